"""Navigation on sensors: the strapdown INS with its error-state EKF as the flight software's
navigation task.

It reads the IMU frames (mechanised at every sample), the GNSS fixes and altimeter ranges
(each applied at its time of validity: the innovation is formed against the solution at that
time, kept for the last seconds; the correction then applies to the current state, first
order in the latency), the nominal vehicle and the commands the plant holds. It never sees the
plant: the mass is its own bookkeeping (commanded throttle x nominal mass flow, per engine),
the CoM and inertia the nominal ones at that mass, the air data from the nominal atmosphere
at the navigated altitude and velocity (no wind).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2

from ..dynamics import NO_AERO, Commands
from ..forces import ANGLE0, E2, GM, J2, J3, RADIUS, RATE
from ..fsw.vehicle import VehicleData
from ..navigation import N_VALUES, NavState
from ..sensors.messages import AltimeterFrame, GnssFrame, ImuFrame
from .assess import sigma_values
from .core import (
    INERTIA_AT,
    NAV_OUT,
    SOLUTION_AT,
    V_FIELDS,
    W_FIELDS,
    filter_sizes,
    gnss_correct,
    history_at,
    nav_frame,
    nav_solution,
    pack_aero,
    packed_buffer,
    push,
    range_correct,
    unpack_views,
    vehicle_sizes,
)  # fmt: skip
from .knowledge import bookkept_mass

G0 = 9.80665


@dataclass(slots=True)
class Solution:
    """The filter's own solution at ``t`` (s): the IMU station's PCI position ``r_I`` (m),
    velocity ``v_I`` (m/s), attitude ``R_IB``, biases (gyro rad/s, accelerometer m/s^2) and the
    15-state covariance ``P`` (r2m2_pin.estimation.ekf)."""

    t: float
    r_I: np.ndarray
    v_I: np.ndarray
    R_IB: np.ndarray
    bias: np.ndarray
    P: np.ndarray
    station_B: np.ndarray


@dataclass(frozen=True)
class FilterModel:
    """What the filter assumes of its sensors (the datasheet's 1-sigma figures, SI, as
    r2m2_pin.sensors.imu.ImuErrors), its gates (probabilities of the chi-square acceptance)
    and its initial bias uncertainty."""

    arw: float
    vrw: float
    gyro_bias: float
    accel_bias: float
    gyro_instability: float
    accel_instability: float
    gyro_tau: float
    accel_tau: float
    gate_probability: float = 0.9999
    process_inflation: float = 1.0
    mass_correction_time: float = 0.0  # s; 0: the bookkept mass alone


class InsNavigation:
    """The navigation task on sensors (see the module's documentation); publishes NavState,
    with the filter's :class:`Solution` as ``nav.solution``. ``rate_filter`` (optional) filters
    the body rate handed to control. Its per-frame work runs in compiled code
    (r2m2_pin.estimation.core) on packed arrays."""

    name = "navigation"
    offset = 0.0
    latency = 0.0
    inputs = (ImuFrame, GnssFrame, AltimeterFrame, VehicleData, Commands)
    output = NavState

    def __init__(self, model: FilterModel, planet, period: float | None = None, rate_filter=None,
                 history: float = 2.0):  # fmt: skip
        self.model, self.planet, self.period = model, planet, period
        self.rate_filter = rate_filter
        m = model
        k = m.process_inflation
        self.q = np.array([
            k * m.arw**2, k * m.vrw**2,
            2.0 * m.gyro_instability**2 / m.gyro_tau if m.gyro_tau > 0 else 0.0,
            2.0 * m.accel_instability**2 / m.accel_tau if m.accel_tau > 0 else 0.0,
        ])  # fmt: skip
        self.taus = np.array([m.gyro_tau, m.accel_tau], float)
        self.gate = {n: float(chi2.ppf(model.gate_probability, n)) for n in (1, 6)}
        K = max(2, int(history / (period or 0.04)) + 2)
        # the filter's arrays are views of one buffer W, handed whole to the compiled frame
        # (r2m2_pin.estimation.core.W_FIELDS); the vehicle's of V, rebuilt per vehicle data
        self.W, self.LW = packed_buffer(filter_sizes(K))
        views = unpack_views(self.W, self.LW, W_FIELDS)
        self.S, self.P, self.C = views["S"], views["P"].reshape(15, 15), views["C"]
        self.f_mean, self.omega, self.K = views["f_mean"], views["omega"], views["K"]
        self.HT, self.HS, self.HC = (
            views["HT"],
            views["HS"].reshape(K, 15),
            views["HC"].reshape(K, 9),
        )
        self._last = views["last"]
        views["q"][:] = [
            k * m.arw**2, k * m.vrw**2,
            2.0 * m.gyro_instability**2 / m.gyro_tau if m.gyro_tau > 0 else 0.0,
            2.0 * m.accel_instability**2 / m.accel_tau if m.accel_tau > 0 else 0.0,
        ]  # fmt: skip
        self.q = views["q"]
        views["taus"][:] = [m.gyro_tau, m.accel_tau]
        self.taus = views["taus"]
        self._scalars = views["scalars"]  # mass correction time (s), a previous output (1/0)
        self._scalars[0] = m.mass_correction_time
        self.K[0] = 1.0  # engines believed firing (r2m2_pin.estimation.knowledge)
        self.Hi = np.zeros(2, np.int64)
        self.started = False
        self.t = None
        self._frame = None
        self._fix_t = self._range_t = -math.inf
        self.consumed: dict[str, float] = {}  # kg per engine name, of the vehicles before
        self._vehicle = None  # the vehicle data the arrays below are of
        self.updates = {"gnss": 0, "gnss_rejected": 0, "altimeter": 0, "altimeter_rejected": 0}
        self._dx = np.zeros(15)

    @property
    def state(self):
        """(r, v, R_IB, biases) of the IMU station (views of the packed solution), or None."""
        S = self.S
        return None if not self.started else (S[0:3], S[3:6], S[6:15].reshape(3, 3), S[15:21])

    # ------------------------------------------------------------------ the task
    def step(self, t: float, inputs: dict) -> NavState | None:
        frame = inputs.get(ImuFrame)
        if frame is None:
            return None
        vehicle = inputs[VehicleData]
        commands = inputs.get(Commands)
        if vehicle is not self._vehicle:
            self._new_vehicle(vehicle)
        if not self.started:
            if frame.alignment is None:
                return None
            self._start(frame)
            push(t, self.S, self.C, self.HT, self.HS, self.HC, self.Hi)
        elif frame is not self._frame:
            ok = commands is not None and commands.throttle.size == self._ne
            throttle = commands.throttle if ok else self._idle
            nav_frame(self.W, self.LW, self.V, self.LV, self.Hi, frame.dtheta_B, frame.dv_B,
                      frame.h, t, throttle, ok, *self._aero)  # fmt: skip
        self._frame = frame
        self.t = t
        gnss = inputs.get(GnssFrame)
        if gnss is not None:
            for fix in gnss.fixes:
                if fix.t > self._fix_t:
                    self._fix_t = fix.t
                    self._gnss(fix, gnss.antenna_B - frame.station_B)
        alt = inputs.get(AltimeterFrame)
        if alt is not None:
            for s in alt.samples:
                if s.t > self._range_t:
                    self._range_t = s.t
                    self._range(s, alt, alt.station_B - frame.station_B)
        return self._nav(t, vehicle, frame.station_B)

    def _start(self, frame: ImuFrame) -> None:
        a, m = frame.alignment, self.model
        self.S[:] = np.r_[a.r_I, a.v_I, a.R_IB.ravel(), np.zeros(6)]
        s = np.r_[a.sigma, np.full(3, math.hypot(m.gyro_bias, m.gyro_instability)),
                  np.full(3, math.hypot(m.accel_bias, m.accel_instability))]  # fmt: skip
        self.P[:] = np.diag(s**2)
        self.started = True

    def _new_vehicle(self, vehicle) -> None:
        """The nominal tables of new vehicle data (set-up, a separation): the engines' mass
        flows, the propellant each has burnt so far (by name), the full and empty mass
        properties."""
        if self._vehicle is not None:
            for e, kg in zip(self._vehicle.layout.engines, self._burnt.tolist()):
                self.consumed[e.name] = kg
        engines = vehicle.layout.engines
        ne = self._ne = len(engines)
        env = np.asarray(vehicle.env, float)
        table = np.asarray(vehicle.mass_table, float)
        self.V, self.LV = packed_buffer(vehicle_sizes(ne, table.shape[0], env.size))
        views = unpack_views(self.V, self.LV, V_FIELDS)
        views["mdot"][:] = [e.thrust_max / (e.isp * G0) for e in engines]
        views["burnt"][:] = [self.consumed.get(e.name, 0.0) for e in engines]
        views["thrust_max"][:] = vehicle.thrust_max
        views["table"][:] = table.ravel()
        views["env"][:] = env
        views["masses"][:] = [vehicle.mass_full, vehicle.mass_empty]
        views["gravity"][:] = [env[GM], env[RADIUS], env[J2], env[J3]]
        self._mdot, self._burnt = views["mdot"], views["burnt"]
        self._idle = np.zeros(ne)
        self._no_thrust = np.zeros(ne)  # (thrust is not navigated)
        self._all_on = np.ones(ne, bool)
        self._none_on = np.zeros(ne, bool)
        self.K[4] = 0.0  # the throttle of the engines before is no evidence
        self._aero = pack_aero(NO_AERO if vehicle.aero is None else vehicle.aero.packed)
        self._aero = (*self._aero, vehicle.aero is not None)
        self._planet = np.array([env[ANGLE0], env[RATE], env[RADIUS], env[E2]])
        self._vehicle = vehicle

    @property
    def engine_on(self) -> np.ndarray:
        """The engines as navigation believes them: all firing unless it saw the thrust go."""
        return self._all_on if self.K[0] > 0.5 else self._none_on

    def mass(self, vehicle=None) -> float:
        """The navigated mass (kg) of the current vehicle: bookkept, with its correction."""
        v = self._vehicle if vehicle is None else vehicle
        return bookkept_mass(v.mass_full, v.mass_empty, float(self._burnt.sum()), self.K[2])

    # ------------------------------------------------------------------ aiding
    def _at(self, t: float):
        """The solution (r, v, R) at the past time t (r2m2_pin.estimation.core.history_at)."""
        r, v, R = np.empty(3), np.empty(3), np.empty((3, 3))
        history_at(t, self.HT, self.HS, self.HC, self.Hi, self.C, r, v, R)
        return r, v, R

    def _gnss(self, fix, lever_B) -> None:
        """A position-velocity fix valid at fix.t; ``lever_B`` antenna minus IMU (m)."""
        ok = gnss_correct(self.S, self.P, self.C, self.HT, self.HS, self.HC, self.Hi, fix.t,
                          fix.r_E, fix.v_E, fix.sigma_r_N, fix.sigma_v_N, lever_B, self.omega,
                          self._planet, self.gate[6], self._dx)  # fmt: skip
        self.updates["gnss" if ok else "gnss_rejected"] += 1

    def _range(self, s, alt: AltimeterFrame, lever_B) -> None:
        """An altimeter range valid at s.t; ``lever_B`` altimeter minus IMU (m)."""
        status = range_correct(self.S, self.P, self.C, self.HT, self.HS, self.HC, self.Hi, s.t,
                               s.range, s.sigma, lever_B, alt.boresight_B, alt.ground_E,
                               alt.up_E, self._planet, self.gate[1], self._dx)  # fmt: skip
        if status >= 0:
            self.updates["altimeter" if status else "altimeter_rejected"] += 1

    # ------------------------------------------------------------------ the output
    def _nav(self, t: float, vehicle, station_B) -> NavState:
        out = np.empty(NAV_OUT)
        nav_solution(self.W, self.LW, self.V, self.LV, station_B, t, out)
        n, x, s = N_VALUES, out.tolist(), SOLUTION_AT
        R = out[s + 6 : s + 15].reshape(3, 3)
        omega = self.omega.copy()
        omega_ctl = omega if self.rate_filter is None else self.rate_filter(t, omega)
        return NavState(
            t, out[0:3], out[3:6], R, omega_ctl, x[6], x[7], x[8], out[9:12],
            (x[12], x[13], x[14]), x[n], out[n + 1 : n + 4],
            out[INERTIA_AT : INERTIA_AT + 9].reshape(3, 3), x[27], x[28], self._no_thrust, None,
            self.engine_on, out[29:32], out[32:35],
            Solution(t, out[s : s + 3], out[s + 3 : s + 6], R, out[s + 15 : s + 21],
                     self.P.copy(), station_B),
        )  # fmt: skip

    @property
    def telemetry(self) -> dict:
        """The filter's 1-sigma in the local NED axes of its own position (channels
        nav_sigma_r_N m, nav_sigma_v_N m/s, nav_sigma_att rad)."""
        if not self.started or self.t is None:
            nan = np.full(3, np.nan)
            return {"nav_sigma_r_N": nan, "nav_sigma_v_N": nan, "nav_sigma_att": nan}
        out = np.empty(9)
        sigma_values(self.P, self.S[0:3], self._planet, self.t, out)
        return {"nav_sigma_r_N": out[0:3], "nav_sigma_v_N": out[3:6], "nav_sigma_att": out[6:9]}
