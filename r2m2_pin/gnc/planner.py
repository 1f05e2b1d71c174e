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

    def _drag(self, plan: Plan | None, t_shift: float, nodes: int, t_f: float, nav, vehicle):
        """The known drag (N, 3) m/s^2 per interval of a burn of t_f s starting t_shift s into
        ``plan``: the plan's own drag at those times (zero without a plan or drag model)."""
        if plan is None or not plan.optimal or self.params.convex_drag == "none":
            return None
        mg = self.mission
        mach, cda = mg.cda(vehicle)
        rho = mg._density(nav)
        if rho <= 0.0 or not np.any(cda):
            return None
        ts = t_shift + (np.arange(nodes) + 0.5) * (t_f / nodes)
        v = np.array([np.interp(ts, plan.t, plan.v_U[:, i]) for i in range(3)]).T
        m = np.interp(ts, plan.t, plan.mass)
        speed = np.linalg.norm(v, axis=1)
        k = rho * float(np.interp(nav.mach, mach, cda)) / (2.0 * m)
        return -(k * speed)[:, None] * v

    def step(self, t: float, inputs: dict) -> DescentPlan | None:
        if not self._active or t < self._next - 1e-9 or NavState not in inputs:
            return None
        nav, vehicle = inputs[NavState], inputs[VehicleData]
        mg, p = self.mission, self.params
        self._next = t + p.convex_replan
        r_T, v_T, _ = mg.site_state(t, nav, vehicle)
        # the CoM's height over the lowest point: the gate is the lowest point's
        offset = -float(r_T[2]) - mg.lowest_point_height(nav, r_T, vehicle)
        r0, v0 = to_U(r_T), to_U(v_T)
        r_f = (p.gate_height + offset, 0.0, 0.0)
        v_f = (-p.gate_speed, 0.0, 0.0)
        cd = self._descent(self._limits(nav, vehicle, self._phase))
        N = cd.N
        last = self._last.plan if self._last is not None else None
        plan = None
        if last is not None and last.optimal:
            t_go = last.t_f - (t - self._last.t0)
            if t_go > 1.0:
                a = self._drag(last, t - self._last.t0, N, t_go, nav, vehicle)
                plan = cd.solve(r0, v0, nav.mass, t_go, r_f, v_f, a)
                if not plan.optimal:
                    plan = cd.plan(r0, v0, nav.mass, r_f, v_f, a, (0.7 * t_go, 1.3 * t_go), 4)
        if plan is None:  # the first: drag along a velocity falling linearly to the gate's
            from .convex import Plan

            guess = None
            if p.convex_drag != "none":
                t_b = float(np.linalg.norm(v0)) / max(cd.limits.rho2 / nav.mass - mg.site.g, 1.0)
                ts = np.linspace(0.0, t_b, N + 1)
                vs = v0 + (np.asarray(v_f) - v0) * (ts / t_b)[:, None]
                m = np.full(N + 1, nav.mass)
                first = Plan(ts, np.zeros((N + 1, 3)), vs, np.zeros((N, 3)), m, np.zeros(N),
                             0.0, "optimal", 0.0)  # fmt: skip
                guess = self._drag(first, 0.0, N, t_b, nav, vehicle)
            plan = cd.plan(r0, v0, nav.mass, r_f, v_f, guess)
            if plan.optimal and p.convex_drag != "none":
                a = self._drag(plan, 0.0, N, plan.t_f, nav, vehicle)
                if a is not None:
                    again = cd.plan(r0, v0, nav.mass, r_f, v_f, a,
                                    (0.8 * plan.t_f, 1.2 * plan.t_f), 4)  # fmt: skip
                    plan = again if again.optimal else plan
        t_go = plan.t_f if last is None else max(last.t_f - (t - self._last.t0), 1.0)
        if not plan.optimal:  # the target out of reach: the closest reachable gate
            near = cd.plan(r0, v0, nav.mass, r_f, v_f, None, (0.5 * t_go, 1.5 * t_go), 4,
                           min_error=True)  # fmt: skip
            if near.optimal:
                self.log.append({"time": t, "status": plan.status, "fuel": math.nan,
                                 "t_f": plan.t_f, "solve_time": plan.solve_time,
                                 "gap": math.nan})  # fmt: skip
                plan = near
        tight = math.nan
        if plan.optimal:  # the relaxation's gap, max | ||T|| - Gamma | / Gamma over the nodes
            T = np.linalg.norm(plan.thrust_U, axis=1)
            tight = float(np.max(np.abs(T - plan.gamma) / plan.gamma))
        self.log.append({"time": t, "status": plan.status, "fuel": plan.fuel, "t_f": plan.t_f,
                         "solve_time": plan.solve_time, "gap": tight})  # fmt: skip
        out = DescentPlan(t, plan if plan.optimal else None, plan.status)
        if plan.optimal:
            self._last = out
        return out
