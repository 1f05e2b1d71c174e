"""Models of the return mission checked against closed forms: the navigation's constant
errors, the usable propellant at a mixture ratio, the footprint's dispersion ellipse."""

import math

import numpy as np
import pytest

from r2m2_pin.campaign.report import dispersion_ellipse, ellipse_curve, landing_statistics
from r2m2_pin.environment.frames import R_EN, R_IE, geodetic_to_pcpf, pcpf_to_geodetic
from r2m2_pin.environment.planet import EARTH
from r2m2_pin.gnc import NavigationBias
from r2m2_pin.navigation import NavState
from r2m2_pin.propulsion import usable_propellant


def _nav(t, lat, lon, alt):
    r_I = R_IE(EARTH, t) @ geodetic_to_pcpf(EARTH, lat, lon, alt)
    R_IB = np.eye(3)
    return NavState(
        t=t, r_I=r_I, v_I=np.zeros(3), R_IB=R_IB, omega_B=np.zeros(3), lat=lat, lon=lon,
        alt=alt, v_rel_N=np.array([1.0, 2.0, 3.0]), euler_NB=(0.0, 0.0, 0.0), mass=1.0,
        com_B=np.zeros(3), inertia_C_B=np.eye(3), q_dyn=0.0, mach=0.0, thrust=np.zeros(0),
        t_liftoff=0.0, engine_on=np.zeros(0, bool), v_air_B=np.array([4.0, 5.0, 6.0]),
    )  # fmt: skip


def test_navigation_bias_moves_the_solution_by_its_ned_errors():
    """The biased position is the true one plus R_IN dr; its geodetic coordinates agree with
    a full conversion of that point to 1 mm (first order in metres on the Earth's radius)."""
    lat, lon, alt, t = math.radians(5.24), math.radians(-52.78), 120.0, 37.0
    dr, dv = np.array([3.0, -2.0, 1.5]), np.array([0.1, -0.2, 0.05])
    nav = _nav(t, lat, lon, alt)
    out = NavigationBias(dr, dv, EARTH)(nav)
    R_IN = R_IE(EARTH, t) @ R_EN(lat, lon)
    np.testing.assert_allclose(out.r_I - nav.r_I, R_IN @ dr, atol=1e-9)
    np.testing.assert_allclose(out.v_I - nav.v_I, R_IN @ dv, atol=1e-12)
    np.testing.assert_allclose(out.v_rel_N - nav.v_rel_N, dv, atol=1e-12)
    np.testing.assert_allclose(out.v_air_B - nav.v_air_B, nav.R_IB.T @ R_IN @ dv, atol=1e-12)
    lat2, lon2, alt2 = pcpf_to_geodetic(EARTH, R_IE(EARTH, t).T @ out.r_I)
    assert out.alt == pytest.approx(alt2, abs=1e-3)
    assert (out.lat - lat2) * EARTH.radius_equatorial == pytest.approx(0.0, abs=0.03)
    assert (out.lon - lon2) * EARTH.radius_equatorial == pytest.approx(0.0, abs=0.03)
    assert nav.alt == alt and np.all(nav.v_rel_N == [1.0, 2.0, 3.0])  # the truth is kept


def test_usable_propellant_is_limited_by_the_first_tank_to_run_dry():
    """O/F 2: fuel 1/3 and oxidizer 2/3 of the flow; 100 kg of usable fuel burn with 200 kg
    of oxidizer (300 kg), 150 kg of usable oxidizer with 75 kg of fuel (225 kg)."""
    feed = np.array([[1.0 / 3.0, 1.0 / 3.0], [2.0 / 3.0, 2.0 / 3.0]])  # tanks x engines
    residual = [10.0, 20.0]
    assert usable_propellant([110.0, 170.0], residual, feed) == pytest.approx(225.0)
    assert usable_propellant([110.0, 300.0], residual, feed) == pytest.approx(300.0)
    assert usable_propellant([5.0, 300.0], residual, feed) == 0.0


