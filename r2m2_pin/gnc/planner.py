"""The convex landing-burn planner as a flight-software task (guidance ``convex``).

While a phase flies the ``convex`` law, the task solves the minimum-fuel burn
(r2m2_pin.gnc.convex) from the navigated state to the gate above the pad (the gate's height of
the lowest point, ``gate_speed`` down, upright) and publishes it as a :class:`DescentPlan`
after its ``latency``; guidance then takes the planned thrust (direction and throttle) of the
interval it is in. The first plan of a burn searches the final time (golden section over the
bracket of r2m2_pin.gnc.convex.ConvexDescent.plan); each re-plan, every ``replan_period`` s,
solves for the time left of the plan before it (and searches +-30 % around it if that fails).
Drag enters as a known acceleration: the previous plan's, -rho C_D A |v| v / (2 m) along its
nodes (the first plan is solved twice, the second time with the first's drag); the density is
the navigated one at the start, held over the burn. A failed solve (its status not optimal)
is logged with the status and the closest reachable gate is planned instead (the
minimum-landing-error programme); if that fails too, guidance falls back to the braking law
until a plan succeeds. The plan's tilt is held within ``convex_max_tilt`` (below what
guidance may fly, ``landing_max_tilt``: the margin the attitude loop needs to follow it).

Frames: the landing site's NED frame T of r2m2_pin.gnc.descent; the programme's U frame is
(up, north, east) at the gate's foot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..fsw.vehicle import VehicleData
from ..navigation import NavState
from .descent import LIFT_ANGLE, lift_slope

if TYPE_CHECKING:  # cvxpy is imported only when a convex phase plans (it takes a second)
    from .convex import ConvexDescent, DescentLimits, Plan

G0 = 9.80665
# the density's scale height near the ground (m): -1 / (d ln rho / dh) of the US Standard
# Atmosphere 1976 troposphere, (g0 / (R L) - 1) L / T0 with L = 6.5 K/km, T0 = 288.15 K
DENSITY_SCALE_HEIGHT = 1.0 / ((G0 / (287.05287 * 0.0065) - 1.0) * 0.0065 / 288.15)
REPLAN_TOL = 0.4  # s: the final time's search tolerance in a re-plan
IGNITION_TOL = 0.1  # s: the predicted ignition's bisection tolerance
PREDICT_WITHIN = 6.0  # s: the braking law's time to ignition below which it is predicted
PREDICT_SLOW = 4.0  # s: ignition further ahead than this is predicted every other period
COAST_STEP = 0.1  # s: the predicted coast's RK4 step
# final times tried for a feasible burn, in the stand-in burn's (near the latest ignition the
# burn is close to it; earlier, the stand-in stops high and the burn is longer)
FEASIBLE_AT = (1.05, 1.2, 1.5, 2.0, 3.0)
DRAG_PASSES = 2  # re-solves of the first plan with the drag along the plan before
# the body's lift per radian at 2 deg for every angle (its secant at the previous plan's own
# angle of attack fed back on the next plan's tilt and made the plans oscillate)
LIFT_ALPHA_MIN = LIFT_ANGLE  # rad


@dataclass
class DescentPlan:
    """A landing-burn plan valid from ``t0`` (s, the navigated state it was solved from):
    ``plan`` (r2m2_pin.gnc.convex.Plan, U frame) or None when the solve failed, ``status``."""

    t0: float
    plan: Plan | None
    status: str
    ignition: float | None = None  # s: before the burn, its predicted ignition time

    def state_T(self, t: float) -> tuple[np.ndarray, np.ndarray] | None:
        """The planned position (m) and velocity (m/s) at ``t`` in the site's NED axes
        (linear between nodes), or None outside the plan."""
        p = self.plan
        if p is None or not 0.0 <= t - self.t0 <= p.t_f:
            return None
        s = t - self.t0
        r = np.array([np.interp(s, p.t, p.r_U[:, i]) for i in range(3)])
        v = np.array([np.interp(s, p.t, p.v_U[:, i]) for i in range(3)])
        return np.array((r[1], r[2], -r[0])), np.array((v[1], v[2], -v[0]))

    def thrust_T(self, t: float) -> np.ndarray | None:
        """The planned thrust (N, site NED axes) held at ``t``, or None outside the plan."""
        p = self.plan
        if p is None:
            return None
        s = t - self.t0
        if s < 0.0 or s > p.t_f:
            return None
        k = min(int(s / (p.t_f / len(p.thrust_U))), len(p.thrust_U) - 1)
        u = p.thrust_U[k]
        return np.array((u[1], u[2], -u[0]))


def to_U(r_T) -> np.ndarray:
    """Site NED (north, east, down) to the programme's (up, north, east)."""
    return np.array((-r_T[2], r_T[0], r_T[1]), float)


