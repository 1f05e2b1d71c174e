"""Flight dynamics: integration order, exact CoM forces, multibody momentum, events."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.aero.database import AeroDatabase, Table2D
from r2m2_pin.dynamics import Commands, Detail, Failures, Plant, PlantOptions
from r2m2_pin.environment import EARTH
from r2m2_pin.integrator import naive_rk4_step, rkmk4_step
from r2m2_pin.simulation import OpenLoop, RunConfig, initial_configuration, simulate

from ..helpers import space_plant, space_state


def _held(plant):
    """Held inputs for zero commands, all engines off."""
    ne, ng, nf, nr = plant.ne, len(plant.gimbal_q), plant.nf, plant.nr
    cmd = Commands(np.zeros(ne), np.zeros(ng), np.zeros(nf), np.zeros(nr, bool))
    return plant.hold(cmd, Failures(np.ones(ne), np.zeros(ne, bool), np.zeros(nr, bool)))


def _rhs_of(plant):
    held = _held(plant)
    return lambda t, q, v, x: plant.rhs(t, q, v, x, held)


@pytest.mark.parametrize("stepper, order", [(rkmk4_step, 4.0), (naive_rk4_step, 2.0)])
def test_integration_order_on_the_manifold(stepper, order):
    """Tumbling, translating brick (torque free): error against a dt/64 RKMK4 reference, over
    dt = 0.08, 0.04, 0.02. RKMK4 must show order 4 (+-0.3), naive RK4 order 2 in q."""
    plant = space_plant(load_vehicle("brick"))
    q0, v0, x0 = initial_configuration(
        plant, space_state(omega=(2.0, 5.0, -1.0), velocity=(10.0, 0.0, 0.0))
    )
    f = _rhs_of(plant)
    T = 0.64

    def solve(dt, step):
        q, v, x = q0.copy(), v0.copy(), x0.copy()
        for k in range(int(round(T / dt))):
            q, v, x = step(plant.model, f, k * dt, q, v, x, dt)
        return q, v

    q_ref, _ = solve(0.08 / 64, rkmk4_step)
    errors = [
        np.linalg.norm(pin.difference(plant.model, solve(dt, stepper)[0], q_ref))
        for dt in (0.08, 0.04, 0.02)
    ]
    measured = np.log2(errors[0] / errors[1]), np.log2(errors[1] / errors[2])
    assert np.mean(measured) == pytest.approx(order, abs=0.3), measured


def _pitch_database(x_cp: float, cz_slope: float, cmq: float) -> AeroDatabase:
    """Normal force cz = slope sin(alpha) acting at x_cp (A frame), no axial force."""
    alpha = np.radians(np.linspace(-180, 180, 361))
    beta = np.radians(np.linspace(-90, 90, 181))
    tot = np.radians(np.linspace(0, 180, 181))
    z = lambda g: tuple(np.zeros(g.size))  # noqa: E731
    tables = {
        "cx": Table2D("alpha_tot", tuple(tot), (z(tot), z(tot))),
        "cl": Table2D("alpha_tot", tuple(tot), (z(tot), z(tot))),
        "cz": Table2D("alpha", tuple(alpha), (tuple(cz_slope * np.sin(alpha)),) * 2),
        "cm": Table2D("alpha", tuple(alpha), (tuple(x_cp * cz_slope * np.sin(alpha)),) * 2),
        "cy": Table2D("beta", tuple(beta), (tuple(cz_slope * np.sin(beta)),) * 2),
        "cn": Table2D("beta", tuple(beta), (tuple(-x_cp * cz_slope * np.sin(beta)),) * 2),
    }
    return AeroDatabase(
        "pitch test",
        "test",
        1.0,
        1.0,
        (0.0, 0.0, 0.0),
        (0.0, 5.0),
        tables,
        {"cmq": (cmq,), "cnr": (cmq,)},
    )


def _airstream_run(x_cp: float, t_end: float, cmq: float = 0.0):
    """Brick (CoM at x = 0) flying at 250 m/s, 5 km up, no gravity, 5 deg initial alpha."""
    planet = EARTH.with_options(gm=0.0, rotating=False)
    db = _pitch_database(x_cp, 2.0, cmq)
    plant = Plant(load_vehicle("brick"), PlantOptions(planet=planet, aero=db))
    a0 = math.radians(5.0)
    from r2m2_pin.environment import initial_state

    state = initial_state(
        planet, 0.0, 0.0, 0.0, 5000.0, (250.0, 0.0, 0.0), (0.0, -a0, 0.0), (0.0, 0.0, 0.0), "I"
    )
    return simulate(
        plant,
        state,
        OpenLoop(0.0),
        RunConfig(t_end=t_end, dt=0.005, controller_dt=0.005, output_dt=0.05, ground_altitude=None),
    )


def test_statically_stable_body_weathercocks_and_unstable_diverges():
    stable = _airstream_run(x_cp=-0.8, t_end=8.0, cmq=-20.0)  # centre of pressure aft of CoM
    alpha = stable["alpha"]
    assert abs(alpha[0]) == pytest.approx(math.radians(5.0), rel=1e-3)
    assert np.max(np.abs(alpha[-20:])) < 0.05 * abs(alpha[0]), "damped back to alpha = 0"
    assert np.any(np.sign(alpha) != np.sign(alpha[0])), "it oscillates through zero"
    unstable = _airstream_run(x_cp=+0.8, t_end=1.5)
    assert np.max(np.abs(unstable["alpha"])) > math.radians(30.0)


def test_force_at_the_com_gives_no_angular_acceleration():
    """A normal force through the exact CoM (x_cp = x_CoM) produces no pitch acceleration even
    though the CoM is far from the body origin; the database is referred to the origin."""
    planet = EARTH.with_options(gm=0.0, rotating=False)
    layout = load_vehicle("benchmark")
    plant = Plant(layout, PlantOptions(planet=planet, aero=None))
    com_x = plant.vm.centroidal(plant.vm.neutral()).com_A[0]
    plant = Plant(
        layout, PlantOptions(planet=planet, aero=_pitch_database(com_x, 2.0, 0.0), fins_aero=False)
    )
    from r2m2_pin.environment import initial_state

    state = initial_state(
        planet,
        0.0,
        0.0,
        0.0,
        3000.0,
        (300.0, 0.0, 0.0),
        (0.0, math.radians(-10.0), 0.0),
        (0.0, 0.0, 0.0),
        "I",
    )
    q, v, x = initial_configuration(plant, state)
    d = Detail()
    a, _ = plant.rhs(0.0, q, v, x, _held(plant), detail=d)
    F = np.array(d.values["loads"].F_B)
    assert np.linalg.norm(F) > 1e4
    np.testing.assert_allclose(d.values["loads"].M_C_B, 0.0, atol=1e-6 * np.linalg.norm(F))
    assert np.linalg.norm(a[3:6]) < 1e-12 * np.linalg.norm(F)
    # and the linear acceleration of the CoM is F/m (Pinocchio's centroidal check)
    pin.computeCentroidalMomentumTimeVariation(plant.model, plant.data, plant.q_local, v, a)
    R = d.values["R_IB"]
    np.testing.assert_allclose(plant.data.dhg.linear, R @ F, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(plant.data.dhg.angular, 0.0, atol=1e-9 * np.linalg.norm(F))


def test_moving_gimbals_conserve_total_momentum_and_report_hinge_torque():
    """Engines swung by their actuators in free space, no thrust: the base counter-rotates
    (tail wags dog) while the total linear and angular momentum stay zero."""
    plant = space_plant(load_vehicle("benchmark"))
    gimbal = np.zeros(10)
    gimbal[0::2] = math.radians(4.0)  # all pitch gimbals to +4 deg
    result = simulate(
        plant,
        space_state(),
        OpenLoop(0.0, gimbal=gimbal.tolist()),
        RunConfig(t_end=1.0, dt=0.002, controller_dt=0.002, output_dt=0.01),
    )
    assert result["tvc"][-1, 0] == pytest.approx(math.radians(4.0), abs=1e-4)
    # RK4 conserves the momentum map to its truncation error: relative 1e-7 of the engines'
    # own angular momentum (5 x (I_yy + m d^2) x peak gimbal rate ~ 1e2 kg m^2/s).
    engine = load_vehicle("benchmark").engines[0]
    scale = (
        5
        * (engine.inertia_C_E[1, 1] + engine.mass * engine.com_offset**2)
        * np.abs(np.diff(result["tvc"][:, 0]) / 0.01).max()
    )
    np.testing.assert_allclose(result["h_G_I"], 0.0, atol=1e-7 * scale)
    assert abs(result["omega_B"][:, 1]).max() > 1e-5, "the base reacts to the swinging engines"
    assert abs(result["hinge_torque"][:, 0]).max() > 10.0


def test_liftoff_when_thrust_exceeds_weight():
    """At 40 % throttle the benchmark (140 t, 2.24 MN) is held until burning brings the weight
    below the thrust: m g_eff = T at t = (m0 - T/g_eff)/mdot, 2 s resolution of the event."""
    from r2m2_pin.environment import initial_state

    layout = load_vehicle("benchmark")
    plant = Plant(layout, PlantOptions(aero=None))
    site = initial_state(
        EARTH, 0.0, math.radians(5.24), math.radians(-52.78), 0.0, euler_NB=(0.0, math.pi / 2, 0.0)
    )
    result = simulate(plant, site, OpenLoop(0.4), RunConfig(t_end=70.0, dt=0.02, on_pad=True))
    lift = [e for e in result.events if e["event"] == "liftoff"]
    assert len(lift) == 1
    thrust = 0.4 * 5 * 561150.0
    mdot = thrust / (9.80665 * 282.0)
    r = np.linalg.norm(result["r_I"][0])
    from r2m2_pin.environment.gravity import gravity

    g = (
        np.linalg.norm(gravity(EARTH, result["r_I"][0]))
        - EARTH.omega**2 * r * math.cos(math.radians(5.24)) ** 2
    )
    expected = (result["mass"][0] - thrust / g) / mdot
    assert lift[0]["time"] == pytest.approx(expected, abs=0.05)
    before = result["t"] < lift[0]["time"] - 1
    np.testing.assert_allclose(result["v_rel_N"][before], 0.0, atol=1e-6)
    assert result["altitude"][-1] > result["altitude"][0] + 1.0


def test_nan_stops_the_run_with_a_message_and_keeps_the_data():
    plant = space_plant(load_vehicle("benchmark"))

    class Broken(OpenLoop):
        def step(self, t, inputs):
            cmd = super().step(t, inputs)
            if t > 0.5:
                cmd.gimbal[:] = np.nan
            return cmd

    result = simulate(
        plant, space_state(), Broken(1.0), RunConfig(t_end=5.0, dt=0.02, output_dt=0.02)
    )
    assert result.status == "diverged"
    assert "not finite" in result.message and "t = 0.5" in result.message
    assert result["t"][-1] == pytest.approx(0.5, abs=0.03) and len(result["t"]) > 20
    assert np.all(np.isfinite(result["r_I"]))


def test_gimbal_servo_respects_rate_and_angle_limits():
    """A 10 deg command on a 5 deg, 20 deg/s gimbal: the rate saturates at 20 deg/s, the angle
    settles at the 5 deg stop (overshoot < 5 %), and a small step follows the PT-2 response."""
    plant = space_plant(load_vehicle("benchmark"))
    gimbal = np.zeros(10)
    gimbal[0] = math.radians(10.0)
    gimbal[1] = math.radians(0.1)  # small yaw step: unsaturated
    result = simulate(
        plant,
        space_state(),
        OpenLoop(0.0, gimbal=gimbal.tolist()),
        RunConfig(t_end=1.5, dt=0.001, controller_dt=0.001, output_dt=0.001),
    )
    t, pitch, yaw = result["t"], result["tvc"][:, 0], result["tvc"][:, 1]
    rate = np.diff(pitch) / np.diff(t)
    assert rate.max() == pytest.approx(math.radians(20.0), rel=2e-3)
    assert pitch.max() < math.radians(5.0) * 1.05
    assert pitch[-1] == pytest.approx(math.radians(5.0), rel=1e-3)
    # PT-2 (wn 40 rad/s, zeta 0.8) step response at t = 0.1 s
    wn, zeta, step = 40.0, 0.8, math.radians(0.1)
    wd = wn * math.sqrt(1 - zeta**2)
    k = np.searchsorted(t, 0.1)
    tt = t[k]
    response = 1 - math.exp(-zeta * wn * tt) * (
        math.cos(wd * tt) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * tt)
    )
    assert yaw[k] == pytest.approx(step * response, rel=1e-3)
