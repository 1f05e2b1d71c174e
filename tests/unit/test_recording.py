"""The packed output recorder against the outputs' definitions from the right-hand side's
detail (r2m2_pin.dynamics.Detail, Python arithmetic) and perfect navigation."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin.dynamics import Commands, Detail, Failures
from r2m2_pin.environment.planet import G0
from r2m2_pin.navigation import navigation
from r2m2_pin.recording import CORE, Recorder
from r2m2_pin.run import prepare
from r2m2_pin.simulation import _Run, initial_configuration
from r2m2_pin.variable_mass import nozzle_axis


def _expected(plant, run, t, cmd, held_in) -> dict:
    """Every CORE channel of one sample, from Detail and navigation."""
    d = Detail()
    plant.rhs(t, run.q, run.v, run.x, held_in, run.held, d)
    val = d.values
    nav = navigation(plant, t, run.q, run.v, run.x, run)
    aero, loads = val["aero"], val["loads"]
    tvc, tvc_cmd = np.zeros((plant.ne, 2)), np.zeros((plant.ne, 2))
    for slot, k in enumerate(plant.gimballed_index):
        tvc[k] = run.q[plant.gimbal_q[2 * slot : 2 * slot + 2]]
        tvc_cmd[k] = cmd.gimbal[2 * slot : 2 * slot + 2]
    rcs = (
        run.x[plant.state_layout.valves] * held_in.rcs_ok
        if plant.state_layout.n_valves
        else np.asarray(held_in.rcs_open, float)
    )
    thrust_B = sum(f * np.array(nozzle_axis(row, run.q)) for row, f in
                   zip(plant.tables.exhaust, val["thrust"]))  # fmt: skip
    return {
        "t": t, "latitude": nav.lat, "longitude": nav.lon, "altitude": nav.alt, "r_I": nav.r_I,
        "v_I": nav.v_I, "v_rel_N": nav.v_rel_N, "r_base_I": run.q[:3], "quat_IB": run.q[3:7],
        "euler_NB": np.array(nav.euler_NB), "omega_B": run.v[3:6], "mass": val["mass"],
        "com_B": val["com_B"], "inertia_C_B": val["inertia_C_B"],
        "density": val["atmosphere"].density, "pressure": val["atmosphere"].pressure,
        "mach": aero.mach, "q_dyn": aero.q_dyn, "alpha": aero.alpha, "beta": aero.beta,
        "alpha_tot": aero.alpha_tot, "thrust": val["thrust"],
        "throttle": cmd.throttle * run.failures.engine_on, "tvc": tvc.ravel(),
        "tvc_cmd": tvc_cmd.ravel(), "fins": run.q[plant.fin_q], "fins_cmd": cmd.fins,
        "rcs": rcs, "rcs_cmd": cmd.rcs, "rcs_thrust": rcs * plant.rcs_thrust_max,
        "hinge_torque": val["hinge"][plant.joint_v - 6],
        "propellant": run.x[plant.state_layout.tanks], "F_aero_B": np.array(loads.F_B),
        "M_aero_B": np.array(loads.M_C_B), "v_air_B": np.array((aero.u, aero.v, aero.w)),
        "aero_clamped": float(loads.clamped), "fin_force": val["fin_force"],
        "fin_hinge_moment": val["fin_hinge"], "fin_alpha": val["fin_alpha"],
        "F_thrust_B": thrust_B, "M_jet_B": np.array(val["m_jet"] or np.zeros(3)),
        "M_Idot_B": np.array(val["m_idot"] or np.zeros(3)), "h_G_I": val["h_G"][3:],
        "f_sensed_B": val["f_sensed_B"],
        "load_factor": float(np.linalg.norm(val["f_sensed_B"])) / G0,
    }  # fmt: skip


def _state(plant, prepared, seed=3):
    q, v, x = initial_configuration(plant, prepared.initial)
    rng = np.random.default_rng(seed)
    v = v.copy()
    v[:6] += [250.0, 3.0, -2.0, 0.02, -0.01, 0.004]
    v[6:] = rng.normal(0.0, 0.05, plant.nv - 6)
    q[plant.gimbal_q] = rng.normal(0.0, 0.02, plant.gimbal_q.size)
    q[plant.fin_q] = rng.normal(0.0, 0.05, plant.fin_q.size)
    if plant.passive is not None:  # swinging and bent
        q[plant.passive.q_idx] = rng.normal(0.0, 0.01, plant.passive.q_idx.size)
    x = x.copy()
    x[: plant.nt] *= 0.6
    ne, nr = plant.ne, plant.nr
    cmd = Commands(rng.uniform(0.5, 1.0, ne), rng.normal(0.0, 0.01, len(plant.gimbal_q)),
                   rng.normal(0.0, 0.02, plant.nf), np.arange(nr) % 2 == 0)  # fmt: skip
    failures = Failures(np.ones(ne), np.ones(ne, bool), np.zeros(nr, bool))
    failures.engine_on[-1] = False
    run = _Run(plant, q, v, x, failures, held=False)
    return run, cmd, plant.hold(cmd, failures)


@pytest.mark.parametrize("scenario", ["benchmark-ascent", "booster-return",
                                      "benchmark-ascent-flex"])  # fmt: skip
def test_every_channel_equals_its_definition(scenario):
    """One compiled call fills the same values the outputs are defined by, to round-off
    (1e-12 of each channel's scale: the inertia and sensed force are summed in another
    order), for a finned and gimballed ascent, a vehicle with legs and RCS, and a flexible one
    (whose slosh and bending channels come from the same Pinocchio data)."""
    prepared = prepare(scenario)
    plant = prepared.plant
    run, cmd, held_in = _state(plant, prepared)
    t = 30.0
    expected = _expected(plant, run, t, cmd, held_in)
    recorder = Recorder()
    recorder.record(run, t, cmd, held_in, prepared.fsw.telemetry())
    got = recorder.channels()
    assert set(CORE) <= set(got)
    for name in CORE:
        want = np.asarray(expected[name], float)
        assert got[name].shape == (1, *want.shape), name
        scale = max(float(np.abs(want).max(initial=0.0)), 1e-300)
        np.testing.assert_allclose(got[name][0], want, rtol=0, atol=1e-12 * scale, err_msg=name)
    assert got["q_dyn"][0] > 1e3 and np.abs(got["hinge_torque"]).max() > 0.0  # not zeros
    if plant.passive is not None:  # the flexible channels, from the same Pinocchio state
        d = Detail()
        plant.rhs(t, run.q, run.v, run.x, held_in, run.held, d)
        for name in ("slosh_angle", "slosh_force", "bending_angle", "tip_deflection"):
            want = d.values[name]
            scale = float(np.abs(want).max())
            assert scale > 0.0
            np.testing.assert_allclose(got[name][0], want, rtol=0, atol=1e-12 * scale)


def test_a_sample_at_the_same_time_is_returned_not_stored():
    prepared = prepare("benchmark-ascent")
    run, cmd, held_in = _state(prepared.plant, prepared)
    recorder = Recorder(capacity=8)
    for k in range(20):  # past the first reservation: the table grows
        recorder.record(run, 0.1 * k, cmd, held_in, {})
    sample = recorder.record(run, 1.9, cmd, held_in, {})
    assert sample["t"] == 1.9 and "q_dyn" in sample and sample["omega_B"].shape == (3,)
    ch = recorder.channels()
    assert ch["t"].shape == (20,) and np.all(np.diff(ch["t"]) > 0)
    np.testing.assert_array_equal(ch["mass"], ch["mass"][0])


def test_channels_across_a_separation_are_padded():
    """After a separation that goes on with the payload (no engines), per-engine channels keep
    the first stage's width, NaN after; channels of unchanged width are joined."""
    from r2m2_pin import load_vehicle
    from r2m2_pin.simulation import OpenLoop, RunConfig, TimeEvent, simulate

    from ..helpers import space_plant, space_state

    plant = space_plant(load_vehicle("benchmark"))
    event = TimeEvent(1.0, "separate", "stage1", continue_run=True)
    result = simulate(plant, space_state(), OpenLoop(0.5),
                      RunConfig(t_end=2.0, dt=0.01, output_dt=0.1, events=(event,)))  # fmt: skip
    after = result["t"] > 1.0 - 1e-9  # the sample at 1 s is taken after the event
    thrust = result["thrust"]
    assert thrust.shape == (len(result["t"]), plant.ne)
    assert np.all(np.isnan(thrust[after])) and np.all(thrust[~after] > 0.0)
    assert result["r_I"].shape == (len(result["t"]), 3) and np.all(np.isfinite(result["r_I"]))
