"""Scenario specification: everything about a run except the vehicle (R2M2's config, GNC, PLANT
and simulation structures, paper section 4.1), as TOML in ``vehicles/``.

A scenario names its vehicle spec; paths inside are relative to the scenario file. Any field can
be overridden from the CLI (``--set controller.kp_pitch=2.0``) or from Python
(``load_scenario(path, overrides={...})``), with the same validation: unknown keys are errors
that list the close matches.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field

from .errors import MISSING, SpecError, closest
from .vehicle.spec import (
    UNIT_SUFFIXES,
    NonNeg,
    Pos,
    Vec3,
    _Spec,
    load_spec_raw,
    parse_spec,
)

MAX_ITEMS = 1000  # events, gusts, mountings of one scenario
MAX_PROFILE_POINTS = 100_000  # points of one guidance profile
_PATH = re.compile(r"[A-Za-z_]\w*(\[\d+\])*(\.[A-Za-z_]\w*(\[\d+\])*)*")  # a.b[2].c
MAX_SAMPLES = 5_000_000  # recorded output samples of one run (t_end / output_dt)


def _within(low_deg: float, high_deg: float, what: str):
    """An angle (rad inside, degrees in messages) that must lie in [low, high] degrees."""

    def check(value: float) -> float:
        if not math.radians(low_deg) - 1e-12 <= value <= math.radians(high_deg) + 1e-12:
            raise ValueError(
                f"{what} must lie within [{low_deg:g}, {high_deg:g}] deg "
                f"(got {math.degrees(value):.6g} deg)"
            )
        return value

    return AfterValidator(check)


class PlanetSpec(_Spec):
    """The central body and its options; any of its constants may be set to match another
    reference exactly (SI: m^3/s^2, m, -, rad/s; unnormalised zonal coefficients)."""

    body: Literal["earth", "moon", "mars"] = "earth"
    shape: Literal["ellipsoid", "sphere"] = "ellipsoid"
    rotating: bool = True
    gravity: Literal["none", "point", "j2", "j2j3"] = "j2j3"
    gravity_gradient: bool = False
    gm: Pos | None = None
    radius_equatorial: Pos | None = None
    flattening: Annotated[float, Field(ge=0.0, lt=1.0)] | None = None
    rotation_rate: float | None = None
    j2: float | None = None
    j3: float | None = None


class AtmosphereSpec(_Spec):
    model: Literal["coesa1976", "vacuum"] = "coesa1976"


class GustSpec(_Spec):
    amplitude: float
    length: Pos
    start: float
    direction_N: Vec3 = (0.0, 1.0, 0.0)
    trigger: Literal["altitude", "time"] = "altitude"


class TurbulenceSpec(_Spec):
    sigma_horizontal: NonNeg
    sigma_vertical: NonNeg
    length_horizontal: Pos = 266.7
    length_vertical: Pos = 533.4
    altitude_max: Pos = 30000.0
    seed: int = 0


class WindSpec(_Spec):
    profile: str = "none"
    scale: float = 1.0
    direction: float = 0.0  # rad (``direction_deg`` in files)
    gusts: Annotated[list[GustSpec], Field(max_length=MAX_ITEMS)] = []
    turbulence: TurbulenceSpec | None = None


class AeroOptions(_Spec):
    """``table`` the coefficient database; ``drag_coefficient`` (constant C_D) or ``drag_mach``
    with ``drag_cd`` (C_D linear in Mach) a drag force exactly along -v_air at the CoM, on
    ``drag_area`` (default: the vehicle's reference area), alone or added to the table."""

    table: str = "none"
    drag_coefficient: Pos | None = None
    drag_mach: Annotated[list[NonNeg], Field(min_length=1, max_length=1000)] | None = None
    drag_cd: Annotated[list[NonNeg], Field(min_length=1, max_length=1000)] | None = None
    drag_area: Pos | None = None
    fins: bool = True
    cx_scale: float = 1.0
    cn_scale: float = 1.0


class InitialSpec(_Spec):
    latitude: Annotated[float, _within(-90.0, 90.0, "latitude")]  # rad (``latitude_deg``)
    longitude: Annotated[float, _within(-180.0, 180.0, "longitude")]
    altitude: float = 0.0
    velocity_N: Vec3 = (0.0, 0.0, 0.0)
    euler: Vec3 = (0.0, 0.0, 0.0)  # yaw, pitch, roll rad (``euler_deg``)
    omega: Vec3 = (0.0, 0.0, 0.0)  # rad/s (``omega_deg_s``)
    omega_relative_to: Literal["planet", "inertial"] = "planet"
    on_pad: bool = False
    attitude: Literal["euler", "launch_frame"] = "euler"  # launch_frame: body = guidance frame


class PropulsionSpec(_Spec):
    dynamics: Literal["none", "first_order", "transfer_function"] = "none"
    time_constant: Pos = 0.1
    numerator: Annotated[list[float], Field(max_length=12)] = [1.0]
    denominator: Annotated[list[float], Field(max_length=12)] = [1.0]
    min_throttle: Annotated[float, Field(ge=0.0, le=1.0)] = 0.0
    pressure_correction: bool = False


class RcsOptions(_Spec):
    valve_time_constant: NonNeg = 0.0


class ActuatorSpec(_Spec):
    gimbal_wn: Pos = 40.0
    gimbal_zeta: Pos = 0.8
    fin_wn: Pos = 30.0
    fin_zeta: Pos = 0.8


class VariableMassSpec(_Spec):
    inertia_rate: bool = True
    jet_damping: bool = True
    coriolis: bool = True


class IntegratorSpec(_Spec):
    """Fixed step ``dt`` (s; events are located and the state checked at its end), split into
    ``substeps`` RK4 steps of the dynamics (stiff passive joints: slosh, bending); controller
    and output periods, whole multiples of dt."""

    method: Literal["rk4", "adaptive"] = "rk4"
    rtol: Pos = 1e-9
    atol: Pos = 1e-9
    dt: Pos = 0.02
    substeps: Annotated[int, Field(ge=1, le=100)] = 1
    controller_dt: Pos = 0.02
    output_dt: Pos = 0.1


class EndSpec(_Spec):
    time: Pos
    ground_altitude: float | None = 0.0
    ground_detection: bool = True


class EventSpec(_Spec):
    time: NonNeg
    action: Literal[
        "engine_failure", "cutoff", "tvc_jam", "fin_jam", "rcs_stuck", "separate", "end"
    ]
    target: str = "all"
    value: float = 0.0
    continue_run: bool = False


class MountingSpec(_Spec):
    """Mounting error of one engine (gimbal) or fin: rotation (rpy rad, ``rotation_deg`` in
    files) and translation (m) of its mounting frame."""

    target: str
    rotation: Vec3 = (0.0, 0.0, 0.0)
    translation: Vec3 = (0.0, 0.0, 0.0)


class ProfileSpec(_Spec):
    """A reference profile: values at times, linearly interpolated, held beyond the ends."""

    time: Annotated[list[float], Field(min_length=1, max_length=MAX_PROFILE_POINTS)]
    value: Annotated[list[float], Field(min_length=1, max_length=MAX_PROFILE_POINTS)]


class GuidanceSpec(_Spec):
    """Open-loop reference profiles (paper Fig. 20): throttle (all engines, or per engine by
    name), yaw/pitch/roll in rad (``*_deg`` in files), relative to the launch-site frame."""

    azimuth: float = 1.5707963267948966  # launch azimuth from north, rad (``azimuth_deg``)
    throttle: ProfileSpec | None = None
    throttle_engines: dict[str, ProfileSpec] = {}
    pitch: ProfileSpec | None = None
    yaw: ProfileSpec | None = None
    roll: ProfileSpec | None = None


class GainScheduleSpec(_Spec):
    """Gains against flight time (s), linearly interpolated and held beyond the ends: one
    [roll, pitch, yaw] row of ``kp`` and ``kd`` per time."""

    time: Annotated[list[float], Field(min_length=1, max_length=MAX_PROFILE_POINTS)]
    kp: Annotated[list[Vec3], Field(min_length=1, max_length=MAX_PROFILE_POINTS)]
    kd: Annotated[list[Vec3], Field(min_length=1, max_length=MAX_PROFILE_POINTS)]


class GyroFilterSpec(_Spec):
    """A second-order filter on the sensed body rate (r2m2_pin.gnc.filters): ``lowpass`` or
    ``notch`` at ``frequency_hz`` with ``damping``; a notch's gain at its centre is ``depth``."""

    type: Literal["lowpass", "notch"]
    frequency_hz: Pos
    damping: Pos = 0.7
    depth: Annotated[float, Field(ge=0.0, le=1.0)] = 0.1


class ControllerSpec(_Spec):
    """``open_loop``: constant throttle, no control. ``pd``: PD with dynamic inversion, gains
    ``kp``, ``kd`` or a ``schedule`` of them along the flight."""

    type: Literal["open_loop", "pd"] = "open_loop"
    throttle: Annotated[float, Field(ge=0.0, le=1.0)] = 1.0
    kp: Vec3 = (1.0, 1.0, 1.0)  # roll, pitch, yaw: rad/s^2 per rad
    kd: Vec3 = (1.4, 1.4, 1.4)  # rad/s^2 per rad/s
    schedule: GainScheduleSpec | None = None
    inertia_full: Vec3 | None = None  # kg m^2 at lift-off mass (None: from the model)
    inertia_empty: Vec3 | None = None
    max_rate: Pos = 0.2  # rad/s, saturation of the rate command
    gyro_filters: list[GyroFilterSpec] = []  # in series on the sensed rate, at controller_dt


class AllocationSpec(_Spec):
    tvc: Literal["equal", "weighted"] = "equal"
    fins: Literal["null_alpha", "share", "moment", "locked"] = "null_alpha"
    rcs_deadband: NonNeg = 500.0  # N m of unmet moment before the RCS fires
    rcs_hysteresis: NonNeg = 200.0
    tvc_min_effectiveness: NonNeg = 0.05  # fraction of full-thrust control moment
    # RCS selection: least-squares fit of the moment (N m) or of the angular acceleration
    # (each axis weighted by 1 / its inertia, so a slender stage's small roll inertia counts)
    rcs_fit: Literal["moment", "acceleration"] = "moment"


class NavigationSpec(_Spec):
    """``type`` "perfect" (the truth sensor), "imu" (the truth with a gyro-only attitude and
    constant errors) or "ekf" (strapdown INS + error-state EKF on the ``[sensors]``). For "ekf":
    the pad alignment's 1-sigma errors per axis (position m, velocity m/s, attitude rad, as
    ``initial_sigma_att_deg``), the innovation gate's chi-square probability, and a factor on
    the filter's process noise; ``mass_correction_time`` (s, 0: off) blends the bookkept mass
    towards the one the measured axial acceleration gives with the nominal thrust. ``seed``
    draws every sensor error of the run."""

    type: Literal["perfect", "imu", "ekf"] = "perfect"
    gyro_noise: NonNeg = 0.0  # rad/s/sqrt(Hz)
    gyro_bias: NonNeg = 0.0  # rad/s (1-sigma, drawn once)
    seed: int = 0
    position_error_N: Vec3 = (0.0, 0.0, 0.0)  # m, local NED (constant)
    velocity_error_N: Vec3 = (0.0, 0.0, 0.0)  # m/s, local NED (constant)
    initial_sigma_r: NonNeg = 0.5
    initial_sigma_v: NonNeg = 0.01
    initial_sigma_att: NonNeg = math.radians(0.05)
    gate_probability: Annotated[float, Field(gt=0.5, lt=1.0)] = 0.9999
    process_inflation: Pos = 1.0
    mass_correction_time: NonNeg = 0.0


class ImuSpec(_Spec):
    """The IMU: a ``preset`` ("tactical", "navigation", "ideal") and any figure replaced, in
    datasheet units (1-sigma): gyro bias and instability deg/h, ARW deg/sqrt(h), scale ppm,
    misalignment mrad, quantum microrad, range rad/s (``gyro_range_deg_s``); accelerometer bias
    and instability mg, VRW m/s/sqrt(h), scale ppm, misalignment mrad, quantum mm/s, range g;
    correlation times s. ``station`` (m, assembly frame), ``rate_hz`` its sample rate."""

    preset: Literal["tactical", "navigation", "ideal"] = "tactical"
    station: Vec3 = (0.0, 0.0, 0.0)
    rate_hz: Annotated[float, Field(gt=0.0, le=100000.0)] = 200.0
    gyro_bias_deg_h: NonNeg | None = None
    gyro_instability_deg_h: NonNeg | None = None
    gyro_tau: Pos | None = None
    arw_deg_rth: NonNeg | None = None
    gyro_scale_ppm: NonNeg | None = None
    gyro_misalignment_mrad: NonNeg | None = None
    gyro_quantum_urad: NonNeg | None = None
    gyro_range: Pos | None = None
    accel_bias_mg: NonNeg | None = None
    accel_instability_mg: NonNeg | None = None
    accel_tau: Pos | None = None
    vrw_m_s_rth: NonNeg | None = None
    accel_scale_ppm: NonNeg | None = None
    accel_misalignment_mrad: NonNeg | None = None
    accel_quantum_mm_s: NonNeg | None = None
    accel_range_g: Pos | None = None


class OutageSpec(_Spec):
    """No GNSS fix for ``start`` <= t < ``end`` (s), or while the antenna's altitude lies in
    [``altitude_low``, ``altitude_high``) (m); give one pair (either end may be left open)."""

    start: NonNeg | None = None
    end: NonNeg | None = None
    altitude_low: float | None = None
    altitude_high: float | None = None


class GnssSpec(_Spec):
    """GNSS receiver: ``antenna`` (m, assembly frame), rate, 1-sigma white noise per north,
    east, down axis (m, m/s), latency (s) and outages."""

    antenna: Vec3 = (0.0, 0.0, 0.0)
    rate_hz: Annotated[float, Field(gt=0.0, le=1000.0)] = 10.0
    sigma_r_N: Vec3 = (1.5, 1.5, 3.0)
    sigma_v_N: Vec3 = (0.05, 0.05, 0.1)
    latency: NonNeg = 0.1
    outages: Annotated[list[OutageSpec], Field(max_length=MAX_ITEMS)] = []


class AltimeterSpec(_Spec):
    """Radar altimeter: ``station`` (m) and ``boresight`` (assembly frame; default aft along
    the vehicle axis), rate, noise sigma0 + sigma_rel x range (m), maximum range (m) and beam
    incidence (rad, ``incidence_max_deg``). It ranges to the ground plane of the mission's
    landing site (the pad without a mission)."""

    station: Vec3 = (0.0, 0.0, 0.0)
    boresight: Vec3 = (-1.0, 0.0, 0.0)
    rate_hz: Annotated[float, Field(gt=0.0, le=1000.0)] = 20.0
    sigma0: NonNeg = 0.3
    sigma_rel: NonNeg = 0.005
    range_max: Pos = 5000.0
    incidence_max: Annotated[float, _within(0.0, 89.0, "incidence_max")] = math.radians(30.0)


class SensorsSpec(_Spec):
    """The sensors navigation "ekf" flies on: an IMU (required), GNSS and an altimeter."""

    imu: ImuSpec | None = None
    gnss: GnssSpec | None = None
    altimeter: AltimeterSpec | None = None


class AbortSpec(_Spec):
    """Limits that end a run with status "aborted", checked at every output sample (none by
    default): attitude error norm (rad, ``attitude_error_deg``), body angular rate norm
    (rad/s, ``angular_rate_deg_s``), load factor |sensed specific force| / g0 (-), and
    dynamic pressure x total angle of attack (Pa rad, ``q_alpha_deg`` in Pa deg)."""

    attitude_error: Pos | None = None
    angular_rate: Pos | None = None
    load_factor: Pos | None = None
    q_alpha: Pos | None = None
    after_time: NonNeg = 0.0  # s; limits apply from this time on


CONDITIONS = (
    "time", "elapsed", "event",
    "altitude_below", "altitude_above", "speed_below", "speed_above",
    "vertical_speed_below", "vertical_speed_above", "q_dyn_below", "q_dyn_above",
    "mach_below", "propellant_below", "usable_propellant_below", "ignition_margin_below",
    "time_to_ignition_below",
    "impact_error_below", "attitude_error_below", "height_below", "convex_ignition_below",
)  # fmt: skip


class WhenSpec(_Spec):
    """Entry condition of a phase, exactly one of: ``time`` (s of flight), ``elapsed`` (s since
    the previous phase began), ``event`` (liftoff, separation, depletion, touchdown: the first
    foot contact), or a state crossing: CoM geodetic altitude (m), planet-relative speed
    (m/s), vertical speed (m/s, up), dynamic pressure (Pa), Mach, propellant left in all tanks
    (kg), usable propellant (kg the engines can still burn at their mixture ratios, above the
    residuals), the landing guidance's ignition margin (m) or time to ignition (s), the
    boostback guidance's predicted impact error along the launch azimuth (m, past the target),
    the attitude error (rad, ``_deg`` in files), or the height of the vehicle's lowest point
    (engine exits or deployed feet, upright) above the pad (m), or the time (s) to the convex
    planner's predicted ignition (the last moment a burn within ``convex_ignition_margin`` of
    full thrust still lands; on a phase flying guidance ``convex``)."""

    time: NonNeg | None = None
    elapsed: NonNeg | None = None
    event: Literal["liftoff", "separation", "depletion", "touchdown"] | None = None
    altitude_below: float | None = None
    altitude_above: float | None = None
    speed_below: NonNeg | None = None
    speed_above: NonNeg | None = None
    vertical_speed_below: float | None = None
    vertical_speed_above: float | None = None
    q_dyn_below: NonNeg | None = None
    q_dyn_above: NonNeg | None = None
    mach_below: NonNeg | None = None
    propellant_below: NonNeg | None = None
    usable_propellant_below: NonNeg | None = None
    ignition_margin_below: float | None = None
    time_to_ignition_below: float | None = None
    impact_error_below: float | None = None
    attitude_error_below: Pos | None = None
    height_below: float | None = None
    convex_ignition_below: float | None = None

    def condition(self) -> tuple[str, Any]:
        given = [(k, getattr(self, k)) for k in CONDITIONS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                f"needs exactly one condition (one of {', '.join(CONDITIONS)}), got "
                f"{', '.join(k for k, _ in given) or 'none'}"
            )
        return given[0]


GUIDANCE_MODES = (
    "profile", "hold", "vertical", "retrograde", "boostback", "aero_descent", "landing",
    "terminal", "convex",
)  # fmt: skip


class PhaseSpec(_Spec):
    """One mission phase: when it begins and what it sets. ``guidance`` the law (profile: the
    [guidance] tables; hold: the attitude at entry; vertical: upright; retrograde: engines
    first along the air-relative velocity; boostback: thrust against the predicted impact
    error; aero_descent: fin-steered lift towards the target; landing: the powered-descent law;
    terminal: constant vertical speed to touchdown); ``engines`` the engines that run (names,
    or "all"; the others are shut down); ``throttle`` for the burn phases (the landing laws set
    their own); ``kp``/``kd`` gains for the phase; ``slew_acceleration`` (rad/s^2, ``_deg_s2``
    in files) the angular deceleration the attitude loop may count on to stop a large rotation
    (its error-driven rate is held to sqrt(2 a |e|): a slew the RCS can brake); ``rcs`` on/off;
    ``fins`` the fin allocation (or "locked" at zero); ``aero_table`` the coefficient table
    from here on; ``separate`` the structures dropped on entry (the run goes on with the
    rest); ``legs = "deploy"`` starts the landing legs' deployment."""

    name: Annotated[str, Field(min_length=1, max_length=64)]
    when: WhenSpec | None = None
    guidance: Literal[GUIDANCE_MODES]  # type: ignore[valid-type]
    engines: Annotated[list[str], Field(max_length=64)] | Literal["all"] = "all"
    throttle: Annotated[float, Field(ge=0.0, le=1.0)] | None = None
    kp: Vec3 | None = None
    kd: Vec3 | None = None
    slew_acceleration: Pos | None = None
    rcs: bool = True
    fins: Literal["null_alpha", "share", "moment", "locked"] | None = None
    aero_table: str | None = None
    separate: str | None = None
    legs: Literal["deploy"] | None = None


class TouchdownLimits(_Spec):
    """Touchdown within these is "landed", otherwise "crashed" (SI; tilt in rad, ``_deg``)."""

    vertical_speed: Pos = 2.0
    horizontal_speed: Pos = 1.0
    tilt: Pos = 0.03490658503988659  # 2 deg
    angular_rate: Pos = 0.08726646259971647  # 5 deg/s
    miss_distance: Pos = 5.0


class MissionSpec(_Spec):
    """The return: landing site (geodetic, default the launch site), the touchdown points (the
    engine exits, or points given in the assembly frame, m), the limits, the return guidance
    parameters (SI, angles rad with ``_deg`` in files) and the engine relight budget."""

    target_latitude: Annotated[float, _within(-90.0, 90.0, "latitude")] | None = None
    target_longitude: Annotated[float, _within(-180.0, 180.0, "longitude")] | None = None
    target_altitude: float | None = None
    touchdown_points: Annotated[list[Vec3], Field(max_length=64)] = []
    touchdown: TouchdownLimits = TouchdownLimits()
    max_ignitions: Annotated[int, Field(ge=0, le=100)] = 0  # per engine after lift-off, 0: any
    boostback_elevation: Annotated[float, _within(-30.0, 60.0, "boostback elevation")] = (
        0.17453292519943295  # 10 deg
    )
    aero_max_tilt: Annotated[float, _within(0.0, 30.0, "aero_max_tilt")] = 0.13962634015954636
    divert_lead: NonNeg = 4.0  # s: the landing burn's horizontal transfer ends this long before
    # the gate, leaving the attitude loop the time to bring the vehicle upright
    divert_min_time: Pos = 6.0  # s: floor of the horizontal time to go (then a PD on the pad)
    landing_throttle: Annotated[float, Field(gt=0.0, le=1.0)] = 0.75
    landing_max_tilt: Annotated[float, _within(0.0, 45.0, "landing_max_tilt")] = 0.2617993877991494
    gate_height: NonNeg = 15.0  # m of the lowest point above the pad where the burn hands over
    gate_speed: Pos = 1.5  # m/s down at the gate and in the terminal descent
    terminal_max_tilt: Annotated[float, _within(0.0, 30.0, "terminal_max_tilt")] = (
        0.05235987755982988  # 3 deg at touchdown
    )
    terminal_bandwidth: Pos = 0.3  # rad/s: the terminal descent's horizontal PD
    ground_slope: Annotated[float, _within(0.0, 60.0, "ground_slope")] = 0.0  # rad: the pad's
    ground_slope_azimuth: float = 0.0  # rad from north: the direction the pad falls towards
    gate_max_tilt: Annotated[float, _within(0.0, 30.0, "gate_max_tilt")] = (
        0.08726646259971647  # 5 deg at the gate, down to terminal_max_tilt at touchdown
    )
    # the convex landing burn (guidance "convex", r2m2_pin.gnc.planner)
    convex_nodes: Annotated[int, Field(ge=3, le=400)] = 50
    convex_replan: Pos = 1.0  # s between solves
    convex_latency: NonNeg = 0.1  # s from the state a plan is solved on to its use
    convex_throttle_margin: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.1  # of full thrust
    convex_glide_slope: Annotated[float, _within(0.0, 89.0, "convex_glide_slope")] = (
        0.08726646259971647  # 5 deg above the horizontal, about the landing point
    )
    # the drag along the previous plan, that drag linearised in the velocity, or none
    convex_drag: Literal["previous", "linearised", "none"] = "previous"
    # the body's lift in the plan: linear in the thrust's tilt from the wind along the previous
    # plan (the plan's thrust direction is then the body's), or left to the tracking law
    convex_lift: bool = True
    # a failed re-plan: the closest reachable gate planned instead (True), or the braking law
    # flown until a re-plan succeeds (False)
    convex_replan_min_error: bool = False
    convex_tracking_bandwidth: NonNeg = 0.5  # rad/s: PD on the planned state between solves
    convex_max_tilt: Annotated[float, _within(0.0, 45.0, "convex_max_tilt")] = (
        0.17453292519943295  # 10 deg: the plan's thrust tilt, below what guidance may fly
    )
    # a re-plan's final time: the time left of the plan before it ("kept", searched about it
    # only when that is not feasible), or searched about it each time ("searched")
    convex_replan_time: Literal["kept", "searched"] = "kept"
    convex_freeze: NonNeg = 3.0  # s of plan left below which it is tracked, no longer re-solved
    # those last seconds: the last plan tracked to its end ("plan"), or the braking law's
    # closed loop to the gate ("braking")
    convex_final: Literal["plan", "braking"] = "braking"
    convex_divert: float = 0.0  # m: the target moved cross-range at ignition (+: right of track)
    convex_ignition_margin: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.15  # of full thrust


class OutputSpec(_Spec):
    csv: bool = True
    mat: bool = True
    plots: bool = True


class TaskSpec(_Spec):
    """One ``[[flight_software]]`` entry: the task ``name``; a shipped one (navigation,
    guidance, control, allocation) is re-rated, or replaced by ``class`` ("module:Class", built
    with ``parameters``); another name adds the user's task, after the task ``after`` (default:
    at the end). ``period`` (default integrator.controller_dt), ``offset`` and ``latency`` (s)."""

    name: Annotated[str, Field(min_length=1, max_length=100)]
    class_: str | None = Field(None, alias="class")
    parameters: dict[str, Any] = {}
    period: Pos | None = None
    offset: NonNeg = 0.0
    latency: NonNeg = 0.0
    after: str | None = None


class ScenarioSpec(_Spec):
    name: str
    description: str = ""
    vehicle: str
    planet: PlanetSpec = PlanetSpec()
    atmosphere: AtmosphereSpec = AtmosphereSpec()
    wind: WindSpec = WindSpec()
    aero: AeroOptions = AeroOptions()
    initial: InitialSpec
    propulsion: PropulsionSpec = PropulsionSpec()
    rcs: RcsOptions = RcsOptions()
    actuators: ActuatorSpec = ActuatorSpec()
    variable_mass: VariableMassSpec = VariableMassSpec()
    integrator: IntegratorSpec = IntegratorSpec()
    end: EndSpec
    events: Annotated[list[EventSpec], Field(max_length=MAX_ITEMS)] = []
    mounting: Annotated[list[MountingSpec], Field(max_length=MAX_ITEMS)] = []
    abort: AbortSpec = AbortSpec()
    guidance: GuidanceSpec = GuidanceSpec()
    controller: ControllerSpec = ControllerSpec()
    allocation: AllocationSpec = AllocationSpec()
    navigation: NavigationSpec = NavigationSpec()
    sensors: SensorsSpec = SensorsSpec()
    mission: MissionSpec | None = None
    phases: Annotated[list[PhaseSpec], Field(max_length=MAX_ITEMS)] = []
    flight_software: Annotated[list[TaskSpec], Field(max_length=100)] = []
    output: OutputSpec = OutputSpec()


# ---------------------------------------------------------------------------- overrides
def parse_override(text: str) -> tuple[str, Any]:
    """``a.b.c=value`` -> ("a.b.c", value), value parsed as TOML (bare words are strings)."""
    if "=" not in text:
        raise SpecError("--set", text, MISSING, "expected PATH=VALUE, e.g. controller.kp=[1,2,1]")
    path, raw = text.split("=", 1)
    path = path.strip()
    if not re.fullmatch(
        r"[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])*)*", path
    ):
        raise SpecError(
            "--set",
            path or "<empty path>",
            raw.strip(),
            "expected PATH=VALUE with a dotted field path, e.g. controller.kp=[1,2,1]",
        )
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return path, value


def apply_overrides(raw: dict, overrides: dict[str, Any], source: str = "--set") -> dict:
    """Set dotted paths in a raw mapping: [k] indexes a list, a bare word after a list of
    named tables picks the element with that name (``phases.landing_burn.kp[1]``); returns
    the same mapping."""
    for path, value in overrides.items():
        parts = [p for p in re.split(r"\.|\[(\d+)\]", path) if p]
        node: Any = raw
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            key: Any = int(part) if part.isdigit() else part
            if isinstance(node, list):
                if isinstance(key, str):  # a list of named tables: the element of that name
                    names = [e.get("name") for e in node if isinstance(e, dict)]
                    if key not in names:
                        raise SpecError(
                            source, path, value,
                            f"no element named {key!r} (have {closest(key, names)})",
                        )  # fmt: skip
                    key = names.index(key)
                elif key >= len(node):
                    raise SpecError(
                        source, path, value, f"no element [{key}] ({len(node)} in the list)"
                    )
                if last:
                    node[key] = copy.deepcopy(value)
                else:
                    node = node[key]
                continue
            if last:
                if isinstance(key, str):  # an SI key replaces a unit-suffixed one
                    for suffix in UNIT_SUFFIXES:
                        node.pop(key + suffix, None)
                node[key] = copy.deepcopy(value)  # later paths may edit inside it
            else:
                node = node.setdefault(key, {})
                if not isinstance(node, (dict, list)):
                    raise SpecError(source, path, value, f"'{part}' is not a table")
    return raw


def load_scenario(path: str | Path, overrides: dict[str, Any] | None = None) -> ScenarioSpec:
    """Read, override and validate a scenario."""
    path = Path(path)
    raw = load_spec_raw(path, "scenario file")
    if overrides:
        apply_overrides(raw, overrides)
    spec = parse_spec(raw, str(path), ScenarioSpec)
    samples = spec.end.time / spec.integrator.output_dt
    if samples > MAX_SAMPLES:
        raise SpecError(
            str(path),
            "integrator.output_dt",
            spec.integrator.output_dt,
            f"{samples:.3g} output samples to t_end = {spec.end.time:g} s: at most {MAX_SAMPLES}",
        )
    return spec
