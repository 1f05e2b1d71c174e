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


def _ring_moments(L: float = -1.85, R: float = 1.85, F: float = 400.0) -> np.ndarray:
    """(3, 8) moments about the CoM of the benchmark's RCS ring: four stations at 45 deg, each a
    +- tangential pair, ``L`` (m) ahead of the CoM along x, radius ``R`` (m), thrust ``F`` (N)."""
    cols = []
    for k in range(4):
        a = np.pi / 4 + k * np.pi / 2
        r = np.array([L, R * np.cos(a), R * np.sin(a)])
        tangent = np.array([0.0, -np.sin(a), np.cos(a)])
        for sign in (1.0, -1.0):
            cols.append(np.cross(r, sign * F * tangent))
    return np.array(cols).T


def test_rcs_selection_is_the_exact_binary_optimum():
    """Against every one of the 2^8 sets: the selection is the least weighted-error set; a pitch
    demand far beyond the ring's authority fires only roll-balanced pairs (no roll moment),
    where thresholding a least-squares solution did not."""
    from itertools import product

    from r2m2_pin.gnc.allocation import rcs_select

    A = _ring_moments()
    rng = np.random.default_rng(5)
    for _ in range(20):
        demand = rng.normal(0.0, 3000.0, 3)
        weight = np.abs(rng.normal(1.0, 0.5, 3)) + 0.1
        s = np.empty(8)
        cost = rcs_select(A, demand, weight, s)
        best = min(float(np.sum((weight * (A @ np.array(c) - demand)) ** 2))
                   for c in product((0.0, 1.0), repeat=8))  # fmt: skip
        assert cost == pytest.approx(best, rel=1e-12, abs=1e-9)
        assert float(np.sum((weight * (A @ s - demand)) ** 2)) == pytest.approx(best, rel=1e-12)
    s = np.empty(8)
    rcs_select(A, np.array([0.0, 5.0e4, 0.0]), np.ones(3), s)
    M = A @ s
    assert M[1] > 2000.0  # every thruster that pitches the right way
    assert abs(M[0]) < 1e-9 and abs(M[2]) < 1e-9


def test_rcs_greedy_beyond_the_exact_size_lowers_the_cost():
    """Past EXACT_RCS thrusters the greedy selection is used: on a doubled ring (16 thrusters)
    it reaches the exact optimum of the 8-thruster ring's demand, scaled."""
    from r2m2_pin.gnc.allocation import EXACT_RCS, rcs_select

    A = _ring_moments()
    A2 = np.hstack([A, A])
    assert A2.shape[1] > EXACT_RCS
    demand = np.array([1500.0, 2500.0, -800.0])
    s, s2 = np.empty(8), np.empty(16)
    exact = rcs_select(A, demand, np.ones(3), s)
    greedy = rcs_select(A2, demand, np.ones(3), s2)
    zero = float(demand @ demand)
    assert greedy < 0.5 * zero
    assert greedy <= exact * (1 + 1e-9) + 1e-6 or greedy < 0.1 * zero


def test_nominal_mass_table_follows_the_draining_tanks(benchmark):
    """The flight software's nominal mass properties along the burn: the first row is the full
    stack, mass decreases along it, and between rows the interpolated CoM equals the model's
    own at the same loads to 1 cm (the CoM moves non-linearly with mass as the tanks drain,
    which the full/empty interpolation it replaces missed by up to 1.6 m on the benchmark)."""
    from r2m2_pin.fsw.vehicle import MASS_POINTS
    from r2m2_pin.model import VehicleModel
    from r2m2_pin.propulsion import usable_propellant

    plant, _ = benchmark
    data = VehicleData.of(plant)
    table = data.mass_table
    assert table.shape == (MASS_POINTS, 7)
    assert table[0, 0] == pytest.approx(data.mass_full, rel=1e-12)
    np.testing.assert_allclose(table[0, 1:4], data.com_full, atol=1e-9)
    assert np.all(np.diff(table[:, 0]) < 0.0)
    lay = plant.layout
    loads = np.array([t.initial_mass for t in lay.tanks])
    residual = np.array([t.residual_mass for t in lay.tanks])
    share = data.feed.sum(axis=1) / data.feed.sum()
    burnt = 0.37 * usable_propellant(loads, residual, data.feed)  # between two rows
    vm = VehicleModel(lay)
    vm.set_tank_masses(np.maximum(loads - share * burnt, residual))
    c = vm.centroidal(vm.neutral())
    com = [np.interp(-c.mass, -table[:, 0], table[:, 1 + i]) for i in range(3)]
    np.testing.assert_allclose(com, c.com_A, atol=0.01)
    linear = data.com_empty + (c.mass - data.mass_empty) / (data.mass_full - data.mass_empty) * (
        data.com_full - data.com_empty
    )
    assert abs(linear[0] - c.com_A[0]) > 0.5  # what the table is for
