"""Fin loads (paper eq. 13-15): the formula, and the plant's use of Pinocchio's velocities."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.aero.loads import fin_load
from r2m2_pin.dynamics import Commands, Detail, Failures, Plant, PlantOptions
from r2m2_pin.environment import EARTH, initial_state
from r2m2_pin.simulation import initial_configuration


def test_fin_load_formula_and_signs():
    v, rho, area, cn, cp = (100.0, 3.0, 10.0), 1.2, 0.5, 6.0, (0.1, 0.45, 0.0)
    load = fin_load(v, rho, area, cn, cp)
    q = 0.5 * rho * (100.0**2 + 3.0**2 + 10.0**2)
    alpha = math.atan2(10.0, 100.0)
    assert load.alpha == pytest.approx(alpha)
    assert load.q_dyn == pytest.approx(q)
    assert load.force_z == pytest.approx(-q * cn * area * math.sin(alpha))
    assert load.force_z < 0.0, "air pushes the fin back against its motion along z_F"
    assert load.hinge_moment == pytest.approx(-cp[0] * load.force_z)
    assert fin_load((0.0, 0.0, 0.0), rho, area, cn, cp).force_z == 0.0
    # beyond 90 deg the sin law keeps the force opposing w (flow from behind)
    assert fin_load((-100.0, 0.0, 10.0), rho, area, cn, cp).force_z < 0.0


def test_plant_fin_velocity_matches_pinocchio_frame_velocity():
    """Rotating, sideslipping vehicle with deflecting fins: each fin's local angle of attack in
    the RHS equals atan2(w, u) of Pinocchio's getFrameVelocity (LOCAL) at its centre of
    pressure (non-rotating planet, calm air: the air is at rest)."""
    planet = EARTH.with_options(gm=0.0, rotating=False)
    layout = load_vehicle("benchmark")
    plant = Plant(layout, PlantOptions(planet=planet, aero=None))
    state = initial_state(
        planet,
        0.0,
        0.0,
        0.0,
        2000.0,
        (250.0, 30.0, -40.0),
        (0.3, -0.2, 0.1),
        (0.05, -0.08, 0.03),
        "I",
    )
    q, v, x = initial_configuration(plant, state)
    q[plant.fin_q] = [0.1, -0.2, 0.05, 0.3]
    v[plant.fin_v] = [0.5, -0.4, 0.2, 0.1]
    cmd = Commands(np.zeros(5), np.zeros(10), np.zeros(4), np.zeros(8, bool))
    held = plant.hold(cmd, Failures(np.ones(5), np.zeros(5, bool), np.zeros(8, bool)))
    detail = Detail()
    plant.rhs(0.0, q, v, x, held, detail=detail)
    model, data = plant.model, plant.data
    ql = q.copy()
    ql[:3] = 0.0
    pin.forwardKinematics(model, data, ql, v)
    pin.updateFramePlacements(model, data)
    rho = detail.values["atmosphere"].density
    for k, fin in enumerate(layout.fins):
        fid = model.getFrameId(fin.name)
        vel = pin.getFrameVelocity(model, data, fid, pin.LOCAL)
        v_cp = vel.linear + np.cross(vel.angular, fin.cp_F)
        alpha = math.atan2(v_cp[2], v_cp[0])
        assert detail.values["fin_alpha"][k] == pytest.approx(alpha, abs=1e-12)
        expected = fin_load(v_cp, rho, fin.area, fin.cn_max, fin.cp_F)
        assert detail.values["fin_force"][k] == pytest.approx(expected.force_z, rel=1e-10)
        assert detail.values["fin_hinge"][k] == pytest.approx(expected.hinge_moment, rel=1e-10)
