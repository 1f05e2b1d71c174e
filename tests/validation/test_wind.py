"""Wind profile interpolation, gusts, Dryden turbulence statistics, air-relative velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from r2m2_pin.environment import EARTH, initial_state
from r2m2_pin.environment.wind import (
    DrydenTurbulence,
    Gust,
    Wind,
    WindProfile,
    air_relative_velocity_I,
    dryden_psd,
)
from r2m2_pin.errors import SpecError

from ..conftest import VEHICLES


def test_profile_interpolates_linearly_and_holds_ends():
    w = WindProfile((0.0, 1000.0, 3000.0), (0.0, 10.0, 0.0), (5.0, 5.0, 25.0), (0.0, 0.0, 1.0))
    assert w(500.0) == pytest.approx((5.0, 5.0, 0.0))
    assert w(2000.0) == pytest.approx((5.0, 15.0, 0.5))
    assert w(1000.0) == pytest.approx((10.0, 5.0, 0.0))
    assert w(-5.0) == w(0.0) and w(9e9) == w(3000.0)


def test_scale_and_direction_rotation():
    w = WindProfile(
        (0.0, 1.0), (10.0, 10.0), (0.0, 0.0), (1.0, 1.0), scale=2.0, direction_rotation=math.pi / 2
    )
    n, e, d = w(0.5)
    assert (n, e, d) == pytest.approx((0.0, 20.0, 2.0), abs=1e-12)  # north wind turned to east


def test_shipped_profile_loads(tmp_path):
    w = WindProfile.from_csv(VEHICLES / "wind" / "representative.csv")
    assert 40.0 < max(w.east) < 50.0 and w.altitudes[0] == 0.0
    bad = tmp_path / "bad.csv"
    bad.write_text("altitude_m,north_m_s,east_m_s,down_m_s\n0,1,2,3\n100,x,2,3\n")
    with pytest.raises(SpecError, match=r"row 2\.north_m_s"):
        WindProfile.from_csv(bad)
    bad.write_text("altitude_m,north_m_s,east_m_s,down_m_s\n0,1,2,3\n0,1,2,3\n")
    with pytest.raises(SpecError, match="increase"):
        WindProfile.from_csv(bad)


def test_one_minus_cosine_gust():
    g = Gust(amplitude=12.0, length=400.0, start=1000.0, direction_N=(0.0, 2.0, 0.0))
    assert g.magnitude(1000.0, 0.0) == 0.0 and g.magnitude(1400.0, 0.0) == 0.0
    assert g.magnitude(1200.0, 0.0) == pytest.approx(12.0)
    assert g.magnitude(1100.0, 0.0) == pytest.approx(6.0)
    wind = Wind(gusts=(g,))
    assert wind(1200.0, 0.0) == pytest.approx((0.0, 12.0, 0.0))
    timed = Gust(amplitude=4.0, length=2.0, start=10.0, trigger="time")
    assert timed.magnitude(0.0, 11.0) == pytest.approx(4.0)
    with pytest.raises(ValueError):
        Gust(1.0, -1.0, 0.0)


def test_dryden_psd_integrates_to_variance():
    w = np.linspace(0.0, 2000.0, 2_000_001)
    for transverse in (False, True):
        psd = dryden_psd(w, 2.0, 300.0, transverse)
        assert np.trapezoid(psd, w) == pytest.approx(4.0, rel=2e-3)  # tail beyond 2000 rad/m


def test_dryden_field_statistics_and_reproducibility():
    """Sample variance and autocorrelation against the analytic Dryden forms. With 60 km of field
    and L = 266/533 m there are ~100-200 independent lengths: sampling error ~10 % (1-sigma
    ~7 %), so the tolerances are 20 %."""
    turb = DrydenTurbulence(
        sigma_horizontal=3.0, sigma_vertical=2.0, altitude_max=60000.0, taper=1.0, seed=42
    )
    alts = np.arange(100.0, 59000.0, 5.0)
    field = np.array([turb(a) for a in alts])
    assert np.std(field[:, 0]) == pytest.approx(3.0, rel=0.2)
    assert np.std(field[:, 2]) == pytest.approx(2.0, rel=0.2)
    lag = int(533.4 / 5.0)  # one vertical length scale
    u = field[:, 2] - field[:, 2].mean()
    rho = np.mean(u[:-lag] * u[lag:]) / np.var(u)
    assert rho == pytest.approx(math.exp(-1.0), abs=0.12)
    lag = int(266.7 / 5.0)
    v = field[:, 0] - field[:, 0].mean()
    rho = np.mean(v[:-lag] * v[lag:]) / np.var(v)
    assert rho == pytest.approx(0.5 * math.exp(-1.0), abs=0.12)
    again = DrydenTurbulence(
        sigma_horizontal=3.0, sigma_vertical=2.0, altitude_max=60000.0, taper=1.0, seed=42
    )
    assert again(12345.6) == turb(12345.6)
    other = DrydenTurbulence(
        sigma_horizontal=3.0, sigma_vertical=2.0, altitude_max=60000.0, taper=1.0, seed=43
    )
    assert other(12345.6) != turb(12345.6)
    assert turb(70000.0) == (0.0, 0.0, 0.0)


def test_air_moves_with_the_planet():
    """A body at rest on the rotating planet in calm air has zero air-relative velocity; a
    wind w_N seen from it gives -w."""
    s = initial_state(EARTH, 50.0, 0.3, -0.9, 200.0)
    assert np.linalg.norm(s.v_I) > 400.0
    np.testing.assert_allclose(
        air_relative_velocity_I(s.r_I, s.v_I, EARTH.omega, np.zeros(3)), 0.0, atol=1e-9
    )
    wind_I = np.array([3.0, -4.0, 1.0])
    np.testing.assert_allclose(
        air_relative_velocity_I(s.r_I, s.v_I, EARTH.omega, wind_I), -wind_I, atol=1e-9
    )


def test_compiled_wind_equals_the_wind_objects():
    """The force kernel's wind (packed tables) gives exactly what Wind.__call__ gives (the same
    operations), for a scaled and turned profile, an altitude- and a time-triggered gust and
    turbulence, below, inside and above every table, and nothing without a wind."""
    from r2m2_pin.environment.wind import pack, wind_at

    profile = WindProfile((0.0, 1000.0, 3000.0, 12000.0), (0.0, 10.0, 0.0, 30.0),
                          (5.0, 5.0, 25.0, -4.0), (0.0, 0.0, 1.0, 0.5), 1.3, 0.4)  # fmt: skip
    gusts = (Gust(10.0, 1500.0, 2000.0, (0.0, 1.0, 0.2)),
             Gust(4.0, 3.0, 20.0, (1.0, 0.0, 0.0), trigger="time"))  # fmt: skip
    turbulence = DrydenTurbulence(2.0, 1.0, altitude_max=8000.0, seed=3)
    wind = Wind(profile, gusts, turbulence)
    tables = pack(wind)
    rng = np.random.default_rng(0)
    for alt, t in [(-10.0, 0.0), (0.0, 21.0), (1000.0, 5.0), (2500.0, 21.5), (7999.0, 22.9),
                   (8000.0, 1.0), (5e4, 30.0), *zip(rng.uniform(-100, 13000, 200),
                   rng.uniform(0, 30, 200))]:  # fmt: skip
        assert wind_at(*tables, float(alt), float(t)) == wind(float(alt), float(t))
    assert wind_at(*pack(None), 1000.0, 0.0) == (0.0, 0.0, 0.0)