@dataclass
class ConvexPlanner:
    """The planner task on the mission guidance ``mission`` (r2m2_pin.gnc.descent
    MissionGuidance: the site, the lowest point, the drag model) with the mission's parameters
    ``params`` (MissionSpec: gate, tilt limit and the ``convex_*`` settings)."""

    mission: object
    params: object
    min_throttle: float
    period: float | None = None
    offset: float = 0.0
    latency: float = 0.0
    name: str = "planner"
    inputs: tuple = (NavState, VehicleData)
    output: type = DescentPlan
    log: list = field(default_factory=list)  # one entry per solve: time, status, fuel, time
    _active: bool = False
    _next: float = math.inf
    _last: DescentPlan | None = None
    _problems: dict = field(default_factory=dict)  # DescentLimits -> ConvexDescent
    _phase: object = None
    phases: tuple = ()  # the mission's phases (r2m2_pin.phases.Phase), to see a burn coming
    _vehicle: object = None
    _R_IT: np.ndarray | None = None
    _burn: object = None
    _ignition: tuple | None = None  # (time, predicted ignition) of the last prediction
    predictions: list = field(default_factory=list)  # (time, predicted ignition, status)
    full_thrust_plans: int = 0  # re-plans that needed the throttle margin
    plans: list = field(default_factory=list)  # every DescentPlan flown, in order

    def enter_phase(self, phase, t: float, inputs: dict) -> None:
        self._phase = phase
        self._active = phase is not None and phase.guidance == "convex"
        self._burn = None  # the phase after this one, if a burn on a predicted ignition
        if phase is not None and not self._active:
            names = [ph.name for ph in self.phases]
            k = names.index(phase.name) + 1 if phase.name in names else len(names)
            if k < len(names) and self.phases[k].kind == "convex_ignition_below":
                self._burn = self.phases[k]
        self._next = t if (self._active or self._burn is not None) else math.inf
        self._last, self._ignition = None, None

    def _limits(self, nav, vehicle, phase) -> DescentLimits:
        from .convex import DescentLimits

        p, mg = self.params, self.mission
        names = [e.name for e in vehicle.layout.engines]
        use = phase.engines if phase is not None and phase.engines is not None else names
        engines = [vehicle.layout.engines[names.index(n)] for n in use if n in names]
        full = sum(e.thrust_max for e in engines)
        isp = sum(e.thrust_max * e.isp for e in engines) / full
        w = vehicle.planet.rate
        lat = math.asin(max(-1.0, min(1.0, -mg.site.R_ET[2, 2])))  # R_ET's down row, z of E
        return DescentLimits(
            rho1=self.min_throttle * full, rho2=(1.0 - p.convex_throttle_margin) * full,
            v_exhaust=isp * G0, dry_mass=vehicle.mass_empty, theta_max=p.convex_max_tilt,
            glide_slope=p.convex_glide_slope, gravity=mg.site.g,
            omega_U=(w * math.sin(lat), w * math.cos(lat), 0.0),
        )  # fmt: skip

    def _descent(self, limits: DescentLimits) -> ConvexDescent:
        """The programme of these limits, built once."""
        from .convex import ConvexDescent

        if limits not in self._problems:
            self._problems[limits] = ConvexDescent(limits, self.params.convex_nodes)
        return self._problems[limits]

    def _drag(self, plan: Plan | None, t_shift: float, nodes: int, t_f: float, nav, r_T, v_T,
              thrust: float = 0.0):  # fmt: skip
        """The aerodynamic acceleration per interval of a burn of t_f s starting t_shift s into
        ``plan`` (r2m2_pin.gnc.convex.External, or None without a plan or a drag model):

        - the drag -rho C_D A |v_air| v_air / (2 m) at the plan's velocity, height and mass at
          the intervals' midpoints (N, 3) m/s^2; with ``convex_drag = "linearised"`` its
          derivative J (N, 3, 3) 1/s in the velocity;
        - with ``convex_lift`` the body's lift L (N, 3, 3), a_L = L u: the force across the
          wind of the body tilted by the thrust, q S c_L(alpha) P u / Gamma, with P the
          projection across the wind, Gamma the plan's thrust (N; ``thrust`` where it has
          none) and c_L the lift per radian of :meth:`_lift_slope`.

        The air data are :meth:`_air`'s."""
        from .convex import External

        if plan is None or not plan.optimal or self.params.convex_drag == "none":
            return None
        mach_tab, cda_tab, rho0, sound, wind_U = self._air(nav, v_T)
        if rho0 <= 0.0 or not np.any(cda_tab) or sound is None:
            return None
        ts = t_shift + (np.arange(nodes) + 0.5) * (t_f / nodes)
        v = np.array([np.interp(ts, plan.t, plan.v_U[:, i]) for i in range(3)]).T - wind_U
        h = np.interp(ts, plan.t, plan.r_U[:, 0])
        m = np.interp(ts, plan.t, plan.mass)
        speed = np.maximum(np.linalg.norm(v, axis=1), 1e-6)
        rho = rho0 * np.exp(-(h - float(-r_T[2])) / DENSITY_SCALE_HEIGHT)
        mach = speed / sound
        k = rho * np.interp(mach, mach_tab, cda_tab) / (2.0 * m)
        a = -(k * speed)[:, None] * v
        J = None
        if self.params.convex_drag == "linearised":  # d(-k |v| v)/dv = -k (|v| I + v v^T / |v|)
            vv = v[:, :, None] * v[:, None, :] / speed[:, None, None]
            J = -k[:, None, None] * (speed[:, None, None] * np.eye(3) + vv)
            a = a - np.einsum("kij,kj->ki", J, v + wind_U)  # (about the planet-relative v)
        L = None
        if self.params.convex_lift and self._vehicle is not None and self._vehicle.aero is not None:
            mid = (np.arange(len(plan.gamma)) + 0.5) * (plan.t_f / len(plan.gamma))
            gamma = np.interp(ts, mid, plan.gamma) if np.any(plan.gamma) else np.zeros(nodes)
            gamma = np.where(gamma > 0.0, gamma, thrust)
            w = v / speed[:, None]  # the wind's direction (of the body's air velocity)
            q_s = 0.5 * rho * speed * speed * self._vehicle.aero.reference_area
            c_l = np.array([self._lift_slope(mk, 0.0) for mk in mach])
            P = np.eye(3) - w[:, :, None] * w[:, None, :]
            scale = np.where(gamma > 0.0, q_s * c_l / np.maximum(gamma, 1.0), 0.0)
            L = scale[:, None, None] * P
        if J is None and L is None:
            return a
        return External(a, J, L)

    def _lift_slope(self, mach: float, alpha: float) -> float:
        """The body's lift per radian (r2m2_pin.gnc.descent.lift_slope) of the active table at
        ``alpha`` (rad, at least LIFT_ALPHA_MIN: the secant through zero)."""
        return lift_slope(self._vehicle.aero, mach, max(float(alpha), LIFT_ALPHA_MIN))

    def _air(self, nav, v_T):
        """The navigated air data, held over a burn: (Mach table, C_D A table m^2, density
        kg/m^3 here (scaled with height by DENSITY_SCALE_HEIGHT where used), speed of sound
        m/s (None without a Mach number), wind (m/s, U))."""
        mach_tab, cda_tab = self.mission.cda(self._vehicle)
        air = math.sqrt(float(nav.v_air_B @ nav.v_air_B))
        sound = air / nav.mach if nav.mach > 0.0 else None
        wind_U = to_U(v_T - self._R_IT.T @ (nav.R_IB @ nav.v_air_B))  # the wind, T then U
        return mach_tab, cda_tab, self.mission._density(nav), sound, wind_U

    def _search(self, cd, state, a_ext, bracket, scan: int, tol: float) -> Plan:
        r0, v0, m0, r_f, v_f = state
        return cd.plan(r0, v0, m0, r_f, v_f, a_ext, bracket, scan, tol)

    def step(self, t: float, inputs: dict) -> DescentPlan | None:
        if t < self._next - 1e-9 or NavState not in inputs:
            return None
        nav, vehicle = inputs[NavState], inputs[VehicleData]
        mg, p = self.mission, self.params
        self._next = t + p.convex_replan
        if self._burn is not None:
            return self._predict(t, nav, vehicle)
        if not self._active:
            return None
        last = self._last.plan if self._last is not None else None
        t_go = last.t_f - (t - self._last.t0) if last is not None else math.inf
        if t_go < p.convex_freeze:  # the last seconds: the last plan is tracked to its end
            return None
        r_T, v_T, self._R_IT = mg.site_state(t, nav, vehicle)
        self._vehicle = vehicle
        # the CoM's height over the lowest point: the gate is the lowest point's
        offset = -float(r_T[2]) - mg.lowest_point_height(nav, r_T, vehicle)
        state = (to_U(r_T), to_U(v_T), nav.mass, (p.gate_height + offset, 0.0, 0.0),
                 (-p.gate_speed, 0.0, 0.0))  # fmt: skip
        cd = self._descent(self._limits(nav, vehicle, self._phase))
        N = cd.N
        drag = lambda pl, shift, tf: self._drag(pl, shift, N, tf, nav, r_T, v_T, cd.limits.rho2)  # noqa: E731
        plan = None
        if last is not None:  # a re-plan: the time left first, else a search about it
            a = drag(last, t - self._last.t0, t_go)
            lim = cd.limits
            # behind the plan: the margins are there for this (full thrust, guidance's tilt)
            rho2, tilt = lim.rho2 / (1.0 - p.convex_throttle_margin), p.landing_max_tilt
            full = self._descent(replace(lim, rho2=rho2, theta_max=max(tilt, lim.theta_max)))
            plan = None
            if p.convex_replan_time == "kept":  # the time left
                plan = cd.solve(*state[:3], t_go, *state[3:], a)
                plan = plan if plan.tight else None
            if plan is None:  # about it
                plan = self._search(cd, state, a, (0.9 * t_go, 1.1 * t_go), 3, REPLAN_TOL)
            if not plan.optimal and p.convex_replan_time == "kept":  # the time left, with margins
                plan = full.solve(*state[:3], t_go, *state[3:], a)
                if plan.tight:
                    self.full_thrust_plans += 1
                else:
                    plan.status = plan.status if not plan.optimal else "relaxation_not_tight"
            if not plan.optimal:
                plan = self._search(cd, state, a, (0.6 * t_go, 1.5 * t_go), 6, REPLAN_TOL)
            if not plan.optimal:
                plan = self._search(full, state, a, (0.6 * t_go, 1.5 * t_go), 6, REPLAN_TOL)
                if plan.optimal:
                    plan.status = "optimal"  # (at full thrust: logged as such below)
                    self.full_thrust_plans += 1
        else:  # the first: drag along a speed falling linearly to the gate's, then iterated
            plan = self._first(cd, state, nav, drag)
        # the target out of reach: the closest reachable gate (a re-plan: only if asked to)
        if not plan.optimal and (last is None or p.convex_replan_min_error):
            span = plan.t_f if not math.isfinite(t_go) else t_go
            near = cd.plan(*state, None, (0.5 * span, 1.5 * span), 8, min_error=True)
            if near.optimal:  # (the failure logged, then the plan flown instead)
                self.log.append({"time": t, "status": plan.status, "fuel": math.nan,
                                 "t_f": plan.t_f, "solve_time": plan.solve_time,
                                 "gap": math.nan})  # fmt: skip
                plan = near
        self.log.append({"time": t, "status": plan.status, "fuel": plan.fuel, "t_f": plan.t_f,
                         "solve_time": plan.solve_time, "gap": plan.gap})  # fmt: skip
        out = DescentPlan(t, plan if plan.optimal else None, plan.status)
        if plan.optimal:
            self._last = out
            self.plans.append(out)
        return out

    def _first(self, cd, state, nav, drag) -> Plan:
        """The first plan of a burn: the final time searched over the whole bracket, with the
        drag of :meth:`_standin` (a retrograde burn at the programme's full thrust), then
        (``DRAG_PASSES`` times) with the drag along the plan before, searched +-20 % about
        its final time."""
        r0, v0, m0, r_f, v_f = state
        p = self.params
        guess = None
        if p.convex_drag != "none":
            first = self._standin(state, nav, cd.limits)
            guess = drag(first, 0.0, first.t_f)
        plan = cd.plan(r0, v0, m0, r_f, v_f, guess)
        for _ in range(DRAG_PASSES if p.convex_drag != "none" else 0):
            if not plan.optimal:
                break
            a = drag(plan, 0.0, plan.t_f)
            again = self._search(cd, state, a, (0.8 * plan.t_f, 1.2 * plan.t_f), 4, REPLAN_TOL)
            if not again.optimal:
                break
            plan = again
        return plan

    # ------------------------------------------------------------------ the ignition
    def _predict(self, t: float, nav, vehicle) -> DescentPlan | None:
        """Before a burn that begins on ``convex_ignition_below``: the latest ignition from
        which a burn within ``convex_ignition_margin`` of full thrust still reaches the gate.
        The coast is predicted with gravity, the rotating frame and the drag; a delay is
        feasible when the programme has a tight solution at one of ``FEASIBLE_AT`` times the
        time a retrograde burn at that thrust takes (:meth:`_standin`, whose drag it is
        given); bisection over the
        delay to ``IGNITION_TOL``. Predicted once the braking law's time to ignition is below
        ``PREDICT_WITHIN`` s, then every ``convex_replan`` s about the last prediction."""
        mg, p, phase = self.mission, self.params, self._burn
        if self._ignition is None:
            ahead = mg.condition("time_to_ignition_below", t, nav, vehicle, phase)
            if ahead > PREDICT_WITHIN:
                return None
        r_T, v_T, self._R_IT = mg.site_state(t, nav, vehicle)
        self._vehicle = vehicle
        offset = -float(r_T[2]) - mg.lowest_point_height(nav, r_T, vehicle)
        r_f, v_f = (p.gate_height + offset, 0.0, 0.0), (-p.gate_speed, 0.0, 0.0)
        lim = self._limits(nav, vehicle, phase)
        full = lim.rho2 / (1.0 - p.convex_throttle_margin)
        cd = self._descent(replace(lim, rho2=(1.0 - p.convex_ignition_margin) * full))
        if self._ignition is None:
            lo, hi = 0.0, max(ahead, 0.0) + 6.0
        else:
            left = self._ignition[1] - t
            lo, hi = max(left - 0.5, 0.0), max(left + 0.5, 0.5)
        r0, v0 = to_U(r_T), to_U(v_T)
        coast = self._fly(r0, v0, nav.mass, nav, r_T, v_T, hi, cd.limits)

        def feasible(tau: float) -> bool:
            r, v, m = coast(tau)
            state = (r, v, m, r_f, v_f)
            burn = self._standin(state, nav, cd.limits)
            a = self._drag(burn, 0.0, cd.N, burn.t_f, nav, r_T, v_T, cd.limits.rho2)
            return any(cd.solve(r, v, m, f * burn.t_f, r_f, v_f, a).tight for f in FEASIBLE_AT)

        status = "predicted"
        if not feasible(lo):
            t_ign = t + lo  # no later ignition lands within the margin: now
            status = "ignite_now"
        else:
            while feasible(hi) and hi < 60.0:  # the prediction moved later: look further
                lo, hi = hi, hi + 2.0
                coast = self._fly(r0, v0, nav.mass, nav, r_T, v_T, hi, cd.limits)
            while hi - lo > IGNITION_TOL:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
            t_ign = t + lo
        self._ignition = (t, t_ign)
        self.predictions.append((t, t_ign, status))
        if t_ign - t > PREDICT_SLOW:  # far from it: half as often
            self._next = t + 2.0 * p.convex_replan
        return DescentPlan(t, None, status, ignition=t_ign)

    def _standin(self, state, nav, limits) -> Plan:
        """A stand-in plan for its drag: the retrograde burn at ``limits.rho2`` from ``state``
        (:meth:`_fly`) until it slows to the gate's speed or reaches the gate's height, on
        the programme's N intervals."""
        from .convex import Plan

        r0, v0, m0, r_f, v_f = state
        N = self.params.convex_nodes
        r_T = np.array((r0[1], r0[2], -r0[0]))
        v_T = np.array((v0[1], v0[2], -v0[0]))
        t_stop = [None]
        fly = self._fly(r0, v0, m0, nav, r_T, v_T, 120.0, limits, burn=True,
                        until=(float(r_f[0]), abs(float(v_f[0]))), stopped=t_stop)  # fmt: skip
        t_b = max(t_stop[0] or 120.0, 1.0)
        ts = np.linspace(0.0, t_b, N + 1)
        xs = [fly(s) for s in ts]
        rs, vs, ms = (np.array([x[i] for x in xs]) for i in range(3))
        return Plan(ts, rs, vs, np.zeros((N, 3)), ms, np.zeros(N), 0.0, "optimal", 0.0)

    def _fly(self, r0, v0, m0, nav, r_T, v_T, span: float, limits, burn: bool = False,
             until=None, stopped=None):  # fmt: skip
        """The fall from (r0, v0, m0) (U) over up to ``span`` s, RK4 at COAST_STEP s: the site's
        gravity, the rotating frame's terms and the drag of :meth:`_drag`'s air data (taken
        from ``nav`` at r_T, v_T), coasting or with ``burn`` a retrograde thrust of
        ``limits.rho2``; ``until`` (height m, speed m/s) stops it at the first of either,
        its time put in ``stopped[0]``. Returns tau -> (r, v, m), interpolated."""
        mg = self.mission
        mach_tab, cda_tab, rho0, sound, wind = self._air(nav, v_T)
        sound = 340.0 if sound is None else sound
        h0 = float(-r_T[2])
        wx, wy, wz = limits.omega_U
        W = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])  # omega x, as a matrix
        WW = W @ W
        g = np.array((-mg.site.g, 0.0, 0.0))
        thrust = limits.rho2 if burn else 0.0
        mdot = thrust / limits.v_exhaust

        def f(x):
            r, v, m = x[:3], x[3:6], x[6]
            va = v - wind
            s = math.sqrt(float(va @ va))
            rho = rho0 * math.exp(-(r[0] - h0) / DENSITY_SCALE_HEIGHT)
            k = rho * float(np.interp(s / sound, mach_tab, cda_tab)) / (2.0 * m)
            a = g - k * s * va - 2.0 * (W @ v) - WW @ r
            if thrust:
                sv = math.sqrt(float(v @ v))
                a = a - (thrust / m / max(sv, 1e-6)) * v
            return np.concatenate((v, a, (-mdot,)))

        n = max(int(math.ceil(span / COAST_STEP)), 1)
        h = span / n
        xs = np.empty((n + 1, 7))
        xs[0] = np.r_[r0, v0, m0]
        last = n
        for i in range(n):
            x = xs[i]
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            xs[i + 1] = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if until is not None:
                nxt = xs[i + 1]
                if nxt[0] <= until[0] or math.sqrt(float(nxt[3:6] @ nxt[3:6])) <= until[1]:
                    last = i + 1
                    if stopped is not None:
                        stopped[0] = last * h
                    break
        ts = np.linspace(0.0, last * h, last + 1)
        xs = xs[: last + 1]

        def at(tau: float):
            x = np.array([np.interp(tau, ts, xs[:, j]) for j in range(7)])
            return x[:3], x[3:6], float(x[6])

        return at


