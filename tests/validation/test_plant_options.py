"""Plant options off the benchmark's path, against closed forms.

- Engine dynamics in flight: a second-order transfer function and a first-order lag follow
  their analytic step responses (scipy.signal.step as the oracle for the second order). RK4 at
  10 ms on poles at |s| = 5 rad/s errs by ~(5 * 0.01)^4 ~ 1e-5 of the step: tolerance 2e-5.
- RCS valves (paper eq. 12): valve states obey tau s_dot = open - s and the base receives
  s * the thruster's wrench, none from a stuck thruster (exact: 1e-12).
- Gravity-gradient couple: what the plant adds to the base moment equals
  3 mu / r^5 (r x I_C r) from the vehicle's own centroidal inertia (1e-9).
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from r2m2_pin import load_vehicle
from r2m2_pin.dynamics import Commands, Detail, Failures, Plant, PlantOptions
from r2m2_pin.environment import EARTH, initial_state
from r2m2_pin.propulsion import EngineDynamics
from r2m2_pin.simulation import OpenLoop, RunConfig, initial_configuration, simulate

from ..helpers import cylinder_spec, layout_from, space_plant, space_state

THRUST = 30000.0


def _thrust_history(dynamics: EngineDynamics):
    plant = space_plant(
        layout_from(cylinder_spec("uniform", thrust=THRUST)), engine_dynamics=dynamics
    )
    result = simulate(
        plant, space_state(), OpenLoop(1.0), RunConfig(t_end=3.0, dt=0.01, output_dt=0.05)
    )
    assert result.status == "ok", result.message
    return result["t"], result["thrust"][:, 0]


def test_engine_transfer_function_follows_its_step_response():
    num, den = (25.0,), (1.0, 8.0, 25.0)
    t, thrust = _thrust_history(EngineDynamics("transfer_function", numerator=num, denominator=den))
    _, expected = signal.step((num, den), T=t)
    assert thrust[-1] > 0.99 * THRUST
    np.testing.assert_allclose(thrust, THRUST * expected, rtol=0, atol=2e-5 * THRUST)


def test_engine_first_order_lag():
    t, thrust = _thrust_history(EngineDynamics("first_order", 0.3))
    np.testing.assert_allclose(
        thrust, THRUST * (1.0 - np.exp(-t / 0.3)), rtol=0, atol=2e-5 * THRUST
    )


def _benchmark_state(plant, euler=(0.0, 0.0, 0.0), alt=5.0e5):
    state = initial_state(
        plant.options.planet, 0.0, 0.3, 0.2, alt, (0.0, 0.0, 0.0), euler, (0.0, 0.0, 0.0), "I"
    )
    return initial_configuration(plant, state)


def _held(plant, rcs_open, stuck):
    ne = plant.ne
    cmd = Commands(
        np.zeros(ne), np.zeros(len(plant.gimbal_q)), np.zeros(plant.nf), np.asarray(rcs_open, bool)
    )
    return plant.hold(cmd, Failures(np.ones(ne), np.ones(ne, bool), np.asarray(stuck, bool)))


def test_rcs_valves_first_order_and_stuck_thruster():
    tau = 0.05
    plant = Plant(
        load_vehicle("benchmark"),
        PlantOptions(aero=None, atmosphere="vacuum", rcs_valve_time_constant=tau),
    )
    q, v, x = _benchmark_state(plant)
    valves = plant.state_layout.valves
    s = np.zeros(plant.nr)
    s[:3] = (0.3, 0.5, 0.8)
    x[valves] = s
    rcs_open = np.zeros(plant.nr, bool)
    rcs_open[[0, 2, 5]] = True
    stuck = np.zeros(plant.nr, bool)
    stuck[1] = True
    detail = Detail()
    _, xdot = plant.rhs(0.0, q, v, x, _held(plant, rcs_open, stuck), False, detail)
    np.testing.assert_allclose(xdot[valves], (rcs_open - s) / tau, rtol=1e-12)
    effective = s * ~stuck
    expected = effective @ plant.rcs_wrench
    np.testing.assert_allclose(
        detail.values["base_wrench"], expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max()
    )
    assert np.abs(expected).max() > 0.0


def test_gravity_gradient_couple_on_the_base():
    euler = (0.4, 0.7, -0.3)
    out = {}
    for gg in (False, True):
        plant = Plant(
            load_vehicle("benchmark"),
            PlantOptions(aero=None, atmosphere="vacuum", gravity_gradient=gg),
        )
        q, v, x = _benchmark_state(plant, euler, alt=4.0e5)
        held = _held(plant, np.zeros(plant.nr), np.zeros(plant.nr))
        detail = Detail()
        plant.rhs(0.0, q, v, x, held, False, detail)
        out[gg] = detail.values
    d = out[True]
    ql = plant.q_local.copy()
    centroidal = plant.vm.centroidal(ql)
    R_IB = d["R_IB"]
    r_B = R_IB.T @ d["com_I"]
    inertia_B = centroidal.inertia_G_A
    rn = np.linalg.norm(r_B)
    expected = 3.0 * EARTH.gm / rn**5 * np.cross(r_B, inertia_B @ r_B)
    assert np.linalg.norm(expected) > 1e-3, "the test needs a visible couple"
    tol = 1e-9 * np.linalg.norm(expected)
    np.testing.assert_allclose(d["m_gg"], expected, rtol=0, atol=tol)
    np.testing.assert_allclose(
        d["base_wrench"][3:] - out[False]["base_wrench"][3:], expected, rtol=0, atol=tol
    )
    np.testing.assert_allclose(d["base_wrench"][:3], out[False]["base_wrench"][:3], rtol=0, atol=0)
