"""Guidance, navigation and control (paper sections 2.1 and 5.1, Figs. 20-21).

Attitude reference frame G (fixed to the planet at the pad): x_G up, z_G = -downrange (launch
azimuth from north), y_G = x_G x ... completing the frame, so the vehicle standing on the pad has
B = G and pitching over towards downrange is a positive rotation about y_G. Attitude is reported
as Euler angles (3-2-1) of B relative to G, with the *pitch angle* given as the elevation of the
vehicle axis above the launch horizontal, 90 deg - tilt (90 deg on the pad), as launch-vehicle
pitch programmes are written; yaw and roll are zero on the nominal trajectory.

* Guidance: open-loop tables against time (throttle, pitch, yaw, roll), linearly interpolated.
* Navigation: the flight software's navigation task (r2m2_pin.estimation: strapdown INS and
  error-state EKF on the IMU, GNSS and altimeter), or the named truth sensor ("perfect"), or
  its older design-work variants (a strapdown gyro integrated from the true initial attitude,
  constant NED position and velocity errors, :class:`NavigationBias`).
* Control: PD with dynamic inversion, M = I_hat (kp e - kd w_err) + w x I_hat w, with I_hat scaled
  linearly with mass between the full and empty inertia (paper Fig. 21), at the controller rate.
* Allocation: TVC first (equal deflection on all gimballed engines for pitch and yaw, or a
  weighted pseudo-inverse over all gimbals including roll), clipped to the gimbal limits; fins
  null their local angle of attack (or share the moment); RCS on/off (the thruster set of least
  moment or angular-acceleration error, r2m2_pin.gnc.allocation.rcs_select, per-axis deadband
  and hysteresis) for what TVC cannot deliver - roll with equal TVC,
  and everything once TVC effectiveness vanishes (low throttle, after cut-off).

A user can replace any of the three with a callable: ``Gnc(guidance=..., controller=...,
allocator=...)`` - see the signatures of :class:`ProfileGuidance`, :class:`PdInversion` and
:class:`Allocator`.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field, replace

import numpy as np

from ..dynamics import Commands
from ..environment.frames import R_EN, R_IE, euler321_to_R
from ..errors import SpecError, closest
from ..fsw.messages import MomentCommand, Reference, attitude_G  # noqa: F401 - re-exported
from .allocation import FINS as FIN_MODES
from .allocation import TVC as TVC_MODES
from .allocation import fins_and_tvc, rcs_select
from .control import pd_moment, scheduled_gains
from .filters import RateFilter, design
from .profiles import guidance_attitude, reference_values
from .profiles import pack as profiles_pack

# ---------------------------------------------------------------------------- frames


def launch_frame(lat: float, lon: float, azimuth: float) -> np.ndarray:
    """R_EG: guidance frame G (x up, y = up x downrange, z = -downrange) -> PCPF."""
    R = R_EN(lat, lon)
    north, east, down = R[:, 0], R[:, 1], R[:, 2]
    up = -down
    downrange = math.cos(azimuth) * north + math.sin(azimuth) * east
    y = np.cross(up, downrange)
    return np.column_stack([up, y, -downrange])


def R_GB_from(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R_GB = Rz(yaw) Ry(pi/2 - pitch) Rx(roll): pitch is the elevation above the horizontal."""
    return euler321_to_R(yaw, math.pi / 2 - pitch, roll)


# ---------------------------------------------------------------------------- guidance
@dataclass(frozen=True)
class Profile:
    """Piecewise-linear table, held constant beyond its ends."""

    time: tuple[float, ...]
    value: tuple[float, ...]

    def __call__(self, t: float) -> float:
        times, values = self.time, self.value
        if t <= times[0]:
            return values[0]
        if t >= times[-1]:
            return values[-1]
        k = bisect_right(times, t) - 1
        t0, t1 = times[k], times[k + 1]
        if t1 == t0:
            return values[k + 1]
        return values[k] + (t - t0) / (t1 - t0) * (values[k + 1] - values[k])


