"""Inertial measurement unit: gyros and accelerometers at a station on the structure.

The IMU samples at ``rate_hz`` (default 200 Hz) and delivers its increments to the flight
computer at the task's frames. The error-free increments come from the true motion of its
station (r2m2_pin.sensors.kinematics: lever-arm accelerations included); each axis then gets

    out = (I + scale + misalignment) true + (turn-on bias + Gauss-Markov bias) h
          + white noise (ARW for gyros, VRW for accelerometers) sqrt(h),

saturated at the measurement range and quantised with the remainder carried to the next
sample (so quantisation never loses a rate). Turn-on bias, scale factor and misalignment are
drawn once per run, from the run's seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..fsw.messages import TruthView
from ..jit import kernel
from .kinematics import point_motion, skew, so3_exp, true_increments
from .messages import Alignment, ImuFrame

DEG_H = math.pi / 180.0 / 3600.0  # rad/s per deg/h
DEG_RTH = math.pi / 180.0 / 60.0  # rad/sqrt(s) per deg/sqrt(h)
M_S_RTH = 1.0 / 60.0  # m/s/sqrt(s) per m/s/sqrt(h)
G0 = 9.80665


@dataclass(frozen=True)
class ImuErrors:
    """1-sigma error figures, SI: gyro ``bias`` rad/s (turn-on), ``instability`` rad/s with
    correlation time ``tau`` s (first-order Gauss-Markov), ``arw`` rad/sqrt(s), ``scale`` (-),
    ``misalignment`` rad, ``quantum`` rad (0: none), ``range`` rad/s; accelerometer the same in
    m/s^2, ``vrw`` m/s/sqrt(s), ``quantum`` m/s, ``range`` m/s^2."""

    gyro_bias: float = 0.0
    gyro_instability: float = 0.0
    gyro_tau: float = 3600.0
    arw: float = 0.0
    gyro_scale: float = 0.0
    gyro_misalignment: float = 0.0
    gyro_quantum: float = 0.0
    gyro_range: float = math.inf
    accel_bias: float = 0.0
    accel_instability: float = 0.0
    accel_tau: float = 3600.0
    vrw: float = 0.0
    accel_scale: float = 0.0
    accel_misalignment: float = 0.0
    accel_quantum: float = 0.0
    accel_range: float = math.inf


# Cited figures (1 sigma); the rest are zero unless a scenario sets them.
PRESETS = {
    # Honeywell HG1700 (tactical grade) datasheet: gyro bias 1 deg/h, ARW 0.125 deg/sqrt(h),
    # accelerometer bias 1 mg, VRW 0.065 ft/s/sqrt(h) = 0.0198 m/s/sqrt(h); range: 1000 deg/s and
    # 50 g (the HG1700AG58's class)
    "tactical": ImuErrors(
        gyro_bias=1.0 * DEG_H,
        arw=0.125 * DEG_RTH,
        accel_bias=1.0e-3 * G0,
        vrw=0.0198 * M_S_RTH,
        gyro_range=math.radians(1000.0),
        accel_range=50.0 * G0,
    ),  # fmt: skip
    # Honeywell HG9900 (navigation grade) brochure: gyro bias 0.0035 deg/h, ARW 0.002 deg/sqrt(h),
    # scale factor 5 ppm; accelerometer bias 25 micro-g, scale factor 100 ppm. The brochure gives
    # no VRW: 0.003 m/s/sqrt(h) is our choice, typical of the grade
    "navigation": ImuErrors(
        gyro_bias=0.0035 * DEG_H,
        arw=0.002 * DEG_RTH,
        gyro_scale=5e-6,
        accel_bias=25e-6 * G0,
        accel_scale=100e-6,
        vrw=0.003 * M_S_RTH,
        gyro_range=math.radians(800.0),
        accel_range=30.0 * G0,
    ),  # fmt: skip
    "ideal": ImuErrors(),
}


@kernel
def apply_errors(dtheta, dv, h: float, M_g, M_a, bias, gm, tau_g: float, tau_a: float,
                 inst_g: float, inst_a: float, arw: float, vrw: float, q_g: float, q_a: float,
                 remainder, range_g: float, range_a: float, noise, out_dtheta,
                 out_dv) -> None:  # fmt: skip
    """The measured increments of n samples of ``h`` s from the true ones (n, 3): ``M_g``/``M_a``
    (3, 3) scale and misalignment, ``bias`` (6,) turn-on (gyro rad/s, accelerometer m/s^2),
    ``gm`` (6,) the Gauss-Markov biases (updated), ``remainder`` (6,) the quantisers' carried
    fractions (updated), ``noise`` (n, 12) standard normal draws."""
    n = dtheta.shape[0]
    eg = math.exp(-h / tau_g) if tau_g > 0.0 else 0.0
    ea = math.exp(-h / tau_a) if tau_a > 0.0 else 0.0
    sg, sa = (
        inst_g * math.sqrt(max(1.0 - eg * eg, 0.0)),
        inst_a * math.sqrt(max(1.0 - ea * ea, 0.0)),
    )
    wg, wa = arw * math.sqrt(h), vrw * math.sqrt(h)
    lim_g, lim_a = range_g * h, range_a * h
    for k in range(n):
        for i in range(3):
            g = M_g[i, 0] * dtheta[k, 0] + M_g[i, 1] * dtheta[k, 1] + M_g[i, 2] * dtheta[k, 2]
            a = M_a[i, 0] * dv[k, 0] + M_a[i, 1] * dv[k, 1] + M_a[i, 2] * dv[k, 2]
            g += (bias[i] + gm[i]) * h + wg * noise[k, i]
            a += (bias[3 + i] + gm[3 + i]) * h + wa * noise[k, 3 + i]
            g = min(max(g, -lim_g), lim_g)
            a = min(max(a, -lim_a), lim_a)
            if q_g > 0.0:
                g += remainder[i]
                q = q_g * math.floor(g / q_g + 0.5)
                remainder[i], g = g - q, q
            if q_a > 0.0:
                a += remainder[3 + i]
                q = q_a * math.floor(a / q_a + 0.5)
                remainder[3 + i], a = a - q, q
            out_dtheta[k, i], out_dv[k, i] = g, a
            gm[i] = eg * gm[i] + sg * noise[k, 6 + i]
            gm[3 + i] = ea * gm[3 + i] + sa * noise[k, 9 + i]


@kernel
def imu_measure(T: float, n: int, r0, v0, R0, w0, r1, v1, R1, w1, p, grav, M_g, M_a, fig,
                state, noise, out_dtheta, out_dv) -> None:  # fmt: skip
    """One frame of the IMU in one call: the true increments of its n samples
    (r2m2_pin.sensors.kinematics.true_increments) with the errors applied (:func:`apply_errors`).
    ``grav`` (gm, radius, j2, j3); ``fig`` (10,): gyro and accelerometer correlation times,
    instabilities, ARW, VRW, quanta and ranges; ``state`` (18,): turn-on biases, Gauss-Markov
    biases and the quantisers' remainders (updated)."""
    dth, dv = np.empty((n, 3)), np.empty((n, 3))
    true_increments(T, n, r0, v0, R0, w0, r1, v1, R1, w1, p, grav[0], grav[1], grav[2], grav[3],
                    dth, dv)  # fmt: skip
    apply_errors(dth, dv, T / n, M_g, M_a, state[0:6], state[6:12], fig[0], fig[1], fig[2], fig[3],
                 fig[4], fig[5], fig[6], fig[7], state[12:18], fig[8], fig[9], noise, out_dtheta,
                 out_dv)  # fmt: skip


