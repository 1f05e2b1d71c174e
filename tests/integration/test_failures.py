"""Each failure case of the paper's section 2.6 changes the flight (benchmark, short runs)."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin.errors import SpecError
from r2m2_pin.run import prepare

# abort limits off: these tests measure what a failure does to the flight, however large
SHORT = {"end.time": 30.0, "events": [], "abort": {}}


@pytest.fixture(scope="module")
def nominal():
    return prepare("benchmark-ascent", overrides=SHORT).run()


def _run(extra: dict):
    return prepare("benchmark-ascent", overrides={**SHORT, **extra}).run()


def _event(action, target, time=12.0, value=0.0):
    return {"events": [{"time": time, "action": action, "target": target, "value": value}]}


def test_engine_derating_and_loss(nominal):
    derated = _run(_event("engine_failure", "main_1", value=0.5))
    lost = _run(_event("engine_failure", "main_0", value=0.0))
    t = nominal["t"]
    late = t > 13.0
    assert derated["thrust"][late, 1] == pytest.approx(0.5 * nominal["thrust"][late, 1], rel=1e-3)
    # total loss: the thrust decays with the engine's 0.1 s time constant
    assert np.all(lost["thrust"][late, 0] < 1e-3 * nominal["thrust"][late, 0])
    assert lost.summary["altitude"] < nominal.summary["altitude"] - 100.0
    # an off-axis engine at half thrust needs a compensating TVC deflection (yaw about z)
    assert np.abs(derated["tvc"][late, 1]).max() > 10 * np.abs(nominal["tvc"][late, 1]).max() + 1e-6


def test_tvc_jam_freezes_the_gimbal(nominal):
    jammed = _run(_event("tvc_jam", "main_2", time=10.0))
    t = jammed["t"]
    after = t > 10.0
    angles = jammed["tvc"][after, 4:6]
    assert np.ptp(angles, axis=0).max() < 1e-12, "gimbal frozen at its jam angle"
    assert np.abs(jammed["tvc"][after, 0] - nominal["tvc"][after, 0]).max() > 1e-5


def test_fin_jam_and_rcs_stuck(nominal):
    fin = _run(_event("fin_jam", "fin_0", time=9.0))
    after = fin["t"] > 9.0
    assert np.ptp(fin["fins"][after, 0]) < 1e-12
    assert np.abs(fin["fins"][after, 2] - nominal["fins"][after, 2]).max() > 1e-4
    stuck = prepare(
        "benchmark-ascent",
        overrides={
            "end.time": 112.0,
            "events": [
                {"time": 110.0, "action": "cutoff", "target": "all"},
                {"time": 1.0, "action": "rcs_stuck", "target": "rcs_1"},
                {"time": 1.0, "action": "rcs_stuck", "target": "rcs_2"},
            ],
        },
    ).run()
    full = prepare("benchmark-ascent").run()
    assert np.all(stuck["rcs"][:, 1:3] == 0.0)
    assert full["rcs"][:, 1:3].max() == 1.0, "nominally these thrusters fire after cut-off"


def test_mounting_errors(nominal):
    tilted = _run({"mounting": [{"target": "main_1", "rotation_deg": [0.0, 0.5, 0.0]}]})
    shifted = _run({"mounting": [{"target": "fin_1", "translation": [0.3, 0.0, 0.0]}]})
    late = nominal["t"] > 5.0
    assert np.abs(tilted["tvc"][late, 0] - nominal["tvc"][late, 0]).max() > 1e-4
    assert np.abs(shifted["euler_G"][late] - nominal["euler_G"][late]).max() > 1e-7
    with pytest.raises(SpecError, match=r"mounting\[0\]\.target"):
        _run({"mounting": [{"target": "main_9"}]})