def plans_record(plans: list[DescentPlan], target_T) -> list[dict]:
    """The plans flown, for the summary and ``landing_plan.png``: per plan its solve time t0
    (s), the node times (s from t0), the CoM relative to the site (m, NED: the target's
    offset ``target_T`` added back), the velocity (m/s, NED) and the thrust per interval (N)."""
    off = np.array((float(target_T[0]), float(target_T[1]), 0.0))
    out = []
    for d in plans:
        p = d.plan
        r = np.column_stack((p.r_U[:, 1], p.r_U[:, 2], -p.r_U[:, 0])) + off
        v = np.column_stack((p.v_U[:, 1], p.v_U[:, 2], -p.v_U[:, 0]))
        out.append({"t0": d.t0, "t": p.t.round(4).tolist(), "r_T": r.round(3).tolist(),
                    "v_T": v.round(4).tolist(),
                    "thrust": np.linalg.norm(p.thrust_U, axis=1).round(1).tolist()})  # fmt: skip
    return out


def gate_error(record: list[dict], t, r_site_T, v_site_T) -> dict | None:
    """The flown state against the last plan's final state, at the plan's end: position and
    velocity differences (m, m/s; the flown CoM relative to the site and planet-relative
    velocity, the recorded truth), or None without a plan."""
    if not record:
        return None
    last = record[-1]
    t_end = last["t0"] + last["t"][-1]
    if not t[0] <= t_end <= t[-1]:
        return None
    r = np.array([np.interp(t_end, t, r_site_T[:, i]) for i in range(3)])
    v = np.array([np.interp(t_end, t, v_site_T[:, i]) for i in range(3)])
    dr, dv = r - np.asarray(last["r_T"][-1]), v - np.asarray(last["v_T"][-1])
    return {"time": float(t_end), "position": float(np.linalg.norm(dr)),
            "velocity": float(np.linalg.norm(dv)), "position_T": dr.tolist(),
            "velocity_T": dv.tolist()}  # fmt: skip
