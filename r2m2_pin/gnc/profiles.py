"""Open-loop guidance's arithmetic, compiled: piecewise-linear profiles against time and the
vehicle's attitude in the guidance frame G (see :mod:`r2m2_pin.gnc`)."""

from __future__ import annotations

import math

import numpy as np

from ..environment.frames import R_to_euler321
from ..jit import kernel


def pack(profiles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, values, offsets) of Profiles laid end to end: profile i is
    times[offsets[i]:offsets[i + 1]]."""
    offsets = np.zeros(len(profiles) + 1, np.int64)
    for i, p in enumerate(profiles):
        offsets[i + 1] = offsets[i] + len(p.time)
    times = np.array([t for p in profiles for t in p.time], float)
    values = np.array([v for p in profiles for v in p.value], float)
    return times, values, offsets


@kernel
def profile_value(times, values, lo: int, hi: int, t: float) -> float:
    """The piecewise-linear table times[lo:hi] -> values[lo:hi] at t, held beyond its ends."""
    if t <= times[lo]:
        return values[lo]
    if t >= times[hi - 1]:
        return values[hi - 1]
    k = lo + np.searchsorted(times[lo:hi], t, side="right") - 1
    t0, t1 = times[k], times[k + 1]
    if t1 == t0:
        return values[k + 1]
    return values[k] + (t - t0) / (t1 - t0) * (values[k + 1] - values[k])


@kernel
def reference_values(times, values, offsets, engine_profile, t: float, h: float, throttle,
                     out) -> None:  # fmt: skip
    """Profiles 0-2 (roll, pitch, yaw, rad) at t into out[0:3] and the pitch programme's rate
    feed-forward about y_G into out[3:6] (0, -d pitch/dt, 0; central difference over +-h, one
    sided at t < h); each engine's throttle into ``throttle``: profile engine_profile[k] (3:
    the common one, -1: full)."""
    for i in range(3):
        out[i] = profile_value(times, values, offsets[i], offsets[i + 1], t)
    lo, hi = offsets[1], offsets[2]
    t_lo = max(t - h, 0.0)
    ahead = profile_value(times, values, lo, hi, t + h)
    rate = (ahead - profile_value(times, values, lo, hi, t_lo)) / (t + h - t_lo)
    out[3], out[4], out[5] = 0.0, -rate, 0.0
    for k in range(throttle.shape[0]):
        j = engine_profile[k]
        throttle[k] = 1.0 if j < 0 else profile_value(times, values, offsets[j], offsets[j + 1], t)


@kernel
def guidance_attitude(R_EG, theta: float, R_IB, R_GB, euler_G) -> None:
    """R_GB = R_EG^T R_IE^T R_IB into ``R_GB``, with R_IE the planet's rotation by theta (rad)
    about z, and (roll, pitch elevation, yaw) of B in G (rad) into ``euler_G``."""
    c, s = math.cos(theta), math.sin(theta)
    R_EB = np.empty((3, 3))
    for j in range(3):
        R_EB[0, j] = c * R_IB[0, j] + s * R_IB[1, j]
        R_EB[1, j] = -s * R_IB[0, j] + c * R_IB[1, j]
        R_EB[2, j] = R_IB[2, j]
    for i in range(3):
        for j in range(3):
            R_GB[i, j] = R_EG[0, i] * R_EB[0, j] + R_EG[1, i] * R_EB[1, j] + R_EG[2, i] * R_EB[2, j]
    yaw, tilt, roll = R_to_euler321(R_GB)
    euler_G[0], euler_G[1], euler_G[2] = roll, math.pi / 2 - tilt, yaw
