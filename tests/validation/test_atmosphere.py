"""COESA 1976 against the published tables and an independent implementation.

References: U.S. Standard Atmosphere 1976 (NASA-TM-X-74335), Table I (geometric altitude, 5
significant digits) and the layer-base pressures of Table 4; oracle: ``fluids``
(Caleb Bell's ATMOSPHERE_1976), used only here.
"""

from __future__ import annotations

import numpy as np
import pytest
from fluids.atmosphere import ATMOSPHERE_1976

from r2m2_pin.environment.atmosphere import (
    H_TOP,
    R0,
    Z_TOP,
    coesa1976,
    geopotential_height,
    vacuum,
)

# Table I of the standard (geometric altitude m: temperature K, pressure Pa, density kg/m^3).
TABLE_I = {
    0: (288.150, 1.01325e5, 1.2250),
    5000: (255.676, 5.4048e4, 7.3643e-1),
    10000: (223.252, 2.6500e4, 4.1351e-1),
    20000: (216.650, 5.5293e3, 8.8910e-2),
    30000: (226.509, 1.1970e3, 1.8410e-2),
    40000: (250.350, 2.8714e2, 3.9957e-3),
    50000: (270.650, 7.9779e1, 1.0269e-3),
    60000: (247.021, 2.1959e1, 3.0968e-4),
    70000: (219.585, 5.2209e0, 8.2829e-5),
    80000: (198.639, 1.0524e0, 1.8458e-5),
    86000: (186.87, 3.7338e-1, 6.958e-6),
}
# Layer bases (geopotential m: pressure Pa), Table 4 of the standard.
LAYER_P = {
    11000: 22632.06,
    20000: 5474.889,
    32000: 868.0187,
    47000: 110.9063,
    51000: 66.93887,
    71000: 3.956420,
    84852: 0.3733836,
}


@pytest.mark.parametrize("z", sorted(TABLE_I))
def test_published_table(z):
    """Table I is rounded to 5 digits: 1e-4 relative (6e-4 for the 4-digit 86 km density)."""
    t, p, rho = TABLE_I[z]
    s = coesa1976(float(z))
    assert s.temperature == pytest.approx(t, rel=1e-4, abs=0.006)
    assert s.pressure == pytest.approx(p, rel=1e-4)
    assert s.density == pytest.approx(rho, rel=6e-4 if z == 86000 else 1e-4)


@pytest.mark.parametrize("h", sorted(LAYER_P))
def test_layer_base_pressures(h):
    z = R0 * h / (R0 - h)
    assert geopotential_height(z) == pytest.approx(h, abs=1e-6)
    assert coesa1976(z).pressure == pytest.approx(LAYER_P[h], rel=2e-6)


def test_against_independent_implementation():
    """fluids from -1 km to 80 km (where kinetic and molecular temperature coincide) every 10 m:
    worst relative error below 1e-9 (same standard, same constants; measured 9e-15)."""
    worst = 0.0
    for z in np.arange(-1000.0, 80000.0, 10.0):
        ref = ATMOSPHERE_1976(float(z))
        s = coesa1976(float(z))
        for mine, theirs in (
            (s.temperature, ref.T),
            (s.pressure, ref.P),
            (s.density, ref.rho),
            (s.speed_of_sound, ref.v_sonic),
            (s.viscosity, ref.mu),
        ):
            worst = max(worst, abs(mine / theirs - 1.0))
    assert worst < 1e-9, worst


def test_above_86_km_positive_and_decaying():
    zs = np.linspace(86000.0, 1.0e6, 500)
    p = np.array([coesa1976(z).pressure for z in zs])
    rho = np.array([coesa1976(z).density for z in zs])
    assert np.all(p > 0) and np.all(rho >= 0) and np.all(np.diff(p) < 0)
    # Continuous at the top of the layered region
    below, above = coesa1976(86000.0 - 1e-6), coesa1976(86000.0 + 1e-6)
    assert above.pressure == pytest.approx(below.pressure, rel=1e-9)
    assert H_TOP == 84852.0


def test_vacuum_switch():
    s = vacuum(1000.0)
    assert s.density == 0.0 and s.pressure == 0.0 and 300.0 / s.speed_of_sound == 0.0


# Table I of the standard above 86 km (geometric km: density kg/m^3), 4 significant digits.
UPPER_DENSITY = {
    100: 5.604e-7,
    150: 2.076e-9,
    200: 2.541e-10,
    230: 1.029e-10,
    300: 1.916e-11,
    400: 2.803e-12,
    500: 5.215e-13,
    600: 1.137e-13,
    700: 3.070e-14,
    800: 1.136e-14,
    900: 5.759e-15,
    1000: 3.561e-15,
}
# Kinetic temperature (K): 110 and 120 km are the standard's defining values, the rest Table I.
UPPER_TEMPERATURE = {91: 186.87, 110: 240.0, 120: 360.0, 150: 634.39, 300: 976.01, 1000: 1000.0}


@pytest.mark.parametrize("z_km", sorted(UPPER_DENSITY))
def test_upper_atmosphere_density_against_the_standard(z_km):
    """Four-digit table: 1e-3 relative covers its rounding (measured within 3e-4)."""
    assert coesa1976(z_km * 1e3).density == pytest.approx(UPPER_DENSITY[z_km], rel=1e-3)


@pytest.mark.parametrize("z_km", sorted(UPPER_TEMPERATURE))
def test_upper_atmosphere_temperature_against_the_standard(z_km):
    assert coesa1976(z_km * 1e3).temperature == pytest.approx(UPPER_TEMPERATURE[z_km], abs=0.006)


def test_upper_atmosphere_is_continuous_at_86_km_and_consistent():
    below, above = coesa1976(Z_TOP - 1e-6), coesa1976(Z_TOP + 1e-6)
    for name in ("temperature", "pressure", "density", "speed_of_sound", "viscosity"):
        assert getattr(above, name) == pytest.approx(getattr(below, name), rel=1e-6), name
    # p = rho R* T / M with the mean molecular weight falling from 28.95 to ~4 kg/kmol (He, H)
    s = coesa1976(1.0e6)
    molar = s.density * 8.31432 * s.temperature / s.pressure  # kg/mol
    assert 0.0025 < molar < 0.006
    assert s.speed_of_sound == pytest.approx((1.4 * 8.31432 * s.temperature / molar) ** 0.5)


def test_far_above_the_table_the_state_stays_finite():
    """A blown-up trajectory may ask for any altitude: the air stays physical (density >= 0,
    the 1000 km composition, a finite speed of sound), never an exception."""
    top = coesa1976(1.0e6)
    for z in (2.0e6, 1.0e8, 1.0e30):
        s = coesa1976(z)
        assert 0.0 <= s.density <= top.density and s.pressure >= 0.0
        assert s.speed_of_sound == pytest.approx(top.speed_of_sound, rel=1e-6)
