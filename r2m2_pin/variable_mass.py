"""Variable-mass corrections to Pinocchio's rigid-body equations (paper eq. 9-10).

Pinocchio integrates d/dt (I w) = M for the *instantaneous* mass properties, i.e.
I w_dot + w x I w = M. For a body whose mass leaves through nozzle exits, Eke's control-volume
equations (NASA CR-1998-208246, 1998; Eke & Mao, Int. J. Mech. Eng. Educ. 28, 2000) about the
moving mass centre C read, with internal relative flow neglected except at the exits,

    I w_dot + w x I w = M_ext - Idot w - sum_e mdot_e J_e w,        (A)
    m a_C = F_ext + F_thrust - 2 sum_e mdot_e w x r_e,               (B)

mdot_e >= 0 the flow out of exit e, r_e the exit centre relative to C and
J_e = avg over the exit disk of (|r|^2 E - r r^T)
    = (|r_e|^2 + R_e^2/2) E - r_e r_e^T - (R_e^2/4)(E - n_e n_e^T)
(n_e the nozzle axis, R_e the exit radius; with n_e = x this is the matrix of paper eq. 10c).

Signs, derived for a body spinning about its symmetry axis x at rate p: its axial angular
momentum I_xx p changes only by what the leaving gas carries, mdot R_e^2/2 p, so
d(I_xx p)/dt = Idot_xx p + I_xx p_dot = -mdot J_xx p, which is (A). Hence the corrections applied
as external couples on the base body are

    M_Idot = -Idot w     (Idot = dI_C/dt from the tank models; Idot <= 0 as mass leaves),
    M_jet  = -sum_e mdot_e J_e w   (J_e positive semi-definite: always damping),

and the Coriolis force F_C2 = -2 sum_e mdot_e w x r_e acts at C (paper eq. 10a). For a
uniform-burn cylinder venting through its whole aft face these give a constant spin rate and a
transverse rate proportional to (m/m0)^(2 L^2 / (3 R^2 + L^2)) (see tests/validation).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel
from .vehicle.layout import VehicleLayout

# Columns of the exhaust table (one row per engine, see :func:`exhaust_table`).
EXHAUST_COLUMNS = (
    "pivot_x pivot_y pivot_z exit_offset exit_r2_quarter pitch_q yaw_q has_mount "
    "m00 m01 m02 m10 m11 m12 m20 m21 m22"
).split()


def exhaust_table(layout: VehicleLayout, pitch_q, yaw_q) -> np.ndarray:
    """(n_engines, 17) table of nozzle-exit geometry: gimbal pivot in A (m), exit offset along the
    nozzle axis from the pivot (m), R_e^2/4 (m^2), q indices of the pitch and yaw gimbal angles
    (-1 if fixed), 1 if a mounting rotation R_mount (row-major, nozzle axis n_A = R_mount n) is
    applied."""
    rows = []
    for k, e in enumerate(layout.engines):
        mount = not np.array_equal(e.R_mount, np.eye(3))
        rows.append(
            [
                *(float(c) for c in e.pivot_A),
                float(e.exit_offset),
                0.25 * e.exit_radius**2,
                float(pitch_q[k]) if e.gimballed else -1.0,
                float(yaw_q[k]) if e.gimballed else -1.0,
                1.0 if mount else 0.0,
                *np.asarray(e.R_mount, float).ravel(),
            ]
        )
    return np.array(rows, float).reshape(-1, len(EXHAUST_COLUMNS))


@kernel
def nozzle_axis(row, q) -> tuple[float, float, float]:
    """Unit nozzle axis in A of the engine of exhaust-table ``row`` at configuration ``q``: the
    gimbal joints turn x by pitch about y, then yaw about the pitched z (revolute pair)."""
    if row[5] >= 0.0:
        p, y = q[int(row[5])], q[int(row[6])]
        cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
        nx, ny, nz = cp * cy, sy, -sp * cy
    else:
        nx, ny, nz = 1.0, 0.0, 0.0
    if row[7] != 0.0:  # mounting error: n_A = R_mount n
        nx, ny, nz = (
            row[8] * nx + row[9] * ny + row[10] * nz,
            row[11] * nx + row[12] * ny + row[13] * nz,
            row[14] * nx + row[15] * ny + row[16] * nz,
        )
    return nx, ny, nz


@kernel
def exhaust_terms(table, mdot, q, com_B, omega_B):
    """Jet-damping couple M_jet = -sum mdot_e J_e w (N m) and Coriolis force
    F_C2 = -2 w x sum mdot_e r_e (N, acting at the CoM), body axes (eq. 10a-10c above).

    ``table`` the :func:`exhaust_table`, ``mdot`` (n_engines,) kg/s >= 0, ``q`` configuration,
    ``com_B`` CoM in A (m), ``omega_B`` body rate (rad/s). Returns (M_jet, F_C2) as 3-tuples.
    """
    cbx, cby, cbz = com_B
    wbx, wby, wbz = omega_B
    jxx = jyy = jzz = jxy = jxz = jyz = 0.0
    sx = sy = sz = 0.0
    for k in range(table.shape[0]):
        md = mdot[k]
        if md == 0.0:
            continue
        row = table[k]
        nx, ny, nz = nozzle_axis(row, q)
        off, r2q = row[3], row[4]
        ex = row[0] + off * nx - cbx  # exit centre relative to the CoM
        ey = row[1] + off * ny - cby
        ez = row[2] + off * nz - cbz
        sx += md * ex
        sy += md * ey
        sz += md * ez
        # J_e = (|r|^2 + R^2/4) E - r r^T + (R^2/4) n n^T
        rr = ex * ex + ey * ey + ez * ez + r2q
        jxx += md * (rr - ex * ex + r2q * nx * nx)
        jyy += md * (rr - ey * ey + r2q * ny * ny)
        jzz += md * (rr - ez * ez + r2q * nz * nz)
        jxy += md * (-ex * ey + r2q * nx * ny)
        jxz += md * (-ex * ez + r2q * nx * nz)
        jyz += md * (-ey * ez + r2q * ny * nz)
    m_jet = (
        -(jxx * wbx + jxy * wby + jxz * wbz),
        -(jxy * wbx + jyy * wby + jyz * wbz),
        -(jxz * wbx + jyz * wby + jzz * wbz),
    )
    f_cor = (
        -2.0 * (wby * sz - wbz * sy),
        -2.0 * (wbz * sx - wbx * sz),
        -2.0 * (wbx * sy - wby * sx),
    )
    return m_jet, f_cor


@kernel
def inertia_rate(tanks, states, mdots, mass: float, h):
    """dI_C/dt (kg m^2/s, body axes) of the whole vehicle due to propellant flow, as the six
    entries (xx, yy, zz, xy, xz, yz).

    ``tanks`` the model's tank table (origins in columns 0-2, see
    :func:`r2m2_pin.model.tank_table`), ``states`` the tanks' TankState rows (n_tanks, 7),
    ``mdots`` per tank (kg/s, <= 0 when draining), ``mass`` total mass (kg), ``h`` = mass x CoM
    position in the body frame (kg m, 3-tuple). Uses I_C = I_O - (|h|^2 E - h h^T)/m with I_O, h
    and m linear in the tank contents.
    """
    dixx = diyy = dizz = dixy = dixz = diyz = 0.0
    dm = dhx = dhy = dhz = 0.0
    for k in range(tanks.shape[0]):
        md = mdots[k]
        if md == 0.0:
            continue
        ox, oy, oz = tanks[k, 0], tanks[k, 1], tanks[k, 2]
        s = states[k]
        m_k, com_x, dcom_dm, dax_dm, dtr_dm = s[0], s[1], s[4], s[5], s[6]
        cx = ox + com_x
        dcx = dcom_dm * md
        dm += md
        dhx += md * cx + m_k * dcx
        dhy += md * oy
        dhz += md * oz
        # d/dt [I_own + m (|c|^2 E - c c^T)], c = (cx, oy, oz), only cx moves inside the tank
        d_own_ax, d_own_tr = dax_dm * md, dtr_dm * md
        dixx += d_own_ax + md * (oy * oy + oz * oz)
        diyy += d_own_tr + md * (cx * cx + oz * oz) + m_k * 2.0 * cx * dcx
        dizz += d_own_tr + md * (cx * cx + oy * oy) + m_k * 2.0 * cx * dcx
        dixy -= md * cx * oy + m_k * dcx * oy
        dixz -= md * cx * oz + m_k * dcx * oz
        diyz -= md * oy * oz
    hx, hy, hz = h
    inv_m = 1.0 / mass
    e = (
        2.0 * (hx * dhx + hy * dhy + hz * dhz) - dm * (hx * hx + hy * hy + hz * hz) * inv_m
    ) * inv_m
    b = dm * inv_m * inv_m
    # coefficient of the (i, j) entry of the h-terms: -(dh_i h_j + h_i dh_j)/m + b h_i h_j
    cxx = e - 2.0 * dhx * hx * inv_m + b * hx * hx
    cyy = e - 2.0 * dhy * hy * inv_m + b * hy * hy
    czz = e - 2.0 * dhz * hz * inv_m + b * hz * hz
    cxy = -(dhx * hy + hx * dhy) * inv_m + b * hx * hy
    cxz = -(dhx * hz + hx * dhz) * inv_m + b * hx * hz
    cyz = -(dhy * hz + hy * dhz) * inv_m + b * hy * hz
    return dixx - cxx, diyy - cyy, dizz - czz, dixy - cxy, dixz - cxz, diyz - cyz