@dataclass
class ProfileGuidance:
    """Open-loop profiles (paper Fig. 20): ``guidance(t, nav, vehicle) -> Reference``."""

    throttle: Profile | None
    throttle_engines: dict[int, Profile]
    pitch: Profile
    yaw: Profile
    roll: Profile

    def _packed(self, ne: int) -> tuple:
        """The profiles as one table (r2m2_pin.gnc.profiles.pack): roll, pitch, yaw, the common
        throttle, the engines' own; each engine's throttle profile index (-1: full)."""
        key = (self.roll, self.pitch, self.yaw, self.throttle)
        for k, prof in self.throttle_engines.items():
            key += (k, prof)
        memo = getattr(self, "_memo", None)
        if (memo is None or len(memo[0]) != len(key) or memo[4].size != ne
                or any(a is not b and a != b for a, b in zip(memo[0], key))):  # fmt: skip
            profiles = [self.roll, self.pitch, self.yaw]
            common = -1
            if self.throttle is not None:
                common = len(profiles)
                profiles.append(self.throttle)
            engine = np.full(ne, common, np.int64)
            for k, prof in self.throttle_engines.items():
                engine[k] = len(profiles)
                profiles.append(prof)
            memo = (key, *profiles_pack(profiles), engine)
            self._memo = memo
        return memo

    def __call__(self, t: float, nav, vehicle) -> Reference:
        _, times, values, offsets, engine = self._packed(vehicle.ne)
        throttle, out = np.empty(vehicle.ne), np.empty(6)
        # the rate feed-forward of the pitch programme, G axes: the tilt turns about +y_G, so
        # the rate is -d(pitch)/dt (central difference of the piecewise-linear table)
        reference_values(times, values, offsets, engine, float(t), 0.05, throttle, out)
        return Reference(throttle, (float(out[0]), float(out[1]), float(out[2])), out[3:6])


# ---------------------------------------------------------------------------- navigation
@dataclass
class GyroNavigation:
    """Strapdown attitude from a gyro with white noise (rad/s/sqrt(Hz)) and a constant bias
    (rad/s, drawn once per axis from N(0, bias^2)); seeded, so a run is reproducible."""

    noise: float
    bias_sigma: float
    seed: int = 0
    _R: np.ndarray | None = None
    _t: float | None = None
    _bias: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self._rng = np.random.default_rng(self.seed)
        self._bias = (
            self._rng.normal(0.0, self.bias_sigma, 3) if self.bias_sigma > 0 else np.zeros(3)
        )

    def __call__(self, nav):
        """Replace the true attitude and rate of ``nav`` by the estimate."""
        if self._R is None:
            self._R, self._t = nav.R_IB.copy(), nav.t
            return nav
        dt = nav.t - self._t
        omega = nav.omega_B + self._bias
        if dt > 0:
            omega = omega + self._rng.normal(0.0, self.noise / math.sqrt(dt), 3)
            angle = np.linalg.norm(omega) * dt
            if angle > 0:
                axis = omega / np.linalg.norm(omega)
                K = np.array(
                    [[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]]
                )
                self._R = self._R @ (
                    np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
                )
        self._t = nav.t
        nav.R_IB = self._R.copy()
        nav.omega_B = omega
        return nav


@dataclass
class NavigationBias:
    """Constant errors of the navigated CoM position (m) and planet-relative velocity (m/s),
    given in the local north-east-down frame N of the current position: the residual biases of
    a GNSS-aided inertial solution. The geodetic position, N-frame velocity and air-relative
    velocity follow (first order in the error: the errors are metres on a planet's radius);
    dynamic pressure and Mach stay the air-data system's. ``planet`` the plant's planet."""

    position_N: np.ndarray
    velocity_N: np.ndarray
    planet: object

    def __call__(self, nav):
        """A copy of ``nav`` with the errors applied (``nav`` is left as it is)."""
        R_IN = R_IE(self.planet, nav.t) @ R_EN(nav.lat, nav.lon)
        dr_I = R_IN @ self.position_N
        dv_I = R_IN @ self.velocity_N
        n, e, d = self.position_N
        radius = self.planet.radius_equatorial + nav.alt
        return replace(
            nav,
            r_I=nav.r_I + dr_I,
            v_I=nav.v_I + dv_I,
            lat=nav.lat + n / radius,
            lon=nav.lon + e / (radius * max(math.cos(nav.lat), 1e-6)),
            alt=nav.alt - d,
            v_rel_N=nav.v_rel_N + self.velocity_N,
            v_air_B=nav.v_air_B + nav.R_IB.T @ dv_I,
        )


