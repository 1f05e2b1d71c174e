"""Convex powered-descent guidance: the fuel-optimal landing burn as a second-order cone
programme, solved with cvxpy and Clarabel.

Lossless convexification (Açıkmeşe & Ploen, JGCD 30(5), 2007): with u = T / m, sigma = Gamma / m
and z = ln m, the non-convex thrust band rho1 <= ||T|| <= rho2 becomes ||u|| <= sigma with

    mu1 (1 - dz + dz^2 / 2) <= sigma <= mu2 (1 - dz),   mu_i = rho_i exp(-z0(t)),

about z0(t) = ln(m0 - alpha rho2 t) (dz = z - z0, alpha = 1 / v_e), and the optimum has
||u|| = sigma, so the relaxation is tight. Thrust pointing within theta_max of the vertical is
u_up >= cos(theta_max) sigma (Açıkmeşe, Carson & Blackmore, IEEE TCST 21(6), 2013); the glide
slope r_up >= tan(gamma) ||r_horizontal||; the final approach is vertical (zero horizontal
velocity and horizontal thrust at the last node); the descent is monotonic (no climb). The
minimum-landing-error variant (Blackmore,
Açıkmeşe & Scharf, JGCD 33(4), 2010) first minimises the final horizontal miss, then the fuel to
the closest reachable point.

Frame U of the landing site: x up (the geodetic vertical), y north, z east, origin at the
target; velocities relative to the rotating planet, whose rate omega_U (rad/s) gives the
Coriolis and centrifugal terms, r'' = g + a_ext - 2 omega x r' - omega x (omega x r) + u (the
centrifugal term of the site itself belongs in ``g``, the effective gravity). Drag enters as
``a_ext``: a known acceleration per interval, or an affine model in the velocity, a_k + J_k
(v_k + v_k+1) / 2 in the interval's mean velocity (the drag linearised about a previous plan
at the intervals' midpoints: the feedback that a faster vehicle meets more drag); zero by
default. The body's lift enters as a part of ``a_ext`` linear in the thrust acceleration,
L_k u_k (:class:`External`): the body flies along the thrust, so tilting the thrust from the
wind tilts the body and its normal force acts across the flight path, against the thrust's
lateral part when it dominates (the engine-first booster's lift, towards its base). The
thrust is held over each of the N intervals
(zero-order hold) and the dynamics are discretised exactly for it. All quantities are scaled
(length: the initial distance; time: sqrt(length / g); mass: the initial mass), so Clarabel
works on numbers near one; problem data are cvxpy Parameters, so a re-solve with another
state or final time reuses the canonicalisation.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
# Clarabel's tolerances: 1e-7 (its default 1e-8 stalls at ~1.2e-8 on some final times of the
# shipped burn, "almost solved"); 1e-7 of the scaled fuel is grams
TIGHT = 1e-6  # the relaxation's gap below which a plan is taken as lossless
SOLVER_SETTINGS = {"CLARABEL": {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7}}


@dataclass(frozen=True)
class DescentLimits:
    """The vehicle and constraints of a landing burn (SI): thrust band ``rho1``..``rho2``
    (N: the running engines' minimum throttle and full nominal thrust), ``v_exhaust`` (m/s),
    ``dry_mass`` (kg: the mass that must remain), ``theta_max`` (rad: thrust tilt from the
    vertical), ``glide_slope`` (rad above the horizontal), ``gravity`` (m/s^2, down, the
    effective value at the site), ``omega_U`` (rad/s, the planet's rate in U)."""

    rho1: float
    rho2: float
    v_exhaust: float
    dry_mass: float
    theta_max: float = math.radians(15.0)
    glide_slope: float = math.radians(5.0)
    gravity: float = 9.80665
    omega_U: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class External:
    """The external (aerodynamic) acceleration of a burn per interval (N), U frame, SI:
    ``a`` (N, 3) m/s^2 known; ``J`` (N, 3, 3) 1/s its derivative in the interval's mean
    velocity (None: none); ``L`` (N, 3, 3) its part per unit thrust acceleration, a_L = L u
    (None: none)."""

    a: np.ndarray
    J: np.ndarray | None = None
    L: np.ndarray | None = None


def external(a_ext, nodes: int) -> External:
    """``a_ext`` as :class:`External`: None (none), an (N, 3) array, an (a, J) tuple or an
    External."""
    if a_ext is None:
        return External(np.zeros((nodes, 3)))
    if isinstance(a_ext, External):
        return a_ext
    if isinstance(a_ext, tuple):
        return External(np.asarray(a_ext[0], float), np.asarray(a_ext[1], float))
    return External(np.asarray(a_ext, float))


@dataclass
class Plan:
    """A solved landing burn: node times ``t`` (s, from the solve's initial state, N + 1),
    position ``r_U`` (m) and velocity ``v_U`` (m/s) at the nodes, thrust ``thrust_U`` (N, held
    over each of the N intervals), ``mass`` (kg, N + 1), the slack ``gamma`` (N, per interval:
    the thrust magnitude bound, ||thrust_U|| = gamma when the relaxation is tight), the
    propellant ``fuel`` (kg), ``status`` (cvxpy's) and ``solve_time`` (s, the solver's)."""

    t: np.ndarray
    r_U: np.ndarray
    v_U: np.ndarray
    thrust_U: np.ndarray
    mass: np.ndarray
    gamma: np.ndarray
    fuel: float
    status: str
    solve_time: float

    @property
    def t_f(self) -> float:
        return float(self.t[-1])

    @property
    def optimal(self) -> bool:
        return self.status == cp.OPTIMAL

    @property
    def gap(self) -> float:
        """The relaxation's gap, max_k | ||T_k|| - Gamma_k | / Gamma_k (0 when tight; nan
        without a solution)."""
        if not self.optimal:
            return math.nan
        T = np.linalg.norm(self.thrust_U, axis=1)
        return float(np.max(np.abs(T - self.gamma) / self.gamma))

    @property
    def tight(self) -> bool:
        """Optimal and lossless: ||T_k|| = Gamma_k at every node to ``TIGHT``. (Away from the
        optimal final time the relaxation may be slack, typically on the last interval, where
        the vertical approach asks for less than the minimum thrust: not a flyable burn.)"""
        return self.optimal and self.gap <= TIGHT


def _skew(w) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def discretise(omega_U, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi (6, 6), G (6, 3)): x_{k+1} = Phi x_k + G a_k for x = (r, v) in the rotating frame
    under an acceleration a held over dt (exact: the exponential of the augmented matrix, by its
    Taylor series summed to round-off; |omega| dt is tiny, so it converges in a few terms, ten
    times faster than scipy's Pade expm on this 9 x 9 matrix)."""
    W = _skew(omega_U)
    M = np.zeros((9, 9))
    M[0:3, 3:6] = np.eye(3)
    M[3:6, 0:3] = -W @ W
    M[3:6, 3:6] = -2.0 * W
    M[3:6, 6:9] = np.eye(3)
    M *= dt
    E, term = np.eye(9), np.eye(9)
    for k in range(1, 30):
        term = term @ M / k
        E += term
        if np.abs(term).max() < 1e-17 * max(1.0, dt):
            break
    return E[0:6, 0:6], E[0:6, 6:9]


class ConvexDescent:
    """The landing-burn programme for ``limits`` on ``nodes`` intervals, built once. Call
    :meth:`solve` for a fixed final time, :meth:`plan` for the one-dimensional search over it."""

    def __init__(self, limits: DescentLimits, nodes: int = 50, solver: str = "CLARABEL"):
        if nodes < 3:
            raise ValueError(f"nodes must be at least 3, got {nodes}")
        if not 0.0 < limits.rho1 < limits.rho2:
            raise ValueError(f"thrust band must be 0 < rho1 < rho2, got {limits.rho1}, "
                             f"{limits.rho2}")  # fmt: skip
        self.limits, self.N, self.solver = limits, int(nodes), solver
        self.solve_times: list[float] = []  # s, every solve's (cvxpy's and the solver's)
        N = self.N
        self.p = {
            "Phi": cp.Parameter((6, 6)),
            "GU": cp.Parameter((6 * N, 3)),  # G (I + L_k) per interval, stacked: the lift
            "x0": cp.Parameter(6), "xf": cp.Parameter(6), "Ga": cp.Parameter((N, 6)),
            "GJ": cp.Parameter((6 * N, 3)),  # G J_k per interval, stacked: a velocity feedback
            "mu1": cp.Parameter(N, nonneg=True), "mu2": cp.Parameter(N, nonneg=True),
            "dz_max": cp.Parameter(N + 1, nonneg=True), "dz0": cp.Parameter(N),
            "alpha_dt": cp.Parameter(nonneg=True), "dz_min_f": cp.Parameter(),
        }  # fmt: skip
        self._fixed = self._build(min_error=False)
        self._error = self._build(min_error=True)

    # ------------------------------------------------------------------ the programme
    def _build(self, min_error: bool):
        p, N, lim = self.p, self.N, self.limits
        x = cp.Variable((N + 1, 6))
        u = cp.Variable((N, 3))
        s = cp.Variable(N)
        dz = cp.Variable(N + 1)  # z - z0 at the nodes (z = ln m / m0)
        c = [x[0] == p["x0"], dz[0] == 0.0]
        cos_t, tan_g = math.cos(lim.theta_max), math.tan(lim.glide_slope)
        for k in range(N):
            c.append(x[k + 1] == p["Phi"] @ x[k] + p["GU"][6 * k : 6 * k + 6, :] @ u[k] + p["Ga"][k]
                     + p["GJ"][6 * k : 6 * k + 6, :] @ (x[k, 3:6] + x[k + 1, 3:6]))  # fmt: skip
            c.append(dz[k + 1] == dz[k] - p["alpha_dt"] * s[k] + p["dz0"][k])
        c += [
            cp.norm(u, 2, axis=1) <= s,
            s >= cp.multiply(p["mu1"], 1.0 - dz[:N] + 0.5 * cp.square(dz[:N])),
            s <= cp.multiply(p["mu2"], 1.0 - dz[:N]),
            dz[1:] >= 0.0,  # (at node 0, dz = 0 is fixed: a bound there has no interior)
            dz[1:] <= p["dz_max"][1:],
            dz[N] >= p["dz_min_f"],  # the dry mass remains
            u[:, 0] >= cos_t * s,
            # the glide slope about the landing point (the target, or the closest reachable),
            # at the nodes before it (at the point itself the cone is its apex: no interior)
            cp.norm(x[1:N, 1:3] - np.ones((N - 1, 1)) @ x[N : N + 1, 1:3], 2, axis=1) * tan_g
            <= x[1:N, 0] - x[N, 0],
            # no climb: a burn that stops short of the gate and climbs back has no place in a
            # landing, and without this the coarse nodes admit one that dips through the gate
            # between them (constant thrust over an interval: v_up <= 0 at its ends holds
            # within it, so the height falls monotonically to the gate's)
            x[1:, 3] <= 0.0,
            x[N, 0] == p["xf"][0],
            x[N, 3:6] == p["xf"][3:6],
            u[N - 1, 1:3] == 0.0,  # upright thrust at touchdown
        ]
        if min_error:
            objective = cp.Minimize(cp.norm(x[N, 1:3] - p["xf"][1:3], 2))
        else:
            c.append(x[N, 1:3] == p["xf"][1:3])
            objective = cp.Minimize(cp.sum(s))
        prob = cp.Problem(objective, c)
        assert prob.is_dcp(dpp=True)
        return prob, x, u, s, dz

    def _scales(self, r0, v0, m0: float):
        g = self.limits.gravity
        L = max(float(np.linalg.norm(r0)), 100.0)
        tau = math.sqrt(L / g)
        return L, tau, L / tau, g, m0

    def _set(self, r0, v0, m0: float, t_f: float, rf, vf, a_ext):
        """Scaled parameters of the state (r0 m, v0 m/s, m0 kg) at t = 0 for the final time
        t_f (s) and target (rf, vf); None if t_f is not possible for the propellant."""
        lim, N, p = self.limits, self.N, self.p
        L, tau, V, A, M = self._scales(r0, v0, m0)
        alpha = 1.0 / lim.v_exhaust * A * tau  # dimensionless (per scaled thrust per mass)
        rho1, rho2 = lim.rho1 / (M * A), lim.rho2 / (M * A)
        dt = t_f / tau / N
        tk = np.arange(N + 1) * dt
        m_min = 1.0 - alpha * rho2 * tk
        if m_min[-1] <= 0.0:
            return None
        z0 = np.log(m_min)
        z1 = np.log(np.maximum(1.0 - alpha * rho1 * tk, 1e-12))
        Phi, G = discretise(np.asarray(lim.omega_U) * tau, dt)
        gvec = np.array([-1.0, 0.0, 0.0])  # gravity, scaled by g
        ext = external(a_ext, N)
        a = ext.a / A
        J = np.zeros((N, 3, 3)) if ext.J is None else ext.J * tau  # 1/s, scaled
        p["GJ"].value = 0.5 * np.einsum("ij,kjl->kil", G, J).reshape(6 * N, 3)  # (v_k+v_k+1)/2
        B = np.broadcast_to(G, (N, 6, 3))
        if ext.L is not None:  # (dimensionless: an acceleration per acceleration)
            B = B + np.einsum("ij,kjl->kil", G, ext.L)
        p["GU"].value = np.ascontiguousarray(B).reshape(6 * N, 3)
        p["Phi"].value = Phi
        p["x0"].value = np.r_[np.asarray(r0, float) / L, np.asarray(v0, float) / V]
        p["xf"].value = np.r_[np.asarray(rf, float) / L, np.asarray(vf, float) / V]
        p["Ga"].value = (a + gvec) @ G.T  # G (gravity + a_ext), per interval
        p["mu1"].value = rho1 * np.exp(-z0[:N])
        p["mu2"].value = rho2 * np.exp(-z0[:N])
        p["dz_max"].value = np.maximum(z1 - z0, 0.0)
        p["dz0"].value = z0[:N] - z0[1:]
        p["alpha_dt"].value = alpha * dt
        p["dz_min_f"].value = math.log(lim.dry_mass / m0) - z0[N]
        return L, tau, V, A, M, tk, z0

    def _result(self, prob, x, u, s, dz, scales, status: str, seconds: float) -> Plan:
        L, tau, V, A, M, tk, z0 = scales
        N = self.N
        if x.value is None:
            nan3, nan = np.full((N + 1, 3), np.nan), np.full(N + 1, np.nan)
            return Plan(tk * tau, nan3, nan3, nan3[:N], nan, nan[:N], math.nan, status, seconds)
        with np.errstate(over="ignore", invalid="ignore"):  # (a failed solve's iterate)
            mass = M * np.exp(z0 + dz.value)
        m_int = mass[:N]  # the thrust of interval k at its start's mass
        with np.errstate(invalid="ignore"):
            fuel = float(mass[0] - mass[-1])
        return Plan(
            t=tk * tau, r_U=x.value[:, 0:3] * L, v_U=x.value[:, 3:6] * V,
            thrust_U=u.value * A * m_int[:, None], mass=mass, gamma=s.value * A * m_int,
            fuel=fuel, status=status, solve_time=seconds,
        )  # fmt: skip

    def solve(self, r0_U, v0_U, m0: float, t_f: float, r_f=(0.0, 0.0, 0.0),
              v_f=(0.0, 0.0, 0.0), a_ext=None, min_error: bool = False) -> Plan:  # fmt: skip
        """The minimum-fuel burn from (r0_U m, v0_U m/s, m0 kg) to (r_f, v_f) in t_f s (the
        target's horizontal position exactly, or with ``min_error`` the closest reachable
        to it, then the least fuel to that point)."""
        scales = self._set(r0_U, v0_U, m0, t_f, r_f, v_f, a_ext)
        if scales is None:
            N = self.N
            nan3, nan = np.full((N + 1, 3), np.nan), np.full(N + 1, np.nan)
            return Plan(np.linspace(0, t_f, N + 1), nan3, nan3, nan3[:N], nan, nan[:N],
                        math.nan, "infeasible", 0.0)  # fmt: skip
        spent = 0.0
        if min_error:
            prob, x, *_ = self._error
            status, seconds = self._run(prob)
            spent += seconds
            if status != cp.OPTIMAL:
                return self._result(prob, *self._error[1:], scales, status, spent)
            L = scales[0]
            reach = np.array([r_f[0], *(x.value[self.N, 1:3] * L)])
            self.p["xf"].value = np.r_[reach / L, self.p["xf"].value[3:6]]
        prob = self._fixed[0]
        status, seconds = self._run(prob)
        return self._result(prob, *self._fixed[1:], scales, status, spent + seconds)

    def _run(self, prob) -> tuple[str, float]:
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # an inaccurate solve is reported by its status
                warnings.simplefilter("ignore", UserWarning)
                prob.solve(
                    solver=self.solver, warm_start=True, **SOLVER_SETTINGS.get(self.solver, {})
                )
            status = prob.status
        except cp.SolverError as exc:
            status = f"solver_error: {exc}"
        seconds = time.perf_counter() - t0
        self.solve_times.append(seconds)
        return status, seconds

    def bracket(self, v0_U, m0: float) -> tuple[float, float]:
        """The final times (s) any burn must lie within (Açıkmeşe & Ploen, 2007): at least
        dry_mass |v0| / rho2 (the speed removed at full thrust, by the lightest vehicle), at
        most the propellant burnt at minimum thrust, (m0 - dry_mass) v_e / rho1."""
        lim = self.limits
        lo = lim.dry_mass * float(np.linalg.norm(v0_U)) / lim.rho2
        hi = (m0 - lim.dry_mass) * lim.v_exhaust / lim.rho1
        return max(lo, 1e-3), hi

    def plan(self, r0_U, v0_U, m0: float, r_f=(0.0, 0.0, 0.0), v_f=(0.0, 0.0, 0.0),
             a_ext=None, bracket=None, scan: int = 8, tol: float = 0.05,
             min_error: bool = False) -> Plan:  # fmt: skip
        """The burn of least fuel (with ``min_error``: of least miss, then least fuel) over
        the final time: ``scan`` final times spread over the bracket (default
        :meth:`bracket`) find the best feasible one, then a golden-section search in the
        intervals either side of it, to ``tol`` s. Only tight plans count (:attr:`Plan.tight`).
        The cost need not be unimodal where the burn becomes infeasible (the fuel optimum often
        lies at the shortest feasible final time); the scan keeps the search inside the
        feasible part, and the golden section then closes on the boundary."""
        lo, hi = bracket if bracket is not None else self.bracket(v0_U, m0)
        args = (r0_U, v0_U, m0)
        kw = dict(r_f=r_f, v_f=v_f, a_ext=a_ext, min_error=min_error)
        target = np.asarray(r_f, float)

        def score(pl: Plan) -> float:
            """Fuel (kg); with ``min_error`` the miss (m) first, the fuel breaking ties."""
            if not pl.tight:
                return math.inf
            if not min_error:
                return pl.fuel
            return float(np.linalg.norm(pl.r_U[-1, 1:] - target[1:])) + 1e-6 * pl.fuel

        grid = np.linspace(lo, hi, scan)
        plans = [self.solve(*args, t, **kw) for t in grid]
        cost = [score(pl) for pl in plans]
        best = int(np.argmin(cost))
        if not math.isfinite(cost[best]):
            slack = next((pl for pl in plans if pl.optimal), None)
            if slack is not None:  # solved, but not a flyable burn at any final time tried
                slack.status = "relaxation_not_tight"
                return slack
            return plans[best]
        a, b = grid[max(best - 1, 0)], grid[min(best + 1, scan - 1)]
        results = {float(grid[best]): plans[best]}

        def fuel(t: float) -> float:
            pl = self.solve(*args, t, **kw)
            results[t] = pl
            return score(pl)

        c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
        fc, fd = fuel(c), fuel(d)
        while b - a > tol:
            if fc <= fd:
                b, d, fd = d, c, fc
                c = b - GOLDEN * (b - a)
                fc = fuel(c)
            else:
                a, c, fc = c, d, fd
                d = a + GOLDEN * (b - a)
                fd = fuel(d)
        return min(results.values(), key=score)
