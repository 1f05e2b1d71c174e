"""Frozen-time stability analysis: margins against python-control on a known loop, and the
benchmark's rigid-body figures against closed forms.

- The margin computation (frequency response of L(z), python-control's FRD margins) on a
  discretized third-order loop: gain and phase margins equal python-control's own state-space
  answer for this small, well-conditioned system (1e-3: the 4000-point grid's interpolation).
- Aerodynamically unstable benchmark at max q: the open-loop pitch divergence rate lies within
  5 % of sqrt(M_alpha) (the rigid-body pole; lift and pitch damping shift it by ~3 %), and the
  TVC effectiveness (engine held at its angle: the servo's tail-wags-dog reaction removed)
  equals T l / I_yy from the recorded thrust, the pivot-to-CoM lever and the centroidal inertia
  (2 %: the thrust's own moment is all the closed form knows).
- The shipped controller closes every loop: finite phase margins above 30 deg in pitch and yaw
  and only the slow trajectory drift left growing (< 0.05 1/s).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from r2m2_pin.linear.analysis import _margins, analyse
from r2m2_pin.run import prepare


def test_margins_match_python_control_on_a_known_loop():
    T = 0.04
    L = control.c2d(control.ss(control.tf([2.0], [1.0, 3.0, 2.0, 0.0])), T, "zoh")
    mine = _margins(L, T)
    gm, pm, _, _, wc, _ = control.stability_margins(L)
    assert mine["gain_margin_high_db"] == pytest.approx(20 * math.log10(gm), rel=1e-3)
    assert mine["phase_margin_deg"] == pytest.approx(pm, rel=1e-3)
    assert mine["crossover_rad_s"] == pytest.approx(wc, rel=1e-3)
    assert mine["delay_margin_s"] == pytest.approx(math.radians(pm) / wc, rel=2e-3)


@pytest.fixture(scope="module")
def max_q():
    prepared = prepare("benchmark-ascent", {"end.time": 46.0})
    models, rows = analyse(prepared, [45.0])
    return prepared, models[0], rows


def test_unstable_pitch_pole_and_tvc_effectiveness_closed_forms(max_q):
    prepared, lm, rows = max_q
    pitch = next(r for r in rows if r.axis == "pitch")
    assert pitch.m_alpha > 0 and pitch.static_margin_cal < 0, "the benchmark is unstable"
    divergence = np.linalg.eigvals(lm.A).real.max()
    assert divergence == pytest.approx(math.sqrt(pitch.m_alpha), rel=0.05)
    engines = prepared.layout.engines
    result = prepare("benchmark-ascent", {"end.time": 46.0}).run()
    k = int(np.argmin(np.abs(result["t"] - lm.time)))
    thrust = result["thrust"][k]
    lever = result["com_B"][k, 0] - np.array([e.pivot_A[0] for e in engines])
    inertia = lm.condition["inertia_yy"]
    closed = float((thrust * lever).sum() / inertia)
    assert abs(pitch.m_delta_tvc) == pytest.approx(closed, rel=0.02)


def test_the_shipped_controller_closes_the_loops(max_q):
    _, _, rows = max_q
    for r in rows:
        assert r.closed_loop_growth < 0.05
        if r.axis in ("pitch", "yaw"):
            assert 30.0 < r.phase_margin_deg < 90.0 and r.crossover_rad_s > 1.0
            assert r.gain_margin_low_db < 0.0 and r.delay_margin_s > 0.1


def test_the_scheduled_benchmark_autopilot_keeps_its_margins_along_the_flight():
    """The shipped gain schedule (kp = 3^2 + M_alpha, kd = 4.8): at every frozen point while
    the engines burn, gain margins of at least 6 dB both ways and 30 deg of phase in pitch and
    yaw (measured: >= 10.5 dB reduction, >= 24 dB increase, >= 44 deg)."""
    _, rows = analyse(prepare("benchmark-ascent", {"end.time": 91.0}), [10.0, 45.0, 60.0, 90.0])
    for r in rows:
        if r.axis == "roll":
            assert math.isnan(r.phase_margin_deg)  # RCS only: no linear loop to measure
            continue
        assert -r.gain_margin_low_db >= 6.0 and r.gain_margin_high_db >= 6.0, r
        assert r.phase_margin_deg >= 30.0, r


def test_gain_schedule_interpolates_and_holds():
    prepared = prepare("benchmark-ascent", {"end.time": 1.0})
    ctl = prepared.gnc.controller
    times, kp, kd = ctl.schedule
    mid = 0.5 * (times[8] + times[9])
    np.testing.assert_allclose(ctl.gains(mid)[0], 0.5 * (kp[8] + kp[9]))
    np.testing.assert_allclose(ctl.gains(-5.0)[1], kd[0])
    np.testing.assert_allclose(ctl.gains(500.0)[0], kp[-1])
    from r2m2_pin.errors import SpecError

    bad = {
        "controller.schedule": {
            "time": [0.0, 1.0],
            "kp": [[1.0, 1.0, 1.0]],
            "kd": [[1.0, 1.0, 1.0]] * 2,
        }
    }
    with pytest.raises(SpecError, match=r"controller\.schedule\.kp.*one row per time"):
        prepare("benchmark-ascent", bad)


def test_cli_analysis_writes_margins_and_figures(tmp_path):
    import csv

    from r2m2_pin.cli import main

    argv = ["linearize", "benchmark-ascent", "--times", "20,45", "--analysis"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "margins.csv").open()))
    assert [(round(float(r["time"])), r["axis"]) for r in rows] == [
        (20, "roll"),
        (20, "pitch"),
        (20, "yaw"),
        (45, "roll"),
        (45, "pitch"),
        (45, "yaw"),
    ]
    assert float(rows[4]["phase_margin_deg"]) > 30.0
    for name in ("margins.png", "nichols.png", "linear_models.npz"):
        assert (tmp_path / name).stat().st_size > 0


def test_the_margins_read_the_same_in_the_table_and_the_figures(tmp_path, monkeypatch, capsys):
    """The console's gain reduction is the figure's (positive dB), the requirement lines are
    labelled, roll's empty rows say why, and the Nichols chart holds the pitch and yaw loops of
    every frozen time with frequency marks."""
    import r2m2_pin.plots as plots
    from r2m2_pin.cli import main

    figures = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.setdefault(path.name, fig))
    argv = ["linearize", "benchmark-ascent", "--times", "20", "45", "--analysis"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    rows = [
        line.split() for line in text.splitlines() if line.strip().startswith(("20.00", "45.00"))
    ]
    pitch = [r for r in rows if len(r) > 2 and r[1] == "pitch"]
    gm, _, nichols = figures["margins.png"].axes[0], None, figures["nichols.png"].axes[0]
    reduction = next(ln for ln in gm.lines if ln.get_label() == "pitch: reduction")
    np.testing.assert_allclose([float(r[2]) for r in pitch], reduction.get_ydata(), atol=0.01)
    assert all(float(r[2]) > 0.0 for r in pitch)
    labels = [t.get_text() for t in gm.get_legend().get_texts()]
    assert "6 dB requirement" in labels
    pm = figures["margins.png"].axes[1]
    assert "30 deg requirement" in [t.get_text() for t in pm.get_legend().get_texts()]
    assert "without a linear actuator" in text and "roll on the on-off RCS" in text
    loops = [t.get_text() for t in nichols.get_legend().get_texts()]
    assert {"pitch, t = 20.0 s", "yaw, t = 20.0 s", "pitch, t = 45.0 s", "yaw, t = 45.0 s"} <= set(
        loops
    )
    assert sum(1 for ln in nichols.lines if ln.get_marker() == "o") >= 8  # frequency marks


def _frozen_closed_loop(prepared, lm, state, axis: int, gain: float, horizon=12.0, dt=0.01):
    """The frozen nonlinear plant under the scenario's own (nonlinear) controller, with the
    moment command of ``axis`` scaled by ``gain`` about its value at the point: perturbation
    dynamics d(dz)/dt = f(z0 (+) dz, u(z)) - f(z0, u0), zero-order hold at the controller's
    period, from a 1 mrad attitude error. Returns the time series of the body rate of ``axis``.
    """
    import pinocchio as pin

    from r2m2_pin.dynamics import Commands, Failures
    from r2m2_pin.navigation import navigation

    t, plant, q, v, x, _ = state
    gnc = prepared.gnc
    gnc.allocator.rcs_deadband = 1e12  # a linear loop: no on/off thrusters
    nv = plant.nv
    dyn = slice(plant.state_layout.n_tanks, plant.state_layout.size)
    failures = Failures(np.ones(plant.ne), np.ones(plant.ne, bool), np.zeros(plant.nr, bool))

    def held(z, M0):
        qq = pin.integrate(plant.model, q, z[:nv])
        xx = x.copy()
        xx[dyn] += z[2 * nv :]
        nav = navigation(plant, t, qq, v + z[nv : 2 * nv], xx)
        M, _, _, throttle = gnc.moment_command(t, nav, prepared.vehicle)
        if M0 is not None:
            M = M.copy()
            M[axis] = M0[axis] + gain * (M[axis] - M0[axis])
        gimbal, fins, _ = gnc.allocator(t, nav, M, prepared.vehicle, throttle)
        return plant.hold(Commands(throttle, gimbal, fins, np.zeros(plant.nr, bool)), failures), M

    def f(z, h):
        qq = pin.integrate(plant.model, q, z[:nv])
        vv, xx = v + z[nv : 2 * nv], x.copy()
        xx[dyn] += z[2 * nv :]
        a, xdot = plant.rhs(t, qq, vv, xx, h)
        J = pin.dIntegrate(plant.model, q, z[:nv], pin.ArgumentPosition.ARG1)
        return np.concatenate((np.linalg.solve(J, vv), a, xdot[dyn]))

    n = lm.A.shape[0]
    h0, M0 = held(np.zeros(n), None)
    f0 = f(np.zeros(n), h0)
    z = np.zeros(n)
    z[3 + axis] = 1e-3
    rate = lm.states.index(("p", "q", "r")[axis])
    period = prepared.config.controller_dt
    steps = int(round(period / dt))
    out = []
    for _ in range(int(round(horizon / period))):
        h, _ = held(z, M0)
        for _ in range(steps):
            k1 = f(z, h) - f0
            k2 = f(z + 0.5 * dt * k1, h) - f0
            k3 = f(z + 0.5 * dt * k2, h) - f0
            k4 = f(z + dt * k3, h) - f0
            z = z + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(z[rate])
    return np.array(out), period


def test_reducing_the_loop_gain_by_its_margin_destabilises_the_nonlinear_loop():
    """At max q, the nonlinear frozen loop under the real controller: with the pitch loop gain
    reduced to 1.1x the reported limit it stays stable, at 1/1.1x it diverges, oscillating at
    the reported phase-crossover frequency (within 25 %; measured: the boundary lies within
    5 % of the reported margin)."""
    prepared = prepare("benchmark-ascent", {"end.time": 46.0})
    states = []

    def observer(t, plant, q, v, x, held_in, held):
        if not states and t >= 45.0 - 1e-9:
            states.append((t, plant, q.copy(), v.copy(), x.copy(), held_in))

    prepared.run(observer=observer)
    laws: list = []
    models, rows = analyse(prepare("benchmark-ascent", {"end.time": 46.0}), [45.0], 0, laws)
    pitch = next(r for r in rows if r.axis == "pitch")
    g_low = 10 ** (pitch.gain_margin_low_db / 20.0)
    lm = models[0]
    horizon = 4.0 * 2.0 * math.pi / pitch.phase_crossover_low_rad_s  # four periods
    stable, period = _frozen_closed_loop(prepared, lm, states[0], 1, 1.1 * g_low, horizon)
    unstable, _ = _frozen_closed_loop(prepared, lm, states[0], 1, g_low / 1.1, horizon)
    half = len(stable) // 2
    assert np.abs(stable[half:]).max() < 0.8 * np.abs(stable[:half]).max()  # decays
    assert np.abs(unstable[half:]).max() > 1.5 * np.abs(unstable[:half]).max()  # grows
    crossings = np.flatnonzero(np.diff(np.sign(unstable)) != 0)[1:]  # after the first swing
    frequency = math.pi / (np.diff(crossings).mean() * period)
    assert frequency == pytest.approx(pitch.phase_crossover_low_rad_s, rel=0.25)
