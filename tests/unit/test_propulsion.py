"""Thrust commands, engine dynamics models and the O/F feed split."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.dynamics import Commands, Failures, Plant, PlantOptions
from r2m2_pin.propulsion import EngineDynamics, applied_thrust, build_propulsion


def _held(plant, throttle, derating=None, on=None):
    ne = plant.ne
    cmd = Commands(np.asarray(throttle, float), np.zeros(10), np.zeros(4), np.zeros(8, bool))
    f = Failures(
        np.ones(ne) if derating is None else np.asarray(derating, float),
        np.ones(ne, bool) if on is None else np.asarray(on, bool),
        np.zeros(8, bool),
    )
    return plant.hold(cmd, f)


def test_throttle_minimum_derating_and_off():
    plant = Plant(load_vehicle("benchmark"), PlantOptions(aero=None, min_throttle=0.4))
    fmax = 561150.0
    held = _held(plant, [0.1, 0.0, 0.9, 1.5, 0.6], derating=[1, 1, 1, 1, 0.5], on=[1, 1, 1, 1, 1])
    np.testing.assert_allclose(held.thrust_list, [0.4 * fmax, 0.0, 0.9 * fmax, fmax, 0.3 * fmax])
    off = _held(plant, np.ones(5), on=[0, 1, 1, 1, 1])
    assert off.thrust_list[0] == 0.0 and off.thrust_list[1] == fmax


def test_engine_dynamics_models():
    a, b, c, d = EngineDynamics("first_order", 0.2).state_space()
    assert a.shape == (1, 1) and a[0, 0] == pytest.approx(-5.0)
    assert (c @ np.linalg.solve(-a, b) + d).item() == pytest.approx(1.0)  # unit DC gain
    assert EngineDynamics().state_space()[0].shape == (0, 0)
    tf = EngineDynamics("transfer_function", numerator=(25.0,), denominator=(1.0, 8.0, 25.0))
    a, b, c, d = tf.state_space()
    assert (c @ np.linalg.solve(-a, b) + d).item() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="stable"):
        EngineDynamics(
            "transfer_function", numerator=(-1.0,), denominator=(1.0, -1.0)
        ).state_space()
    with pytest.raises(ValueError, match="unit steady-state gain"):
        EngineDynamics("transfer_function", numerator=(2.0,), denominator=(1.0, 1.0)).state_space()
    with pytest.raises(ValueError, match="proper"):
        EngineDynamics(
            "transfer_function", numerator=(1.0, 0.0, 0.0), denominator=(1.0, 1.0)
        ).state_space()


def test_feed_split_follows_the_mixture_ratio_and_pressure_correction():
    layout = load_vehicle("benchmark")
    prop = build_propulsion(layout, pressure_correction=True)
    fuel, ox = layout.tank_index("fuel"), layout.tank_index("oxidizer")
    np.testing.assert_allclose(prop.feed[fuel], 1.0 / 3.56)  # mdot / (1 + O/F), eq. 8a
    np.testing.assert_allclose(prop.feed[ox], 2.56 / 3.56)  # O/F mdot / (1 + O/F), eq. 8b
    vac = np.full(5, 561150.0)
    sea = applied_thrust(prop, vac, 101325.0)
    np.testing.assert_allclose(sea, vac - 101325.0 * np.pi * 0.45**2)


def test_pressure_correction_at_sea_level_keeps_the_mass_flow_of_the_vacuum_thrust():
    """An engine throttled below p_a A_e pushes nothing at sea level but still burns
    F_vac / (g0 Isp) (eq. 11 uses the vacuum thrust); a full one pushes F_vac - p_a A_e."""
    from r2m2_pin.dynamics import Detail
    from r2m2_pin.environment.planet import G0
    from r2m2_pin.run import prepare
    from r2m2_pin.simulation import initial_configuration

    prepared = prepare(
        "benchmark-ascent",
        {"propulsion.pressure_correction": True, "propulsion.dynamics": "none"},
    )
    plant = prepared.plant
    q, v, x = initial_configuration(plant, prepared.initial)
    held = _held(plant, [0.1, 1.0, 1.0, 1.0, 1.0])
    detail = Detail()
    _, xdot = plant.rhs(0.0, q, v, x, held, True, detail)
    d = detail.values
    p_a = d["atmosphere"].pressure
    area = np.pi * 0.45**2
    vac = np.array(held.thrust_list)
    assert 0.1 * 561150.0 < p_a * area, "engine 0 must be below the ambient-pressure loss"
    np.testing.assert_allclose(d["thrust_vac"], vac)
    np.testing.assert_allclose(d["thrust"], np.maximum(vac - p_a * area, 0.0), rtol=1e-12)
    assert d["thrust"][0] == 0.0
    mdot = vac / (G0 * plant.prop.isp)
    np.testing.assert_allclose(d["mdot"], mdot, rtol=1e-12)
    np.testing.assert_allclose(xdot[: plant.nt].sum(), -mdot.sum(), rtol=1e-12)
    # every engine below the loss: no thrust at all, the propellant still flows
    low = _held(plant, np.full(5, 0.1))
    _, xdot = plant.rhs(0.0, q, v, x, low, True)
    np.testing.assert_allclose(xdot[: plant.nt].sum(), -5 * mdot[0], rtol=1e-12)
