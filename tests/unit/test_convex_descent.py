"""Convex powered-descent guidance (r2m2_pin.gnc.convex) against a closed-form optimum, its
own relaxation's tightness and a general non-linear solver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve, minimize

from r2m2_pin.gnc.convex import ConvexDescent, DescentLimits, discretise

G0 = 9.80665
VE = 2766.0  # m/s: the booster's Isp 282 s
RHO2, RHO1 = 800e3, 320e3  # N: full thrust and 40 % throttle of one engine
M0, DRY = 30e3, 22e3  # kg
OMEGA = 7.292115e-5


@pytest.fixture(scope="module")
def vertical():
    return ConvexDescent(DescentLimits(RHO1, RHO2, VE, DRY, gravity=G0), nodes=50)


@pytest.fixture(scope="module")
def threed():
    lat = 0.5
    lim = DescentLimits(RHO1, RHO2, VE, DRY, theta_max=math.radians(20.0),
                        glide_slope=math.radians(10.0), gravity=G0,
                        omega_U=(OMEGA * math.sin(lat), OMEGA * math.cos(lat), 0.0))  # fmt: skip
    cd = ConvexDescent(lim, nodes=50)
    r0, v0 = np.array([2000.0, 300.0, -150.0]), np.array([-150.0, -10.0, 8.0])
    return cd, r0, v0, cd.plan(r0, v0, M0, tol=0.02)


def _arc(state, thrust, t):
    """Vertical flight at constant thrust (N) for t s from (h m, v m/s up, m kg): the exact
    ODE, integrated to 1e-12."""

    def f(_, y):
        return [y[1], thrust / y[2] - G0, -thrust / VE]

    return solve_ivp(f, (0.0, t), state, rtol=1e-12, atol=1e-9).y[:, -1]


def test_vertical_descent_matches_the_closed_form_optimum(vertical):
    """Constant gravity, a thrust band, a vertical fall: the fuel-optimal burn is minimum
    thrust, then full thrust to touch down at rest (the two arcs solved exactly, their
    lengths by Newton). The programme's propellant is within 0.5 % of it (the zero-order hold
    on 50 intervals costs a little) and its switch to full thrust within one node."""
    h0, v0 = 2000.0, -150.0

    def end(p):
        s = _arc(_arc([h0, v0, M0], RHO1, p[0]), RHO2, p[1])
        return [s[0], s[1]]

    t1, t2 = fsolve(end, [5.0, 10.0], xtol=1e-12)
    fuel = M0 - _arc(_arc([h0, v0, M0], RHO1, t1), RHO2, t2)[2]
    plan = vertical.plan([h0, 0.0, 0.0], [v0, 0.0, 0.0], M0, tol=0.01)
    assert plan.optimal
    assert plan.fuel == pytest.approx(fuel, rel=5e-3)
    assert plan.t_f == pytest.approx(t1 + t2, rel=5e-3)
    thrust = np.linalg.norm(plan.thrust_U, axis=1)
    full = np.nonzero(thrust > 0.5 * (RHO1 + RHO2))[0]
    dt = plan.t_f / vertical.N
    assert abs(full[0] * dt - t1) <= dt  # ignition of the full-thrust arc
    assert np.all(np.diff(full) == 1) and full[-1] == vertical.N - 1  # one arc, to the end


def test_the_relaxation_is_tight_and_every_constraint_holds(threed):
    """A 3-D divert on a rotating planet: ||T_k|| = Gamma_k at every node to 1e-6 relative
    (lossless), the thrust band in the true mass at each interval's start, the thrust within
    20 deg of the vertical, the glide slope, the final state on target and upright thrust at
    touchdown (the solver's tolerances, 1e-6 of the scales)."""
    cd, r0, v0, plan = threed
    lim = cd.limits
    assert plan.optimal
    T = np.linalg.norm(plan.thrust_U, axis=1)
    assert np.max(np.abs(T - plan.gamma) / plan.gamma) < 1e-6
    assert np.all(T >= RHO1 * (1 - 1e-6)) and np.all(T <= RHO2 * (1 + 1e-6))
    tilt = np.arccos(np.clip(plan.thrust_U[:, 0] / T, -1.0, 1.0))
    assert np.all(tilt <= lim.theta_max + 1e-6)
    slope = plan.r_U[1:, 0] - math.tan(lim.glide_slope) * np.linalg.norm(plan.r_U[1:, 1:], axis=1)
    assert np.all(slope >= -1e-6 * np.linalg.norm(r0))
    np.testing.assert_allclose(plan.r_U[-1], 0.0, atol=1e-5)
    np.testing.assert_allclose(plan.v_U[-1], 0.0, atol=1e-5)
    np.testing.assert_allclose(plan.thrust_U[-1, 1:], 0.0, atol=1e-6 * RHO2)
    assert plan.mass[-1] >= DRY and plan.fuel == pytest.approx(plan.mass[0] - plan.mass[-1])
    assert np.all(plan.v_U[1:, 0] <= 1e-6 * np.linalg.norm(v0))  # no climb


@pytest.mark.parametrize("kappa", [0.0, 0.5, 2.0])
def test_lift_linear_in_the_thrust_is_flown_as_planned(kappa):
    """The body's lift as a part of the external acceleration linear in the thrust
    acceleration, a_L = -kappa P u with P the projection across a vertical wind (the lateral
    axes): the plan replayed through r'' = g + (I + L) u by an independent integration
    (scipy, to 1e-10) ends on the gate; with the lift stronger than the thrust's own lateral
    part (kappa > 1, the engine-first booster's at high dynamic pressure) the plan tilts the
    thrust away from the target early, and towards it without lift."""
    from r2m2_pin.gnc.convex import External

    lim = DescentLimits(RHO1, RHO2, VE, DRY, theta_max=math.radians(15.0),
                        glide_slope=math.radians(30.0), gravity=G0)  # fmt: skip
    cd = ConvexDescent(lim, nodes=40)
    r0, v0 = np.array([2500.0, 0.0, 150.0]), np.array([-200.0, 0.0, 0.0])
    P = np.diag([0.0, 1.0, 1.0])
    L = np.broadcast_to(-kappa * P, (cd.N, 3, 3)).copy()
    plan = cd.plan(r0, v0, M0, a_ext=External(np.zeros((cd.N, 3)), None, L), tol=0.02)
    assert plan.tight

    def f(t, x):
        k = min(int(t / (plan.t_f / cd.N)), cd.N - 1)
        u = plan.thrust_U[k] / plan.mass[k]
        return np.r_[x[3:], (np.eye(3) + L[k]) @ u - G0 * np.eye(3)[0]]

    edges = np.linspace(0.0, plan.t_f, cd.N + 1)
    x = np.r_[r0, v0]
    for a, b in zip(edges[:-1], edges[1:]):  # the thrust held per interval
        x = solve_ivp(f, (a, b), x, rtol=1e-10, atol=1e-8).y[:, -1]
    # (the plan's mass at the intervals' starts: the replay is first order in the mass)
    assert np.linalg.norm(x[:3] - plan.r_U[-1]) < 0.5 and np.linalg.norm(x[3:]) < 0.1
    first = plan.thrust_U[: cd.N // 4, 2].mean()
    assert (first > 0.0) if kappa > 1.0 else (first < 0.0)


def test_the_plan_follows_its_own_dynamics(threed):
    """Replaying the plan's accelerations through the exact discretisation reproduces its
    states (the discretisation is the one the programme was given), to twice the solver's
    feasibility tolerance (1e-7) of the length scale, |r0|."""
    cd, r0, v0, plan = threed
    dt = plan.t_f / cd.N
    Phi, G = discretise(cd.limits.omega_U, dt)
    x = np.r_[r0, v0]
    for k in range(cd.N):
        a = plan.gamma[k] / plan.mass[k] * plan.thrust_U[k] / np.linalg.norm(plan.thrust_U[k])
        x = Phi @ x + G @ (a + np.array([-G0, 0.0, 0.0]))
        np.testing.assert_allclose(x[:3], plan.r_U[k + 1], atol=2e-7 * np.linalg.norm(r0))


def test_a_general_solver_finds_the_same_cost(threed):
    """The same discretised problem as a non-linear programme in the original variables
    (acceleration held per interval, the exact mass, the non-convex band rho1 <= ||T|| <= rho2
    at each interval's start), solved by SLSQP from the convex solution perturbed by 5 %:
    the same propellant within 0.1 %."""
    cd, r0, v0, plan = threed
    lim, N = cd.limits, cd.N
    L, tau, V, A, M = cd._scales(r0, v0, M0)
    alpha = A * tau / VE
    dt = plan.t_f / tau / N
    Phi, G = discretise(np.asarray(lim.omega_U) * tau, dt)
    g = np.array([-1.0, 0.0, 0.0])
    x0 = np.r_[r0 / L, v0 / V]
    cos_t, tan_g = math.cos(lim.theta_max), math.tan(lim.glide_slope)

    def rollout(flat):
        u = flat.reshape(N, 3)
        norms = np.linalg.norm(u, axis=1)
        z = np.r_[0.0, -np.cumsum(alpha * dt * norms)]
        xs = [x0]
        for k in range(N):
            xs.append(Phi @ xs[-1] + G @ (u[k] + g))
        return u, norms, z, np.array(xs)

    def fuel(flat):
        return 1.0 - math.exp(rollout(flat)[2][-1])

    def equalities(flat):
        u, _, _, xs = rollout(flat)
        return np.r_[xs[-1], u[-1, 1:]]

    def inequalities(flat):
        u, norms, z, xs = rollout(flat)
        thrust = norms * np.exp(z[:N]) * M * A
        return np.r_[
            thrust / RHO2 - RHO1 / RHO2, 1.0 - thrust / RHO2, u[:, 0] - cos_t * norms,
            xs[1:N, 0] - tan_g * np.linalg.norm(xs[1:N, 1:3], axis=1), z[-1] - math.log(DRY / M0),
        ]  # fmt: skip

    u_cvx = plan.gamma[:, None] / plan.mass[:N, None] * plan.thrust_U / np.linalg.norm(
        plan.thrust_U, axis=1, keepdims=True) / A  # fmt: skip
    rng = np.random.default_rng(3)
    start = (u_cvx * (1.0 + 0.05 * rng.uniform(-1.0, 1.0, u_cvx.shape))).ravel()
    res = minimize(fuel, start, method="SLSQP", options={"maxiter": 500, "ftol": 1e-12},
                   constraints=[{"type": "eq", "fun": equalities},
                                {"type": "ineq", "fun": inequalities}])  # fmt: skip
    assert res.success, res.message
    assert np.max(np.abs(equalities(res.x))) < 1e-6 and inequalities(res.x).min() > -1e-6
    assert fuel(res.x) * M0 == pytest.approx(plan.fuel, rel=1e-3)


def test_minimum_landing_error_reaches_the_closest_point():
    """A target too far to reach with the propellant aboard: the fixed-target burn is
    infeasible, the minimum-error burn lands at the closest reachable point on the ground,
    short of the target in its direction, with the least fuel to it."""
    lim = DescentLimits(RHO1, RHO2, VE, 26.5e3, theta_max=math.radians(30.0),
                        glide_slope=math.radians(1.0), gravity=G0)  # fmt: skip
    cd = ConvexDescent(lim, nodes=30)
    r0, v0 = [1500.0, 0.0, 0.0], [-100.0, 0.0, 0.0]
    far = (0.0, 3000.0, 0.0)
    assert not cd.plan(r0, v0, M0, r_f=far, scan=6).optimal
    near = cd.plan(r0, v0, M0, r_f=far, scan=12, min_error=True)
    assert near.optimal
    end = near.r_U[-1]
    assert end[0] == pytest.approx(0.0, abs=1e-3) and abs(end[2]) < 1e-3
    assert 0.0 < end[1] < far[1]
    assert near.mass[-1] == pytest.approx(26.5e3, rel=1e-4)  # all the propellant, for range


def test_bad_limits_are_refused():
    with pytest.raises(ValueError, match="rho1 < rho2"):
        ConvexDescent(DescentLimits(RHO2, RHO1, VE, DRY))
    with pytest.raises(ValueError, match="nodes"):
        ConvexDescent(DescentLimits(RHO1, RHO2, VE, DRY), nodes=2)


def test_discretisation_is_the_matrix_exponential():
    """The Taylor-summed transition equals scipy's expm of the augmented matrix to 1e-14
    (a fast and a slow rotation, a short and a long interval)."""
    from scipy.linalg import expm

    for w, dt in (((1e-4, 2e-3, 0.0), 0.03), ((0.3, -0.2, 0.5), 2.0), ((0.0, 0.0, 0.0), 5.0)):
        Phi, G = discretise(w, dt)
        W = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
        M = np.zeros((9, 9))
        M[0:3, 3:6], M[3:6, 0:3], M[3:6, 3:6], M[3:6, 6:9] = np.eye(3), -W @ W, -2 * W, np.eye(3)
        E = expm(M * dt)
        np.testing.assert_allclose(Phi, E[:6, :6], atol=1e-14 * max(1.0, dt))
        np.testing.assert_allclose(G, E[:6, 6:9], atol=1e-14 * max(1.0, dt * dt))


def _drag_about(plan, c, N, linear):
    """Quadratic drag -c |v| v at the plan's interval midpoints, fixed or linearised."""
    ts = (np.arange(N) + 0.5) * plan.t_f / N
    v = np.array([np.interp(ts, plan.t, plan.v_U[:, i]) for i in range(3)]).T
    s = np.linalg.norm(v, axis=1)
    a = -(c * s)[:, None] * v
    if not linear:
        return a
    J = -c * (s[:, None, None] * np.eye(3) + v[:, :, None] * v[:, None, :] / s[:, None, None])
    return a - np.einsum("kij,kj->ki", J, v), J


def test_drag_linearised_about_the_plan_matches_the_nonlinear_flight():
    """A burn in air as dense as the booster's landing burn (drag 700 kN at 300 m/s, about
    two g): each plan's thrust flown through the nonlinear drag by RK4 (an independent
    integration). With the drag linearised about the previous plan, the first pass ends
    within 3 m of the gate (with the drag held fixed along the guess: tens of metres) and
    the second within 0.5 m and 0.05 m/s: the affine model is consistent with the flight."""
    from r2m2_pin.gnc.convex import Plan

    lim = DescentLimits(253.5e3, 760.5e3, 2765.0, 27734.0, theta_max=math.radians(10.0),
                        glide_slope=math.radians(70.0), gravity=9.78)  # fmt: skip
    cd = ConvexDescent(lim, nodes=50)
    r0, v0, m0 = np.array([3296.0, 0.9, 319.0]), np.array([-307.0, -0.17, -35.7]), 35968.0
    gate, v_gate = np.array([20.0, 0.0, 0.0]), np.array([-1.5, 0.0, 0.0])
    c = 700e3 / m0 / 300.0**2

    def flown(plan):
        def f(_, x):
            k = min(int(_ / (plan.t_f / cd.N)), cd.N - 1)
            v = x[3:]
            return np.r_[v, plan.thrust_U[k] / plan.mass[k] - 9.78 * np.eye(3)[0]
                         - c * np.linalg.norm(v) * v]  # fmt: skip

        edges = np.linspace(0.0, plan.t_f, cd.N + 1)
        x = np.r_[r0, v0]
        for a, b in zip(edges[:-1], edges[1:]):  # interval by interval: the thrust is held
            x = solve_ivp(f, (a, b), x, rtol=1e-10, atol=1e-8, first_step=(b - a) / 4).y[:, -1]
        return x

    ts = np.linspace(0.0, 25.0, 51)
    guess = Plan(ts, np.zeros((51, 3)), v0 + (v_gate - v0) * (ts / 25.0)[:, None],
                 np.zeros((50, 3)), np.full(51, m0), np.zeros(50), 0.0, "optimal", 0.0)  # fmt: skip
    misses = {}
    for linear in (False, True):
        plan, out = guess, []
        for _ in range(2):
            plan = cd.plan(r0, v0, m0, gate, v_gate, _drag_about(plan, c, cd.N, linear),
                           (10.0, 40.0), 8, 0.05)  # fmt: skip
            assert plan.tight
            x = flown(plan)
            out.append((np.linalg.norm(x[:3] - gate), np.linalg.norm(x[3:] - v_gate)))
        misses[linear] = out
    assert misses[False][0][0] > 10.0  # held fixed along the guess: far off
    assert misses[True][0][0] < 3.0
    assert misses[True][1][0] < 0.5 and misses[True][1][1] < 0.05


def test_bench_reports_the_solve_times():
    """r2m2 bench's convex line comes from the flight's summary (none without a planner)."""
    from r2m2_pin.bench import convex_solves

    assert convex_solves({}) is None and convex_solves({"convex": {"solves": 0}}) is None
    c = convex_solves({"convex": {"solves": 90, "plans": 20, "nodes": 50,
                                  "solve_time_median": 0.013, "solve_time_p95": 0.03}})  # fmt: skip
    assert c == {"solves": 90, "plans": 20, "nodes": 50, "median_s": 0.013, "p95_s": 0.03}


@pytest.mark.parametrize("mach", [0.3, 0.8, 1.5])
def test_the_planned_lift_is_the_plants_force_across_the_wind(mach):
    """The planner's lift per radian (r2m2_pin.gnc.planner) against the plant's own body
    loads (r2m2_pin.aero.loads: the flight condition from the body-axis air velocity, the
    table lookup and eq. 6) of the shipped booster's descent table: the body flying engine
    first, tilted 2 deg from the wind, feels q S c_L d across the wind, along the tilt's
    direction (c_L < 0: towards its base, against the thrust's lateral part), to 1e-9."""
    from types import SimpleNamespace

    from r2m2_pin.aero.database import load_database
    from r2m2_pin.aero.loads import aero_state, body_loads
    from r2m2_pin.gnc.planner import LIFT_ALPHA_MIN, ConvexPlanner

    from ..conftest import VEHICLES

    db = load_database(VEHICLES / "aero" / "ring9_booster_descent.toml")
    planner = ConvexPlanner(None, None, 0.4)
    planner._vehicle = SimpleNamespace(aero=db)
    c_l = planner._lift_slope(mach, 0.0)
    d, speed, rho = LIFT_ALPHA_MIN, 340.0 * mach, 1.1
    # body axes, x towards the nose: the air velocity of a body falling engine first, its
    # nose tilted by d from the retrograde direction towards +z
    state = aero_state(-speed * math.cos(d), 0.0, speed * math.sin(d), rho, 340.0)
    F_B = np.array(body_loads(db, state, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)).F_B)
    wind = np.array((-math.cos(d), 0.0, math.sin(d)))  # the air velocity's direction
    tilt = np.array((math.sin(d), 0.0, math.cos(d)))  # across it, towards the nose's lean
    assert abs(F_B @ wind) > 0.0 and abs(tilt @ wind) < 1e-15
    q_s = 0.5 * rho * speed**2 * db.reference_area
    assert F_B @ tilt == pytest.approx(q_s * c_l * d, rel=1e-9)
    assert c_l < 0.0
