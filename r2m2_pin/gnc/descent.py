"""Return guidance of a reusable first stage, one law per mission phase.

Every law returns a :class:`~r2m2_pin.gnc.Reference` with a commanded attitude (the body x-axis,
i.e. the thrust axis of the undeflected engines, along a direction u; the attitude is the
shortest rotation taking the current body x-axis to u, so roll is left free and only damped) and
a throttle per engine (the phase's engines; the others are shut down).

Frames: the landing site's NED frame T (north, east, down) at ``target`` (geodetic), fixed to
the planet; positions of the CoM relative to the site and planet-relative velocities in T.

* ``hold``: the attitude at the start of the phase.
* ``vertical``: upright (body x along the site's up).
* ``retrograde``: engines first along the air-relative velocity (u = -v_air), upright below
  1 m/s.
* ``boostback``: thrust horizontally against the error of the predicted impact point (ballistic
  with drag, :mod:`~r2m2_pin.gnc.impact`), raised by ``boostback_elevation`` above the
  horizon; the phase that follows enters on ``impact_error_below`` (the error along the launch
  azimuth, m).
* ``aero_descent``: retrograde, tilted so that the body's lift cancels the predicted miss with
  a constant horizontal acceleration a = -2 e / t_go^2 over the time to impact; the lift per
  radian of tilt comes from the active table (its sign too: a base-first body is pushed towards
  the side its base points to), the tilt is limited to ``aero_max_tilt``.
* ``landing``: :mod:`~r2m2_pin.gnc.landing` - the braking law to the gate (``gate_height`` of
  the lowest point above the pad, ``gate_speed`` down), ZEM/ZEV in the horizontal plane aimed
  ``divert_lead`` before the gate (its time to go floored at ``divert_min_time``), tilt
  limited to ``landing_max_tilt``; ignition when the ignition margin at ``landing_throttle``
  reaches zero.
* ``convex``: the fuel-optimal burn to the gate planned on board (r2m2_pin.gnc.planner, a task
  re-solving it every ``convex_replan`` s): the planned thrust's direction and magnitude of
  the interval it is in; the braking law while no plan is valid.
* ``terminal``: constant vertical speed ``gate_speed`` down to touchdown, horizontal velocity
  and position nulled by a critically damped PD of natural frequency ``terminal_bandwidth``
  (well below the attitude loop's), tilt limited to ``gate_max_tilt`` at the gate shrinking linearly
  with the height to ``terminal_max_tilt`` at touchdown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..environment.frames import R_EN, R_IE, geodetic_to_pcpf
from ..environment.gravity import gravity
from . import Reference, landing
from .impact import impact_point

UP_T = np.array([0.0, 0.0, -1.0])
LIFT_EPS = 3.0  # m/s^2 per rad: regularisation of the landing burn's tilt per acceleration
AERO_UPDATE = 0.2  # s between impact predictions of the aerodynamic descent steering


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest rotation taking unit vector a to unit vector b (Rodrigues, in floats: numpy's
    small-array calls cost more than the arithmetic)."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    c = ax * bx + ay * by + az * bz
    kx, ky, kz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    s = math.sqrt(kx * kx + ky * ky + kz * kz)
    if s < 1e-12:
        if c > 0.0:
            return np.eye(3)
        a_ = np.array((ax, ay, az))
        p = np.array([0.0, 1.0, 0.0]) if abs(ay) < 0.9 else np.array([0.0, 0.0, 1.0])
        axis = p - a_ * float(p @ a_)
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    kx, ky, kz = kx / s, ky / s, kz / s
    v = 1.0 - c  # R = I + s K + (1 - c) K^2, K^2 = k k^T - I
    return np.array((
        (1.0 + v * (kx * kx - 1.0), v * kx * ky - s * kz, v * kx * kz + s * ky),
        (v * kx * ky + s * kz, 1.0 + v * (ky * ky - 1.0), v * ky * kz - s * kx),
        (v * kx * kz - s * ky, v * ky * kz + s * kx, 1.0 + v * (kz * kz - 1.0)),
    ))  # fmt: skip


@dataclass
class Site:
    """The landing site: PCPF position (m), R_ET (NED -> PCPF), geodetic altitude (m), effective
    gravity magnitude there (m/s^2, centrifugal term included) and the downrange unit (T)."""

    r_E: np.ndarray
    R_ET: np.ndarray
    altitude: float
    g: float
    downrange_T: np.ndarray

    @staticmethod
    def of(planet, lat: float, lon: float, alt: float, azimuth: float) -> Site:
        r_E = geodetic_to_pcpf(planet, lat, lon, alt)
        w = np.array([0.0, 0.0, planet.rate])
        g_eff = gravity(planet, r_E) - np.cross(w, np.cross(w, r_E))
        down = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        return Site(r_E, R_EN(lat, lon), alt, float(np.linalg.norm(g_eff)), down)


LIFT_ANGLE = math.radians(2.0)  # rad: the tilt at which the body's lift per radian is taken


def lift_slope(db, mach: float, angle: float = LIFT_ANGLE) -> float:
    """The engine-first body's lift per radian from aerodynamic table ``db`` at ``mach``: the
    force across the wind over q S, per rad of the body's tilt ``angle`` from the retrograde
    direction (the secant through zero; negative: towards its base), -(c_X sin a + c_Z cos a)
    / a at alpha_tot = 180 deg - a."""
    c = db.lookup(mach, math.pi - angle, 0.0, math.pi - angle)
    return -(c.cx * math.sin(angle) + c.cz * math.cos(angle)) / angle


@dataclass
class MissionGuidance:
    """Guidance of a phased mission: ``guidance(t, nav, vehicle) -> Reference`` by the active
    phase's law (set by :meth:`enter`); ``condition`` answers the guidance-based phase
    conditions. ``params`` the scenario's MissionSpec, ``profile`` the ascent tables."""

    profile: object
    params: object
    site: Site
    R_EG: np.ndarray
    phase: object | None = None
    ignitions: dict = field(default_factory=dict)
    refused: dict = field(default_factory=dict)
    _hold_R_GB: np.ndarray | None = None
    _lit: dict = field(default_factory=dict)
    _cda: tuple | None = None
    _x_low: tuple | None = None  # (layout, lowest engine exit x in A, m)
    _steer: tuple | None = None  # (time, impact prediction) of the aerodynamic descent
    _impact_memo: tuple | None = None  # (state key, prediction) of the last impact() call
    _site_memo: tuple | None = None  # (state key, site_state) of the last site_state() call
    _names: tuple | None = None  # (layout, engine names)
    plan: object | None = None  # the convex planner's last DescentPlan with a plan
    fallback_frames: int = 0  # frames of the convex law flown on the braking law
    target_T: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m: the divert (NED)
    ignition_at: float = math.inf  # s: the convex planner's predicted ignition

    def take_plan(self, message) -> None:
        """A convex plan (r2m2_pin.gnc.planner.DescentPlan): flown from now on; a failed solve
        (no plan) hands the burn to the braking law until a plan succeeds. Before the burn, a
        message carries the predicted ignition time instead (condition
        ``convex_ignition_below``)."""
        if message.ignition is not None:
            self.ignition_at = message.ignition
            return
        self.plan = message if message.plan is not None else None

    # ------------------------------------------------------------------ frames
    def R_GI(self, t: float, vehicle) -> np.ndarray:
        """PCI -> guidance frame G at time t."""
        return self.R_EG.T @ R_IE(vehicle.planet, t).T

    def site_state(self, t: float, nav, vehicle):
        """(r_T m, v_T m/s, R_IT): CoM relative to the target (the site, or the site moved by a
        divert, ``target_T``) and the planet-relative velocity, in T."""
        key = (t, *nav.r_I.tolist(), *nav.v_I.tolist())
        if self._site_memo is not None and self._site_memo[0] == key:
            return self._site_memo[1]  # the same state: the law, its telemetry, a condition
        planet = vehicle.planet
        R_IE_t = R_IE(planet, t)
        w = planet.rate
        r, v = nav.r_I, nav.v_I
        v_rel_I = np.array((v[0] + w * r[1], v[1] - w * r[0], v[2]))
        R_IT = R_IE_t @ self.site.R_ET
        r_T = R_IT.T @ (r - R_IE_t @ self.site.r_E) - self.target_T
        out = (r_T, R_IT.T @ v_rel_I, R_IT)
        self._site_memo = (key, out)
        return out

    def lowest_point_height(self, nav, r_T, vehicle) -> float:
        """Height (m) of the lowest point of an upright vehicle above the pad plane: its engine
        exits, or its feet with the legs deployed (they touch first)."""
        lay = vehicle.layout
        if self._x_low is None or self._x_low[0] is not lay:  # once per vehicle (separation)
            low = [e.pivot_A[0] + e.exit_offset for e in lay.engines]
            if lay.legs:
                from ..legs import deployed_feet_A

                low += deployed_feet_A(lay)[:, 0].tolist()
            self._x_low = (lay, min(low, default=0.0))
        x_low = self._x_low[1]
        return -float(r_T[2]) - (float(nav.com_B[0]) - x_low)

    # ------------------------------------------------------------------ drag model
    def cda(self, vehicle) -> tuple[np.ndarray, np.ndarray]:
        """C_D A (m^2) against Mach of the engine-first body: the active table's axial force at
        alpha_tot = 180 deg (its reference area), for the impact and braking predictions."""
        db = vehicle.aero
        key = id(db)
        if self._cda is None or self._cda[0] != key:
            if db is None:
                self._cda = (key, np.zeros(1), np.zeros(1))
            else:
                mach = np.asarray(db.mach, float)
                cx = np.array([abs(db.lookup(m, math.pi, 0.0, math.pi).cx) for m in mach])
                self._cda = (key, mach, cx * db.reference_area)
        return self._cda[1], self._cda[2]

    def impact(self, t: float, nav, vehicle):
        """Predicted ballistic impact on the site altitude: (t_impact, error_T (3,) m) or None.
        RK4 at 2 s steps (centimetres from the 0.5 s solution over a few minutes of fall)."""
        key = (t, nav.mass, *nav.r_I.tolist(), *nav.v_I.tolist())
        if self._impact_memo is not None and self._impact_memo[0] == key:
            return self._impact_memo[1]  # the same state: guidance and its phase condition
        mach, cda = self.cda(vehicle)
        hit = impact_point(
            vehicle.env, t, nav.r_I, nav.v_I, nav.mass, mach, cda, self.site.altitude, step=2.0
        )
        out = None
        if hit is not None:
            t_i, _, _, r_I, _ = hit
            e_T = self.site.R_ET.T @ (R_IE(vehicle.planet, t_i).T @ r_I - self.site.r_E)
            out = (t_i, e_T)
        self._impact_memo = (key, out)
        return out

    # ------------------------------------------------------------------ phases
    def enter(self, phase, t: float, nav, vehicle) -> None:
        self.phase, self._steer = phase, None
        d = self.params.convex_divert if self.params is not None else 0.0
        if phase is not None and phase.guidance == "convex" and d and not self.target_T.any():
            down = self.site.downrange_T  # the divert: the target moved right of the track
            self.target_T = d * np.array((-down[1], down[0], 0.0))
            self._site_memo = self._impact_memo = None
        self._hold_R_GB = self.R_GI(t, vehicle) @ nav.R_IB

    def _available_thrust(self, vehicle, nav, phase) -> float:
        """Full thrust (N) of the engines a phase runs."""
        names = [e.name for e in vehicle.layout.engines]
        use = phase.engines if phase is not None and phase.engines is not None else names
        tmax = vehicle.thrust_max
        return float(sum(tmax[names.index(n)] for n in use if n in names))

    def _density(self, nav) -> float:
        v2 = float(nav.v_air_B @ nav.v_air_B)
        return 2.0 * nav.q_dyn / v2 if v2 > 1.0 else 0.0

    def _braking(self, t, nav, vehicle, phase):
        """(height to the gate m, speed down m/s, k 1/m, b_design m/s^2) for the landing law."""
        r_T, v_T, _ = self.site_state(t, nav, vehicle)
        p = self.params
        height = self.lowest_point_height(nav, r_T, vehicle) - p.gate_height
        mach, cda = self.cda(vehicle)
        k = self._density(nav) * float(np.interp(nav.mach, mach, cda)) / (2.0 * nav.mass)
        thrust = self._available_thrust(vehicle, nav, phase) * p.landing_throttle
        return height, float(v_T[2]), k, thrust / nav.mass - self.site.g, r_T, v_T

    def condition(self, kind: str, t: float, nav, vehicle, phase) -> float:
        """Value of a guidance-based phase condition (see :mod:`r2m2_pin.phases`) at this
        state; ``phase`` the phase about to begin."""
        if kind in ("ignition_margin_below", "time_to_ignition_below"):
            height, speed, k, b, _, _ = self._braking(t, nav, vehicle, phase)
            v_end = self.params.gate_speed
            h_stop = landing.stop_height(speed, v_end, b, k)
            margin = height - h_stop
            if kind == "ignition_margin_below":
                return margin
            return margin / max(speed, 1.0)
        if kind == "convex_ignition_below":
            return self.ignition_at - t
        if kind == "height_below":
            r_T, _, _ = self.site_state(t, nav, vehicle)
            return self.lowest_point_height(nav, r_T, vehicle)
        if kind == "impact_error_below":
            hit = self.impact(t, nav, vehicle)
            if hit is None:
                return math.inf
            return float(hit[1] @ self.site.downrange_T)
        if kind == "attitude_error_below":
            u_I = self._direction(t, nav, vehicle)
            if u_I is None:
                return 0.0
            x_B = nav.R_IB[:, 0]
            return math.acos(min(max(float(x_B @ u_I), -1.0), 1.0))
        raise ValueError(f"unknown guidance condition {kind!r}")

    # ------------------------------------------------------------------ laws
    def _direction(self, t: float, nav, vehicle, out: dict | None = None):
        """Commanded body x-axis (PCI unit vector) of the active law, None for profile and
        hold; ``out`` receives the thrust magnitude (N) the law asks for, if any."""
        mode = self.phase.guidance if self.phase is not None else "profile"
        p = self.params
        if mode in ("profile", "hold"):
            return None
        r_T, v_T, R_IT = self.site_state(t, nav, vehicle)
        if mode == "retrograde":
            return self._retrograde(nav, R_IT)
        if mode == "vertical":
            return R_IT @ UP_T
        if mode == "boostback":
            hit = self.impact(t, nav, vehicle)
            e = np.zeros(3) if hit is None else hit[1]
            h = -np.array((e[0], e[1], 0.0))
            n = math.hypot(h[0], h[1])
            h = h / n if n > 1e-9 else -self.site.downrange_T
            el = p.boostback_elevation
            return R_IT @ (math.cos(el) * h + math.sin(el) * UP_T)
        if mode == "aero_descent":
            u = self._retrograde(nav, R_IT)
            if self._steer is None or t - self._steer[0] >= AERO_UPDATE - 1e-9:
                self._steer = (t, self.impact(t, nav, vehicle))  # the miss changes slowly
            hit = self._steer[1]
            if hit is None or nav.q_dyn <= 0.0:
                return u
            t_go = max(hit[0] - t, 1.0)
            e = hit[1]
            a = -(2.0 / (t_go * t_go)) * np.array((e[0], e[1], 0.0))
            lift = self._lift_per_rad(nav, vehicle)
            if lift == 0.0:
                return u
            a_I = R_IT @ a
            a_perp = a_I - u * float(a_I @ u)
            mag = math.sqrt(float(a_perp @ a_perp))
            if mag < 1e-9:
                return u
            tilt = min(mag / abs(lift), p.aero_max_tilt)
            n = a_perp / mag * math.copysign(1.0, lift)
            return math.cos(tilt) * u + math.sin(tilt) * n
        if mode == "convex":  # the planned thrust, else (no plan, a failed solve) braking
            planned = None if self.plan is None else self.plan.thrust_T(t)
            left = math.inf if self.plan is None else self.plan.t0 + self.plan.plan.t_f - t
            last = left < p.convex_freeze and p.convex_final == "braking"
            if planned is None or last:  # no plan, or the last seconds on the braking law:
                if left >= p.convex_freeze:  # the braking law's closed loop to the gate
                    self.fallback_frames += 1
                # (slower than the gate's descent, or climbing: the terminal law's descent at
                # the gate's speed, where the braking law would hold the vehicle up)
                law = "terminal" if float(v_T[2]) < p.gate_speed else "landing"
                thrust_T = self._landing_thrust(t, nav, vehicle, law, r_T, v_T)
            else:  # the plan, and a PD on the planned state between solves
                wn = p.convex_tracking_bandwidth
                fix = np.zeros(3)  # (the PD's acceleration, m/s^2)
                if wn > 0.0:
                    ref = self.plan.state_T(t)
                    dr, dv = ref[0] - r_T, ref[1] - v_T  # (the plan's CoM, as r_T)
                    fix = wn * wn * dr + 2.0 * wn * dv
                up = max(-float(planned[2]) - nav.mass * float(fix[2]), 0.0)
                per_rad = up / nav.mass + self._lift_per_rad(nav, vehicle)
                if p.convex_lift:  # the plan's tilt is the body's (its lift planned), the PD's
                    tan_h = -planned[:2] / min(float(planned[2]), -1.0)  # tilt added to it
                    tan_h = tan_h + fix[:2] * per_rad / (per_rad * per_rad + LIFT_EPS * LIFT_EPS)
                    thrust_T = self._leaned(nav, vehicle, tan_h, up, p.landing_max_tilt)
                else:  # its horizontal acceleration, the body's lift counted as braking does
                    a_h = planned[:2] / nav.mass + fix[:2]
                    thrust_T = self._tilted(nav, vehicle, a_h, up, per_rad, p.landing_max_tilt)
            mag = math.sqrt(float(thrust_T @ thrust_T))
            if out is not None:
                out["thrust"] = mag
            return R_IT @ (thrust_T / mag) if mag > 0.0 else R_IT @ UP_T
        if mode in ("landing", "terminal"):
            thrust_T = self._landing_thrust(t, nav, vehicle, mode, r_T, v_T)
            mag = math.sqrt(float(thrust_T @ thrust_T))
            if out is not None:
                out["thrust"] = mag
            return R_IT @ (thrust_T / mag) if mag > 0.0 else R_IT @ UP_T
        raise ValueError(f"unknown guidance mode {mode!r}")

    def _retrograde(self, nav, R_IT) -> np.ndarray:
        v_air_I = nav.R_IB @ nav.v_air_B
        s = math.sqrt(float(v_air_I @ v_air_I))
        return -v_air_I / s if s > 1.0 else R_IT @ UP_T

    def _lift_per_rad(self, nav, vehicle) -> float:
        """Lift acceleration (m/s^2 per rad) of the body tilted from retrograde towards its
        nose (negative: towards its base), from the active table at the current Mach."""
        db = vehicle.aero
        if db is None:
            return 0.0
        return lift_slope(db, nav.mach) * nav.q_dyn * db.reference_area / nav.mass

    def _landing_thrust(self, t, nav, vehicle, mode, r_T, v_T) -> np.ndarray:
        """Thrust vector (N, T axes) of the landing or terminal law.

        The horizontal command a_h is met by tilting the thrust; in the dense air of the landing
        burn the body's own lift (towards its base, :meth:`_lift_per_rad`) acts against the
        thrust's lateral component and is counted: the tilt per m/s^2 is 1 / P with
        P = T/m + lift per rad, regularised (P / (P^2 + LIFT_EPS^2)) where thrust and lift
        cancel, so its sign flips while the lift dominates. (Adding the lift of the flight path's
        own angle from the vertical as a feed-forward made the dispersed landings worse: the
        lift is far from linear at the burn's first angles of attack.)"""
        p = self.params
        m, g = nav.mass, self.site.g
        if mode == "landing":
            height, speed, k, _, _, _ = self._braking(t, nav, vehicle, self.phase)
            b = landing.braking_deceleration(speed, p.gate_speed, max(height, 0.05), k)
            t_go = landing.stop_time(speed, p.gate_speed, b, k)
            # the energy-optimal transfer brakes hardest at its end: aimed divert_lead before
            # the gate, so the vehicle is upright again when it gets there; its gains grow as
            # 1 / t_go^2 and are held from divert_min_time on (a PD on the pad)
            t_h = max(t_go - p.divert_lead, p.divert_min_time)
            a_h = np.asarray(landing.zem_zev(r_T[:2], v_T[:2], (0.0, 0.0), (0.0, 0.0), t_h))
            up = max(m * (b + g), 0.0)
            tilt_max = p.landing_max_tilt
            lift = self._lift_per_rad(nav, vehicle)
            per_rad = up / m + lift
        else:
            v_up = -float(v_T[2])
            up = max(m * (g + 2.0 * (-p.gate_speed - v_up)), 0.0)
            wn = p.terminal_bandwidth  # critically damped PD on the pad
            a_h = -2.0 * wn * v_T[:2] - wn * wn * r_T[:2]
            # the tilt allowed shrinks with the height: gate_max_tilt at the gate,
            # terminal_max_tilt at touchdown
            h = self.lowest_point_height(nav, r_T, vehicle)
            f = min(max(h / p.gate_height, 0.0), 1.0) if p.gate_height > 0.0 else 0.0
            tilt_max = p.terminal_max_tilt + f * max(p.gate_max_tilt - p.terminal_max_tilt, 0.0)
            per_rad = up / m
        return self._tilted(nav, vehicle, a_h, up, per_rad, tilt_max)

    def _tilted(self, nav, vehicle, a_h, up: float, per_rad: float, tilt_max: float):
        """Thrust (N, T axes) of vertical component ``up`` (N) tilted for the horizontal
        acceleration ``a_h`` (m/s^2, north-east): ``per_rad`` the horizontal acceleration per
        radian of tilt (thrust over mass, plus the body's lift), tilt within ``tilt_max``, the
        full thrust of the phase's engines not exceeded (braking first)."""
        n = math.hypot(a_h[0], a_h[1])
        if n < 1e-9:
            return np.array((0.0, 0.0, -up))
        # regularised inverse: no tilt where thrust and lift cancel (and the sign turns)
        signed = n * per_rad / (per_rad * per_rad + LIFT_EPS * LIFT_EPS)
        tilt = min(abs(signed), tilt_max)
        return self._leaned(nav, vehicle, a_h / n * math.copysign(math.tan(tilt), signed), up,
                            tilt_max)  # fmt: skip

    def _leaned(self, nav, vehicle, tan_h, up: float, tilt_max: float):
        """Thrust (N, T axes) of vertical component ``up`` (N) leaning by ``tan_h`` (the tilt's
        tangent towards north and east), within ``tilt_max``, the full thrust of the phase's
        engines not exceeded (braking first)."""
        n = math.hypot(tan_h[0], tan_h[1])
        if n < 1e-12:
            return np.array((0.0, 0.0, -up))
        d = np.asarray(tan_h[:2], float) / n
        s = min(n, math.tan(tilt_max)) * up
        full = self._available_thrust(vehicle, nav, self.phase)
        if s * s + up * up > full * full:  # braking first: the tilt takes what thrust is left
            s = math.sqrt(max(full * full - up * up, 0.0))
        return np.array((d[0] * s, d[1] * s, -up))

    def __call__(self, t: float, nav, vehicle):
        phase = self.phase
        mode = phase.guidance if phase is not None else "profile"
        base = self.profile(t, nav, vehicle) if mode == "profile" else None
        lay = vehicle.layout
        if self._names is None or self._names[0] is not lay:
            self._names = (lay, [e.name for e in lay.engines])
        names = self._names[1]
        use = None if phase is None or phase.engines is None else set(phase.engines)
        out: dict = {}
        u_I = self._direction(t, nav, vehicle, out)
        if mode == "profile":
            throttle = np.asarray(base.throttle, float).copy()
        else:
            level = phase.throttle if phase.throttle is not None else 0.0
            if "thrust" in out:
                level = out["thrust"] / max(self._available_thrust(vehicle, nav, phase), 1.0)
            throttle = np.full(vehicle.ne, level)
        for k, name in enumerate(names):
            if use is not None and name not in use:
                throttle[k] = 0.0
        self._count_ignitions(throttle, names, nav)
        if mode == "profile":
            return Reference(throttle, base.attitude, base.rate)
        if mode == "hold" or u_I is None:
            R_GB = self._hold_R_GB
        else:
            R_IB_cmd = _rotation_between(nav.R_IB[:, 0], u_I) @ nav.R_IB
            R_GB = self.R_GI(t, vehicle) @ R_IB_cmd
        return Reference(throttle, (0.0, 0.0, 0.0), np.zeros(3), R_GB)

    def _count_ignitions(self, throttle, names, nav) -> None:
        """Ignitions per engine after lift-off; beyond ``max_ignitions`` an engine stays off."""
        limit = self.params.max_ignitions
        level, alive = throttle.tolist(), nav.engine_on.tolist()  # floats: no numpy scalars
        for k, name in enumerate(names):
            on = level[k] > 0.0 and alive[k]
            was = self._lit.get(name, None)
            if on and was is False:
                if limit and self.ignitions.get(name, 0) >= limit:
                    throttle[k] = 0.0
                    self.refused[name] = self.refused.get(name, 0) + 1
                    continue
                self.ignitions[name] = self.ignitions.get(name, 0) + 1
            self._lit[name] = on
