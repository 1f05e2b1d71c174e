"""Aerodynamic states and loads: body (paper eq. 1-6) and fins (eq. 13-15).

All inputs are floats or 3-sequences; outputs are named tuples. The functions are compiled
kernels (:mod:`r2m2_pin.jit`) that the plant's right-hand side calls from compiled code. Body axes
B = the assembly frame A (x up the vehicle axis).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..jit import kernel
from .database import AeroDatabase, AeroTables, locate, lookup_tables


class AeroState(NamedTuple):
    """Air-relative flight condition of the CoM.

    ``airspeed`` m/s; ``mach``; ``q_dyn`` Pa; ``alpha`` = atan2(w, u), ``beta`` = asin(v/V),
    ``alpha_tot`` = acos(cos alpha cos beta), rad (paper eq. 2-3); (u, v, w) body axes, m/s.
    """

    airspeed: float
    mach: float
    q_dyn: float
    alpha: float
    beta: float
    alpha_tot: float
    u: float
    v: float
    w: float


@kernel
def aero_state(u: float, v: float, w: float, density: float, speed_of_sound: float) -> AeroState:
    """Flight condition from the air-relative CoM velocity (u, v, w) in body axes (m/s)."""
    speed = math.sqrt(u * u + v * v + w * w)
    if speed < 1e-9:
        return AeroState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, u, v, w)
    beta = math.asin(max(-1.0, min(1.0, v / speed)))
    alpha = math.atan2(w, u)
    alpha_tot = math.acos(max(-1.0, min(1.0, u / speed)))
    return AeroState(
        speed,
        speed / speed_of_sound,
        0.5 * density * speed * speed,
        alpha,
        beta,
        alpha_tot,
        u,
        v,
        w,
    )


class BodyLoads(NamedTuple):
    """Body aerodynamic load: force F_B (N, body axes), moment about the CoM M_C_B (N m) and
    about the assembly-frame origin M_O_B (what Pinocchio's base-joint fext takes), and whether
    the table lookup was clamped."""

    F_B: tuple[float, float, float]
    M_C_B: tuple[float, float, float]
    M_O_B: tuple[float, float, float]
    clamped: bool


ZERO_LOADS = BodyLoads((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False)


def body_loads(
    db: AeroDatabase,
    state: AeroState,
    com_B,
    omega_air_B,
    cx_scale: float = 1.0,
    cn_scale: float = 1.0,
) -> BodyLoads:
    """Eq. 6 loads of database ``db`` (see :func:`body_loads_of`)."""
    return body_loads_of(
        db.packed,
        AeroState(*(float(c) for c in state)),
        (float(com_B[0]), float(com_B[1]), float(com_B[2])),
        (float(omega_air_B[0]), float(omega_air_B[1]), float(omega_air_B[2])),
        float(cx_scale),
        float(cn_scale),
    )


@kernel
def body_loads_of(
    tables: AeroTables,
    state: AeroState,
    com_B: tuple[float, float, float],
    omega_air_B: tuple[float, float, float],
    cx_scale: float,
    cn_scale: float,
) -> BodyLoads:
    """Eq. 6 loads plus damping, referred exactly to the CoM and to the body origin.

    ``tables`` the packed database, ``com_B`` CoM in body axes from the body origin (m);
    ``omega_air_B`` body rate relative to the air (the rotating atmosphere), rad/s. Roll, pitch
    and yaw moments use their own reference lengths L_l, L_m, L_n; the damping moment is
    q S [L_l clp p L_l, L_m cmq q L_m, L_n cnr r L_n] / (2 max(V, V_min)). ``cx_scale`` scales
    the axial and ``cn_scale`` the normal/side coefficients (dispersions).
    """
    zero = (0.0, 0.0, 0.0)
    if state.q_dyn == 0.0:
        return BodyLoads(zero, zero, zero, False)
    c = lookup_tables(tables, state.mach, state.alpha, state.beta, state.alpha_tot)
    h = tables.header
    area, l_roll, l_pitch, l_yaw = h[0], h[1], h[2], h[3]
    qs = state.q_dyn * area
    fx, fy, fz = -qs * c.cx * cx_scale, -qs * c.cy * cn_scale, -qs * c.cz * cn_scale
    k = 0.5 / max(state.airspeed, h[8])
    p, q, r = omega_air_B
    mx = qs * l_roll * (c.cl + c.clp * p * l_roll * k)
    my = qs * l_pitch * (c.cm * cn_scale + c.cmq * q * l_pitch * k)
    mz = qs * l_yaw * (c.cn * cn_scale + c.cnr * r * l_yaw * k)
    cx_, cy_, cz_ = com_B
    if h[4] == 0.0:  # moments given about the CoM
        rx, ry, rz = cx_, cy_, cz_
    else:
        rx, ry, rz = h[5], h[6], h[7]
    # About the origin: M_O = M_ref + r_ref x F; about the CoM: M_C = M_O - r_com x F.
    mox = mx + ry * fz - rz * fy
    moy = my + rz * fx - rx * fz
    moz = mz + rx * fy - ry * fx
    return BodyLoads(
        (fx, fy, fz),
        (mox - (cy_ * fz - cz_ * fy), moy - (cz_ * fx - cx_ * fz), moz - (cx_ * fy - cy_ * fx)),
        (mox, moy, moz),
        c.clamped,
    )


@kernel
def drag_force(drag, area: float, state: AeroState) -> tuple[float, float, float]:
    """Drag exactly along the air-relative velocity: F_B = -q S C_D(Mach) (u, v, w) / V (N,
    body axes), acting at the CoM. ``drag`` (2, n): Mach grid and C_D, linear in Mach and held
    beyond the ends (one column: constant C_D)."""
    if state.q_dyn == 0.0:
        return 0.0, 0.0, 0.0
    n = drag.shape[1]
    i, w, _ = locate(drag[0], n, state.mach)
    cd = drag[1, i] if n == 1 else drag[1, i] + w * (drag[1, i + 1] - drag[1, i])
    k = -state.q_dyn * area * cd / state.airspeed
    return k * state.u, k * state.v, k * state.w


class FinLoad(NamedTuple):
    """Normal force on one fin along its z-axis (N), its hinge moment about y_F (N m), local
    angle of attack (rad) and dynamic pressure (Pa)."""

    force_z: float
    hinge_moment: float
    alpha: float
    q_dyn: float


@kernel
def fin_load(v_air_F, density: float, area: float, cn_max: float, cp_F) -> FinLoad:
    """F = -q_F c_N,max A_F sin(alpha_F) along z_F (paper eq. 13-15).

    ``v_air_F`` air-relative velocity of the fin's centre of pressure in fin axes (m/s),
    ``cp_F`` the centre of pressure in the fin's hinge frame (m).
    """
    u, _, w = v_air_F
    q = 0.5 * density * (v_air_F[0] ** 2 + v_air_F[1] ** 2 + w * w)
    if q == 0.0:
        return FinLoad(0.0, 0.0, 0.0, 0.0)
    alpha = math.atan2(w, u)
    force = -q * cn_max * area * math.sin(alpha)
    # Hinge moment about y_F of a force along z_F at cp: (r x F)_y = -r_x F_z.
    return FinLoad(force, -cp_F[0] * force, alpha, q)
