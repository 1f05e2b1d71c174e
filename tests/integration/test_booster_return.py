"""The shipped return mission end to end: ring9_booster with its upper stage lifts off, cuts
off with its reserve, separates, flips, boosts back, flips again, brakes for entry, steers
with its fins, lands on the centre engine at the pad within the touchdown limits."""

import math

import numpy as np
import pytest

from r2m2_pin.run import prepare

PHASES = [
    "ascent", "meco", "separation", "flip", "boostback", "coast", "entry_burn",
    "aero_descent", "final_descent", "landing_burn", "terminal",
]  # fmt: skip


@pytest.fixture(scope="module")
def mission():
    p = prepare("booster-return")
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