def _axes(rng, scale: float, misalignment: float) -> np.ndarray:
    """I + diag(scale factors) + small-angle misalignment (skew), drawn once."""
    M = np.eye(3) + np.diag(rng.normal(0.0, scale, 3) if scale > 0 else np.zeros(3))
    if misalignment > 0:
        a = rng.normal(0.0, misalignment, 3)
        M += skew(a)
    return M


NOISE_BLOCK = 1024  # samples of white noise drawn at a time


class ImuTask:
    """The IMU as a task: reads the truth at its frames (``period`` s), publishes an
    :class:`~r2m2_pin.sensors.messages.ImuFrame` with the samples at ``rate_hz`` since the last
    frame; its first frame carries the pad alignment (the true station state with errors of
    1-sigma ``alignment_sigma`` (9,): position m, velocity m/s, attitude rad, per axis).
    ``gravity`` (gm, radius, j2, j3) the plant's field; ``seed`` draws every error."""

    def __init__(self, errors: ImuErrors, station_B, gravity, alignment_sigma, seed: int = 0,
                 rate_hz: float = 200.0, period: float | None = None,
                 name: str = "imu"):  # fmt: skip
        self.name, self.period, self.offset, self.latency = name, period, 0.0, 0.0
        self.inputs, self.output = (TruthView,), ImuFrame
        self.errors, self.rate_hz = errors, float(rate_hz)
        self.station_B = np.asarray(station_B, float)
        self.gravity = np.array(gravity, float)
        self.alignment_sigma = np.asarray(alignment_sigma, float)
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
        e, rng = errors, self.rng
        self.state = np.zeros(18)  # turn-on biases, Gauss-Markov biases, quantisers' remainders
        self.bias[:] = np.r_[rng.normal(0.0, e.gyro_bias, 3), rng.normal(0.0, e.accel_bias, 3)]
        self.gm[:] = np.r_[rng.normal(0.0, e.gyro_instability, 3),
                           rng.normal(0.0, e.accel_instability, 3)]  # fmt: skip
        self.M_g = _axes(rng, e.gyro_scale, e.gyro_misalignment)
        self.M_a = _axes(rng, e.accel_scale, e.accel_misalignment)
        self.figures = np.array([e.gyro_tau, e.accel_tau, e.gyro_instability, e.accel_instability,
                                 e.arw, e.vrw, e.gyro_quantum, e.accel_quantum, e.gyro_range,
                                 e.accel_range], float)  # fmt: skip
        self._last = None  # (t, r, v, R, omega, p) at the last frame
        self._noise, self._drawn = np.zeros((0, 12)), 0  # drawn ahead (_draws)

    def step(self, t: float, inputs: dict) -> ImuFrame | None:
        r, v, R, w, p = inputs[TruthView].station(self.station_B)
        last, self._last = self._last, (t, r, v, R, w, p)
        if last is None:
            return ImuFrame(t, 1.0 / self.rate_hz, np.zeros((0, 3)), np.zeros((0, 3)),
                            self.station_B, self._align(r, v, R, w, p))  # fmt: skip
        t0, r0, v0, R0, w0, p0 = last
        T = t - t0
        if T <= 1e-9:
            self._last = last
            return None
        n = max(1, round(T * self.rate_hz))
        out_th, out_v = np.empty((n, 3)), np.empty((n, 3))
        imu_measure(T, n, r0, v0, R0, w0, r, v, R, w, p, self.gravity, self.M_g, self.M_a,
                    self.figures, self.state, self._draws(n), out_th, out_v)  # fmt: skip
        return ImuFrame(t0, T / n, out_th, out_v, self.station_B)

    def _draws(self, n: int) -> np.ndarray:
        """The next n samples' standard normal draws (n, 12), taken from the generator in
        blocks: the same stream as n at a time."""
        k = self._drawn
        if k + n > self._noise.shape[0]:
            rest = self._noise[k:]
            self._noise = np.concatenate([rest, self.rng.standard_normal((NOISE_BLOCK, 12))])
            k = 0
        self._drawn = k + n
        return self._noise[k : k + n]

    def _align(self, r, v, R, w, p) -> Alignment:
        """The station's true state with the alignment errors drawn once."""
        r_s, v_s = point_motion(r, v, R, w, p)
        d = self.rng.normal(0.0, 1.0, 9) * self.alignment_sigma
        E = np.empty((3, 3))
        so3_exp(d[6], d[7], d[8], E)
        return Alignment(r_s + d[0:3], v_s + d[3:6], E @ R, self.alignment_sigma.copy())

    @property
    def bias(self) -> np.ndarray:
        """The turn-on biases (gyro rad/s, accelerometer m/s^2), a view (settable per item)."""
        return self.state[0:6]

    @bias.setter
    def bias(self, value) -> None:
        self.state[0:6] = value

    @property
    def gm(self) -> np.ndarray:
        """The Gauss-Markov biases now (a view)."""
        return self.state[6:12]

    @property
    def truth_bias(self) -> np.ndarray:
        """The current total biases (gyro rad/s, accelerometer m/s^2): for analysis only."""
        return self.bias + self.gm


def with_overrides(base: ImuErrors, **changes) -> ImuErrors:
    """A preset with some figures replaced (None: kept)."""
    return replace(base, **{k: v for k, v in changes.items() if v is not None})
