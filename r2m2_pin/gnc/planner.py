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
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..fsw.vehicle import VehicleData
from ..navigation import NavState

if TYPE_CHECKING:  # cvxpy is imported only when a convex phase plans (it takes a second)
    from .convex import ConvexDescent, DescentLimits, Plan

G0 = 9.80665
# the density's scale height near the ground (m): -1 / (d ln rho / dh) of the US Standard
# Atmosphere 1976 troposphere, (g0 / (R L) - 1) L / T0 with L = 6.5 K/km, T0 = 288.15 K
DENSITY_SCALE_HEIGHT = 1.0 / ((G0 / (287.05287 * 0.0065) - 1.0) * 0.0065 / 288.15)
REPLAN_TOL = 0.25  # s: the final time's search tolerance in a re-plan
DRAG_PASSES = 2  # re-solves of the first plan with the drag along the plan before


@dataclass
class DescentPlan:
    """A landing-burn plan valid from ``t0`` (s, the navigated state it was solved from):
    ``plan`` (r2m2_pin.gnc.convex.Plan, U frame) or None when the solve failed, ``status``."""

    t0: float
    plan: Plan | None
    status: str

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
    _vehicle: object = None
    _R_IT: np.ndarray | None = None

    def enter_phase(self, phase, t: float, inputs: dict) -> None:
        self._phase = phase
        self._active = phase is not None and phase.guidance == "convex"
        self._next, self._last = (t if self._active else math.inf), None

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

    def _drag(self, plan: Plan | None, t_shift: float, nodes: int, t_f: float, nav, r_T, v_T):
        """The known drag (N, 3) m/s^2 per interval of a burn of t_f s starting t_shift s into
        ``plan``: -rho C_D A |v_air| v_air / (2 m) at the plan's velocity, height and mass at
        the intervals' midpoints (None without a plan or a drag model). The air data are the
        navigated ones now: the wind held, the density scaled with height by the troposphere's
        scale height, the speed of sound held for the Mach number."""
        if plan is None or not plan.optimal or self.params.convex_drag == "none":
            return None
        mg = self.mission
        mach_tab, cda_tab = mg.cda(self._vehicle)
        rho0 = mg._density(nav)
        air = math.sqrt(float(nav.v_air_B @ nav.v_air_B))
        if rho0 <= 0.0 or not np.any(cda_tab) or nav.mach <= 0.0:
            return None
        sound = air / nav.mach
        wind_U = to_U(v_T - self._R_IT.T @ (nav.R_IB @ nav.v_air_B))  # the wind, T then U
        ts = t_shift + (np.arange(nodes) + 0.5) * (t_f / nodes)
        v = np.array([np.interp(ts, plan.t, plan.v_U[:, i]) for i in range(3)]).T - wind_U
        h = np.interp(ts, plan.t, plan.r_U[:, 0])
        m = np.interp(ts, plan.t, plan.mass)
        speed = np.linalg.norm(v, axis=1)
        rho = rho0 * np.exp(-(h - float(-r_T[2])) / DENSITY_SCALE_HEIGHT)
        k = rho * np.interp(speed / sound, mach_tab, cda_tab) / (2.0 * m)
        return -(k * speed)[:, None] * v

    def _search(self, cd, state, a_ext, bracket, scan: int, tol: float) -> Plan:
        r0, v0, m0, r_f, v_f = state
        return cd.plan(r0, v0, m0, r_f, v_f, a_ext, bracket, scan, tol)

    def step(self, t: float, inputs: dict) -> DescentPlan | None:
        if not self._active or t < self._next - 1e-9 or NavState not in inputs:
            return None
        nav, vehicle = inputs[NavState], inputs[VehicleData]
        mg, p = self.mission, self.params
        self._next = t + p.convex_replan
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
        drag = lambda pl, shift, tf: self._drag(pl, shift, N, tf, nav, r_T, v_T)  # noqa: E731
        plan = None
        if last is not None:  # a re-plan: the final time walked by a local search about t_go
            a = drag(last, t - self._last.t0, t_go)
            plan = self._search(cd, state, a, (0.9 * t_go, 1.1 * t_go), 3, REPLAN_TOL)
            if not plan.optimal:
                plan = self._search(cd, state, a, (0.6 * t_go, 1.5 * t_go), 6, REPLAN_TOL)
        else:  # the first: drag along a speed falling linearly to the gate's, then iterated
            plan = self._first(cd, state, nav, drag)
        if not plan.optimal:  # the target out of reach: the closest reachable gate
            self.log.append({"time": t, "status": plan.status, "fuel": math.nan,
                             "t_f": plan.t_f, "solve_time": plan.solve_time,
                             "gap": math.nan})  # fmt: skip
            span = plan.t_f if not math.isfinite(t_go) else t_go
            near = cd.plan(*state, None, (0.5 * span, 1.5 * span), 8, min_error=True)
            if near.optimal:
                plan = near
        self.log.append({"time": t, "status": plan.status, "fuel": plan.fuel, "t_f": plan.t_f,
                         "solve_time": plan.solve_time, "gap": plan.gap})  # fmt: skip
        out = DescentPlan(t, plan if plan.optimal else None, plan.status)
        if plan.optimal:
            self._last = out
        return out

    def _first(self, cd, state, nav, drag) -> Plan:
        """The first plan of a burn: the final time searched over the whole bracket, with the
        drag of a speed falling linearly to the gate's, then (``DRAG_PASSES`` times) with the
        drag along the plan before, searched +-20 % about its final time."""
        from .convex import Plan

        r0, v0, m0, r_f, v_f = state
        N, p = cd.N, self.params
        guess = None
        if p.convex_drag != "none":
            t_b = float(np.linalg.norm(v0)) / max(cd.limits.rho2 / m0 - self.mission.site.g, 1.0)
            ts = np.linspace(0.0, t_b, N + 1)
            vs = v0 + (np.asarray(v_f) - v0) * (ts / t_b)[:, None]
            rs = r0 + v0 * ts[:, None] + 0.5 * (np.asarray(v_f) - v0) / t_b * ts[:, None] ** 2
            first = Plan(ts, rs, vs, np.zeros((N, 3)), np.full(N + 1, m0), np.zeros(N),
                         0.0, "optimal", 0.0)  # fmt: skip
            guess = drag(first, 0.0, t_b)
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
