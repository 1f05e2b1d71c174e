"""Pinocchio's mass and centroidal quantities against independent sums of parts.

The reference (r2m2_pin.vehicle.massprops) adds the parts with the parallel-axis theorem in plain
numpy, without Pinocchio. Agreement is expected to rounding (1e-10 relative).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.model import BASE_JOINT, VehicleModel
from r2m2_pin.vehicle.massprops import PartProps, combine, part_properties

from ..conftest import SHIPPED_VEHICLES


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@pytest.mark.parametrize("name", SHIPPED_VEHICLES)
@pytest.mark.parametrize("level", ["full", "half", "empty"])
def test_centroidal_equals_sum_of_parts(name, level):
    layout = load_vehicle(name)
    vm = VehicleModel(layout)
    masses = {
        "full": [t.initial_mass for t in layout.tanks],
        "half": [0.5 * (t.initial_mass + t.residual_mass) for t in layout.tanks],
        "empty": [t.residual_mass for t in layout.tanks],
    }[level]
    vm.set_tank_masses(masses)
    c = vm.centroidal(vm.neutral())
    ref = combine(part_properties(layout, masses))
    assert c.mass == pytest.approx(ref.mass, rel=1e-12)
    np.testing.assert_allclose(c.com_A, ref.com_A, atol=1e-10 * np.abs(ref.com_A).max())
    np.testing.assert_allclose(c.inertia_G_A, ref.inertia_C_A, atol=1e-10 * ref.inertia_C_A.max())


@pytest.mark.parametrize("name", SHIPPED_VEHICLES)
def test_rebuilt_base_inertia_equals_parsed_urdf(name):
    """Dry + tanks rebuilt by the model equals what Pinocchio merged from the URDF links."""
    vm = VehicleModel(load_vehicle(name))
    parsed = pin.buildModelFromXML(vm.urdf, pin.JointModelFreeFlyer()).inertias[BASE_JOINT]
    rebuilt = vm.model.inertias[BASE_JOINT]
    np.testing.assert_allclose(rebuilt.matrix(), parsed.matrix(), rtol=1e-9, atol=1e-6)


def test_deflected_engines_and_fins_match_rotated_parts():
    layout = load_vehicle("benchmark")
    vm = VehicleModel(layout)
    q = vm.neutral()
    rng = np.random.default_rng(7)
    angles = rng.uniform(-0.08, 0.08, size=(len(layout.engines), 2))
    fin_angles = rng.uniform(-0.5, 0.5, size=len(layout.fins))
    q[vm.gimbal_q] = angles.ravel()
    q[vm.fin_q] = fin_angles
    parts = [p for p in part_properties(layout) if p.kind not in ("engine", "fin")]
    for eng, (pitch, yaw) in zip(layout.engines, angles):
        R = rot_y(pitch) @ rot_z(yaw)
        parts.append(
            PartProps(
                eng.name,
                "engine",
                eng.mass,
                eng.pivot_A + R @ np.array([eng.com_offset, 0, 0]),
                R @ eng.inertia_C_E @ R.T,
            )
        )
    for fin, delta in zip(layout.fins, fin_angles):
        R = fin.R_A_F @ rot_y(delta)
        parts.append(
            PartProps(
                fin.name, "fin", fin.mass, fin.hinge_A + R @ fin.com_F, R @ fin.inertia_C_F @ R.T
            )
        )
    ref = combine(parts)
    c = vm.centroidal(q)
    np.testing.assert_allclose(c.com_A, ref.com_A, atol=1e-12 * 20)
    np.testing.assert_allclose(c.inertia_G_A, ref.inertia_C_A, rtol=1e-10, atol=1e-5)


def test_heavy_engine_deflection_moves_com_as_expected():
    """Pitching one engine by delta shifts the CoM by m_e (R_y(delta) - I) r_cg / M."""
    layout = load_vehicle("benchmark")
    vm = VehicleModel(layout)
    q0 = vm.neutral()
    c0 = vm.centroidal(q0)
    eng = layout.engines[0]
    delta = 0.08
    q = q0.copy()
    q[vm.gimbal_q[0]] = delta
    c1 = vm.centroidal(q)
    r = np.array([eng.com_offset, 0.0, 0.0])
    expected = eng.mass * (rot_y(delta) - np.eye(3)) @ r / c0.mass
    np.testing.assert_allclose(c1.com_A - c0.com_A, expected, atol=1e-13)
    # +pitch about y_A turns the thrust axis x_E towards -z, so the mass aft of the pivot swings +z.
    assert c1.com_A[2] > c0.com_A[2]


def test_com_velocity_is_derivative_of_com_while_gimbals_move():
    vm = VehicleModel(load_vehicle("benchmark"))
    rng = np.random.default_rng(3)
    q = vm.neutral()
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.2, -0.4, 0.9)).coeffs()
    q[vm.gimbal_q] = rng.uniform(-0.05, 0.05, len(vm.gimbal_q))
    v = np.zeros(vm.model.nv)
    v[:3] = [120.0, -3.0, 8.0]
    v[3:6] = [0.3, -0.2, 0.1]
    v[vm.gimbal_v] = rng.uniform(-0.3, 0.3, len(vm.gimbal_v))  # gimbal rates 1-3x the base rates
    v[vm.fin_v] = rng.uniform(-0.6, 0.6, len(vm.fin_v))
    c = vm.centroidal(q, v)
    h = 1e-5

    def com_abs(dt):
        pin.centerOfMass(vm.model, vm.data, pin.integrate(vm.model, q, v * dt))
        return vm.data.com[0].copy()

    fd = (com_abs(h) - com_abs(-h)) / (2 * h)
    # Central difference: truncation ~ h^2 |c'''|, rounding ~ 1e-16 |c| / h: both below 1e-8 m/s.
    np.testing.assert_allclose(c.vcom_W, fd, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(c.h_G[:3], c.mass * c.vcom_W, rtol=1e-12)
    # The joint rates matter: freezing them changes the CoM velocity measurably.
    frozen = v.copy()
    frozen[6:] = 0.0
    assert np.linalg.norm(vm.centroidal(q, frozen).vcom_W - c.vcom_W) > 1e-4  # 0.6 mm/s here


def test_models_do_not_share_state():
    layout = load_vehicle("benchmark")
    a, b = VehicleModel(layout), VehicleModel(layout)
    a.set_tank_masses([t.residual_mass for t in layout.tanks])
    assert b.centroidal(b.neutral()).mass == pytest.approx(
        combine(part_properties(layout)).mass, rel=1e-12
    )
    assert a.centroidal(a.neutral()).mass < b.centroidal(b.neutral()).mass


def test_hot_path_com_query_equals_the_centroidal_record():
    from r2m2_pin.model import com_and_velocity

    vm = VehicleModel(load_vehicle("benchmark"))
    q = vm.neutral()
    q[vm.gimbal_q] = 0.03
    v = np.zeros(vm.model.nv)
    v[:6] = [10.0, 1.0, -2.0, 0.1, 0.2, -0.1]
    v[vm.gimbal_v] = 0.2
    com, vcom = com_and_velocity(vm, q, v)
    c = vm.centroidal(q, v)
    np.testing.assert_allclose(com, c.com_W, atol=1e-12)
    np.testing.assert_allclose(vcom, c.vcom_W, atol=1e-12)
