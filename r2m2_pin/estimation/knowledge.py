"""What navigation knows of its engines and mass, per frame in compiled code: whether the
engines fire (the measured axial specific force against the commanded nominal thrust) and the
correction of the bookkept mass from that same measurement.

State ``K`` (5,): engines believed firing (1/0), frames of contrary evidence, the mass
correction (kg, added to the bookkept mass), the time the throttle last changed (s), whether a
throttle has been seen (1/0); ``held`` the throttle last seen (per engine).
"""

from __future__ import annotations

import math

from ..aero.database import lookup_tables
from ..jit import kernel

PERSIST = 5  # frames of evidence before the engines are believed out (or back)
SETTLE = 0.5  # s at a held throttle before the thrust is taken as the commanded one
F_MIN = 2.0  # m/s^2: below it the axial specific force says too little about the mass


@kernel
def bookkept_mass(m_full: float, m_empty: float, burnt: float, correction: float) -> float:
    """The navigated mass (kg): full minus the propellant burnt (kg), plus the correction,
    within [m_empty, m_full]."""
    return min(max(m_full - burnt + correction, m_empty), m_full)


@kernel
def knowledge(K, held, throttle, thrust_max, R_IB, f_mean, burnt: float, m_full: float,
              m_empty: float, t: float, T: float, tau: float, last, has_last: bool, aero,
              has_aero: bool) -> None:  # fmt: skip
    """Update ``K`` and ``held`` (see the module) after a frame of ``T`` s ending at ``t``:
    ``throttle`` commanded (per engine, 0-1) of nominal full thrust ``thrust_max`` (N);
    ``R_IB`` (9,) the navigated attitude, ``f_mean`` (m/s^2, PCI axes) the frame's mean
    specific force; ``burnt`` (kg) the bookkept propellant; ``tau`` (s) the mass correction's
    time constant (0: none); ``last`` the previous navigation output (r2m2_pin.estimation.core
    NAV_OUT: q_dyn 27, Mach 28, v_air_B 32-34) for the nominal axial aerodynamic force from
    ``aero`` (r2m2_pin.aero.database.AeroTables, used if ``has_aero``).

    Engines: out after PERSIST frames below a quarter of the commanded thrust, back after as
    many above half of it (hysteresis and persistence keep ignition transients from toggling
    it); unchanged while no thrust is commanded. Mass: blended towards
    m = (T_nominal + F_aero_x) / f_x with time constant ``tau``, only while the engines fire
    at a throttle held for SETTLE s and f_x > F_MIN, within 10 % of the full mass; thrust
    dispersions then enter the mass, so the commanded throttle gives the acceleration guidance
    expects."""
    commanded = 0.0
    for e in range(throttle.size):
        commanded += throttle[e] * thrust_max[e]
    f_x = R_IB[0] * f_mean[0] + R_IB[3] * f_mean[1] + R_IB[6] * f_mean[2]
    mass = bookkept_mass(m_full, m_empty, burnt, K[2])
    if commanded <= 0.0:
        K[1] = 0.0
    else:
        ratio = f_x * mass / commanded
        contrary = ratio < 0.25 if K[0] > 0.5 else ratio > 0.5
        if contrary:
            K[1] += 1.0
            if K[1] >= PERSIST:
                K[0], K[1] = 1.0 - K[0], 0.0
        else:
            K[1] = 0.0
    if tau <= 0.0:
        return
    changed = K[4] < 0.5
    for e in range(throttle.size):
        if throttle[e] != held[e]:
            changed = True
    if changed:
        for e in range(throttle.size):
            held[e] = throttle[e]
        K[3], K[4] = t, 1.0
    if not (K[0] > 0.5 and commanded > 0.0 and t - K[3] >= SETTLE and has_last):
        return
    if f_x < F_MIN:
        return
    aero_x = 0.0
    if has_aero and last[27] > 0.0:
        u, v, w = last[32], last[33], last[34]
        V = math.sqrt(u * u + v * v + w * w)
        if V > 1.0:
            c = lookup_tables(aero, last[28], math.atan2(w, u),
                              math.asin(max(-1.0, min(1.0, v / V))),
                              math.acos(max(-1.0, min(1.0, u / V))))  # fmt: skip
            aero_x = -last[27] * aero.header[0] * c.cx
    measured = (commanded + aero_x) / f_x
    k = min(T / tau, 1.0)
    limit = 0.1 * m_full
    K[2] = min(max(K[2] + k * (measured - mass), -limit), limit)
