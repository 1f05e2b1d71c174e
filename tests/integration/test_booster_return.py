"""The shipped return mission end to end: ring9_booster with its upper stage lifts off, cuts
off with its reserve, separates, flips, boosts back, flips again, brakes for entry, steers
with its fins, lands on the centre engine at the pad within the touchdown limits."""

import copy
import math
import re

import numpy as np
import pytest

from r2m2_pin.campaign import campaign_report, draw_case, load_campaign
from r2m2_pin.campaign.runner import prepare_case, run_campaign
from r2m2_pin.campaign.spec import validate_cases
from r2m2_pin.paths import resolve_spec
from r2m2_pin.run import prepare

pytestmark = pytest.mark.slow  # end-to-end: pytest -m "not slow" skips it

PHASES = [
    "ascent", "meco", "separation", "flip", "boostback", "coast", "entry_burn",
    "aero_descent", "final_descent", "landing_burn", "terminal", "on_the_legs",
]  # fmt: skip


@pytest.fixture(scope="module")
def mission():
    p = prepare("booster-return", {"integrator.output_dt": 0.04})  # a sample every step
    return p, p.run()


def test_the_mission_lands_within_the_limits(mission):
    p, r = mission
    assert r.status == "landed", r.message
    td = r.summary["touchdown"]
    assert set(td) >= {"time", "vertical_speed", "horizontal_speed", "tilt", "angular_rate",
                       "miss_distance", "propellant"}  # fmt: skip
    assert 0.0 < td["vertical_speed"] <= 2.0
    assert td["horizontal_speed"] <= 1.0 and td["miss_distance"] <= 5.0
    assert td["tilt"] <= math.radians(2.0) and td["angular_rate"] <= math.radians(5.0)
    assert td["propellant"] > sum(t.residual_mass for t in p.layout.tanks)
    assert [ph["name"] for ph in r.summary["phases"]] == PHASES


def test_the_stage_settles_on_its_legs(mission):
    """The legs deploy in the terminal descent, the feet touch, the engine cuts off, and the
    stage comes to rest on four loaded legs: their normal forces then carry its weight under
    the effective gravity at the pad (0.5 %: the last sample still rocks by 0.05 deg)."""
    p, r = mission
    td = r.summary["touchdown"]
    assert td["time"] < td["settled_time"] < r["t"][-1]
    assert len(td["max_leg_force"]) == 4 and min(td["max_leg_force"]) > 0.0
    kinds = [e["event"] for e in r.events]
    assert kinds.index("legs_deploy") < kinds.index("touchdown")
    angle = r["leg_angle"][-1]
    np.testing.assert_allclose(angle, np.radians(135.0), atol=1e-6)
    normal = r["leg_force"][-1][:, 0]
    assert np.all(normal > 0.0) and np.all(r["leg_stroke"][-1] > 0.0)
    g_eff = 9.78  # normal gravity at 5.2 deg latitude (the centrifugal term included), m/s^2
    assert normal.sum() == pytest.approx(r["mass"][-1] * g_eff, rel=5e-3)
    assert np.nanmax(r["thrust"][-1]) < 1.0  # the engine is off