# ---------------------------------------------------------------------------- control
@dataclass
class PdInversion:
    """PD + dynamic inversion (paper Fig. 21): ``controller(t, nav, ref, R_GB) -> (M_cmd_B,
    attitude error rotation vector, body axes)``.

    alpha_des = kd (clip(kp/kd e, +-max_rate) + w_ref - w_rel): a PD law kp e - kd w_err whose
    error-driven rate is saturated; w_ref is the guidance rate and w_rel the body rate relative
    to G (which turns with the planet). M = I_hat alpha_des + w x I_hat w. With
    ``slew_acceleration`` a (rad/s^2, set by a mission phase) the error-driven rate is also held
    to sqrt(2 a |e|), the rate from which a deceleration a stops the rotation at the target.
    """

    kp: np.ndarray
    kd: np.ndarray
    inertia_full: np.ndarray  # diag, kg m^2
    inertia_empty: np.ndarray
    mass_full: float
    mass_empty: float
    max_rate: float = 0.2
    schedule: tuple | None = None  # (times (n,), kp (n, 3), kd (n, 3)): gains against time
    override: tuple | None = None  # (kp, kd) set by a mission phase
    nav_inertia: bool = False  # the navigated inertia (a mission that drops stages) or the table
    slew_acceleration: float | None = None  # rad/s^2: braking-limited slews (a mission phase)

    def gains(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(kp, kd) at flight time t: a mission phase's gains, else the schedule interpolated
        linearly, else the constants."""
        if self.override is not None:
            return self.override
        if self.schedule is None:
            return self.kp, self.kd
        times, kp, kd = self.schedule
        kp_t, kd_t = np.empty(kp.shape[1]), np.empty(kd.shape[1])
        scheduled_gains(times, kp, kd, float(t), kp_t, kd_t)
        return kp_t, kd_t

    def inertia(self, mass: float) -> np.ndarray:
        """Diagonal inertia estimate, linear in mass between the empty and full vehicle."""
        span = max(self.mass_full - self.mass_empty, 1e-9)
        w = min(max((mass - self.mass_empty) / span, 0.0), 1.0)
        return self.inertia_empty + w * (self.inertia_full - self.inertia_empty)

    def _gain_table(self) -> tuple:
        """(times, kp rows, kd rows) the law interpolates: a mission phase's gains or the
        constants as a one-row table, else the schedule (rebuilt when the gains change)."""
        source = self.override if self.override is not None else self.schedule
        if source is None:
            source = (self.kp, self.kd)
        key = (source, self.inertia_full, self.inertia_empty, self.mass_full, self.mass_empty)
        memo = getattr(self, "_table_memo", None)
        if memo is None or any(a is not b for a, b in zip(memo[0], key)):
            if len(source) == 3:
                table = tuple(np.ascontiguousarray(a, float) for a in source)
            else:
                kp, kd = (np.asarray(g, float).reshape(1, 3) for g in source)
                table = (np.zeros(1), kp, kd)
            span = max(self.mass_full - self.mass_empty, 1e-9)
            empty = np.asarray(self.inertia_empty, float)
            d = np.asarray(self.inertia_full, float) - empty
            memo = (key, table, span, empty, d, np.zeros(3))
            self._table_memo = memo
        return memo

    def __call__(self, t: float, nav, ref: Reference, R_GB: np.ndarray):
        R_cmd = ref.R_GB if ref.R_GB is not None else R_GB_from(*ref.attitude)
        _, (times, kp, kd), span, empty, d_inertia, zero = self._gain_table()
        if self.nav_inertia:
            inertia0, d_inertia, w = np.diag(nav.inertia_C_B).copy(), zero, 0.0
        else:
            inertia0, w = empty, min(max((nav.mass - self.mass_empty) / span, 0.0), 1.0)
        slew = self.slew_acceleration if self.slew_acceleration is not None else 0.0
        M, err = np.empty(3), np.empty(3)
        pd_moment(
            np.ascontiguousarray(R_GB), np.ascontiguousarray(R_cmd), np.asarray(ref.rate, float),
            nav.omega_B, nav.omega_planet_B, times, kp, kd, float(t), float(self.max_rate),
            float(slew), inertia0, d_inertia, w, M, err,
        )  # fmt: skip
        return M, err


# ---------------------------------------------------------------------------- allocation
@dataclass
class Allocator:
    """``allocator(t, nav, M_cmd_B, vehicle, throttle) -> (gimbal, fins, rcs)``; ``vehicle``
    the nominal :class:`~r2m2_pin.fsw.vehicle.VehicleData`."""

    tvc: str = "equal"
    fins: str = "null_alpha"
    rcs_deadband: float = 500.0
    rcs_hysteresis: float = 200.0
    tvc_min_effectiveness: float = 0.05
    rcs_enabled: bool = True
    rcs_fit: str = "moment"
    _axis_active: np.ndarray = field(default_factory=lambda: np.zeros(3, bool))
    _unit: np.ndarray = field(default_factory=lambda: np.ones(3))

    def _tables(self, vehicle) -> dict:
        """Geometry arrays of the nominal vehicle, computed once per vehicle data (a separation
        publishes new data)."""
        if getattr(self, "_vehicle_id", None) != id(vehicle):
            lay = vehicle.layout
            g = vehicle.gimballed_index
            self._geo = {
                "pivot": np.array([lay.engines[k].pivot_A for k in g]).reshape(-1, 3),
                "tmax": np.array([lay.engines[k].thrust_max for k in g]),
                "hinge_cp": np.array([f.hinge_A + f.R_A_F @ f.cp_F for f in lay.fins]).reshape(
                    -1, 3
                ),
                "R_AF": np.array([f.R_A_F for f in lay.fins]).reshape(-1, 3, 3),
                "rcs_pos": np.array([t.position_A for t in lay.thrusters]).reshape(-1, 3),
                "rcs_force": np.array(
                    [-t.R_A_T[:, 2] * t.thrust_max for t in lay.thrusters]
                ).reshape(-1, 3),
            }
            geo = self._geo
            geo["rcs_moment0"] = np.cross(geo["rcs_pos"], geo["rcs_force"]) if vehicle.nr else None
            geo["fin_z"] = np.ascontiguousarray(geo["R_AF"][:, :, 2])
            geo["fin_hz"] = np.cross(geo["hinge_cp"], geo["fin_z"]).T.reshape(3, -1)  # (3, nf)
            geo["fin_cn_area"] = np.array([f.cn_max * f.area for f in lay.fins], float)
            ng = vehicle.ng
            geo["fin_limit"] = np.ascontiguousarray(vehicle.angle_max[ng:], float)
            geo["gimbal_limit"] = np.ascontiguousarray(vehicle.angle_max[:ng], float)
            geo["fin_hz"] = np.ascontiguousarray(geo["fin_hz"])
            self._vehicle_id = id(vehicle)
        return self._geo

    def __call__(self, t, nav, M_cmd, vehicle, throttle: np.ndarray):
        geo = self._tables(vehicle)
        ng = vehicle.ng
        com = nav.com_B
        fins, gimbal, achieved = np.empty(vehicle.nf), np.empty(ng), np.empty(3)
        fins_and_tvc(
            FIN_MODES.index(self.fins), TVC_MODES.index(self.tvc), float(nav.q_dyn), com,
            nav.omega_B - nav.omega_planet_B, nav.v_air_B, np.asarray(M_cmd, float),
            geo["hinge_cp"], geo["R_AF"], geo["fin_limit"], geo["fin_z"], geo["fin_hz"],
            geo["fin_cn_area"], np.asarray(throttle, float), vehicle.thrust_max,
            np.asarray(nav.engine_on, float), vehicle.gimballed_index, geo["pivot"], geo["tmax"],
            self.tvc_min_effectiveness, geo["gimbal_limit"], fins, gimbal, achieved,
        )  # fmt: skip
        rcs = np.zeros(vehicle.nr, bool)
        if vehicle.nr and self.rcs_enabled:  # per axis: on past the deadband, off below it
            residual = [m - a for m, a in zip(np.asarray(M_cmd, float).tolist(), achieved.tolist())]
            on, off = self.rcs_deadband, self.rcs_deadband - self.rcs_hysteresis
            was = self._axis_active.tolist()
            active = [abs(r) > on or (w and abs(r) > off) for r, w in zip(residual, was)]
            if active != was:
                self._axis_active = np.array(active)
            if any(active):
                demand = np.where(self._axis_active, residual, 0.0)
                f = geo["rcs_force"]
                A = (
                    geo["rcs_moment0"]
                    - np.column_stack(
                        [
                            com[1] * f[:, 2] - com[2] * f[:, 1],
                            com[2] * f[:, 0] - com[0] * f[:, 2],
                            com[0] * f[:, 1] - com[1] * f[:, 0],
                        ]
                    )
                ).T
                if self.rcs_fit == "acceleration":  # rows in rad/s^2: 1 / inertia
                    weight = 1.0 / np.maximum(np.diag(nav.inertia_C_B), 1e-9)
                else:
                    weight = self._unit
                s = np.empty(vehicle.nr)
                rcs_select(np.ascontiguousarray(A), demand, weight, s)
                rcs = s > 0.5
        return gimbal, fins, rcs


# ---------------------------------------------------------------------------- assembly
@dataclass
class Gnc:
    """The shipped flight software's parts: navigation models, guidance, control, allocation.

    The flight loop runs them as tasks (:mod:`r2m2_pin.fsw.shipped`), each reading messages;
    calling the object runs the whole chain at once on a navigation state (the linear
    analysis does, about a frozen point). ``vehicle`` arguments are the nominal
    :class:`~r2m2_pin.fsw.vehicle.VehicleData`, never the plant."""

    guidance: object
    controller: object
    allocator: object
    R_EG: np.ndarray
    navigation: object | None = None
    fins_default: str | None = None
    bias: NavigationBias | None = None
    rate_filter: RateFilter | None = None

    def sensed(self, nav):
        """What guidance sees of ``nav``: with the navigation's constant errors, if any."""
        return self.bias(nav) if self.bias is not None else nav

    def navigate(self, t: float, nav):
        """The navigation solution from the truth sensor's ``nav``: the gyro model, the
        constant errors, then the rate filter on the body rate."""
        if self.navigation is not None:
            nav = self.navigation(nav)
        nav = self.sensed(nav)
        if self.rate_filter is not None:
            nav = replace(nav, omega_B=self.rate_filter(t, nav.omega_B))
        return nav

    def control(self, t: float, nav, ref: Reference, vehicle) -> MomentCommand:
        """The attitude law on a guidance reference: the moment command and its telemetry."""
        planet = vehicle.planet
        theta = planet.rotation_angle0 + planet.rate * t
        R_GB, euler_G = np.empty((3, 3)), np.empty(3)
        guidance_attitude(self.R_EG, theta, nav.R_IB, R_GB, euler_G)
        M_cmd, err = self.controller(t, nav, ref, R_GB)
        throttle = np.minimum(np.maximum(ref.throttle, 0.0), 1.0)
        return MomentCommand(M_cmd, err, throttle, euler_G)

    def allocate(self, t: float, nav, moment: MomentCommand, vehicle) -> Commands:
        gimbal, fins, rcs = self.allocator(t, nav, moment.M_cmd_B, vehicle, moment.throttle)
        return Commands(moment.throttle, gimbal, fins, rcs)

    def moment_command(self, t: float, nav, vehicle):
        """(M_cmd_B N m, attitude error rad, reference, throttle) from navigation."""
        ref = self.guidance(t, nav, vehicle)
        m = self.control(t, nav, ref, vehicle)
        return m.M_cmd_B, m.attitude_error, ref, m.throttle

    def __call__(self, t: float, nav, vehicle) -> Commands:
        nav = self.navigate(t, nav)
        ref = self.guidance(t, nav, vehicle)
        return self.allocate(t, nav, self.control(t, nav, ref, vehicle), vehicle)

    # ------------------------------------------------------------------ mission phases
    def enter_guidance(self, phase, t: float, nav, vehicle) -> None:
        """A mission phase's guidance law."""
        if hasattr(self.guidance, "enter"):
            self.guidance.enter(phase, t, nav, vehicle)

    def enter_control(self, phase, t: float) -> None:
        """A mission phase's gains and slew limit."""
        if phase.kp is not None or phase.kd is not None:
            kp, kd = self.controller.gains(t)
            self.controller.override = (
                np.array(phase.kp) if phase.kp is not None else kp,
                np.array(phase.kd) if phase.kd is not None else kd,
            )
        else:
            self.controller.override = None
        if hasattr(self.controller, "slew_acceleration"):
            self.controller.slew_acceleration = phase.slew_acceleration

    def enter_allocation(self, phase) -> None:
        """A mission phase's fin allocation and RCS."""
        if self.fins_default is None:  # the scenario's allocation, for phases that set none
            self.fins_default = self.allocator.fins
        self.allocator.fins = phase.fins or self.fins_default
        self.allocator.rcs_enabled = phase.rcs

    def condition(self, kind: str, t: float, nav, vehicle, phase) -> float:
        """A guidance-based phase condition (see :mod:`r2m2_pin.phases`)."""
        return self.guidance.condition(kind, t, nav, vehicle, phase)


def _profile(spec, scale: float = 1.0) -> Profile | None:
    if spec is None:
        return None
    return Profile(tuple(spec.time), tuple(v * scale for v in spec.value))


def _schedule(spec, scenario, source: str):
    """(times, kp, kd) arrays of a gain schedule, checked; None without one."""
    if spec is None:
        return None
    given = scenario.controller.model_fields_set & {"kp", "kd"}
    if given:
        key = sorted(given)[0]
        raise SpecError(
            source,
            f"controller.{key}",
            list(getattr(scenario.controller, key)),
            "not used with controller.schedule: set the schedule's gains instead",
        )
    n = len(spec.time)
    if len(spec.kp) != n or len(spec.kd) != n:
        raise SpecError(
            source, "controller.schedule.kp", len(spec.kp), f"needs one row per time ({n})"
        )
    if any(b <= a for a, b in zip(spec.time, spec.time[1:])):
        raise SpecError(source, "controller.schedule.time", spec.time, "must increase strictly")
    return np.asarray(spec.time, float), np.asarray(spec.kp, float), np.asarray(spec.kd, float)


def _default_mission():
    from ..scenario import MissionSpec

    return MissionSpec()


def build_gnc(scenario, vehicle, source: str) -> Gnc:
    """GNC of a scenario (controller type "pd") on the nominal ``vehicle`` (VehicleData)."""
    g = scenario.guidance
    for name in ("throttle", "pitch", "yaw", "roll"):
        prof = getattr(g, name)
        if prof is not None and len(prof.time) != len(prof.value):
            raise SpecError(
                source,
                f"guidance.{name}.value",
                list(prof.value),
                f"needs {len(prof.time)} values, one per time",
            )
        if prof is not None and any(b < a for a, b in zip(prof.time, prof.time[1:])):
            raise SpecError(
                source, f"guidance.{name}.time", list(prof.time), "times must not decrease"
            )
    names = [e.name for e in vehicle.layout.engines]
    per_engine = {}
    for name, prof in g.throttle_engines.items():
        if name not in names:
            raise SpecError(
                source,
                f"guidance.throttle_engines.{name}",
                name,
                f"no such engine (have {closest(name, names)})",
            )
        per_engine[names.index(name)] = _profile(prof)
    zero = Profile((0.0,), (0.0,))
    guidance = ProfileGuidance(
        _profile(g.throttle),
        per_engine,
        _profile(g.pitch) or Profile((0.0,), (math.pi / 2,)),
        _profile(g.yaw) or zero,
        _profile(g.roll) or zero,
    )
    c = scenario.controller
    controller = PdInversion(
        np.array(c.kp),
        np.array(c.kd),
        np.array(c.inertia_full) if c.inertia_full else vehicle.inertia_full,
        np.array(c.inertia_empty) if c.inertia_empty else vehicle.inertia_empty,
        vehicle.mass_full,
        vehicle.mass_empty,
        c.max_rate,
        _schedule(c.schedule, scenario, source),
    )
    a = scenario.allocation
    allocator = Allocator(
        a.tvc, a.fins, a.rcs_deadband, a.rcs_hysteresis, a.tvc_min_effectiveness,
        rcs_fit=a.rcs_fit,
    )  # fmt: skip
    i = scenario.initial
    R_EG = launch_frame(i.latitude, i.longitude, g.azimuth)
    if scenario.phases:
        from .descent import MissionGuidance, Site

        m = scenario.mission or _default_mission()
        site = Site.of(
            vehicle.planet,
            i.latitude if m.target_latitude is None else m.target_latitude,
            i.longitude if m.target_longitude is None else m.target_longitude,
            i.altitude if m.target_altitude is None else m.target_altitude,
            g.azimuth,
        )
        guidance = MissionGuidance(guidance, m, site, R_EG)
        controller.nav_inertia = True  # the stack's inertia table ends at separation
    n = scenario.navigation
    navigation = None
    if n.type == "imu":
        navigation = GyroNavigation(n.gyro_noise, n.gyro_bias, n.seed)
    bias = None
    if n.type == "ekf" and (any(n.position_error_N) or any(n.velocity_error_N)):
        key = "position_error_N" if any(n.position_error_N) else "velocity_error_N"
        raise SpecError(source, f"navigation.{key}", list(getattr(n, key)),
                        'constant errors are for navigation "perfect" or "imu"; "ekf" has its '
                        "sensors' errors")  # fmt: skip
    if any(n.position_error_N) or any(n.velocity_error_N):
        bias = NavigationBias(
            np.array(n.position_error_N, float),
            np.array(n.velocity_error_N, float),
            vehicle.planet,
        )
    rate_filter = None
    if c.gyro_filters:
        sections = []
        for k, f in enumerate(c.gyro_filters):
            try:
                sections.append(
                    design(f.type, f.frequency_hz, f.damping, f.depth,
                           scenario.integrator.controller_dt)
                )  # fmt: skip
            except ValueError as exc:
                raise SpecError(
                    source, f"controller.gyro_filters[{k}].frequency_hz", f.frequency_hz, str(exc)
                ) from None
        rate_filter = RateFilter(tuple(sections), scenario.integrator.controller_dt)
    _load_kernels()
    return Gnc(
        guidance, controller, allocator, R_EG, navigation, bias=bias,
        rate_filter=rate_filter,
    )  # fmt: skip


def _load_kernels() -> None:
    """Compile or load the control kernels now (at set-up), not inside the first flight."""
    z3, e = np.zeros(3), np.eye(3)
    guidance_attitude(e, 0.0, e, np.empty((3, 3)), np.empty(3))
    i4 = np.array([0, 2, 4, 6], np.int64)
    reference_values(np.zeros(6), np.zeros(6), i4, np.zeros(1, np.int64), 0.5, 0.05,
                     np.empty(1), np.empty(6))  # fmt: skip
    z1, o13 = np.zeros(1), np.ones((1, 3))
    pd_moment(e, e, z3, z3, z3, z1, o13, o13, 0.0, 0.2, 0.0, np.ones(3), z3, 0.0, np.empty(3),
              np.empty(3))  # fmt: skip
    scheduled_gains(np.zeros(2), np.zeros((2, 3)), np.zeros((2, 3)), 0.5, np.empty(3),
                    np.empty(3))  # fmt: skip
    i0, z0 = np.zeros(0, np.int64), np.zeros(0)
    fins_and_tvc(0, 0, 0.0, z3, z3, z3, z3, np.zeros((0, 3)), np.zeros((0, 3, 3)), z0,
                 np.zeros((0, 3)), np.zeros((3, 0)), z0, z0, z0, z0, i0, np.zeros((0, 3)), z0,
                 0.05, z0, z0, z0, np.empty(3))  # fmt: skip
