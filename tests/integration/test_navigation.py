"""Navigation on sensors in the flight loop.

* Mechanisation: error-free IMU, exact alignment, no aiding: the INS follows the truth through
  the whole benchmark ascent, position error < 1 m and attitude < 1e-4 rad (the issue's bounds;
  measured: micrometres and 1e-15 rad up to cut-off, the increments being exact by
  construction).
* The benchmark with navigation "ekf" flies its guidance and control on the EKF: the
  filter's errors lie within its own bounds (chi-square 95 % NEES in >= 90 % of the
  samples, as in the campaign criterion); the bookkept mass stays within 2 % of the truth.
* A GNSS outage grows the filter's sigma; an outlying fix is rejected by the gate.
* Bad sensor specs are refused with the field named.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from r2m2_pin.errors import SpecError
from r2m2_pin.estimation import InsNavigation
from r2m2_pin.run import prepare

EKF = {"navigation.type": "ekf"}  # the shipped sensors, flown (the scenarios default to the truth)
IDEAL = {
    **EKF,
    "sensors.imu": {"preset": "ideal", "station": [10.0, 0.3, 0.0]},
    "sensors.gnss.outages": [{"start": 0.0}],  # no fix at all
    "navigation.initial_sigma_r": 0.0,
    "navigation.initial_sigma_v": 0.0,
    "navigation.initial_sigma_att": 0.0,
}


@pytest.fixture(scope="module")
def shipped():
    p = prepare("benchmark-ascent", EKF)
    return p, p.run()


def test_mechanisation_follows_the_truth_through_the_ascent():
    p = prepare("benchmark-ascent", IDEAL)
    res = p.run()
    ch = res.channels
    ok = np.isfinite(ch["nav_error_r_N"][:, 0])  # (no NEES: the filter's P is zero here)
    assert ok.sum() > 500 and res.summary["t_final"] == pytest.approx(112.0)
    assert np.abs(ch["nav_error_r_N"][ok]).max() < 1.0
    assert np.abs(ch["nav_error_att"][ok]).max() < 1e-4
    assert p.fsw.task("navigation").updates["gnss"] == 0


def test_the_benchmark_flies_on_its_filter(shipped):
    p, res = shipped
    assert isinstance(p.fsw.task("navigation"), InsNavigation)
    assert [t.name for t in p.fsw.tasks][:3] == ["imu", "gnss", "navigation"]
    nav = res.summary["navigation"]
    assert nav["sensors"] == ["imu", "gnss"]
    assert nav["nees_inside_95"] >= 0.9
    assert max(nav["rms_position_N"]) < 1.0 and max(nav["rms_velocity_N"]) < 0.05
    assert nav["updates"]["gnss"] > 1000
    for name in (
        "nav_error_r_N",
        "nav_error_v_N",
        "nav_error_att",
        "nav_sigma_r_N",
        "nav_sigma_v_N",
        "nav_sigma_att",
    ):
        assert res.channels[name].shape[1] == 3
    # the flight software's mass is its own bookkeeping (commanded throttle x nominal flow):
    # 1.2 % under the truth's at cut-off here, the engines lagging their commands
    assert p.fsw.bus[type(p.fsw.task("navigation")).output].mass == pytest.approx(
        res.channels["mass"][-2], rel=0.02
    )
    assert res.status == "ok"


def test_gnss_outage_grows_the_uncertainty():
    p = prepare("benchmark-ascent", {**EKF, "sensors.gnss.outages": [{"start": 40.0, "end": 70.0}]})
    res = p.run()
    ch, t = res.channels, res.channels["t"]
    sig = ch["nav_sigma_r_N"][:, 0]
    before, during, after = (sig[np.searchsorted(t, x)] for x in (39.8, 69.8, 80.0))
    assert during > 5 * before and after < during / 3
    assert p.fsw.task("gnss").outage_epochs == pytest.approx(300, abs=2)


def test_outlying_fix_is_rejected_by_the_gate(shipped):
    p, _ = shipped
    nav = p.fsw.task("navigation")
    fix = nav._frame  # the last IMU frame: the filter has a state
    assert fix is not None
    from r2m2_pin.environment.frames import R_IE
    from r2m2_pin.sensors.messages import GnssFix

    r, v, R = nav._at(nav.t)
    R_EI = R_IE(nav.planet, nav.t).T
    w = np.array([0.0, 0.0, nav.planet.rate])
    before = dict(nav.updates)
    far = GnssFix(
        nav.t,
        R_EI @ (r + np.array([500.0, 0.0, 0.0])),
        R_EI @ (v - np.cross(w, r)),
        np.full(3, 1.5),
        np.full(3, 0.05),
    )
    nav._gnss(far, np.zeros(3))
    assert nav.updates["gnss_rejected"] == before["gnss_rejected"] + 1
    near = GnssFix(nav.t, R_EI @ r, R_EI @ (v - np.cross(w, r)), np.full(3, 1.5), np.full(3, 0.05))
    nav._gnss(near, np.zeros(3))
    assert nav.updates["gnss"] == before["gnss"] + 1


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"sensors.gnss.outages": [{"start": 1.0, "altitude_low": 0.0}]}, "outages[0]"),
        ({"sensors.imu.preset": "consumer"}, "preset"),
        ({"sensors.imu.rate_hz": -5.0}, "rate_hz"),
        ({"navigation.gate_probability": 1.5}, "gate_probability"),
    ],
)
def test_bad_sensor_specs_are_refused(overrides, field):
    with pytest.raises(SpecError, match=re.escape(field)):
        prepare("benchmark-ascent", {**EKF, **overrides})


def test_ekf_without_an_imu_is_refused():
    from r2m2_pin.paths import resolve_spec
    from r2m2_pin.scenario import load_scenario

    s = load_scenario(resolve_spec("benchmark-ascent", "scenario"))
    s = s.model_copy(update={"sensors": s.sensors.model_copy(update={"imu": None})})
    s = s.model_copy(update={"navigation": s.navigation.model_copy(update={"type": "ekf"})})
    with pytest.raises(SpecError, match="sensors.imu"):
        prepare("benchmark-ascent", spec=s)


def test_navigation_figure_draws_errors_inside_their_bounds(shipped, tmp_path):
    import matplotlib.pyplot as plt

    from r2m2_pin import plots

    _, res = shipped
    closed = []
    real_close = plt.close
    plt.close = lambda fig: closed.append(fig)  # keep the figure to look at it
    try:
        path = plots.navigation(res, tmp_path / "navigation.png")
    finally:
        plt.close = real_close
    assert path.exists() and path.stat().st_size > 10_000
    fig = closed[0]
    axes = fig.axes
    assert len(axes) == 9
    assert axes[0].get_ylabel() == "position error [m]"
    assert "east" in axes[1].get_title() and "attitude" in axes[8].get_title()
    # each panel: the error line and the 3-sigma band, with data
    for a in axes:
        assert len(a.lines) == 1 and len(a.collections) == 1
        assert np.isfinite(a.lines[0].get_ydata()).sum() > 500
    assert "navigation.png" in {p.name for p in plots.plot_result(res, tmp_path / "all")}
    real_close(fig)


def _hot_engines(scale: float, overrides: dict):
    """The benchmark whose engines truly give ``scale`` x their nominal thrust, flown 60 s."""
    from r2m2_pin.paths import resolve_spec
    from r2m2_pin.vehicle.spec import load_spec_raw

    path = resolve_spec("benchmark", "vehicle")
    raw = load_spec_raw(path, "vehicle file")
    for engine in raw["engines"]:
        engine["thrust_max_kN" if "thrust_max_kN" in engine else "thrust_max"] *= scale
    p = prepare("benchmark-ascent", {**EKF, "end.time": 60.0, "events": [], **overrides},
                vehicle_raw=raw, vehicle_dir=path.parent)  # fmt: skip
    return p, p.run()


def test_mass_from_the_measured_acceleration_absorbs_a_thrust_error():
    """Engines 3 % hotter than their nominal data: the corrected mass is the true mass / 1.03
    (the mass the nominal thrust gives the measured acceleration: what guidance needs), to
    0.5 % at 60 s (the nominal axial aerodynamic force is the true one here); bookkeeping alone
    stays near the true mass instead (the propellant flow errs by the same 3 %: about 1 %)."""
    p, r = _hot_engines(1.03, {})
    nav, true_mass = p.fsw.bus[InsNavigation.output], float(r["mass"][-1])
    assert nav.mass == pytest.approx(true_mass / 1.03, rel=0.005)
    p, r = _hot_engines(1.03, {"navigation.mass_correction_time": 0.0})
    nav, true_mass = p.fsw.bus[InsNavigation.output], float(r["mass"][-1])
    assert nav.mass == pytest.approx(true_mass, rel=0.02)
    assert abs(nav.mass - true_mass / 1.03) > 0.01 * true_mass


def test_navigation_sees_the_cutoff_and_stops_the_flow(shipped):
    """At the 110 s cut-off the measured axial acceleration drops to the drag's: after five
    frames the filter believes its engines out (the allocator then hands everything to the
    RCS) and no longer bookkeeps their flow."""
    p, res = shipped
    nav = p.fsw.task("navigation")
    assert not nav.engine_on.any()
    rcs = res["t"][res["rcs"].sum(axis=1) > 0]
    assert rcs.min() >= 110.0 and rcs.size > 0
