"""A sensor's view of the truth between its frames: epochs of its own clock that fall between
two frames are sampled on the interpolated motion (r2m2_pin.sensors.kinematics), so a sensor's
rate need not divide the flight computer's frame."""

from __future__ import annotations

import math

import numpy as np

from .kinematics import point_motion, relative_rotation, station_at


class Track:
    """The motion of a station over the last frame, and the epochs k / rate_hz inside it."""

    def __init__(self, station_B, rate_hz: float):
        self.station_B = np.asarray(station_B, float)
        self.period = 1.0 / float(rate_hz)
        self._last = None
        self._next_k = 0  # the next epoch's index

    def update(self, t: float, truth):
        """Take the truth at frame time ``t``; yield (epoch time, r_I, v_I, R_IB) of each epoch
        in (t_last, t] (at the first frame: the epoch at t, if any)."""
        r, v, R, w, p = truth.station(self.station_B)
        last, self._last = self._last, (t, r, v, R, w, p)
        out = []
        if last is None:
            self._next_k = math.ceil(t / self.period - 1e-9)
            if abs(self._next_k * self.period - t) < 1e-9:
                self._next_k += 1
                out.append((t, *point_motion(r, v, R, w, p), R))
            return out
        t0, r0, v0, R0, w0, _ = last
        T = t - t0
        if T <= 1e-9:
            self._last = last
            return out
        phi = None  # the frame's rotation, found once an epoch falls in it
        while self._next_k * self.period <= t + 1e-9:
            if phi is None:
                phi = np.empty(3)
                relative_rotation(R0, R, phi)
            te = self._next_k * self.period
            self._next_k += 1
            rs, vs, Rs, ws = np.empty(3), np.empty(3), np.empty((3, 3)), np.empty(3)
            s = min(max((te - t0) / T, 0.0), 1.0)
            station_at(s, T, r0, v0, R0, w0, r, v, phi, w, p, rs, vs, Rs, ws)
            out.append((te, rs, vs, Rs))
        return out
