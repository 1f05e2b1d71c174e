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
    """A jammed fin keeps its angle (1e-12) and carries the load of its local angle of attack:
    hinge moment = -x_cp F exactly, F = -q c_N,max A sin(alpha_F) with the fin's dynamic
    pressure within 1 % of the CoM's (the body rate changes the local flow by less)."""
    fin = _run(_event("fin_jam", "fin_0", time=9.0))
    after = (fin["t"] > 9.0) & (fin["q_dyn"] > 1e3)
    assert np.ptp(fin["fins"][after, 0]) < 1e-12
    spec = prepare("benchmark-ascent", overrides=SHORT).layout.fins[0]
    force, hinge, alpha = (fin[k][after, 0] for k in ("fin_force", "fin_hinge_moment", "fin_alpha"))
    np.testing.assert_allclose(hinge, -spec.cp_F[0] * force, rtol=1e-12, atol=1e-9)
    q_fin = -force / (spec.cn_max * spec.area * np.sin(alpha))
    assert np.abs(alpha).max() > np.radians(0.5), "the jammed fin sees incidence"
    loaded = np.abs(alpha) > np.radians(0.2)
    np.testing.assert_allclose(q_fin[loaded], fin["q_dyn"][after][loaded], rtol=1e-2)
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
    late = stuck["t"] > 1.0 + 1e-9
    commanded = stuck["rcs_cmd"][late, 1:3] > 0.5
    assert commanded.any(), "the controller asks the stuck thrusters to fire"
    assert np.all(stuck["rcs"][late, 1:3] == 0.0) and np.all(stuck["rcs_thrust"][late, 1:3] == 0.0)
    assert full["rcs"][:, 1:3].max() == 1.0, "nominally these thrusters fire after cut-off"
    fired = full["rcs"][:, 1] > 0.5
    thrust = prepare("benchmark-ascent", overrides=SHORT).layout.thrusters[1].thrust_max
    np.testing.assert_array_equal(full["rcs_thrust"][fired, 1], thrust)


def test_mounting_errors(nominal):
    tilted = _run({"mounting": [{"target": "main_1", "rotation_deg": [0.0, 0.5, 0.0]}]})
    late = nominal["t"] > 5.0
    assert np.abs(tilted["tvc"][late, 0] - nominal["tvc"][late, 0]).max() > 1e-4
    with pytest.raises(SpecError, match=r"mounting\[0\]\.target"):
        _run({"mounting": [{"target": "main_9"}]})


def test_a_shifted_fin_applies_its_force_displaced_by_the_shift():
    """Mounting error of a fin by d (assembly frame): in the same flight state (no rotation, so
    the same local flow) its force F is unchanged and its moment about the base origin changes
    by (R_IB d) x F, as Pinocchio transmits the joint's fext. Tolerances: the fin's mass moves
    the CoM by ~1e-4 m, where the air data are taken, which changes F by 7e-9: 1e-7 on F and
    1e-6 of |d| |F| on the moment."""
    from r2m2_pin.dynamics import Commands, Failures
    from r2m2_pin.environment import initial_state
    from r2m2_pin.simulation import initial_configuration

    shift = np.array([0.3, 0.0, 0.0])
    wrenches = []
    for mounting in ([], [{"target": "fin_1", "translation": shift.tolist()}]):
        prepared = prepare("benchmark-ascent", overrides={**SHORT, "mounting": mounting})
        plant = prepared.plant
        state = initial_state(
            plant.options.planet, 0.0, 0.1, -0.9, 9000.0, (60.0, -40.0, -350.0), (0.2, 1.3, 0.1)
        )
        q, v, x = initial_configuration(plant, state)
        v[3:6] = 0.0  # no body rate: each fin sees the same air
        cmd = Commands(
            np.zeros(plant.ne),
            np.zeros(len(plant.gimbal_q)),
            np.zeros(plant.nf),
            np.zeros(plant.nr, bool),
        )
        held = plant.hold(
            cmd, Failures(np.ones(plant.ne), np.ones(plant.ne, bool), np.zeros(plant.nr, bool))
        )
        plant.rhs(0.0, q, v, x, held)
        j = plant.fin_joints[1]
        wrenches.append((plant.data.oMi[j].act(plant.fext[j]), plant.data.oMi[1].rotation.copy()))
    (w0, R_IB), (w1, _) = wrenches
    force = w0.linear
    assert np.linalg.norm(force) > 1e3, "the fin must be loaded for this to mean anything"
    np.testing.assert_allclose(w1.linear, force, rtol=1e-7)
    expected = np.cross(R_IB @ shift, force)
    assert np.abs((w1.angular - w0.angular) - expected).max() < 1e-6 * 0.3 * np.linalg.norm(force)
