"""Instantaneous impact point: ballistic propagation with drag to a ground altitude.

The predictor flies a point mass with the simulation's own models: zonal gravity
(:func:`~r2m2_pin.environment.gravity.gravity_xyz`), the COESA 1976 atmosphere (or vacuum), the
rotating planet and a drag force exactly along the air-relative velocity (still air), with C_D A
(m^2) a function of Mach. RK4 at a fixed step; the ground crossing (geodetic altitude of the
point reaching ``alt_target``) is located by re-integrating the last step to a fraction found by
the Illinois method, to 1e-6 s. Positions and velocities are PCI (m, m/s).
"""

from __future__ import annotations

import math

import numpy as np

from ..environment.atmosphere import coesa1976
from ..environment.frames import pci_to_geodetic
from ..environment.gravity import gravity_xyz
from ..forces import ANGLE0, COESA, E2, GM, J2, J3, RADIUS, RATE
from ..jit import kernel
from ..roots import illinois_trial, illinois_update


@kernel
def _accel(env, cda_mach, cda, mass: float, t: float, s):
    """Derivative of the point-mass state s = (r_I, v_I) (6,) at time t (s)."""
    x, y, z, vx, vy, vz = s[0], s[1], s[2], s[3], s[4], s[5]
    gx, gy, gz = gravity_xyz(env[GM], env[RADIUS], env[J2], env[J3], x, y, z)
    out = np.empty(6)
    out[0], out[1], out[2] = vx, vy, vz
    w = env[RATE]
    ux, uy, uz = vx + w * y, vy - w * x, vz  # v_I - omega x r
    speed = math.sqrt(ux * ux + uy * uy + uz * uz)
    ax, ay, az = gx, gy, gz
    if env[COESA] != 0.0 and speed > 0.0:
        alt = pci_to_geodetic(env[RADIUS], env[E2], w, env[ANGLE0], t, x, y, z)[2]
        atm = coesa1976(alt)
        mach = speed / atm.speed_of_sound
        n = cda_mach.size
        if mach <= cda_mach[0]:
            c = cda[0]
        elif mach >= cda_mach[n - 1]:
            c = cda[n - 1]
        else:
            i = 0
            while cda_mach[i + 1] < mach:
                i += 1
            f = (mach - cda_mach[i]) / (cda_mach[i + 1] - cda_mach[i])
            c = cda[i] + f * (cda[i + 1] - cda[i])
        k = -0.5 * atm.density * speed * c / mass
        ax += k * ux
        ay += k * uy
        az += k * uz
    out[3], out[4], out[5] = ax, ay, az
    return out


@kernel
def _rk4(env, cda_mach, cda, mass, t, s, h):
    k1 = _accel(env, cda_mach, cda, mass, t, s)
    k2 = _accel(env, cda_mach, cda, mass, t + 0.5 * h, s + 0.5 * h * k1)
    k3 = _accel(env, cda_mach, cda, mass, t + 0.5 * h, s + 0.5 * h * k2)
    k4 = _accel(env, cda_mach, cda, mass, t + h, s + h * k3)
    return s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@kernel
def _altitude(env, t, s) -> float:
    return pci_to_geodetic(env[RADIUS], env[E2], env[RATE], env[ANGLE0], t, s[0], s[1], s[2])[2]


@kernel
def propagate_to_ground(env, cda_mach, cda, mass, t0, state, alt_target, h, t_max):
    """(t_impact s, state (6,) PCI at impact, found): the point mass from ``state`` at t0 until
    its geodetic altitude falls to ``alt_target`` (m), at most ``t_max`` s later."""
    t = t0
    s = state.copy()
    g0 = _altitude(env, t, s) - alt_target
    while t < t0 + t_max:
        s1 = _rk4(env, cda_mach, cda, mass, t, s, h)
        g1 = _altitude(env, t + h, s1) - alt_target
        if g1 <= 0.0 and g0 > 0.0:
            lo, hi, glo, ghi = 0.0, h, g0, g1
            best = s1
            side = 0
            for _ in range(80):
                trial = illinois_trial(lo, hi, glo, ghi)
                st = _rk4(env, cda_mach, cda, mass, t, s, trial)
                g = _altitude(env, t + trial, st) - alt_target
                lo, hi, glo, ghi, side, moved = illinois_update(trial, g, lo, hi, glo, ghi, side)
                if moved:
                    best = st
                if hi - lo < 1e-6:
                    break
            return t + hi, best, True
        t += h
        s = s1
        g0 = g1
    return t, s, False


def impact_point(
    env,
    t: float,
    r_I,
    v_I,
    mass: float,
    cda_mach,
    cda,
    alt_target: float,
    step: float = 0.5,
    t_max: float = 2000.0,
):
    """(t_impact s, lat rad, lon rad, r_I (3,) m, v_I (3,) m/s) of the ballistic impact of a
    point mass at (r_I, v_I) PCI, time t, with drag C_D A (``cda``, m^2) against Mach; the
    plant supplies the planet, gravity and atmosphere. None if it does not come down within
    ``t_max``."""
    state = np.concatenate((np.asarray(r_I, float), np.asarray(v_I, float)))
    t_i, s, found = propagate_to_ground(
        env,
        np.asarray(cda_mach, float),
        np.asarray(cda, float),
        float(mass),
        float(t),
        state,
        float(alt_target),
        float(step),
        float(t_max),
    )
    if not found:
        return None
    lat, lon, _ = pci_to_geodetic(env[RADIUS], env[E2], env[RATE], env[ANGLE0], t_i, *s[:3])
    return t_i, lat, lon, s[:3].copy(), s[3:].copy()
