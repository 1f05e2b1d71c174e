"""Aerodynamic models against closed forms.

- Exact drag: F = -q S C_D v_air / |v_air| at the CoM, so a sphere's trajectory does not depend
  on its attitude, with wind (1e-9 relative: the runs differ only in round-off), and the force is
  along -v_air with magnitude q S C_D(Mach) (1e-12 relative, C_D linear in Mach as numpy.interp).
- Reference lengths per axis and damping: roll/pitch/yaw moments are q S L_i c_i with their own
  L_i; damping q S L_i^2 c_i,rate omega_i / (2 max(V, V_min)), bilinear in (Mach, alpha_tot)
  (1e-12: the same arithmetic in another order).
- Air data are flight properties: without any aerodynamic model, Mach, q, alpha, beta are still
  recorded and agree with rho |v_air|^2 / 2 (1e-12).
- Centre of pressure of the generator at 30 deg incidence, where the crossflow term carries a
  third of the normal force, against an independent slender-body + crossflow computation
  (Jorgensen TR R-474: slender-body force at 2/3 of the cone, crossflow at the planform
  centroid, eta from Allen & Perkins at l/d = 16.5, C_dc = 1.2 subcritical), to 1e-9.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from r2m2_pin.aero.database import database_from_dict
from r2m2_pin.aero.generator import BodyGeometry, generate_database
from r2m2_pin.aero.loads import AeroState, body_loads_of
from r2m2_pin.run import prepare

WIND = {"wind.profile": "wind/representative.csv", "end.time": 60.0}


def _sphere(euler_deg, **extra):
    return prepare("dropped-sphere", {**WIND, "initial.euler_deg": euler_deg, **extra}).run()


def test_a_sphere_falls_the_same_whatever_its_attitude():
    runs = [_sphere(e) for e in ([0.0, 0.0, 0.0], [90.0, 0.0, 0.0], [30.0, -40.0, 75.0])]
    for r in runs:
        assert r.status == "ok", r.message
    ref = runs[0]
    for other in runs[1:]:
        scale = np.abs(ref["r_I"]).max()
        assert np.abs(other["r_I"] - ref["r_I"]).max() < 1e-9 * scale
        assert np.abs(other["altitude"] - ref["altitude"]).max() < 1e-6  # m
        np.testing.assert_allclose(other["q_dyn"], ref["q_dyn"], rtol=1e-9, atol=1e-9)
    assert np.abs(ref["v_air_B"]).max() > 5.0, "the wind must blow for this to mean anything"


def test_drag_acts_along_minus_v_air_with_q_s_cd_of_mach():
    mach, cd = [0.0, 0.3, 0.8, 1.2], [0.47, 0.50, 0.80, 0.95]
    r = _sphere(
        [10.0, 20.0, 30.0],
        **{"aero.drag_coefficient": None, "aero.drag_mach": mach, "aero.drag_cd": cd},
    )
    assert r.status == "ok", r.message
    v, f = r["v_air_B"], r["F_aero_B"]
    speed = np.linalg.norm(v, axis=1)
    moving = speed > 1.0
    expected = r["q_dyn"] * 0.785398 * np.interp(r["mach"], mach, cd)
    np.testing.assert_allclose(np.linalg.norm(f, axis=1)[moving], expected[moving], rtol=1e-12)
    along = -(f * v).sum(axis=1)[moving] / (np.linalg.norm(f, axis=1) * speed)[moving]
    assert np.abs(along - 1.0).max() < 1e-12
    assert np.abs(r["M_aero_B"]).max() < 1e-9  # at the CoM: no moment


def _database(extra_header=None, damping=None):
    angles = [0.0, 30.0]
    flat = [[0.1, 0.1], [0.1, 0.1]]
    raw = {
        "header": {
            "reference_area": 2.0,
            "reference_length": 3.0,
            "moment_reference": "com",
            "mach": [0.0, 2.0],
            **(extra_header or {}),
        },
        **{
            k: {"angle": kind, "angle_deg": angles, "values": flat}
            for k, kind in (("cx", "alpha_tot"), ("cy", "beta"), ("cz", "alpha"))
        },
        "cl": {"angle": "alpha_tot", "angle_deg": angles, "values": [[0.2, 0.2], [0.2, 0.2]]},
        "cm": {"angle": "alpha", "angle_deg": angles, "values": [[0.3, 0.3], [0.3, 0.3]]},
        "cn": {"angle": "beta", "angle_deg": angles, "values": [[0.4, 0.4], [0.4, 0.4]]},
    }
    if damping is not None:
        raw["damping"] = damping
    return database_from_dict(raw)


def _state(speed, alpha_tot=0.1):
    u, w = speed * math.cos(alpha_tot), speed * math.sin(alpha_tot)
    return AeroState(
        speed, speed / 300.0, 0.5 * 1.2 * speed**2, alpha_tot, 0.0, alpha_tot, u, 0.0, w
    )


def test_each_axis_uses_its_own_reference_length():
    db = _database({"reference_lengths": [5.0, 3.0, 7.0]})
    s = _state(100.0)
    loads = body_loads_of(db.packed, s, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 1.0)
    qs = s.q_dyn * 2.0
    np.testing.assert_allclose(
        loads.M_C_B, [qs * 5.0 * 0.2, qs * 3.0 * 0.3, qs * 7.0 * 0.4], rtol=1e-12
    )
    one = _database()
    assert one.lengths == (3.0, 3.0, 3.0)


def test_damping_tables_over_mach_and_alpha_with_an_airspeed_floor():
    damping = {
        "alpha_tot_deg": [0.0, 20.0],
        "clp": [-0.5],
        "cmq": [[-10.0, -20.0], [-30.0, -60.0]],
        "cnr": [-4.0, -8.0],
    }
    db = _database({"reference_lengths": [2.0, 3.0, 4.0], "damping_min_airspeed": 50.0}, damping)
    omega = (0.1, 0.2, 0.3)
    for speed, alpha_tot in ((300.0, math.radians(5.0)), (20.0, math.radians(12.0))):
        s = _state(speed, alpha_tot)
        plain = body_loads_of(db.packed, s, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 1.0)
        rates = body_loads_of(db.packed, s, (0.0, 0.0, 0.0), omega, 1.0, 1.0)
        wm = s.mach / 2.0
        wa = alpha_tot / math.radians(20.0)
        cmq = (1 - wm) * (-10.0 + wa * (-20.0 + 10.0)) + wm * (-30.0 + wa * (-60.0 + 30.0))
        cnr = -4.0 + wm * (-8.0 + 4.0)
        v = max(speed, 50.0)
        qs = s.q_dyn * 2.0
        expected = [
            qs * 2.0 * (-0.5) * 0.1 * 2.0 / (2 * v),
            qs * 3.0 * cmq * 0.2 * 3.0 / (2 * v),
            qs * 4.0 * cnr * 0.3 * 4.0 / (2 * v),
        ]
        np.testing.assert_allclose(
            np.subtract(rates.M_C_B, plain.M_C_B), expected, rtol=1e-12, atol=1e-9
        )


def test_damping_table_errors_name_the_field():
    with pytest.raises(Exception, match=r"damping\.cmq.*alpha_tot_deg"):
        _database(damping={"cmq": [[-1.0, -2.0], [-1.0, -2.0]]})
    with pytest.raises(Exception, match=r"reference_lengths"):
        _database({"reference_lengths": [1.0, -2.0, 3.0]})


def test_air_data_are_recorded_without_any_aerodynamic_model():
    r = prepare(
        "dropped-sphere",
        {
            "aero.drag_coefficient": None,
            "end.time": 20.0,
            **{"wind.profile": "wind/representative.csv"},
        },
    ).run()
    assert r.status == "ok", r.message
    assert np.abs(r["F_aero_B"]).max() == 0.0  # no model: no force ...
    speed = np.linalg.norm(r["v_air_B"], axis=1)
    assert r["mach"].max() > 0.1  # ... but the flight condition is there
    np.testing.assert_allclose(r["q_dyn"], 0.5 * r["density"] * speed**2, rtol=1e-12)
    moving = speed > 1.0
    np.testing.assert_allclose(
        r["alpha"][moving], np.arctan2(r["v_air_B"][moving, 2], r["v_air_B"][moving, 0]), atol=1e-12
    )


def test_centre_of_pressure_where_the_crossflow_term_matters():
    g = BodyGeometry(0.0, 30.0, 1.0, 3.0)  # cylinder 0-30 m, r = 1 m, 3 m cone: l/d = 16.5
    db = generate_database(g, moment_reference_x=0.0)
    a = math.radians(30.0)
    c = db.lookup(0.5, a, 0.0, a)
    x_cp = c.cm / c.cz * db.reference_length  # c_m = x_cp c_z / L about x = 0
    # independent: slender body at 2/3 of the cone from its tip, crossflow at the planform centroid
    slender = math.sin(2 * a) * math.cos(a / 2)
    eta = 0.70 + (16.5 - 12.0) / 8.0 * 0.05
    planform = 2 * 1.0 * 30.0 + 1.0 * 3.0
    cross = eta * 1.2 * planform / math.pi * math.sin(a) ** 2
    x_slender = 33.0 - 2.0 * 3.0 / 3.0
    x_planform = (60.0 * 15.0 + 3.0 * (30.0 + 1.0)) / 63.0
    expected = (slender * x_slender + cross * x_planform) / (slender + cross)
    assert cross / (slender + cross) > 0.3, "the crossflow term must carry weight here"
    assert x_cp == pytest.approx(expected, rel=1e-9)
    assert abs(x_cp - x_slender) > 3.0  # dropping the crossflow term moves x_cp by metres