def test_dispersion_ellipse_of_a_known_normal_scatter():
    """Semi-axes 3 sqrt(eigenvalues) of the covariance, the major axis's angle, and 98.9 %
    (1 - exp(-4.5)) of 40 000 normal points inside (binomial sigma 0.05 %: 0.3 % allowed)."""
    angle, s1, s2 = math.radians(30.0), 4.0, 1.5
    R = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    cov = R @ np.diag([s1**2, s2**2]) @ R.T
    rng = np.random.default_rng(7)
    pts = rng.multivariate_normal([2.0, -1.0], cov, 40000)
    ell = dispersion_ellipse(pts)
    a, b = ell["semi_axes"]
    assert a == pytest.approx(3 * s1, rel=0.02) and b == pytest.approx(3 * s2, rel=0.02)
    assert math.cos(ell["angle"] - angle) ** 2 == pytest.approx(1.0, abs=1e-3)
    d = pts - np.array(ell["mean"])
    m2 = np.einsum("ij,jk,ik->i", d, np.linalg.inv(np.array(ell["covariance"])), d)
    assert np.mean(m2 <= 9.0) == pytest.approx(1.0 - math.exp(-4.5), abs=0.003)
    curve = ellipse_curve(ell) - np.array(ell["mean"])
    on = np.einsum("ij,jk,ik->i", curve, np.linalg.inv(np.array(ell["covariance"])), curve)
    np.testing.assert_allclose(on, 9.0, rtol=1e-9)


def test_landing_statistics_count_landed_and_crashed_runs():
    rows = [
        {"run": 0, "status": "landed", "touchdown_miss_distance": 1.0, "touchdown_north": 1.0,
         "touchdown_east": 0.0},
        {"run": 1, "status": "landed", "touchdown_miss_distance": 2.0, "touchdown_north": 0.0,
         "touchdown_east": 2.0},
        {"run": 2, "status": "crashed", "touchdown_miss_distance": 9.0, "touchdown_north": -9.0,
         "touchdown_east": 0.0},
        {"run": 3, "status": "aborted"},
    ]  # fmt: skip
    stats = landing_statistics(rows)
    assert (stats["landed"], stats["crashed"], stats["no_touchdown"]) == (2, 1, 1)
    assert stats["success_rate"] == 0.5
    assert stats["footprint_3sigma"]["mean"] == pytest.approx([-8.0 / 3.0, 2.0 / 3.0])
    assert landing_statistics([{"run": 0, "status": "ok"}]) is None


def test_a_braking_limited_slew_commands_the_stopping_rate():
    """With slew_acceleration a the error-driven rate is sqrt(2 a |e|) when that is below the
    PD's own (kp/kd |e|, max_rate): at rest, M = I kd rate (1e-12)."""
    from types import SimpleNamespace

    from r2m2_pin.gnc import PdInversion, Reference

    inertia = np.array([1.0e5, 4.0e6, 4.0e6])
    ctrl = PdInversion(np.full(3, 9.0), np.full(3, 4.8), inertia, inertia, 1.0, 1.0,
                       max_rate=0.2, nav_inertia=True)  # fmt: skip
    nav = SimpleNamespace(omega_B=np.zeros(3), omega_planet_B=np.zeros(3), mass=1.0,
                          inertia_C_B=np.diag(inertia))  # fmt: skip
    angle = math.radians(60.0)
    R_cmd = np.array([[math.cos(angle), 0.0, math.sin(angle)], [0.0, 1.0, 0.0],
                      [-math.sin(angle), 0.0, math.cos(angle)]])  # fmt: skip
    ref = Reference(np.zeros(0), (0.0, 0.0, 0.0), np.zeros(3), R_cmd)
    M_free, err = ctrl(0.0, nav, ref, np.eye(3))
    assert np.linalg.norm(err) == pytest.approx(angle, rel=1e-12)
    assert M_free[1] / inertia[1] / 4.8 == pytest.approx(0.2, rel=1e-12)  # max_rate
    ctrl.slew_acceleration = math.radians(1.0)
    M, _ = ctrl(0.0, nav, ref, np.eye(3))
    stop_rate = math.sqrt(2.0 * math.radians(1.0) * angle)
    assert abs(M[1]) / inertia[1] / 4.8 == pytest.approx(stop_rate, rel=1e-12)
    assert np.sign(M[1]) == np.sign(M_free[1]) and abs(M[0]) < 1e-9 and abs(M[2]) < 1e-9


def test_shortest_rotation_between_two_directions():
    """R a = b, R orthonormal with det 1, its angle acos(a . b) about a x b (1e-12); opposite
    vectors turn by pi about an axis normal to a."""
    from r2m2_pin.gnc.descent import _rotation_between

    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = (x / np.linalg.norm(x) for x in rng.normal(size=(2, 3)))
        R = _rotation_between(a, b)
        np.testing.assert_allclose(R @ a, b, atol=1e-12)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        angle = math.acos(min(max((np.trace(R) - 1.0) / 2.0, -1.0), 1.0))
        assert angle == pytest.approx(math.acos(float(a @ b)), abs=1e-9)
        axis = np.cross(a, b)
        np.testing.assert_allclose(R @ axis, axis, atol=1e-12)
    a = np.array([0.0, 0.0, 1.0])
    R = _rotation_between(a, -a)
    np.testing.assert_allclose(R @ a, -a, atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
