"""Powered-descent landing guidance: ignition, throttle and thrust direction to reach a gate
above the pad with a small vertical speed, upright.

Vertical channel: the braking law of a constant-thrust "suicide burn". A vehicle falling at V
(m/s, down) and braked by net upward acceleration b = T/m - g plus drag k w^2 (k = rho C_D A /
(2 m), 1/m) stops after

    h_stop = ln(1 + k V^2 / b) / (2 k),      t_stop = atan(V sqrt(k / b)) / sqrt(k b)

(constant mass and density; the vacuum limits V^2 / (2 b) and V / b). In vacuum with the mass
decreasing at mdot = T / v_e the exact burn time solves v_e ln(m0 / (m0 - mdot t)) = g t + V
and the height is V t - g t^2 / 2 ... (:func:`vacuum_burn`). Ignition is when the height above
the gate equals h_stop at the design throttle (the margin below full thrust is what the law
keeps for errors); during the burn the law re-solves, every cycle, the thrust that stops the
vehicle exactly at the gate: b = k V^2 / (exp(2 k h) - 1) (vacuum: V^2 / (2 h)).

Horizontal channel: the zero-effort-miss / zero-effort-velocity law (Ebrahimi, Bahrami & Roshanian,
Acta Astronautica 62, 2008; Guo, Hawkins & Wie, JGCD 36(3), 2013), a = 6 ZEM / t_go^2 - 2 ZEV /
t_go, with t_go the braking time of the vertical channel; without gravity in the horizontal plane
ZEM = r_f - (r + v t_go) and ZEV = v_f - v.
"""

from __future__ import annotations

import math

import numpy as np


def stop_height(speed: float, v_end: float, b: float, k: float) -> float:
    """Height (m) to slow from ``speed`` to ``v_end`` (m/s, down) under net deceleration ``b``
    (m/s^2, thrust minus gravity) plus drag ``k`` w^2 (k 1/m): ln((b + k V^2) / (b + k
    v_end^2)) / (2 k), or (V^2 - v_end^2) / (2 b) without drag; inf if b <= 0."""
    if speed <= v_end:
        return 0.0
    if b <= 0.0:
        return math.inf
    if k * speed * speed < 1e-9 * b:
        return (speed * speed - v_end * v_end) / (2.0 * b)
    return math.log((b + k * speed * speed) / (b + k * v_end * v_end)) / (2.0 * k)


def stop_time(speed: float, v_end: float, b: float, k: float) -> float:
    """Time (s) of the same braking: (atan(V r) - atan(v_end r)) / sqrt(k b), r = sqrt(k / b),
    or (V - v_end) / b without drag."""
    if speed <= v_end or b <= 0.0 or not math.isfinite(b):
        return 1e-3
    if k * speed * speed < 1e-9 * b:
        return (speed - v_end) / b
    r = math.sqrt(k / b)
    return (math.atan(speed * r) - math.atan(v_end * r)) / math.sqrt(k * b)


def braking_deceleration(speed: float, v_end: float, height: float, k: float) -> float:
    """Net deceleration b (m/s^2) that slows from ``speed`` to ``v_end`` within ``height`` (m):
    the inverse of :func:`stop_height`, k (V^2 - e^x v_end^2) / (e^x - 1) with x = 2 k h."""
    if speed <= v_end:
        return 0.0
    if height <= 0.0:
        return math.inf
    x = 2.0 * k * height
    if x < 1e-9:
        return (speed * speed - v_end * v_end) / (2.0 * height)
    ex = math.exp(x)
    return k * (speed * speed - ex * v_end * v_end) / (ex - 1.0)


def vacuum_burn(speed: float, mass: float, thrust: float, ve: float, g: float):
    """Exact constant-thrust vertical braking in vacuum with the rocket equation: (height m,
    burn time s) to stop from ``speed`` (m/s down); mass kg, thrust N, exhaust speed ve m/s,
    constant gravity g m/s^2. Height: V t - g t^2 / 2 ... as the integral of v(t) =
    -V + ve ln(m0 / m(t)) - g t."""
    mdot = thrust / ve
    # Newton on f(t) = ve ln(m0 / (m0 - mdot t)) - g t - V, from the constant-mass guess
    t = speed / max(thrust / mass - g, 1e-12)
    for _ in range(50):
        m = mass - mdot * t
        f = ve * math.log(mass / m) - g * t - speed
        df = ve * mdot / m - g
        step = f / df
        t -= step
        if abs(step) < 1e-13 * max(t, 1.0):
            break
    m = mass - mdot * t
    height = speed * t + 0.5 * g * t * t - ve * (t - m / mdot * math.log(mass / m))
    return height, t


def zem_zev(r, v, r_f, v_f, t_go: float, g=0.0) -> np.ndarray:
    """Acceleration command besides gravity (m/s^2) of the ZEM/ZEV law: a = 6 ZEM / t_go^2 -
    2 ZEV / t_go, ZEM = r_f - (r + v t_go + g t_go^2 / 2), ZEV = v_f - (v + g t_go); g the
    constant gravity (m/s^2, zero in the horizontal plane)."""
    t_go = max(t_go, 1e-3)
    r, v, g = np.asarray(r, float), np.asarray(v, float), np.asarray(g, float)
    zem = np.asarray(r_f, float) - (r + v * t_go + 0.5 * g * t_go * t_go)
    zev = np.asarray(v_f, float) - (v + g * t_go)
    return 6.0 * zem / (t_go * t_go) - 2.0 * zev / t_go


def energy_optimal(r0, v0, r_f, v_f, t_f: float, g, t: float):
    """Analytic energy-optimal transfer (control linear in time) from (r0, v0) to (r_f, v_f) in
    t_f s under constant gravity g (m/s^2 vector): (r(t), v(t), a(t)) with a the commanded
    acceleration besides gravity - the open-loop solution the ZEM/ZEV feedback reproduces."""
    r0, v0, r_f, v_f, g = (np.asarray(a, float) for a in (r0, v0, r_f, v_f, g))
    T = t_f
    # a(t) = c0 + c1 t: r_f = r0 + v0 T + (g + c0) T^2 / 2 + c1 T^3 / 6,
    # v_f = v0 + (g + c0) T + c1 T^2 / 2
    dr = r_f - r0 - v0 * T - 0.5 * g * T * T
    dv = v_f - v0 - g * T
    c1 = (12.0 * (0.5 * dv * T - dr)) / T**3
    c0 = dv / T - 0.5 * c1 * T
    r = r0 + v0 * t + 0.5 * (g + c0) * t * t + c1 * t**3 / 6.0
    v = v0 + (g + c0) * t + 0.5 * c1 * t * t
    return r, v, c0 + c1 * t
