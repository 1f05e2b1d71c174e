"""The native (C++) Pinocchio calls of the right-hand side against the same calls from Python."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from r2m2_pin import native
from r2m2_pin.dynamics import Commands, Failures
from r2m2_pin.forces import GEODETIC
from r2m2_pin.run import prepare
from r2m2_pin.simulation import initial_configuration


def _require_native() -> None:
    """Skip a test of the native path where the extension cannot be had; in CI (CI=true) that
    is a failure: .ci/run installs the compiler, so a missing path is a broken build."""
    if native.load() is None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"the native extension is missing in CI: {native.why_not()}")
        pytest.skip(native.why_not())


@pytest.mark.skipif(
    shutil.which(os.environ.get("CXX", "g++")) is None and os.environ.get("CI") != "true",
    reason="no compiler",
)
def test_the_extension_builds_where_a_compiler_is():
    assert native.load() is not None, native.why_not()
    assert native.cached()


def _state(plant, prepared):
    q, v, x = initial_configuration(plant, prepared.initial)
    rng = np.random.default_rng(5)
    v = v.copy()
    v[:6] += [300.0, 2.0, -3.0, 0.01, -0.02, 0.005]
    v[6:] = rng.normal(0.0, 0.05, plant.nv - 6)
    q[plant.gimbal_q] = rng.normal(0.0, 0.02, plant.gimbal_q.size)
    q[plant.fin_q] = rng.normal(0.0, 0.05, plant.fin_q.size)
    ne, nr = plant.ne, plant.nr
    cmd = Commands(np.full(ne, 0.8), np.full(len(plant.gimbal_q), 0.01),
                   np.full(plant.nf, 0.02), np.zeros(nr))  # fmt: skip
    held = plant.hold(cmd, Failures(np.ones(ne), np.ones(ne, bool), np.zeros(nr, bool)))
    return q, v, x, held


@pytest.mark.parametrize("scenario", ["benchmark-ascent", "booster-return"])
def test_native_rhs_equals_the_python_calls(scenario):
    """Base and joint accelerations and state derivatives with the native calls equal those
    of the same calls from Python to 1e-13 relative (Eigen's 6x6 product against NumPy's:
    round-off), for a vehicle with fins and gimbals and one with legs."""
    _require_native()
    prepared = prepare(scenario)
    plant = prepared.plant
    q, v, x, held = _state(plant, prepared)
    a_native, xd_native = plant.rhs(10.0, q, v, x, held)
    plant._native = None
    a_python, xd_python = plant.rhs(10.0, q, v, x, held)
    scale = np.abs(a_python).max()
    np.testing.assert_allclose(a_native, a_python, rtol=0, atol=1e-13 * scale)
    np.testing.assert_array_equal(xd_native, xd_python)
    assert np.abs(a_python[:6]).max() > 1.0  # a real solve, not zeros


def test_without_the_extension_the_python_path_flies():
    code = (
        "from r2m2_pin import native; from r2m2_pin.run import prepare;"
        "r = prepare('dropped-sphere').run(); print(native.load(), native.why_not(), r.status)"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, R2M2_NATIVE="0"), timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr[-1500:]
    assert "None disabled by R2M2_NATIVE=0" in run.stdout and run.stdout.split()[-1] != "error"


@pytest.mark.parametrize("wind", [False, True])
def test_one_call_rhs_equals_the_separate_calls(wind):
    """The whole right-hand side in one native call (tank and force kernels as C callbacks)
    gives the accelerations, state derivatives, loads and wind of the separate calls exactly
    (the same compiled code on the same inputs), with and without a scenario wind; it is used
    only where it applies (not on legs or a flexible vehicle)."""
    _require_native()
    over = {"wind.profile": "wind/representative.csv", "wind.scale": 1.2} if wind else None
    prepared = prepare("benchmark-ascent", over)
    plant = prepared.plant
    q, v, x, held = _state(plant, prepared)
    plant.rhs(0.0, q, v, x, held)  # sets it up
    assert plant._fast is not None
    r0 = q[:3].copy()
    for t, alt in ((10.0, 4000.0), (40.0, 11000.0)):  # up through the wind profile
        q[:3] = r0 * (1.0 + alt / np.linalg.norm(r0))
        a_one, xd_one = plant.rhs(t, q, v, x, held)
        sc_one = plant._sc.copy()
        fast, plant._fast = plant._fast, None
        a_sep, xd_sep = plant.rhs(t, q, v, x, held)
        plant._fast = fast
        np.testing.assert_array_equal(a_one, a_sep)
        np.testing.assert_array_equal(xd_one, xd_sep)
        np.testing.assert_array_equal(sc_one, plant._sc)
        assert np.abs(a_one[:6]).max() > 1.0
        assert (np.abs(plant._wind).max() > 0.5) == wind
    assert prepare("benchmark-ascent-flex").plant._native_rhs() is None  # passive: mixed solve


def test_legs_take_the_one_call_path_only_while_idle():
    """A vehicle with landing legs evaluates in one native call while its legs are stowed and
    far above the ground (the same numbers as the separate calls); once deployment is
    commanded, a whole native step is refused and every evaluation takes the legs' model."""
    _require_native()
    prepared = prepare("booster-return")
    plant = prepared.plant
    q, v, x, held = _state(plant, prepared)
    a_one, xd_one = plant.rhs(50.0, q, v, x, held)
    assert plant._fast is not None and plant.legs.idle(float(plant._sc[GEODETIC + 2]))
    fast, plant._fast = plant._fast, None
    a_sep, xd_sep = plant.rhs(50.0, q, v, x, held)
    plant._fast = fast
    np.testing.assert_array_equal(a_one, a_sep)
    np.testing.assert_array_equal(xd_one, xd_sep)
    assert plant.native_step(50.0, q, v, x, 0.02, held, False) is not None
    plant.legs.deploy_at = 40.0
    assert not plant.legs.idle(1e9)
    assert plant.native_step(50.0, q, v, x, 0.02, held, False) is None
    a_dep, _ = plant.rhs(50.0, q, v, x, held)
    assert np.abs(a_dep[plant.legs.v_idx]).max() > 0.0  # the deployment servos act


def test_one_call_step_equals_the_python_step():
    """A whole RKMK4 step in one native call (its stage algebra as callbacks, Pinocchio's
    integrate) gives exactly the state of rkmk4_step over the same right-hand side, and is
    refused on the pad (the held base takes the separate path)."""
    from r2m2_pin.integrator import rkmk4_step

    _require_native()
    prepared = prepare("benchmark-ascent")
    plant = prepared.plant
    q, v, x, held = _state(plant, prepared)
    one = plant.native_step(30.0, q, v, x, 0.04, held, False)
    fast, plant._fast = plant._fast, None  # the RHS from its separate calls

    def f(tt, qq, vv, xx):
        return plant.rhs(tt, qq, vv, xx, held, False)

    two = rkmk4_step(plant.model, f, 30.0, q, v, x, 0.04)
    plant._fast = fast
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)
    assert np.abs(one[1] - v).max() > 1e-3  # it moved
    assert plant.native_step(30.0, q, v, x, 0.04, held, True) is None
