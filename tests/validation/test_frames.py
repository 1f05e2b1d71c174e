"""Frames and geodesy: round trips, known points, an independent geodesy library as oracle.

Tolerances: round trips < 1 mm and < 1e-9 rad (the issue's acceptance); against pymap3d
(independent implementation of the same WGS-84 formulas) < 1e-6 m.
"""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest

from r2m2_pin.environment import (
    EARTH,
    R_EN,
    LaunchSite,
    R_to_euler321,
    euler321_to_R,
    geodetic_to_pcpf,
    initial_state,
    pcpf_to_geodetic,
    planet_relative,
)

rng = np.random.default_rng(11)
POINTS = [
    (float(la), float(lo), float(h))
    for la, lo, h in zip(
        rng.uniform(-math.pi / 2, math.pi / 2, 300),
        rng.uniform(-math.pi, math.pi, 300),
        rng.uniform(-1000.0, 2.0e6, 300),
    )
]
POINTS += [
    (math.pi / 2, 0.3, 0.0),
    (-math.pi / 2, -2.0, 5000.0),
    (0.0, 0.0, 0.0),
    (math.pi / 2 - 1e-12, 1.0, 1.0e5),
    (1e-12, math.pi, -200.0),
]


@pytest.mark.parametrize(
    "planet", [EARTH, EARTH.with_options(shape="sphere")], ids=["ellipsoid", "sphere"]
)
def test_geodetic_round_trip(planet):
    worst_m, worst_rad = 0.0, 0.0
    for lat, lon, h in POINTS:
        r = geodetic_to_pcpf(planet, lat, lon, h)
        lat2, lon2, h2 = pcpf_to_geodetic(planet, r)
        r2 = geodetic_to_pcpf(planet, lat2, lon2, h2)
        worst_m = max(worst_m, float(np.linalg.norm(r2 - r)), abs(h2 - h))
        dlon = (lon2 - lon + math.pi) % (2 * math.pi) - math.pi
        worst_rad = max(worst_rad, abs(lat2 - lat), abs(dlon) * math.cos(lat))
    assert worst_m < 1e-3 and worst_rad < 1e-9, (worst_m, worst_rad)


def test_geodetic_against_pymap3d():
    """pymap3d's forward conversion is the exact textbook formula: agree to 1e-6 m. Its inverse is
    an approximation (9 cm off at 2000 km altitude), so the inverse is held to its forward image:
    our inverse maps pymap3d's point back to the geodetic coordinates it came from."""
    for lat, lon, h in POINTS:
        x, y, z = pymap3d.geodetic2ecef(lat, lon, h, deg=False)
        np.testing.assert_allclose(geodetic_to_pcpf(EARTH, lat, lon, h), [x, y, z], atol=1e-6)
        lat2, lon2, h2 = pcpf_to_geodetic(EARTH, (x, y, z))
        assert abs(h2 - h) < 1e-6 and abs(lat2 - lat) < 1e-12


def test_known_points():
    a, b = EARTH.radius_equatorial, EARTH.radius_polar
    np.testing.assert_allclose(geodetic_to_pcpf(EARTH, 0.0, 0.0, 0.0), [a, 0, 0], atol=1e-9)
    np.testing.assert_allclose(geodetic_to_pcpf(EARTH, math.pi / 2, 0.0, 0.0), [0, 0, b], atol=1e-9)
    assert b == pytest.approx(6356752.314245, abs=1e-6)  # WGS-84 semi-minor axis
    lat, lon, h = pcpf_to_geodetic(EARTH, (0.0, 0.0, b + 1000.0))
    assert lat == pytest.approx(math.pi / 2) and h == pytest.approx(1000.0, abs=1e-6)
    lat, lon, h = pcpf_to_geodetic(EARTH, (0.0, 0.0, -b))
    assert lat == pytest.approx(-math.pi / 2) and abs(h) < 1e-6
    # Kourou (CSG ELA-3): 5.239 N, 52.768 W. Geocentric latitude is below geodetic at 5 deg.
    lat = math.radians(5.239)
    r = geodetic_to_pcpf(EARTH, lat, math.radians(-52.768), 0.0)
    # Geocentric radius of the ellipsoid at geodetic latitude lat (independent closed form).
    c, s = math.cos(lat), math.sin(lat)
    radius = math.sqrt(((a * a * c) ** 2 + (b * b * s) ** 2) / ((a * c) ** 2 + (b * s) ** 2))
    assert np.linalg.norm(r) == pytest.approx(radius, abs=1e-6)
    assert radius == pytest.approx(6377960.18, abs=0.01)
    assert math.atan2(r[2], math.hypot(r[0], r[1])) < math.radians(5.239)


