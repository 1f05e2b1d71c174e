"""The compiled fin and TVC allocation delivers what it is asked, within its limits."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin.fsw import VehicleData
from r2m2_pin.gnc import Allocator
from r2m2_pin.navigation import navigation
from r2m2_pin.run import prepare
from r2m2_pin.simulation import initial_configuration


@pytest.fixture(scope="module")
def benchmark():
    p = prepare("benchmark-ascent")
    q, v, x = initial_configuration(p.plant, p.initial)
    v = v.copy()
    v[:3] += [400.0, 3.0, -2.0]  # 400 m/s along the axis, a small crossflow
    nav = navigation(p.plant, 30.0, q, v, x)
    nav.q_dyn = 2.0e4
    return p.plant, nav


def _moment_of(allocator, plant, nav, M, throttle):
    gimbal, fins, _ = allocator(0.0, nav, M, VehicleData.of(plant), throttle)
    return gimbal, fins


def test_weighted_tvc_delivers_the_moment_on_all_axes(benchmark):
    """Five gimballed engines in a cross reach roll, pitch and yaw: the weighted minimum-norm
    solution delivers a small commanded moment exactly in the linearised TVC model."""
    plant, nav = benchmark
    alloc = Allocator("weighted", "locked", rcs_enabled=False)
    M = np.array([2.0e3, 5.0e4, -3.0e4])
    gimbal, _ = _moment_of(alloc, plant, nav, M, np.full(plant.ne, 0.8))
    geo = alloc._geo
    T = 0.8 * plant.prop.thrust_max[plant.gimballed_index]
    r = geo["pivot"] - nav.com_B
    achieved = np.zeros(3)
    for i in range(len(T)):  # dM/d_pitch = (-r_y T, r_x T, 0), dM/d_yaw = (-r_z T, 0, r_x T)
        achieved += gimbal[2 * i] * np.array([-r[i, 1], r[i, 0], 0.0]) * T[i]
        achieved += gimbal[2 * i + 1] * np.array([-r[i, 2], 0.0, r[i, 0]]) * T[i]
    np.testing.assert_allclose(achieved, M, rtol=1e-9)


def test_equal_tvc_delivers_pitch_and_yaw_and_saturates(benchmark):
    plant, nav = benchmark
    alloc = Allocator("equal", "locked", rcs_enabled=False)
    small = _moment_of(alloc, plant, nav, np.array([0.0, 5.0e4, -2.0e4]), np.ones(plant.ne))[0]
    assert np.allclose(small[0::2], small[0]) and np.allclose(small[1::2], small[1])
    T = plant.prop.thrust_max[plant.gimballed_index]
    r_x = alloc._geo["pivot"][:, 0] - nav.com_B[0]  # pivots aft of the CoM: r_x < 0
    by = float(r_x @ T)  # pitch (and yaw) moment per radian of equal deflection
    assert small[0] * by == pytest.approx(5.0e4) and small[1] * by == pytest.approx(-2.0e4)
    limit = plant.actuators.angle_max[: len(plant.gimbal_q)]
    big = _moment_of(alloc, plant, nav, np.array([0.0, 5.0e8, 0.0]), np.ones(plant.ne))[0]
    np.testing.assert_allclose(np.abs(big[0::2]), limit[0::2])
    off = _moment_of(alloc, plant, nav, np.array([0.0, 5.0e4, 0.0]), np.zeros(plant.ne))[0]
    assert np.all(off == 0.0)  # no thrust, no TVC authority


@pytest.mark.parametrize("mode, share", [("moment", 1.0), ("share", 0.5)])
def test_fins_deliver_their_share_of_the_moment(benchmark, mode, share):
    """With the fins' linearised normal-force model, the extra deflections beyond the null
    give the commanded moment (all of it or half) when nothing saturates."""
    plant, nav = benchmark
    M = np.array([3.0e3, -4.0e3, 2.0e3])
    null = Allocator("equal", "null_alpha", rcs_enabled=False)
    fins0 = _moment_of(null, plant, nav, M, np.zeros(plant.ne))[1]
    alloc = Allocator("equal", mode, rcs_enabled=False)
    fins = _moment_of(alloc, plant, nav, M, np.zeros(plant.ne))[1]
    geo = alloc._geo
    lay = plant.layout
    moment = np.zeros(3)
    for k, fin in enumerate(lay.fins):
        z = fin.R_A_F[:, 2]
        cp = geo["hinge_cp"][k] - nav.com_B
        force = -nav.q_dyn * fin.cn_max * fin.area * (fins[k] - fins0[k]) * z
        moment += np.cross(cp, force)
    np.testing.assert_allclose(moment, share * M, rtol=1e-6)


def test_null_alpha_aligns_each_fin_with_its_local_flow(benchmark):
    """After the null deflection about the fin's y-axis, the flow at each centre of pressure
    has no component along the deflected fin's normal."""
    plant, nav = benchmark
    fins = _moment_of(Allocator("equal", "null_alpha", rcs_enabled=False), plant, nav,
                      np.zeros(3), np.zeros(plant.ne))[1]  # fmt: skip
    assert np.any(np.abs(fins) > 1e-4)
    w = nav.omega_B - nav.omega_planet_B
    for k, fin in enumerate(plant.layout.fins):
        p = fin.hinge_A + fin.R_A_F @ fin.cp_F - nav.com_B
        v = fin.R_A_F.T @ (nav.v_air_B + np.cross(w, p))  # fin axes
        c, s = np.cos(fins[k]), np.sin(fins[k])
        normal = np.array([s, 0.0, c])  # z_F turned by the deflection about y_F
        assert abs(v @ normal) < 1e-9 * np.linalg.norm(v)
