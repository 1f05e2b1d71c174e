"""The semi-empirical generator reproduces the limits it claims (r2m2_pin.aero.generator)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.aero.database import database_to_toml
from r2m2_pin.aero.generator import (
    BodyGeometry,
    body_geometry,
    generate_database,
    normal_force_terms,
    stagnation_cp,
)

from ..conftest import VEHICLES

SLENDER = BodyGeometry(0.0, 30.0, 1.0, 3.0)  # l/d = 16.5
RECIPES = [
    ("benchmark", "ascent", None),
    ("benchmark", "descent", "stage1"),
    ("ring9_booster", "ascent", None),
    ("ring9_booster", "descent", "core"),
    ("strapon", "ascent", None),
]


@pytest.mark.parametrize("mach", [0.3, 0.9, 2.0, 6.0])
def test_normal_force_slope_is_two_per_radian(mach):
    """Slender-body theory: dC_N/d alpha = 2 (A_base / A_ref) per rad as alpha -> 0 (to 1e-4 at
    1e-5 rad). The crossflow term grows as alpha^2 x (A_p/A_ref = 20 here), so the table's first
    secant (0 to 0.5 deg) is 2 within 10 %."""
    sb, cf = normal_force_terms(SLENDER, mach, 1e-5)
    assert (sb + cf) / 1e-5 == pytest.approx(2.0, rel=1e-4)
    db = generate_database(SLENDER)
    a = math.radians(0.5)
    assert db.lookup(mach, a, 0.0, a).cz / a == pytest.approx(2.0, rel=0.1)
    assert db.lookup(mach, 0.0, 0.0, 0.0).cz == 0.0


def test_symmetry():
    db = generate_database(SLENDER)
    for deg in (3.0, 20.0, 75.0, 150.0):
        a = math.radians(deg)
        up, down = db.lookup(1.5, a, 0.0, a), db.lookup(1.5, -a, 0.0, a)
        assert down.cz == pytest.approx(-up.cz) and down.cm == pytest.approx(-up.cm)
    for deg in (3.0, 40.0):
        b = math.radians(deg)
        left, right = db.lookup(1.5, 0.0, b, b), db.lookup(1.5, 0.0, -b, b)
        assert left.cy == pytest.approx(-right.cy) and left.cn == pytest.approx(-right.cn)
        # An axisymmetric body: side force at beta equals normal force at alpha = beta.
        assert left.cy == pytest.approx(db.lookup(1.5, b, 0.0, b).cz)


def test_axial_force_flips_sign_between_nose_and_tail_first():
    db = generate_database(SLENDER)
    for mach in db.mach:
        assert db.lookup(mach, 0.0, 0.0, 0.0).cx > 0.0
        assert db.lookup(mach, math.pi, 0.0, math.pi).cx < 0.0
        assert abs(db.lookup(mach, math.pi / 2, 0.0, math.pi / 2).cx) < 1e-12


def test_transonic_drag_rise_and_hypersonic_trends():
    db = generate_database(SLENDER)
    cx = {m: db.lookup(m, 0.0, 0.0, 0.0).cx for m in db.mach}
    assert cx[1.0] > 2.0 * cx[0.5], "transonic drag rise"
    assert cx[1.05] > cx[3.0] > cx[10.0], "drag falls off supersonic"
    # Flat face (tail first) tends to 0.8 x the Rayleigh pitot Cp (1.84 hypersonic).
    assert stagnation_cp(0.0) == 1.0
    assert stagnation_cp(1.0) == pytest.approx(1.2756, abs=1e-4)  # isentropic = normal shock at M 1
    assert stagnation_cp(10.0) == pytest.approx(1.8316, abs=1e-4)  # Rayleigh pitot, by hand
    assert stagnation_cp(1e4) == pytest.approx(1.8394, abs=1e-4)  # modified-Newtonian limit


def test_crossflow_dominates_at_90_deg():
    """At 90 deg the slender-body term vanishes and C_N = eta C_dc A_p / A_ref (Jorgensen)."""
    db = generate_database(SLENDER)
    c = db.lookup(0.2, math.pi / 2, 0.0, math.pi / 2)
    planform = 2 * 1.0 * 30.0 + 1.0 * 3.0
    eta = 0.70 + (16.5 - 12.0) / 8.0 * 0.05  # Allen & Perkins at l/d = 16.5
    assert c.cz == pytest.approx(eta * 1.2 * planform / math.pi, rel=1e-9)


def test_centre_of_pressure_moves_aft_with_incidence():
    """Nose first: x_cp at the cone's slender-body centre (2/3 of the nose from the tip) as
    alpha -> 0, moving monotonically to the planform centroid at 90 deg."""
    g = SLENDER
    db = generate_database(g, moment_reference_x=0.0)
    x_cp = []
    for deg in (0.5, 10.0, 30.0, 60.0, 90.0):
        a = math.radians(deg)
        c = db.lookup(0.5, a, 0.0, a)
        x_cp.append(c.cm / c.cz * db.reference_length)  # c_m = x_cp c_z / L about x = 0
    sb, cf = normal_force_terms(g, 0.5, 1e-6)
    assert (sb * (g.x_top - 2.0) + cf * 15.76) / (sb + cf) == pytest.approx(31.0, abs=1e-3)
    assert all(a > b for a, b in zip(x_cp, x_cp[1:]))
    centroid = (60.0 * 15.0 + 3.0 * 31.0) / 63.0
    assert x_cp[-1] == pytest.approx(centroid, rel=1e-9)
    assert db.damping["cmq"][0] < 0.0


@pytest.mark.parametrize("vehicle, regime, stage", RECIPES)
def test_shipped_tables_are_the_generator_output(vehicle, regime, stage):
    layout = load_vehicle(vehicle)
    name = f"{layout.name} {regime}" + (f" ({stage})" if stage else "")
    db = generate_database(
        body_geometry(layout, regime, stage),
        regime,
        name,
        layout.aero.reference_area,
        layout.aero.reference_length,
    )
    shipped = (VEHICLES / "aero" / f"{vehicle}_{regime}.toml").read_text()
    assert shipped == database_to_toml(db), (
        f"vehicles/aero/{vehicle}_{regime}.toml is stale: "
        f"r2m2 aero {vehicle} --regime {regime} --shipped" + (f" --stage {stage}" if stage else "")
    )
    assert np.isfinite(db.damping["cmq"][0])