def test_the_touchdown_record_is_the_contact_free_state(mission):
    """The record at the first foot contact is the state just before it, against the channels
    of the last four samples before the contact (every 40 ms step) extrapolated to the contact
    instant by a cubic: vertical and horizontal speed within 1e-3 (measured 1e-6), the angular
    rate within 1 % (its extrapolation crosses the controller's held-command kinks: 0.5 %). A
    record taken from a trial step past the contact carries a stage of the dampers' impulse:
    0.6 % in speed, 5 % in rate."""
    p, r = mission
    td, t = r.summary["touchdown"], r["t"]
    before = np.flatnonzero(t < td["time"])[-4:]
    assert td["time"] - t[before[-1]] <= 0.04 + 1e-9

    def at_contact(values):
        fits = [np.polyfit(t[before] - td["time"], values[before, i], 3) for i in range(3)]
        return np.array([fit[-1] for fit in fits])

    v_N = at_contact(r["v_rel_N"])
    assert td["vertical_speed"] == pytest.approx(v_N[2], rel=1e-3)
    assert td["horizontal_speed"] == pytest.approx(math.hypot(v_N[0], v_N[1]), rel=1e-3)
    x, y, z, w0 = r["quat_IB"][before[-1]]  # (x, y, z, w); the attitude moves by 1e-4 rad
    R_IB = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w0), 2 * (x * z + y * w0)],
        [2 * (x * y + z * w0), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w0)],
        [2 * (x * z - y * w0), 2 * (y * z + x * w0), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    omega_planet_B = R_IB.T @ np.array([0.0, 0.0, p.plant.options.planet.rate])
    w = at_contact(r["omega_B"]) - omega_planet_B  # relative to the ground
    assert td["angular_rate"] == pytest.approx(float(np.linalg.norm(w)), rel=1e-2)


def test_mass_bookkeeping_closes_over_the_mission(mission):
    """Lift-off mass = touchdown mass + the upper stage + the propellant burned (< 1 kg)."""
    p, r = mission
    ch = r.channels
    upper = next(s for s in p.layout.structures if s.name == "upper").mass
    burned = ch["propellant"][0].sum() - np.nansum(ch["propellant"][-1])
    assert abs(ch["mass"][0] - ch["mass"][-1] - upper - burned) < 1.0


def test_engines_loads_and_relights_stay_within_their_limits(mission):
    p, r = mission
    ch = r.channels
    assert r.summary["max_q_dyn"] < 60e3 and np.max(ch["load_factor"]) < 5.0
    assert max(r.summary["relights"].values()) <= p.scenario.mission.max_ignitions
    lit = ch["throttle"][ch["throttle"] > 0.0]
    assert lit.min() >= p.scenario.propulsion.min_throttle - 1e-12 or lit.size == 0
    # the landing burn runs the centre engine alone
    phase = ch["phase"]
    k = PHASES.index("landing_burn")
    others = np.nan_to_num(ch["thrust"][phase == k][:, 1:])
    assert np.all(others < 1.0) and np.all(ch["thrust"][phase == k][5:, 0] > 0.0)


def test_dispersion_draws_edit_copies_not_the_campaign(tmp_path):
    """Draws inside a list the campaign's overrides give (a gust's direction) change that run's
    copy only: run 0 and run 1 differ, the campaign's overrides stay as written."""
    c = load_campaign("booster-return-dispersions", runs=2)
    before = copy.deepcopy(c.spec.overrides)
    cases = [draw_case(c, k) for k in range(2)]
    validate_cases(c, cases)
    specs = [prepare_case(case).scenario for case in cases]
    assert c.spec.overrides == before
    d0, d1 = (s.wind.gusts[1].direction_N for s in specs)
    assert d0 != d1
    assert specs[0].navigation.seed != specs[1].navigation.seed  # each run its sensor errors


def test_the_dispersion_campaign_counts_landings_and_draws_the_footprint(tmp_path):
    c = load_campaign("booster-return-dispersions", runs=2)
    out = tmp_path / "mc"
    rows = run_campaign(c, out, serial=True).rows
    assert {r["status"] for r in rows} <= {"landed", "crashed"}
    report = campaign_report(out)
    landing = report["landing"]
    assert landing["landed"] + landing["crashed"] == 2
    assert landing["success_rate"] == sum(r["status"] == "landed" for r in rows) / 2
    assert report["failed_runs"] == sorted(r["run"] for r in rows if r["status"] != "landed")
    assert "landing.png" in report["figures"] and (out / "landing.png").stat().st_size > 10_000
    margin = report["statistics"]["touchdown_propellant_margin"]
    assert margin["n"] == 2 and margin["min"] > 0.0
    for r in rows:  # the footprint columns are the touchdown record's
        assert math.hypot(r["touchdown_north"], r["touchdown_east"]) == pytest.approx(
            r["touchdown_miss_distance"], rel=1e-9
        )


def test_the_mission_figures(mission, tmp_path):
    """The mission's own figures: trajectory with phase markers, timeline, touchdown state."""
    from r2m2_pin.plots import plot_result

    _, r = mission
    names = {p.name for p in plot_result(r, tmp_path)}
    assert {"mission_trajectory.png", "mission_timeline.png", "touchdown.png"} <= names
    assert {"actuators.png", "trajectory.png"} <= names  # TVC and fins command vs actual
    for name in ("mission_trajectory.png", "mission_timeline.png", "touchdown.png"):
        assert (tmp_path / name).stat().st_size > 20_000


def test_the_mission_figures_read_cleanly(mission, tmp_path, monkeypatch):
    """What a reader of the mission figures sees: a colour of its own per phase, no phase
    label on top of another, one unit per axis of the ground track, the throttle of each
    engine as flown (no offsets) with its legend beside the panel, and the axial load factor
    positive under thrust."""
    import math

    from matplotlib.colors import to_hex

    import r2m2_pin.plots as plots

    figures = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.setdefault(path.name, fig))
    _, r = mission
    plots.plot_result(r, tmp_path)
    phases, throttle, _, _, load = figures["mission_timeline.png"].axes
    bars = [to_hex(b.get_facecolor()) for b in phases.patches]
    assert len(bars) == len(r.summary["phases"]) >= 12 and len(set(bars)) == len(bars)
    names = r.summary["parts"]["engines"]
    assert [ln.get_label() for ln in throttle.lines[: len(names)]] == names
    for k, line in enumerate(throttle.lines[: len(names)]):
        np.testing.assert_array_equal(line.get_ydata(), r["throttle"][:, k])
    anchor = throttle.get_legend().get_bbox_to_anchor().transformed(throttle.transAxes.inverted())
    assert anchor.x0 >= 0.99  # beside the panel, not over the data
    axial = next(ln for ln in load.lines if "axial" in ln.get_label())
    burning = r["thrust"].sum(axis=1) > 1e5
    assert np.median(np.asarray(axial.get_ydata())[burning]) > 1.0
    trajectory = figures["mission_trajectory.png"].axes
    assert "[km]" in trajectory[2].get_xlabel() and "[km]" in trajectory[2].get_ylabel()
    ax = trajectory[0]
    spots = [ax.transAxes.inverted().transform(ax.transData.transform(t.xy)) for t in ax.texts]
    for i, a in enumerate(spots):
        for b in spots[i + 1 :]:
            assert math.hypot(*(a - b)) > 0.05, "two phase labels on top of each other"


