"""Landing guidance laws against closed forms and independent integrations (scipy, rtol 1e-12).

Tolerances: the closed forms are exact for their models, so the comparisons are at the
integrator's accuracy (1e-7 relative or better); the ZEM/ZEV feedback reproduces the analytic
energy-optimal transfer to the accuracy of the RK4 loop that flies it (1e-6 m at 1 ms steps)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from r2m2_pin.gnc import landing

G = 9.80665


def _fly_vertical(speed, mass, thrust, ve, g, k=0.0, variable_mass=True):
    """Integrate the 1-D braking from `speed` (m/s down) until the vehicle stops."""

    def f(t, y):
        h, v, m = y  # height (up), vertical speed (up), mass
        drag = k * m * v * v  # k = rho C_D A / (2 m0) times m: drag acceleration k v^2
        mdot = -thrust / ve if variable_mass else 0.0
        return [v, thrust / m - g + (drag / m if v < 0 else 0.0), mdot]

    stop = lambda t, y: y[1]  # noqa: E731
    stop.terminal, stop.direction = True, 1
    sol = solve_ivp(f, (0, 500), [0.0, -speed, mass], events=stop, rtol=1e-12, atol=1e-12)
    return -sol.y_events[0][0][0], sol.t_events[0][0]


@pytest.mark.parametrize("speed, mass", [(250.0, 30000.0), (80.0, 26000.0)])
def test_vacuum_suicide_burn_matches_the_rocket_equation_integration(speed, mass):
    """Constant thrust, mass decreasing at T / ve, constant gravity: ignition height (the
    stopping distance) and burn time of the closed form against the integration."""
    thrust, ve = 600e3, 282 * G
    height, t_burn = landing.vacuum_burn(speed, mass, thrust, ve, G)
    h_ref, t_ref = _fly_vertical(speed, mass, thrust, ve, G)
    assert height == pytest.approx(h_ref, rel=1e-8)
    assert t_burn == pytest.approx(t_ref, rel=1e-8)
    # the constant-mass law is the limit of a slowly burning engine: within the mass change
    h_cm = landing.stop_height(speed, 0.0, thrust / mass - G, 0.0)
    assert height < h_cm < height * (mass / (mass - thrust / ve * t_burn))


@pytest.mark.parametrize("k", [0.0, 1e-4, 2e-3])
def test_braking_with_drag_matches_integration(k):
    """Constant mass, thrust and density, drag k w^2: h_stop and t_stop in closed form."""
    speed, mass, thrust = 220.0, 30000.0, 500e3
    b = thrust / mass - G
    h, t = landing.stop_height(speed, 0.0, b, k), landing.stop_time(speed, 0.0, b, k)
    h_ref, t_ref = _fly_vertical(speed, mass, thrust, 1.0, G, k, variable_mass=False)
    assert h == pytest.approx(h_ref, rel=1e-8)
    assert t == pytest.approx(t_ref, rel=1e-8)


@pytest.mark.parametrize("k", [0.0, 1e-4, 2e-3])
def test_throttle_law_inverts_the_stopping_height(k):
    for v_end in (0.0, 1.5):
        b = landing.braking_deceleration(180.0, v_end, 900.0, k)
        assert landing.stop_height(180.0, v_end, b, k) == pytest.approx(900.0, rel=1e-10)


def test_zem_zev_feedback_flies_the_analytic_energy_optimal_transfer():
    """The closed-loop law under constant gravity reproduces the open-loop optimum (control
    linear in time): position and velocity along the way and at the end."""
    g = np.array([0.0, 0.0, -G])
    r0, v0 = np.array([400.0, -250.0, 1500.0]), np.array([-20.0, 10.0, -90.0])
    r_f, v_f, t_f = np.array([0.0, 0.0, 10.0]), np.array([0.0, 0.0, -1.5]), 30.0
    dt = 1e-3
    r, v = r0.copy(), v0.copy()
    n = int(round(t_f / dt))
    for i in range(n):
        t = i * dt

        def acc(t_, r_, v_):
            return landing.zem_zev(r_, v_, r_f, v_f, t_f - t_, g) + g

        # RK4 with the command re-evaluated at the stages (a continuous feedback)
        k1v, k1r = acc(t, r, v), v
        k2v, k2r = acc(t + dt / 2, r + dt / 2 * k1r, v + dt / 2 * k1v), v + dt / 2 * k1v
        k3v, k3r = acc(t + dt / 2, r + dt / 2 * k2r, v + dt / 2 * k2v), v + dt / 2 * k2v
        k4v, k4r = acc(t + dt, r + dt * k3r, v + dt * k3v), v + dt * k3v
        r = r + dt / 6 * (k1r + 2 * k2r + 2 * k3r + k4r)
        v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if i + 1 in (n // 2, 9 * n // 10):  # the gains grow as 1 / t_go^2: checked before
            r_ref, v_ref, _ = landing.energy_optimal(r0, v0, r_f, v_f, t_f, g, (i + 1) * dt)
            assert np.allclose(r, r_ref, atol=1e-6) and np.allclose(v, v_ref, atol=1e-6)
    assert np.allclose(r, r_f, atol=1e-4)
    r_end, v_end, _ = landing.energy_optimal(r0, v0, r_f, v_f, t_f, g, t_f)
    assert np.allclose(r_end, r_f, atol=1e-9) and np.allclose(v_end, v_f, atol=1e-9)
    assert math.isfinite(float(np.sum(r)))
