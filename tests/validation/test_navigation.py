"""Perfect navigation against a direct evaluation from the vehicle's centroidal quantities
(VehicleModel.centroidal), the frame functions and COESA 1976, at a moving, rotating, deflected
state with the planet turned and the vehicle tilted away from the vertical (where Euler angles are
singular). Tolerance 1e-12 relative (the same formulas in another order)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from r2m2_pin.environment.atmosphere import coesa1976
from r2m2_pin.environment.frames import R_EN, R_IE, R_to_euler321, pcpf_to_geodetic
from r2m2_pin.navigation import navigation
from r2m2_pin.run import prepare
from r2m2_pin.simulation import initial_configuration


def test_navigation_matches_a_direct_evaluation():
    prepared = prepare("benchmark-ascent")
    plant = prepared.plant
    planet = plant.options.planet
    q, v, x = initial_configuration(plant, prepared.initial)
    q[:3] *= 1.002  # 13 km up
    R0 = pin.Quaternion(q[3:7]).toRotationMatrix()
    tilt = pin.utils.rpyToMatrix(0.1, 0.5, -0.2)  # away from vertical (Euler angles singular)
    q[3:7] = pin.Quaternion(R0 @ tilt).coeffs()
    q[plant.gimbal_q] = 0.02
    v[:3] += [400.0, -30.0, 20.0]
    v[3:6] = [0.05, -0.03, 0.02]
    v[plant.gimbal_v] = 0.1
    x[plant.state_layout.tanks] *= 0.6
    t = 40.0
    nav = navigation(plant, t, q, v, x)

    plant.vm.set_tank_masses(x[plant.state_layout.tanks])
    ql = q.copy()
    ql[:3] = 0.0
    c = plant.vm.centroidal(ql, v)
    r_I = q[:3] + c.com_W
    v_I = c.vcom_W
    R_EI = R_IE(planet, t).T
    r_E = R_EI @ r_I
    lat, lon, alt = pcpf_to_geodetic(planet, r_E)
    w_E = np.array([0.0, 0.0, planet.rate])
    v_rel_E = R_EI @ v_I - np.cross(w_E, r_E)
    R_NE = R_EN(lat, lon).T
    R_IB = nav.R_IB
    v_air_I = v_I - np.cross(w_E, r_I)
    atm = coesa1976(alt)
    speed = np.linalg.norm(v_air_I)
    expected = {
        "r_I": r_I,
        "v_I": v_I,
        "v_rel_N": R_NE @ v_rel_E,
        "euler_NB": np.array(R_to_euler321(R_NE @ R_EI @ R_IB)),
        "com_B": c.com_A,
        "inertia_C_B": c.inertia_G_A,
        "omega_planet_B": R_IB.T @ w_E,
        "v_air_B": R_IB.T @ v_air_I,
    }
    for name, value in expected.items():
        got = np.asarray(getattr(nav, name), float)
        np.testing.assert_allclose(
            got, value, rtol=0, atol=1e-12 * np.abs(value).max(), err_msg=name
        )
    np.testing.assert_allclose((nav.lat, nav.lon), (lat, lon), rtol=0, atol=1e-14)
    assert math.isclose(nav.alt, alt, rel_tol=1e-12)
    assert math.isclose(nav.mass, c.mass, rel_tol=1e-14)
    assert math.isclose(nav.q_dyn, 0.5 * atm.density * speed**2, rel_tol=1e-12)
    assert math.isclose(nav.mach, speed / atm.speed_of_sound, rel_tol=1e-12)
    assert nav.q_dyn > 1e3 and nav.mach > 0.5, "the test needs air data"