def test_ned_frame_is_orthonormal_and_down_points_inward():
    for lat, lon, _ in POINTS[:50]:
        R = R_EN(lat, lon)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
        assert np.linalg.det(R) == pytest.approx(1.0)
        up = geodetic_to_pcpf(EARTH, lat, lon, 1.0) - geodetic_to_pcpf(EARTH, lat, lon, 0.0)
        np.testing.assert_allclose(R[:, 2], -up, atol=1e-9)


@pytest.mark.parametrize("lat_deg", [0.0, 5.24, 45.0, 89.0])
def test_body_at_rest_on_rotating_planet(lat_deg):
    """Inertial speed of a point fixed on the planet is omega r cos(lat_gc) (465.10 m/s at the
    equator for WGS-84: 7.292115e-5 rad/s x 6 378 137 m)."""
    lat = math.radians(lat_deg)
    s = initial_state(EARTH, 0.0, lat, 0.3, 0.0)
    rho = math.hypot(s.r_I[0], s.r_I[1])
    assert np.linalg.norm(s.v_I) == pytest.approx(EARTH.omega * rho, rel=1e-13)
    if lat_deg == 0.0:
        assert np.linalg.norm(s.v_I) == pytest.approx(465.101, abs=1e-3)
    np.testing.assert_allclose(s.omega_BI_B, s.R_IB.T @ [0, 0, EARTH.omega], atol=1e-18)
    rel = planet_relative(EARTH, 0.0, s.r_I, s.v_I, s.R_IB, s.omega_BI_B)
    np.testing.assert_allclose(rel.v_rel_N, 0.0, atol=1e-9)
    np.testing.assert_allclose(rel.omega_BE_B, 0.0, atol=1e-18)


def test_no_rotation_switch():
    still = EARTH.with_options(rotating=False)
    s = initial_state(still, 100.0, 0.1, 0.2, 0.0)
    assert np.linalg.norm(s.v_I) == 0.0


def test_state_round_trip_through_inertial():
    t = 1234.5
    args = dict(
        lat=math.radians(5.24),
        lon=math.radians(-52.78),
        alt=12000.0,
        v_rel_N=(30.0, -250.0, -400.0),
        euler_NB=(0.4, 1.1, -0.3),
        omega_B=(0.01, -0.02, 0.03),
    )
    s = initial_state(EARTH, t, **args)
    rel = planet_relative(EARTH, t, s.r_I, s.v_I, s.R_IB, s.omega_BI_B)
    assert rel.lat == pytest.approx(args["lat"], abs=1e-12)
    assert rel.lon == pytest.approx(args["lon"], abs=1e-12)
    assert rel.alt == pytest.approx(args["alt"], abs=1e-6)
    np.testing.assert_allclose(rel.v_rel_N, args["v_rel_N"], atol=1e-9)
    np.testing.assert_allclose(rel.euler_NB, args["euler_NB"], atol=1e-12)
    np.testing.assert_allclose(rel.omega_BE_B, args["omega_B"], atol=1e-15)
    inertial = initial_state(EARTH, t, **args, omega_relative_to="I")
    np.testing.assert_allclose(inertial.omega_BI_B, args["omega_B"], atol=0)


def test_euler_conventions_and_gimbal_lock():
    # Standing on the pad: pitch 90 deg puts the body x-axis along up (-D).
    R = euler321_to_R(0.3, math.pi / 2, 0.0)
    np.testing.assert_allclose(R[:, 0], [0, 0, -1], atol=1e-15)
    yaw, pitch, roll = R_to_euler321(R)
    assert pitch == pytest.approx(math.pi / 2) and roll == 0.0
    np.testing.assert_allclose(euler321_to_R(yaw, pitch, roll), R, atol=1e-12)
    for angles in rng.uniform([-3, -1.5, -3], [3, 1.5, 3], size=(100, 3)):
        np.testing.assert_allclose(R_to_euler321(euler321_to_R(*angles)), angles, atol=1e-10)


def test_launch_site_frame():
    site = LaunchSite(math.radians(5.24), math.radians(-52.78), 0.0, EARTH)
    np.testing.assert_allclose(site.to_site(site.r_E), 0.0, atol=1e-9)
    up = geodetic_to_pcpf(EARTH, site.lat, site.lon, 100.0)
    np.testing.assert_allclose(site.to_site(up), [0, 0, -100.0], atol=1e-8)


def test_geodetic_conversion_near_centre_is_not_silently_wrong():
    lat, lon, h = pcpf_to_geodetic(EARTH, (6.0e6, 0.0, 1.0e6))
    np.testing.assert_allclose(geodetic_to_pcpf(EARTH, lat, lon, h), [6.0e6, 0.0, 1.0e6], atol=1e-6)
