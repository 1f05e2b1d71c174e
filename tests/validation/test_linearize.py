"""Frozen-time linear models against the nonlinear plant.

Oracle: five-point central differences of the full right-hand side (``Plant.rhs``: loads,
Pinocchio's dynamics and the base solve) on the configuration manifold, q = q0 (+) dq with
d(dq)/dt = dIntegrate(q0, dq)^-1 v, steps 1e-4 (truncation ~1e-13, round-off ~1e-11 of each
block). The linear model (analytic multibody derivatives, central differences of the loads)
must agree to 1e-6 of each block's largest entry, at two flight points of the benchmark with
engines, gimbals and fins in the air and variable mass (frozen).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from r2m2_pin.linear import linearize
from r2m2_pin.linear.linearize import _Loads, linearize_state
from r2m2_pin.run import prepare

TIMES = (30.0, 60.0)


@pytest.fixture(scope="module")
def flight_points():
    prepared = prepare(
        "benchmark-ascent",
        {"end.time": 61.0, "wind.profile": "wind/representative.csv", "abort": {}},
    )
    points = []

    def observer(t, plant, q, v, x, held_in, held):
        if len(points) < len(TIMES) and t >= TIMES[len(points)] - 1e-9:
            points.append((t, plant, q.copy(), v.copy(), x.copy(), held_in))

    prepared.run(observer=observer)
    return points


def _oracle(plant, t, q, v, x, held_in):
    """Five-point differences of the full RHS in the model's states, inputs and wind."""
    nv = plant.nv
    dyn = slice(plant.state_layout.n_tanks, plant.state_layout.size)
    loads = _Loads(plant, t, q, v, x, held_in)
    plant.applied(t, q, v, x, held_in)
    wind0 = plant._wind.copy() if plant.options.wind is not None else np.zeros(3)
    n = 2 * nv + (dyn.stop - dyn.start)
    nu = len(plant.gimbal_q) + plant.nf + plant.ne + plant.nr

    def F(z):
        dq, dv, dx = z[:nv], z[nv : 2 * nv], z[2 * nv : n]
        du, dw = z[n : n + nu], z[n + nu :]
        qq = pin.integrate(plant.model, q, dq)
        vv, xx = v + dv, x.copy()
        xx[dyn] += dx
        a, xdot = plant.rhs(t, qq, vv, xx, loads._inputs(du), wind_N=wind0 + dw)
        J = pin.dIntegrate(plant.model, q, dq, pin.ArgumentPosition.ARG1)
        return np.concatenate((np.linalg.solve(J, vv), a, xdot[dyn]))

    columns = []
    for k in range(n + nu + 3):
        e = np.zeros(n + nu + 3)
        s = 1e-4 * (max(1.0, abs(v[k - nv])) if nv <= k < 2 * nv else 1.0)
        e[k] = s
        columns.append((-F(2 * e) + 8 * F(e) - 8 * F(-e) + F(-2 * e)) / (12 * s))
    J = np.column_stack(columns)
    return J[:, :n], J[:, n : n + nu], J[:, n + nu :]


@pytest.mark.parametrize("k", range(len(TIMES)))
def test_jacobians_match_differences_of_the_nonlinear_plant(flight_points, k):
    t, plant, q, v, x, held_in = flight_points[k]
    lm = linearize_state(plant, t, q, v, x, held_in)
    A, B, E = _oracle(plant, t, q, v, x, held_in)
    nv = plant.nv
    # inputs and wind act on rates, never directly on d(dq)/dt = dv: exactly zero there
    assert not lm.B[:nv].any() and not lm.E[:nv].any()
    for name, mine, ref, blocks in (
        ("A", lm.A, A, (slice(0, nv), slice(nv, 2 * nv), slice(2 * nv, None))),
        ("B", lm.B, B, (slice(nv, 2 * nv), slice(2 * nv, None))),
        ("E", lm.E, E, (slice(nv, 2 * nv), slice(2 * nv, None))),
    ):
        floor = 1e-9 * np.abs(ref).max()  # blocks that are zero up to the oracle's round-off
        for rows in blocks:
            scale = max(np.abs(ref[rows]).max(), floor / 1e-6)
            worst = np.abs(mine[rows] - ref[rows]).max() / scale
            assert worst < 1e-6, f"{name} rows {rows}: {worst:.2e} of {scale:.3g}"
    assert lm.condition["q_dyn"] > 1e3, "the point must be in the atmosphere"


def test_named_signals_and_statespace(flight_points):
    t, plant, q, v, x, held_in = flight_points[0]
    lm = linearize_state(plant, t, q, v, x, held_in)
    sys = lm.statespace()
    assert sys.nstates == len(lm.states) == lm.A.shape[0]
    assert sys.ninputs == len(lm.inputs) + 3 and sys.noutputs == len(lm.outputs)
    assert "main_0_pitch_cmd" in lm.inputs and "fin_0_hinge_angle" in lm.states
    assert sys.input_labels[-3:] == ["wind_N", "wind_E", "wind_D"]
    # outputs: attitude and rates are read straight from the states
    assert lm.C[lm.outputs.index("q"), lm.states.index("q")] == 1.0


