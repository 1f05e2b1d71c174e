"""Gravity: the acceleration is the gradient of the potential; surface values; J3 asymmetry;
gravity-gradient torque against an explicit sum over point masses."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin.environment import (
    EARTH,
    geodetic_to_pcpf,
    gravity,
    gravity_gradient_torque,
    potential,
)

rng = np.random.default_rng(5)


@pytest.mark.parametrize("terms", ["point", "j2", "j2j3"])
def test_acceleration_is_gradient_of_potential(terms):
    """Fourth-order central differences of V with a 200 m step: truncation ~ (h/r)^4 ~ 1e-18,
    rounding of V (~6e7 m^2/s^2, 1e-16 relative) over 200 m ~ 3e-11 relative. Require < 1e-9."""
    planet = EARTH.with_options(gravity_terms=terms)
    for _ in range(50):
        r = geodetic_to_pcpf(
            EARTH, rng.uniform(-1.5, 1.5), rng.uniform(-3, 3), rng.uniform(0, 1.0e6)
        )
        h = 200.0

        def d(e):
            return (
                8 * (potential(planet, r + h * e) - potential(planet, r - h * e))
                - (potential(planet, r + 2 * h * e) - potential(planet, r - 2 * h * e))
            ) / (12 * h)

        grad = np.array([d(e) for e in np.eye(3)])
        g = gravity(planet, r)
        assert np.linalg.norm(g - grad) / np.linalg.norm(g) < 1e-9


def test_surface_gravity_equator_and_pole():
    """WGS-84 normal gravity (NIMA TR8350.2 Table 3.4): 9.7803253359 m/s^2 at the equator (with
    the centrifugal term -omega^2 a) and 9.8321849378 at the pole. J2+J3 omits J4..., whose effect
    at the surface is ~1e-5 relative: tolerance 3e-5."""
    a, b = EARTH.radius_equatorial, EARTH.radius_polar
    g_eq = gravity(EARTH, [a, 0, 0])
    g_eq_effective = np.linalg.norm(g_eq + np.array([EARTH.omega**2 * a, 0, 0]))
    assert g_eq_effective == pytest.approx(9.7803253359, rel=3e-5)
    g_pole = gravity(EARTH, [0, 0, b])
    assert np.linalg.norm(g_pole) == pytest.approx(9.8321849378, rel=3e-5)
    assert gravity(EARTH.with_options(gravity_terms="point"), [a, 0, 0])[0] == pytest.approx(
        -EARTH.gm / a**2, rel=1e-15
    )


def test_j3_makes_north_south_asymmetry():
    """P3 is odd in z: mirrored about the equator the J3 acceleration keeps its z-component and
    flips its equatorial ones, while point mass + J2 is mirror symmetric. J3/J2 ~ 2e-3."""
    r_n = np.array([4.0e6, 0.0, 5.0e6])
    r_s = r_n * [1, 1, -1]
    sym = EARTH.with_options(gravity_terms="j2")
    np.testing.assert_allclose(gravity(sym, r_s), gravity(sym, r_n) * [1, 1, -1], rtol=1e-15)
    g3_n = gravity(EARTH, r_n) - gravity(sym, r_n)
    g3_s = gravity(EARTH, r_s) - gravity(sym, r_s)
    np.testing.assert_allclose(g3_s, g3_n * [-1, -1, 1], rtol=1e-9)
    assert 1e-6 < np.linalg.norm(g3_n) / np.linalg.norm(gravity(EARTH, r_n)) < 1e-5
    assert np.linalg.norm(gravity(EARTH, r_n)) != pytest.approx(
        np.linalg.norm(gravity(EARTH, r_s)), rel=1e-8
    )


def test_j3_radial_term_exact():
    """On the spin axis, P3(1) = 1 and g_z = -mu/r^2 [1 - 3 J2 (a/r)^2 - 4 J3 (a/r)^3]."""
    r = 7.0e6
    ar = EARTH.radius_equatorial / r
    expected = -EARTH.gm / r**2 * (1 - 3 * EARTH.j2 * ar**2 - 4 * EARTH.j3 * ar**3)
    assert gravity(EARTH, [0, 0, r])[2] == pytest.approx(expected, rel=1e-14)
    assert gravity(EARTH, [0, 0, -r])[2] == pytest.approx(
        EARTH.gm / r**2 * (1 - 3 * EARTH.j2 * ar**2 + 4 * EARTH.j3 * ar**3), rel=1e-14
    )


def test_gravity_gradient_torque_against_point_masses():
    """A rigid cloud of point masses: sum of r_i x m_i g(R + r_i) (point-mass field) equals
    3 mu/R^5 (R x I R) to first order in size/R (here 50 m / 6.7e6 m ~ 1e-5)."""
    planet = EARTH.with_options(gravity_terms="point")
    pts = rng.normal(size=(400, 3)) * [20.0, 3.0, 2.0]
    masses = rng.uniform(10.0, 100.0, 400)
    pts -= (masses[:, None] * pts).sum(0) / masses.sum()
    inertia = sum(m * (p @ p * np.eye(3) - np.outer(p, p)) for m, p in zip(masses, pts))
    R = np.array([4.1e6, -3.3e6, 4.0e6])
    R *= 6.7e6 / np.linalg.norm(R)
    direct = sum(np.cross(p, m * gravity(planet, R + p)) for m, p in zip(masses, pts))
    formula = gravity_gradient_torque(EARTH.gm, R, inertia)
    assert np.linalg.norm(direct - formula) < 1e-4 * np.linalg.norm(formula)


def test_planet_constants_from_the_scenario_reach_the_kernel():
    """[planet] constants replace the body's: the same values fly bit-identically, others
    reach the compiled force kernel (GM, a, f via e^2, rotation, J2, J3)."""
    from r2m2_pin.forces import E2, GM, J2, J3, RADIUS, RATE
    from r2m2_pin.run import prepare

    base = {"end.time": 20.0, "atmosphere.model": "vacuum", "aero.drag_coefficient": None}
    nominal = prepare("dropped-sphere", base)
    p = nominal.plant.options.planet
    same = {
        "planet.gm": p.gm,
        "planet.radius_equatorial": p.radius_equatorial,
        "planet.flattening": p.flattening,
        "planet.rotation_rate": p.omega,
        "planet.j2": p.j2,
        "planet.j3": p.j3,
    }
    a, b = nominal.run(), prepare("dropped-sphere", {**base, **same}).run()
    np.testing.assert_array_equal(a["r_I"], b["r_I"])
    other = prepare(
        "dropped-sphere",
        {
            **base,
            "planet.gm": 3.9860e14,
            "planet.radius_equatorial": 6378000.0,
            "planet.flattening": 0.0,
            "planet.rotation_rate": 7.0e-5,
            "planet.j2": 1.0e-3,
            "planet.j3": 0.0,
        },
    )
    env = other.plant.tables.env
    assert env[GM] == 3.9860e14 and env[RADIUS] == 6378000.0 and env[E2] == 0.0
    assert env[RATE] == 7.0e-5 and env[J3] == 0.0
    assert env[J2] == 1.0e-3
    c = other.run()
    assert np.abs(c["r_I"][-1] - a["r_I"][-1]).max() > 1.0  # a different planet, another fall
