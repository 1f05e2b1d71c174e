"""The PD + dynamic-inversion law of :class:`r2m2_pin.gnc.PdInversion`, compiled."""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel


@kernel
def pd_moment(R_GB, R_cmd, rate_G, omega_B, omega_planet_B, times, kp_table, kd_table,
              t: float, max_rate: float, slew: float, inertia0, d_inertia, w: float, M,
              err) -> None:  # fmt: skip
    """Commanded moment (N m, body axes) into ``M`` and the attitude error rotation vector
    (rad, body axes) into ``err``: E = R_GB^T R_cmd, err its rotation vector; rate command
    clip(kp / kd err, +-max_rate), held to sqrt(2 slew |err|) when ``slew`` > 0 (rad/s^2);
    alpha = kd (rate_cmd + R_GB^T rate_G - (omega_B - omega_planet_B)); M = I alpha +
    omega x I omega with the diagonal inertia I = inertia0 + w d_inertia (kg m^2). The gains
    (kp, kd) are the rows of the gain table (times, kp_table, kd_table) at t (s), see
    :func:`scheduled_gains` (one row: constant gains)."""
    kp, kd = np.empty(3), np.empty(3)
    scheduled_gains(times, kp_table, kd_table, t, kp, kd)
    inertia = np.empty(3)
    for i in range(3):
        inertia[i] = inertia0[i] + w * d_inertia[i]
    E = R_GB.T @ R_cmd
    e0 = 0.5 * (E[2, 1] - E[1, 2])
    e1 = 0.5 * (E[0, 2] - E[2, 0])
    e2 = 0.5 * (E[1, 0] - E[0, 1])
    s = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if s > 1e-12:  # rotation vector: angle along the axis
        f = math.atan2(s, 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)) / s
        e0, e1, e2 = e0 * f, e1 * f, e2 * f
    err[0], err[1], err[2] = e0, e1, e2
    rate = R_GB.T @ rate_G
    cmd0 = min(max(kp[0] / max(kd[0], 1e-12) * e0, -max_rate), max_rate)
    cmd1 = min(max(kp[1] / max(kd[1], 1e-12) * e1, -max_rate), max_rate)
    cmd2 = min(max(kp[2] / max(kd[2], 1e-12) * e2, -max_rate), max_rate)
    if slew > 0.0 and s > 1e-12:
        brake = math.sqrt(2.0 * slew * math.sqrt(e0 * e0 + e1 * e1 + e2 * e2))
        n = math.sqrt(cmd0 * cmd0 + cmd1 * cmd1 + cmd2 * cmd2)
        if n > brake:
            cmd0, cmd1, cmd2 = cmd0 * (brake / n), cmd1 * (brake / n), cmd2 * (brake / n)
    wx, wy, wz = omega_B[0], omega_B[1], omega_B[2]
    a0 = kd[0] * (cmd0 + rate[0] - (wx - omega_planet_B[0]))
    a1 = kd[1] * (cmd1 + rate[1] - (wy - omega_planet_B[1]))
    a2 = kd[2] * (cmd2 + rate[2] - (wz - omega_planet_B[2]))
    hx, hy, hz = inertia[0] * wx, inertia[1] * wy, inertia[2] * wz
    M[0] = inertia[0] * a0 + (wy * hz - wz * hy)
    M[1] = inertia[1] * a1 + (wz * hx - wx * hz)
    M[2] = inertia[2] * a2 + (wx * hy - wy * hx)


@kernel
def scheduled_gains(times, kp, kd, t: float, kp_out, kd_out) -> None:
    """(kp, kd) rows of a gain schedule interpolated linearly at t (s), held beyond its ends."""
    n = times.shape[0]
    i = np.searchsorted(times, t, side="right") - 1
    if i < 0:
        i, w = 0, 0.0
    elif i >= n - 1:
        i, w = n - 1, 0.0
    else:
        w = (t - times[i]) / (times[i + 1] - times[i])
    for k in range(kp_out.shape[0]):
        if w == 0.0:
            kp_out[k], kd_out[k] = kp[i, k], kd[i, k]
        else:
            kp_out[k] = kp[i, k] + w * (kp[i + 1, k] - kp[i, k])
            kd_out[k] = kd[i, k] + w * (kd[i + 1, k] - kd[i, k])
