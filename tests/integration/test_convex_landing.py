"""booster-return-convex: the landing burn planned on board by the convex programme."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from r2m2_pin.gnc.planner import ConvexPlanner, DescentPlan
from r2m2_pin.navigation import NavState
from r2m2_pin.run import prepare

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def flown():
    p = prepare("booster-return-convex")
    return p, p.run()


@pytest.fixture(scope="module")
def diverted():
    return prepare("booster-return-convex", {"mission.convex_divert": 300.0}).run()


def _planner(p):
    return next(t for t in p.fsw.tasks if t.name == "planner")


def test_the_convex_landing_lands_within_the_limits(flown):
    """The nominal mission on its navigation filter, its landing burn flown on the plans:
    landed within the touchdown limits; about a solve a second over the burn, every optimal
    plan tight (||T|| = Gamma at every node to 1e-6 relative: the relaxation is lossless on
    the shipped case)."""
    p, r = flown
    assert r.status == "landed", r.message
    c = r.summary["convex"]
    assert c["plans"] >= 10 and c["first_plan"]["status"] == "optimal"
    assert 0.0 < c["first_plan"]["fuel"] < 10_000.0
    gaps = [e["gap"] for e in _planner(p).log if e["status"] == "optimal"]
    assert len(gaps) >= 10 and max(gaps) < 1e-6


def test_a_failed_solve_falls_back_to_the_braking_law(flown):
    """A gate out of reach (the stage 2 km higher and falling at 900 m/s): the planner logs
    the solver's status and publishes no plan; guidance then drops its plan and the convex
    law flies the braking law's thrust."""
    p, _ = flown
    planner, guidance = _planner(p), p.gnc.guidance
    fresh = ConvexPlanner(guidance, planner.params, planner.min_throttle)
    phase = next(ph for ph in p.scenario.phases if ph.guidance == "convex")
    fresh.enter_phase(phase, 0.0, {})
    nav = p.fsw.bus[NavState]
    vehicle = p.fsw.bus[type(p.vehicle)]
    up = nav.r_I / np.linalg.norm(nav.r_I)
    fast = replace(nav, r_I=nav.r_I + 2000.0 * up, v_I=nav.v_I - 900.0 * up)
    msg = fresh.step(nav.t, {NavState: fast, type(vehicle): vehicle})
    assert isinstance(msg, DescentPlan) and msg.plan is None
    assert msg.status != "optimal" and fresh.log[-1]["status"] == msg.status
    guidance.take_plan(msg)
    assert guidance.plan is None
    before = guidance.fallback_frames
    guidance.enter(phase, nav.t, fast, vehicle)
    guidance(nav.t, fast, vehicle)
    assert guidance.fallback_frames == before + 1


def test_the_flight_ends_where_the_plan_does(flown):
    """Plan against flight: at the last plan's end (the gate above the pad) the flown CoM
    (the recorded truth) is within 5 m and 0.5 m/s of the plan's final state (measured 3.4 m,
    0.19 m/s, the position almost all height: the last 5 s fly the braking law's closed loop,
    which reaches the gate's height a little early; issue 28 asks for 2 m and 0.5 m/s), and
    the summary holds every plan flown for landing_plan.png."""
    _, r = flown
    c = r.summary["convex"]
    g = c["gate_error"]
    assert g is not None and g["position"] < 5.0 and g["velocity"] < 0.5, g
    assert len(c["plans_flown"]) == sum(e["status"] == "optimal" for e in c_log(flown))


def c_log(flown):
    p, _ = flown
    return _planner(p).log


def test_a_divert_of_300_m_lands_on_the_new_target(diverted):
    """The target moved 300 m right of the track at ignition (mission.convex_divert): the
    stage lands within the 5 m limit of the new target, about 300 m from the site."""
    r = diverted
    assert r.status == "landed", r.message
    td, c = r.summary["touchdown"], r.summary["convex"]
    assert np.hypot(*c["target_T"]) == pytest.approx(300.0)
    assert td["miss_distance"] < 5.0
    assert np.hypot(*td["position_T"]) == pytest.approx(300.0, abs=5.0)


def test_a_divert_of_300_m_is_flown_to_the_new_target(diverted):
    """The divert moves the touchdown: the stage comes down within 15 m of the new target,
    300 m right of the track, and the touchdown is judged against that target."""
    r = diverted
    td, c = r.summary["touchdown"], r.summary["convex"]
    assert np.hypot(*c["target_T"]) == pytest.approx(300.0)
    az = r.summary["landing_site"]["azimuth"]
    right = 300.0 * np.array((-np.sin(az), np.cos(az)))
    assert np.allclose(c["target_T"], right)
    miss = float(np.hypot(*(np.asarray(td["position_T"]) - right)))
    assert td["miss_distance"] == pytest.approx(miss, abs=1e-6) and miss < 15.0


def test_landing_plan_figure(flown, tmp_path):
    """landing_plan.png is drawn from the plans in the summary (one per optimal solve)."""
    from r2m2_pin.plots import plot_result

    _, r = flown
    out = [p.name for p in plot_result(r, tmp_path)]
    assert "landing_plan.png" in out
    assert (tmp_path / "landing_plan.png").stat().st_size > 20_000
