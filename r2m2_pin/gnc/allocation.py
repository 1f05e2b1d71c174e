"""Control allocation of fins and thrust vectoring, compiled (the hot part of
:class:`r2m2_pin.gnc.Allocator`, and its RCS selection, which runs only when an axis is past
its deadband).

Fins (paper section 2.6.3): each fin first nulls its local angle of attack from the air
velocity at its centre of pressure (in reversed flow, engines first, the null is -atan(w_f /
u_f) and a deflection acts with the opposite sign). ``share`` or ``moment`` then add the
minimum-norm deflections giving half or all of the commanded moment, linearised as
dF/d delta = -q c_N,max A cos(alpha_F) along z_F at the centre of pressure, and clip.

TVC: gimbal moments linearised about zero deflection, thrust direction n ~ (1, d_yaw,
-d_pitch), so dM/d_pitch = r x (0, 0, -T) = (-r_y T, r_x T, 0) and dM/d_yaw = (-r_z T, 0,
r_x T) with r the pivot from the CoM (body axes). ``equal`` gives every engine the same
deflection; ``weighted`` the minimum-norm solution with weights limit^2. Below a fraction
``min_effectiveness`` of the full-thrust pitch authority the gimbals stay at zero.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel

FINS = ("locked", "null_alpha", "share", "moment")
TVC = ("equal", "weighted")


@kernel
def solve3(A, b0: float, b1: float, b2: float, eps: float):
    """x of (A + eps I) x = b for a symmetric 3x3 A, by the adjugate."""
    a, b_, c = A[0, 0] + eps, A[0, 1], A[0, 2]
    d, e, f = A[1, 1] + eps, A[1, 2], A[2, 2] + eps
    c00, c01, c02 = d * f - e * e, c * e - b_ * f, b_ * e - c * d
    c11, c12, c22 = a * f - c * c, b_ * c - a * e, a * d - b_ * b_
    det = a * c00 + b_ * c01 + c * c02
    return (
        (c00 * b0 + c01 * b1 + c02 * b2) / det,
        (c01 * b0 + c11 * b1 + c12 * b2) / det,
        (c02 * b0 + c12 * b1 + c22 * b2) / det,
    )


@kernel
def fins_and_tvc(fin_mode, tvc_mode, q_dyn, com, omega_rel, v_air, M_cmd, hinge_cp, R_AF,
                 fin_limit, fin_z, fin_hz, fin_cn_area, throttle, thrust_max, engine_on,
                 gimballed, pivot, tmax, min_effectiveness, gimbal_limit, fins, gimbal,
                 achieved) -> None:  # fmt: skip
    """Fin deflections (rad) into ``fins``, gimbal angles (pitch, yaw per gimballed engine,
    rad) into ``gimbal`` and the moment they give (N m, body axes) into ``achieved``, for the
    commanded moment ``M_cmd`` (N m). ``fin_mode``/``tvc_mode`` index FINS/TVC; ``com`` (m),
    ``omega_rel`` (rad/s, relative to the rotating air), ``v_air`` (m/s), body axes;
    ``hinge_cp`` (nf, 3) centres of pressure, ``R_AF`` (nf, 3, 3), ``fin_z`` (nf, 3),
    ``fin_hz`` (3, nf) = h x z_F, ``fin_cn_area`` (nf,) c_N,max A; ``pivot`` (ng, 3) and
    ``tmax`` (ng,) of the gimballed engines ``gimballed`` (indices into ``throttle``,
    ``thrust_max`` and ``engine_on``)."""
    nf = fins.shape[0]
    cx, cy, cz = com[0], com[1], com[2]
    fm0, fm1, fm2 = 0.0, 0.0, 0.0
    for k in range(nf):
        fins[k] = 0.0
    if nf > 0 and q_dyn > 0.0 and fin_mode != 0:
        wx, wy, wz = omega_rel[0], omega_rel[1], omega_rel[2]
        ux, uy, uz = v_air[0], v_air[1], v_air[2]
        cos_a = np.ones(nf)
        for k in range(nf):
            px, py, pz = hinge_cp[k, 0] - cx, hinge_cp[k, 1] - cy, hinge_cp[k, 2] - cz
            vx, vy, vz = ux + wy * pz - wz * py, uy + wz * px - wx * pz, uz + wx * py - wy * px
            R = R_AF[k]
            u_f = R[0, 0] * vx + R[1, 0] * vy + R[2, 0] * vz
            w_f = R[0, 2] * vx + R[1, 2] * vy + R[2, 2] * vz
            if u_f > 1.0:
                fins[k] = -math.atan2(w_f, u_f)
            elif u_f < -1.0:
                fins[k] = -math.atan(w_f / u_f)
                cos_a[k] = -1.0
        null = fins.copy()
        B = np.zeros((3, nf))
        if fin_mode >= 2:
            share = 0.5 if fin_mode == 2 else 1.0
            for k in range(nf):
                z0, z1, z2 = fin_z[k, 0], fin_z[k, 1], fin_z[k, 2]
                gain = -q_dyn * fin_cn_area[k]
                if fin_mode == 3:
                    gain = gain * cos_a[k]
                B[0, k] = (fin_hz[0, k] - (cy * z2 - cz * z1)) * gain
                B[1, k] = (fin_hz[1, k] - (cz * z0 - cx * z2)) * gain
                B[2, k] = (fin_hz[2, k] - (cx * z1 - cy * z0)) * gain
            BBt = np.zeros((3, 3))
            for i in range(3):
                for j in range(3):
                    acc = 0.0
                    for k in range(nf):
                        acc += B[i, k] * B[j, k]
                    BBt[i, j] = acc
            x0, x1, x2 = solve3(BBt, share * M_cmd[0], share * M_cmd[1], share * M_cmd[2], 1e-9)
            for k in range(nf):
                fins[k] += B[0, k] * x0 + B[1, k] * x1 + B[2, k] * x2
        for k in range(nf):
            fins[k] = min(max(fins[k], -fin_limit[k]), fin_limit[k])
        if fin_mode >= 2:
            for k in range(nf):
                d = fins[k] - null[k]
                fm0 += B[0, k] * d
                fm1 += B[1, k] * d
                fm2 += B[2, k] * d
    achieved[0], achieved[1], achieved[2] = fm0, fm1, fm2
    ng = gimballed.shape[0]
    for i in range(2 * ng):
        gimbal[i] = 0.0
    if ng == 0:
        return
    m1, m2 = M_cmd[1] - fm1, M_cmd[2] - fm2
    m0 = M_cmd[0] - fm0
    full, by = 0.0, 0.0
    T = np.empty(ng)
    for i in range(ng):
        e = gimballed[i]
        T[i] = throttle[e] * thrust_max[e] * engine_on[e]
        rx = pivot[i, 0] - cx
        full += tmax[i] * abs(rx)
        by += rx * T[i]
    if not (full > 0.0 and abs(by) > min_effectiveness * full):
        return
    B = np.zeros((3, 2 * ng))
    for i in range(ng):
        rx, ry, rz = pivot[i, 0] - cx, pivot[i, 1] - cy, pivot[i, 2] - cz
        B[0, 2 * i], B[1, 2 * i] = -ry * T[i], rx * T[i]
        B[0, 2 * i + 1], B[2, 2 * i + 1] = -rz * T[i], rx * T[i]
    if tvc_mode == 0:  # the same deflection on every engine
        for i in range(ng):
            gimbal[2 * i] = m1 / by
            gimbal[2 * i + 1] = m2 / by
    else:  # weighted minimum norm, weights limit^2
        A = np.zeros((3, 3))
        for r in range(3):
            for c in range(3):
                acc = 0.0
                for j in range(2 * ng):
                    acc += B[r, j] * gimbal_limit[j] ** 2 * B[c, j]
                A[r, c] = acc
        x0, x1, x2 = solve3(A, m0, m1, m2, 1e-12)
        for j in range(2 * ng):
            gimbal[j] = gimbal_limit[j] ** 2 * (B[0, j] * x0 + B[1, j] * x1 + B[2, j] * x2)
    for j in range(2 * ng):
        g = min(max(gimbal[j], -gimbal_limit[j]), gimbal_limit[j])
        gimbal[j] = g
        achieved[0] += B[0, j] * g
        achieved[1] += B[1, j] * g
        achieved[2] += B[2, j] * g


EXACT_RCS = 12  # thrusters up to which the on/off selection enumerates every combination


@kernel
def rcs_select(A, demand, weight, out) -> float:
    """On/off RCS selection: the thruster set s (``out``, 1.0 on) minimising
    sum_i (weight_i (A s - demand)_i)^2, with A (3, n) each thruster's moment about the CoM
    (N m, body axes) and ``demand`` the moment wanted (N m; 0 on axes that must not be
    disturbed). Exact by enumeration up to EXACT_RCS thrusters (ties go to fewer thrusters);
    beyond, greedy: add, then drop, the thruster that lowers the cost most, until none does.
    Returns the cost."""
    n = A.shape[1]
    for j in range(n):
        out[j] = 0.0
    d0, d1, d2 = demand[0] * weight[0], demand[1] * weight[1], demand[2] * weight[2]
    if n <= EXACT_RCS:
        best, best_mask, best_count = d0 * d0 + d1 * d1 + d2 * d2, 0, 0
        for mask in range(1, 1 << n):
            m0 = m1 = m2 = 0.0
            count = 0
            for j in range(n):
                if mask >> j & 1:
                    m0 += A[0, j]
                    m1 += A[1, j]
                    m2 += A[2, j]
                    count += 1
            e0, e1, e2 = m0 * weight[0] - d0, m1 * weight[1] - d1, m2 * weight[2] - d2
            cost = e0 * e0 + e1 * e1 + e2 * e2
            tie = abs(cost - best) <= 1e-12 * best
            if (cost < best and not tie) or (tie and count < best_count):
                best, best_mask, best_count = cost, mask, count
        for j in range(n):
            if best_mask >> j & 1:
                out[j] = 1.0
        return best
    m0 = m1 = m2 = 0.0
    best = d0 * d0 + d1 * d1 + d2 * d2
    while True:
        pick, pick_cost = -1, best
        for j in range(n):
            sign = -1.0 if out[j] > 0.5 else 1.0
            e0 = (m0 + sign * A[0, j]) * weight[0] - d0
            e1 = (m1 + sign * A[1, j]) * weight[1] - d1
            e2 = (m2 + sign * A[2, j]) * weight[2] - d2
            cost = e0 * e0 + e1 * e1 + e2 * e2
            if cost < pick_cost * (1.0 - 1e-12):
                pick, pick_cost = j, cost
        if pick < 0:
            return best
        sign = -1.0 if out[pick] > 0.5 else 1.0
        out[pick] = 1.0 if sign > 0.0 else 0.0
        m0 += sign * A[0, pick]
        m1 += sign * A[1, pick]
        m2 += sign * A[2, pick]
        best = pick_cost