def test_the_animation_poses_the_legs(mission):
    """The animation's joint setter puts each recorded leg angle on its deploy joint: stowed
    at lift-off, 135 deg at the end."""
    import pinocchio as pin

    from r2m2_pin.viz import _joint_setter

    p, r = mission
    model = pin.buildModelFromXML(r.vehicle_urdf, pin.JointModelFreeFlyer())
    joints = _joint_setter(model, r.summary["parts"])
    legs = r.summary["parts"]["legs"]
    assert len(legs) == 4
    for k, expected in ((0, 0.0), (-1, math.radians(135.0))):
        q7 = joints({"tvc": r["tvc"][k], "fins": r["fins"][k], "legs": r["leg_angle"][k]})
        for name in legs:
            iq = model.idx_qs[model.getJointId(f"{name}_deploy")] - 7
            assert q7[iq] == pytest.approx(expected, abs=1e-6)


def test_the_terminal_descent_begins_with_the_feet_at_the_gate(mission):
    """The terminal phase waits for height_below = 15 m: the deployed feet (the lowest point,
    2.65 m below the engine exits) 15 m above the pad (linear interpolation between 0.2 s
    samples of a descent braking at up to 10 m/s^2: a dt^2 / 8 = 5 cm)."""
    from r2m2_pin.legs import deployed_feet_A

    p, r = mission
    start = next(ph["start"] for ph in r.summary["phases"] if ph["name"] == "terminal")
    x_feet = float(deployed_feet_A(p.layout)[:, 0].min())
    exits = min(e.pivot_A[0] + e.exit_offset for e in p.layout.engines)
    assert x_feet < exits - 2.0
    height = -r["r_site_T"][:, 2] - (r["com_B"][:, 0] - x_feet)
    assert np.interp(start, r["t"], height) == pytest.approx(15.0, abs=0.05)


def _stated(text: str, pattern: str) -> tuple[float, float]:
    """The figure a comment states (first group of ``pattern``) and half its last digit."""
    match = re.search(pattern, text)
    assert match, f"no {pattern!r} in the spec's comments"
    figure = match.group(1)
    decimals = len(figure.split(".")[1]) if "." in figure else 0
    return float(figure), 0.5 * 10.0**-decimals


def test_the_spec_comments_state_the_mission_as_it_flies(mission):
    """The figures booster-return.toml and ring9_booster.toml state of the flown mission (the
    propellant budget, the landed mass, the struts' static compression and damping ratio) are
    those of the run, to the digits they are written with."""
    p, r = mission
    budget = resolve_spec("booster-return", "scenario").read_text()
    phases = {ph["name"]: ph["propellant"] for ph in r.summary["phases"]}
    burns = {
        r"boostback \(3 engines\): ([\d.]+) t": phases["boostback"] - phases["coast"],
        r"entry burn \(3 engines\): ([\d.]+) t": phases["entry_burn"] - phases["aero_descent"],
        r"landing burn \(centre\n#\s+engine\): ([\d.]+) t": (
            phases["landing_burn"] - phases["terminal"]
        ),
        r"terminal descent: ([\d.]+) t": phases["terminal"] - phases["on_the_legs"],
        r"left at touchdown ([\d.]+) t": r.summary["touchdown"]["propellant"],
        r"of which ([\d.]+) t usable": r.summary["touchdown"]["propellant_margin"],
    }
    for pattern, kg in burns.items():
        figure, half = _stated(budget, pattern)
        assert abs(kg / 1000.0 - figure) <= half + 1e-9, (pattern, kg)
    vehicle = resolve_spec("ring9_booster", "vehicle").read_text()
    leg = p.layout.legs[0]
    landed = float(r["mass"][-1])
    figure, half = _stated(vehicle, r"the landed stage \(([\d.]+) t\)")
    assert abs(landed / 1000.0 - figure) <= half
    figure, half = _stated(vehicle, r"compresses each strut ([\d.]+) m")
    assert abs(float(np.mean(r["leg_stroke"][-1])) - figure) <= half + 2e-3  # it still rocks
    zeta = leg.damping / (2.0 * math.sqrt(leg.stiffness * landed / len(p.layout.legs)))
    figure, half = _stated(vehicle, r"damping ratio ([\d.]+) of one leg's share")
    assert abs(zeta - figure) <= half
