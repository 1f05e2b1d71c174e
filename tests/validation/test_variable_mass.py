"""Variable-mass dynamics against closed-form solutions and balance laws (r2m2_pin.variable_mass).

Torque-free uniform-burn cylinder venting through its whole aft face (radius R, length L):
spin p is constant and the transverse rate scales as (m/m0)^k with k = 2 L^2 / (3 R^2 + L^2)
(derivation in r2m2_pin.variable_mass). Centrifugal burn (bore r growing to R, exit radius R):
I_x p_dot = -mdot (r^2 - R^2/2) p integrates to p/p0 = (m0/m)^(1/2) ((R^2 + r0^2)/(R^2 + r^2))^(3/2)
(Eke & Mao 2000 set-up). Tolerances 1e-6 relative: RKMK4 at 20 ms on a smooth burn is accurate to
~1e-9, the weightless case and engine (1e-6 kg) perturb at 1e-9.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.environment.planet import G0
from r2m2_pin.simulation import OpenLoop, RunConfig, simulate

from ..helpers import cylinder_spec, layout_from, rel, space_plant, space_state

R, L = 0.5, 4.0


def test_uniform_burn_keeps_spin_and_transverse_rate_follows_power_law():
    layout = layout_from(cylinder_spec("uniform", R, L))
    plant = space_plant(layout)
    result = simulate(
        plant,
        space_state(omega=(1.0, 0.1, 0.0)),
        OpenLoop(1.0),
        RunConfig(t_end=200.0, dt=0.02, output_dt=1.0),
    )
    assert result.status == "ok", result.message
    w = result["omega_B"]
    m = result["mass"]
    assert rel(w[:, 0], np.ones(len(w))) < 1e-6, "spin must stay constant"
    k = 2 * L**2 / (3 * R**2 + L**2)
    expected = 0.1 * (m / m[0]) ** k
    transverse = np.hypot(w[:, 1], w[:, 2])
    assert m[-1] < 0.3 * m[0]
    assert rel(transverse, expected) < 1e-6
    # Without the variable-mass couples the rigid-body equations keep |w_t| at 0.1 (wrong).
    bare = simulate(
        space_plant(layout, inertia_rate=False, jet_damping=False),
        space_state(omega=(1.0, 0.1, 0.0)),
        OpenLoop(1.0),
        RunConfig(t_end=200.0, dt=0.02, output_dt=1.0),
    )
    assert np.hypot(*bare["omega_B"][-1, 1:]) == pytest.approx(0.1, rel=1e-6)
    assert transverse[-1] < 0.2 * 0.1


def test_centrifugal_burn_spin_closed_form():
    layout = layout_from(cylinder_spec("centrifugal", R, L, initial_fraction=0.9))
    result = simulate(
        space_plant(layout),
        space_state(omega=(2.0, 0.0, 0.0)),
        OpenLoop(1.0),
        RunConfig(t_end=200.0, dt=0.02, output_dt=1.0),
    )
    rho_pi_l = 1000.0 * math.pi * L
    m = result["propellant"][:, 0]
    r2 = R**2 - m / rho_pi_l
    expected = 2.0 * np.sqrt(m[0] / m) * ((R**2 + r2[0]) / (R**2 + r2)) ** 1.5
    assert rel(result["omega_B"][:, 0], expected) < 1e-6
    assert abs(expected[-1] / 2.0 - 1.0) > 0.05, "the closed form must change the spin measurably"


def test_angular_momentum_changes_only_by_the_exit_flux():
    """Benchmark vehicle, vacuum, no gravity, five engines, nutating: h_G(t) - h_G(0) equals the
    integral of the jet-damping flux R_IB M_jet_B (Simpson over 10 ms samples, ~1e-8)."""
    plant = space_plant(load_vehicle("benchmark"))
    result = simulate(
        plant,
        space_state(omega=(0.05, 0.02, -0.03)),
        OpenLoop(1.0),
        RunConfig(t_end=20.0, dt=0.01, output_dt=0.01),
    )
    from scipy.integrate import simpson

    t = result["t"]
    quat = result["quat_IB"]
    from scipy.spatial.transform import Rotation

    flux_I = Rotation.from_quat(quat).apply(result["M_jet_B"])
    change = result["h_G_I"][-1] - result["h_G_I"][0]
    integral = simpson(flux_I, x=t, axis=0)
    scale = np.linalg.norm(result["h_G_I"][0])
    assert np.linalg.norm(change) > 1e-3 * scale, "the flux must change h measurably"
    assert np.linalg.norm(change - integral) < 1e-6 * scale


@pytest.mark.parametrize("vehicle", ["single", "cluster"])
def test_tsiolkovsky(vehicle):
    """Vacuum, no gravity, burn to depletion: delta v = Isp g0 ln(m0/m1) to 1e-8 relative."""
    if vehicle == "single":
        layout = layout_from(cylinder_spec("end", R, L))
        isp = 250.0
    else:
        layout = load_vehicle("benchmark")
        isp = 282.0
    plant = space_plant(layout)
    result = simulate(
        plant, space_state(), OpenLoop(1.0), RunConfig(t_end=400.0, dt=0.02, output_dt=1.0)
    )
    assert any(e["event"] == "depletion" for e in result.events)
    m0, m1 = result["mass"][0], result["mass"][-1]
    dv = np.linalg.norm(result["v_I"][-1] - result["v_I"][0])
    assert dv == pytest.approx(isp * G0 * math.log(m0 / m1), rel=1e-8)
    margin = result["propellant"][-1] - [t.residual_mass for t in layout.tanks]
    assert margin.min() == pytest.approx(0.0, abs=1e-6), "the first tank to empty stops the engine"
    assert np.all(margin >= -1e-9)
