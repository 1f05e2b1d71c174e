"""Tank models against closed-form cylinder results (paper section 2.5.2, Fig. 6).

References: solid cylinder I_axial = m R^2/2, I_transverse = m (R^2/4 + L^2/12); a hollow
cylinder equals the full cylinder minus its bore (same density), which gives the centrifugal
formula I_axial = m (R^2 + r^2)/2, I_transverse = m ((R^2 + r^2)/4 + L^2/12) independently.
Tolerances are a few ulps (1e-12 relative): all results are closed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from r2m2_pin.vehicle.tanks import BURN_TYPES, TankGeometry, tank_state

R, L, RHO = 1.8, 5.85, 1141.0
REL = 1e-12


def solid(mass, radius, length):
    return mass * radius**2 / 2, mass * (radius**2 / 4 + length**2 / 12)


@pytest.mark.parametrize("burn", BURN_TYPES)
def test_full_tank_is_solid_cylinder(burn):
    g = TankGeometry(burn, R, L, RHO)
    s = tank_state(g, g.capacity)
    ia, it = solid(g.capacity, R, L)
    assert s.mass == pytest.approx(RHO * math.pi * R**2 * L, rel=REL)
    assert s.com_x == pytest.approx(L / 2, rel=REL)
    assert s.i_axial == pytest.approx(ia, rel=REL)
    assert s.i_transverse == pytest.approx(it, rel=REL)


@pytest.mark.parametrize("burn", BURN_TYPES)
def test_empty_tank_holds_the_residual_and_is_continuous(burn):
    g = TankGeometry(burn, R, L, RHO)
    residual = 256.0
    s = tank_state(g, residual)
    assert s.mass == residual
    masses = np.linspace(residual, g.capacity, 2001)
    states = np.array([tank_state(g, m)[1:4] for m in masses])
    jumps = np.abs(np.diff(states, axis=0)).max(axis=0)
    slopes = np.abs(np.array([tank_state(g, m)[4:7] for m in masses])).max(axis=0)
    # Continuous: no step larger than the largest slope times the mass step (plus rounding).
    assert np.all(jumps <= slopes * (masses[1] - masses[0]) * 1.0001 + 1e-9)


def test_end_burn_com_moves_forward_inverse_end_moves_aft():
    g_end = TankGeometry("end", R, L, RHO)
    g_inv = TankGeometry("inverse_end", R, L, RHO)
    masses = np.linspace(g_end.capacity, 0.05 * g_end.capacity, 50)  # burning: mass decreasing
    com_end = [tank_state(g_end, m).com_x for m in masses]
    com_inv = [tank_state(g_inv, m).com_x for m in masses]
    assert np.all(np.diff(com_end) > 0), "end burn: the grain left is at the forward end"
    assert np.all(np.diff(com_inv) < 0), "inverse end burn: liquid drains to the aft end"
    h = masses[-1] / (RHO * math.pi * R**2)
    assert com_end[-1] == pytest.approx(L - h / 2, rel=REL)
    assert com_inv[-1] == pytest.approx(h / 2, rel=REL)
    it = tank_state(g_inv, masses[-1]).i_transverse
    assert it == pytest.approx(solid(masses[-1], R, h)[1], rel=REL)


@pytest.mark.parametrize("fraction", [0.9, 0.5, 0.1])
def test_centrifugal_is_full_minus_bore(fraction):
    g = TankGeometry("centrifugal", R, L, RHO)
    m = fraction * g.capacity
    r = math.sqrt(R**2 - m / (RHO * math.pi * L))
    outer_m, bore_m = g.capacity, RHO * math.pi * r**2 * L
    ia = solid(outer_m, R, L)[0] - solid(bore_m, r, L)[0]
    it = solid(outer_m, R, L)[1] - solid(bore_m, r, L)[1]
    s = tank_state(g, m)
    assert s.i_axial == pytest.approx(ia, rel=1e-10)
    assert s.i_transverse == pytest.approx(it, rel=1e-10)
    assert s.i_axial == pytest.approx(m * (R**2 + r**2) / 2, rel=REL)
    assert s.i_transverse == pytest.approx(m * ((R**2 + r**2) / 4 + L**2 / 12), rel=REL)


@pytest.mark.parametrize("fraction", [0.9, 0.5, 0.1])
def test_centripetal_is_shrinking_solid_cylinder(fraction):
    g = TankGeometry("centripetal", R, L, RHO)
    m = fraction * g.capacity
    r = math.sqrt(m / (RHO * math.pi * L))
    ia, it = solid(m, r, L)
    s = tank_state(g, m)
    assert s.i_axial == pytest.approx(ia, rel=REL) and s.i_transverse == pytest.approx(it, rel=REL)


@pytest.mark.parametrize("burn", BURN_TYPES)
@pytest.mark.parametrize("fraction", [0.8, 0.35])
def test_derivatives_match_finite_difference(burn, fraction):
    """dI/dt = dI/dm * mdot: check dI/dm by a central difference (step 1e-5 of capacity:
    truncation ~1e-10, rounding ~1e-10)."""
    g = TankGeometry(burn, R, L, RHO)
    m, h = fraction * g.capacity, 1e-5 * g.capacity
    up, down, s = tank_state(g, m + h), tank_state(g, m - h), tank_state(g, m)
    for value, deriv in ((1, 4), (2, 5), (3, 6)):
        fd = (up[value] - down[value]) / (2 * h)
        assert s[deriv] == pytest.approx(fd, rel=1e-7, abs=1e-12), (burn, value)


def test_unknown_burn_type():
    with pytest.raises(ValueError, match="unknown burn type"):
        tank_state(TankGeometry("sideways", R, L, RHO), 1.0)
