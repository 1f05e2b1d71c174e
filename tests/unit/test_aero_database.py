"""Aerodynamic database format: validation errors, exact/linear interpolation, clamping flag."""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest

from r2m2_pin.aero.database import database_from_dict, database_to_toml, load_database
from r2m2_pin.errors import SpecError

from ..conftest import VEHICLES

SHIPPED = sorted((VEHICLES / "aero").glob("*.toml"))


def small_raw() -> dict:
    mach = [0.0, 1.0, 2.0]
    ang = [-10.0, 0.0, 10.0]
    tot = [0.0, 10.0, 20.0]
    beta = [-10.0, 0.0, 10.0]

    def t(kind, grid, f):
        return {"angle": kind, "angle_deg": grid, "values": [[f(m, a) for a in grid] for m in mach]}

    return {
        "header": {
            "name": "small",
            "reference_area": 2.0,
            "reference_length": 1.5,
            "moment_reference": [1.0, 0.0, 0.0],
            "mach": mach,
        },
        "cx": t("alpha_tot", tot, lambda m, a: 0.3 + 0.1 * m + 0.01 * a),
        "cy": t("beta", beta, lambda m, a: 0.05 * a),
        "cz": t("alpha", ang, lambda m, a: 0.04 * a * (1 + m)),
        "cl": t("alpha_tot", tot, lambda m, a: 0.0),
        "cm": t("alpha", ang, lambda m, a: -0.02 * a),
        "cn": t("beta", beta, lambda m, a: 0.02 * a),
        "damping": {"cmq": [-1.0, -2.0, -3.0]},
    }


def test_exact_on_grid_points_and_linear_between():
    db = database_from_dict(small_raw())
    for m in (0.0, 1.0, 2.0):
        for a in (-10.0, 0.0, 10.0):
            c = db.lookup(m, math.radians(a), math.radians(a), math.radians(abs(a)))
            assert c.cz == pytest.approx(0.04 * a * (1 + m), abs=1e-15)
            assert c.cx == pytest.approx(0.3 + 0.1 * m + 0.01 * abs(a), abs=1e-15)
            assert not c.clamped
    # Bilinear: the test functions are bilinear, so interpolation reproduces them exactly.
    c = db.lookup(0.37, math.radians(-3.3), math.radians(7.1), math.radians(13.7))
    assert c.cz == pytest.approx(0.04 * -3.3 * 1.37, rel=1e-12)
    assert c.cy == pytest.approx(0.05 * 7.1, rel=1e-12)
    assert c.cx == pytest.approx(0.3 + 0.037 + 0.137, rel=1e-12)
    assert c.cmq == pytest.approx(-1.37, rel=1e-12)


def test_clamps_outside_with_a_flag():
    db = database_from_dict(small_raw())
    inside = db.lookup(2.0, math.radians(10.0), 0.0, 0.0)
    outside = db.lookup(3.5, math.radians(25.0), 0.0, 0.0)
    assert outside.clamped and not inside.clamped
    assert outside.cz == pytest.approx(inside.cz)
    assert db.lookup(-0.1, 0.0, 0.0, 0.0).clamped
    assert db.lookup(1.0, 0.0, math.radians(-12.0), 0.0).clamped


@pytest.mark.parametrize(
    "mutate, field, words",
    [
        (lambda r: r["cz"]["values"][1].pop(), "cz.values[1]", "ragged"),
        (lambda r: r["cz"]["values"].pop(), "cz.values", "one per Mach"),
        (lambda r: r["header"]["mach"].__setitem__(1, 0.0), "header.mach[1]", "increase"),
        (lambda r: r["cx"]["angle_deg"].__setitem__(2, 5.0), "cx.angle_deg[2]", "increase"),
        (lambda r: r["cm"]["values"][0].__setitem__(0, float("nan")), "cm.values[0][0]", "finite"),
        (lambda r: r.pop("cn"), "cn", "missing"),
        (lambda r: r["header"].pop("reference_area"), "header.reference_area", "positive"),
        (lambda r: r["cz"].__setitem__("angle", "beta"), "cz.angle", "alpha"),
        (
            lambda r: r["header"].__setitem__("moment_reference", "nose"),
            "header.moment_reference",
            "com",
        ),
        (lambda r: r["damping"].__setitem__("cmq", [1.0, 2.0]), "damping.cmq", "values"),
        (lambda r: r.__setitem__("cq", {}), "cq", "unknown"),
    ],
)
def test_bad_tables_name_the_field(mutate, field, words):
    raw = small_raw()
    mutate(raw)
    with pytest.raises(SpecError) as info:
        database_from_dict(raw, "tab.toml")
    assert info.value.field == field and words in str(info.value), str(info.value)
    assert "tab.toml" in str(info.value)


def test_toml_round_trip(tmp_path):
    db = database_from_dict(small_raw())
    path = tmp_path / "db.toml"
    path.write_text(database_to_toml(db))
    again = load_database(path)
    for args in [(0.5, 0.1, -0.05, 0.12), (1.7, -0.15, 0.1, 0.2)]:
        assert again.lookup(*args) == pytest.approx(db.lookup(*args), rel=1e-5)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_tables_load(path):
    db = load_database(path)
    assert db.mach[0] == 0.0 and db.mach[-1] == 10.0
    assert np.degrees(db.tables["cx"].angles[-1]) == pytest.approx(180.0)
    raw = tomllib.loads(path.read_text())
    assert raw["header"]["moment_reference"][0] == pytest.approx(db.moment_reference[0])
    _ = copy