def test_linearize_flies_the_nominal_and_returns_models_in_order():
    models = linearize(prepare("benchmark-ascent", {"end.time": 21.0}), [20.0, 10.0])
    assert [m.time for m in models] == pytest.approx([20.0, 10.0], abs=0.05)
    assert models[0].condition["q_dyn"] > models[1].condition["q_dyn"] > 0.0
    with pytest.raises(ValueError, match="no state at t = 30"):
        linearize(prepare("benchmark-ascent", {"end.time": 21.0}), [30.0])
    # a time asked twice is the same sample twice, not the next one
    (once,) = linearize(prepare("benchmark-ascent", {"end.time": 11.0}), [10.0])
    twice = linearize(prepare("benchmark-ascent", {"end.time": 11.0}), [10.0, 10.0])
    assert [m.time for m in twice] == [once.time, once.time]
    np.testing.assert_array_equal(twice[1].A, once.A)


def test_cli_writes_models_that_load_back(tmp_path):
    from r2m2_pin.cli import main

    assert main(["linearize", "benchmark-ascent", "--times", "20,40", "--out", str(tmp_path)]) == 0
    data = np.load(tmp_path / "linear_models.npz")
    assert data["A"].shape[0] == 2 and data["A"].shape[1] == data["A"].shape[2] == len(
        data["states"]
    )
    assert list(data["disturbances"]) == ["wind_N", "wind_E", "wind_D"]
    from scipy.io import loadmat

    mat = loadmat(tmp_path / "linear_models.mat")
    np.testing.assert_array_equal(mat["A"], data["A"])
    assert main(["linearize", "benchmark-ascent", "--times", "x", "--out", str(tmp_path)]) == 2
    # the times also as separate words, as a shell user writes them
    spaced = tmp_path / "spaced"
    assert main(["linearize", "benchmark-ascent", "--times", "20", "40", "--out", str(spaced)]) == 0
    np.testing.assert_array_equal(np.load(spaced / "linear_models.npz")["A"], data["A"])


def _frozen_response(plant, t, q, v, x, held_in, du, dw, lm, horizon=1.0, dt=0.005):
    """Nonlinear and linear responses to an input step ``du`` and a wind step ``dw`` at a point
    frozen in time and mass, as perturbations about it: d(dz)/dt = f(z0 (+) dz, u0 + du) -
    f(z0, u0), the nonlinear system whose linearization the model is (RK4, both)."""
    nv = plant.nv
    dyn = slice(plant.state_layout.n_tanks, plant.state_layout.size)
    loads = _Loads(plant, t, q, v, x, held_in)
    plant.applied(t, q, v, x, held_in)
    wind0 = plant._wind.copy() if plant.options.wind is not None else np.zeros(3)

    def f(z, du_, dw_):
        qq = pin.integrate(plant.model, q, z[:nv])
        vv, xx = v + z[nv : 2 * nv], x.copy()
        xx[dyn] += z[2 * nv :]
        a, xdot = plant.rhs(t, qq, vv, xx, loads._inputs(du_), wind_N=wind0 + dw_)
        J = pin.dIntegrate(plant.model, q, z[:nv], pin.ArgumentPosition.ARG1)
        return np.concatenate((np.linalg.solve(J, vv), a, xdot[dyn]))

    n = lm.A.shape[0]
    zero_u, zero_w = np.zeros_like(du), np.zeros(3)
    f0 = f(np.zeros(n), zero_u, zero_w)

    def nonlinear(z):
        return f(z, du, dw) - f0

    def linear(z):
        return lm.A @ z + lm.B @ du + lm.E @ dw

    out = []
    for rhs in (nonlinear, linear):
        z = np.zeros(n)
        for _ in range(int(round(horizon / dt))):
            k1 = rhs(z)
            k2 = rhs(z + 0.5 * dt * k1)
            k3 = rhs(z + 0.5 * dt * k2)
            k4 = rhs(z + dt * k3)
            z = z + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(z)
    return out


def test_small_steps_match_the_nonlinear_plant_and_the_error_is_quadratic(flight_points):
    """A gimbal-command step and a wind step at max-q-like conditions (t = 60 s): the linear
    response matches the nonlinear one, and the mismatch falls 100x for 10x smaller steps (a
    second-order error: the Jacobians are right)."""
    t, plant, q, v, x, held_in = flight_points[1]
    lm = linearize_state(plant, t, q, v, x, held_in)
    pitch = [k for k, name in enumerate(lm.inputs) if name.endswith("_pitch_cmd")]
    iq = lm.states.index("q")
    for kind in ("gimbal", "wind"):
        errors = []
        for amplitude in (2e-3, 2e-4):
            du, dw = np.zeros(len(lm.inputs)), np.zeros(3)
            if kind == "gimbal":
                du[pitch] = amplitude  # rad on every engine
            else:
                dw[1] = 2000.0 * amplitude  # m/s east: 4 and 0.4 m/s
            nl, li = _frozen_response(plant, t, q, v, x, held_in, du, dw, lm)
            assert abs(nl[iq]) > 0.0
            errors.append((np.abs(nl - li).max(), np.abs(nl).max()))
        (big, size), (small, _) = errors
        assert big < 1e-2 * size, (kind, errors)  # the linear response is the response
        assert small < big / 50.0, (kind, errors)  # the mismatch is quadratic: ~1/100
