"""The navigation filter's per-frame work in compiled code: the frame's mechanisation and
covariance propagation, the solution history, and the GNSS and altimeter corrections.

State arrays (r2m2_pin.estimation.navigator): ``S`` (21,) the IMU station's PCI position r (m),
velocity v (m/s), attitude R_IB (row-major) and the bias estimates (gyro rad/s, accelerometer
m/s^2); ``P`` (15, 15) the error covariance (r2m2_pin.estimation.ekf); ``C`` (9,) the corrections
applied so far (r, v, theta), summed. The history keeps the solution at the last K frames:
``HT`` (K,) times, ``HS`` (K, 15) r, v, R, ``HC`` (K, 9) the corrections summed then, and
``Hi`` (2,) the next slot and the count.
"""

from __future__ import annotations

import math

import numpy as np

from ..aero.database import AeroTables
from ..environment.frames import geodetic_xyz
from ..force_unpack import _f1, _f2, _f3
from ..forces import pack_arrays
from ..jit import kernel
from ..navigation import N_VALUES, navigation_values
from ..sensors.kinematics import so3_exp
from .ekf import N, predict, update
from .ins import mechanise
from .knowledge import knowledge


@kernel
def frame_step(S, P, dtheta, dv, h: float, grav, taus, q, t: float, f_mean, omega, HT, HS, HC,
               Hi, C, throttle, mdot, burnt, flowing: bool) -> None:  # fmt: skip
    """One IMU frame: mechanise its samples, propagate P over it, keep the solution at ``t``
    in the history, and if ``flowing`` add the propellant burnt at the commanded
    ``throttle`` (per engine, nominal mass flows ``mdot`` kg/s) to ``burnt`` (kg)."""
    n = dtheta.shape[0]
    r, v, R, bias = S[0:3], S[3:6], S[6:15].reshape(3, 3), S[15:21]
    if n > 0:
        R0 = R.copy()
        mechanise(r, v, R, bias, dtheta, dv, h, grav[0], grav[1], grav[2], grav[3], f_mean,
                  omega)  # fmt: skip
        T = n * h
        predict(P, 0.5 * (R0 + R), f_mean, r, T, grav[0], taus[0], taus[1], q)
        for e in range(throttle.size if flowing else 0):
            if throttle[e] > 0.0:
                burnt[e] += throttle[e] * mdot[e] * T
    push(t, S, C, HT, HS, HC, Hi)


@kernel
def push(t: float, S, C, HT, HS, HC, Hi) -> None:
    """Keep the solution (r, v, R) at ``t`` and the corrections summed so far."""
    k, K = Hi[0], HT.size
    HT[k] = t
    for i in range(15):
        HS[k, i] = S[i]
    for i in range(9):
        HC[k, i] = C[i]
    Hi[0] = (k + 1) % K
    Hi[1] = min(Hi[1] + 1, K)


@kernel
def history_at(t: float, HT, HS, HC, Hi, C, r, v, R) -> None:
    """The solution at the past time ``t``: cubic Hermite in position, linear in velocity
    between the two frames around it (the nearer frame's attitude), plus the corrections made
    since then, so that no measurement counts twice."""
    K, count, last = HT.size, Hi[1], (Hi[0] - 1) % HT.size
    a = b = last
    s = 0.0
    for m in range(count - 1):  # from the newest back
        k1 = (last - m) % K
        k0 = (last - m - 1) % K
        if HT[k0] <= t <= HT[k1] + 1e-9:
            a, b = k0, k1
            span = HT[k1] - HT[k0]
            s = 0.0 if span <= 0.0 else (t - HT[k0]) / span
            break
        if m == count - 2:  # older than the history: its oldest frame
            a = b = k0
    T = HT[b] - HT[a]
    s2, s3 = s * s, s * s * s
    h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
    near = b if s >= 0.5 else a
    d = np.empty(9)
    for i in range(9):
        d[i] = C[i] - HC[near, i]
    for i in range(3):
        r[i] = (h00 * HS[a, i] + h10 * T * HS[a, 3 + i] + h01 * HS[b, i]
                + h11 * T * HS[b, 3 + i] + d[i])  # fmt: skip
        v[i] = HS[a, 3 + i] + s * (HS[b, 3 + i] - HS[a, 3 + i]) + d[3 + i]
    E = np.empty((3, 3))
    so3_exp(d[6], d[7], d[8], E)
    for i in range(3):
        for j in range(3):
            R[i, j] = (E[i, 0] * HS[near, 6 + j] + E[i, 1] * HS[near, 9 + j]
                       + E[i, 2] * HS[near, 12 + j])  # fmt: skip


@kernel
def inject(S, C, dx) -> None:
    """Apply the correction dx (15,) to the solution and count it in C."""
    for i in range(6):
        S[i] += dx[i]
    E = np.empty((3, 3))
    so3_exp(dx[6], dx[7], dx[8], E)
    R = S[6:15].reshape(3, 3)
    Rn = E @ R
    for i in range(3):
        for j in range(3):
            R[i, j] = Rn[i, j]
    for i in range(6):
        S[15 + i] += dx[9 + i]
    for i in range(9):
        C[i] += dx[i]


@kernel
def _R_IE(theta: float, R) -> None:
    c, s = math.cos(theta), math.sin(theta)
    R[0, 0], R[0, 1], R[0, 2] = c, -s, 0.0
    R[1, 0], R[1, 1], R[1, 2] = s, c, 0.0
    R[2, 0], R[2, 1], R[2, 2] = 0.0, 0.0, 1.0


@kernel
def _skew_into(a0: float, a1: float, a2: float, M, r0: int, c0: int, sign: float) -> None:
    """M[r0:r0+3, c0:c0+3] = sign [a x]."""
    M[r0, c0 + 1], M[r0, c0 + 2] = -sign * a2, sign * a1
    M[r0 + 1, c0], M[r0 + 1, c0 + 2] = sign * a2, -sign * a0
    M[r0 + 2, c0], M[r0 + 2, c0 + 1] = -sign * a1, sign * a0


@kernel
def gnss_correct(S, P, C, HT, HS, HC, Hi, t_fix: float, z_r_E, z_v_E, sigma_r_N, sigma_v_N,
                 lever_B, omega, planet, gate: float, dx) -> bool:  # fmt: skip
    """A GNSS fix valid at ``t_fix`` (s): antenna PCPF position ``z_r_E`` (m) and planet-
    relative velocity ``z_v_E`` (m/s), 1-sigma per N axis; ``lever_B`` antenna minus IMU (m);
    ``planet`` (rotation angle at t = 0, rate rad/s, equatorial radius m, e^2). Innovation
    against the solution at t_fix, correction of the current one; False if gated out."""
    R_IE = np.empty((3, 3))
    _R_IE(planet[0] + planet[1] * t_fix, R_IE)
    w = planet[1]
    z_r = R_IE @ z_r_E
    z_v = R_IE @ z_v_E
    z_v[0] -= w * z_r[1]  # + omega_planet x r
    z_v[1] += w * z_r[0]
    r, v, R = np.empty(3), np.empty(3), np.empty((3, 3))
    history_at(t_fix, HT, HS, HC, Hi, C, r, v, R)
    wl = np.empty(3)
    wl[0] = omega[1] * lever_B[2] - omega[2] * lever_B[1]
    wl[1] = omega[2] * lever_B[0] - omega[0] * lever_B[2]
    wl[2] = omega[0] * lever_B[1] - omega[1] * lever_B[0]
    Rl, Rwl = R @ lever_B, R @ wl
    y = np.empty(6)
    for i in range(3):
        y[i] = z_r[i] - r[i] - Rl[i]
        y[3 + i] = z_v[i] - v[i] - Rwl[i]
    Rc = S[6:15].reshape(3, 3)
    cl, cwl = Rc @ lever_B, Rc @ wl
    H = np.zeros((6, N))
    for i in range(3):
        H[i, i] = 1.0
        H[3 + i, 3 + i] = 1.0
    _skew_into(cl[0], cl[1], cl[2], H, 0, 6, -1.0)
    _skew_into(cwl[0], cwl[1], cwl[2], H, 3, 6, -1.0)
    # the local frame at the fix: R_IN = R_IE R_EN(lat, lon)
    lat, lon, _ = geodetic_xyz(planet[2], planet[3], z_r_E[0], z_r_E[1], z_r_E[2])
    sp, cp, sl, cl_ = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    R_EN = np.array([[-sp * cl_, -sl, -cp * cl_], [-sp * sl, cl_, -cp * sl], [cp, 0.0, -sp]])
    R_IN = R_IE @ R_EN
    Rm = np.zeros((6, 6))
    for i in range(3):
        for j in range(3):
            a = b = 0.0
            for k in range(3):
                a += R_IN[i, k] * sigma_r_N[k] ** 2 * R_IN[j, k]
                b += R_IN[i, k] * sigma_v_N[k] ** 2 * R_IN[j, k]
            Rm[i, j], Rm[3 + i, 3 + j] = a, b
    nis = update(P, H, y, Rm, gate, dx)
    if not nis <= gate:
        return False
    inject(S, C, dx)
    return True


@kernel
def range_correct(S, P, C, HT, HS, HC, Hi, t_s: float, rho: float, sigma: float, lever_B,
                  boresight_B, ground_E, up_E, planet, gate: float, dx) -> int:  # fmt: skip
    """An altimeter range ``rho`` (m, 1-sigma ``sigma``) valid at ``t_s`` along
    ``boresight_B`` to the plane through ``ground_E`` normal to ``up_E`` (PCPF); ``lever_B``
    altimeter minus IMU (m). 1: applied, 0: gated out, -1: geometry not valid (above no
    ground, grazing beam)."""
    R_IE = np.empty((3, 3))
    _R_IE(planet[0] + planet[1] * t_s, R_IE)
    up, ground = R_IE @ up_E, R_IE @ ground_E
    r, v, R = np.empty(3), np.empty(3), np.empty((3, 3))
    history_at(t_s, HT, HS, HC, Hi, C, r, v, R)
    Rl, b = R @ lever_B, R @ boresight_B
    h = 0.0
    c = 0.0
    for i in range(3):
        h += up[i] * (r[i] + Rl[i] - ground[i])
        c -= up[i] * b[i]
    if h <= 0.0 or c <= 0.1:
        return -1
    H = np.zeros((1, N))
    bu = (b[1] * up[2] - b[2] * up[1], b[2] * up[0] - b[0] * up[2], b[0] * up[1] - b[1] * up[0])
    lu = (Rl[1] * up[2] - Rl[2] * up[1], Rl[2] * up[0] - Rl[0] * up[2],
          Rl[0] * up[1] - Rl[1] * up[0])  # fmt: skip
    for i in range(3):
        H[0, i] = up[i] / c
        H[0, 6 + i] = (h / (c * c)) * bu[i] + lu[i] / c
    y = np.array([rho - h / c])
    Rm = np.array([[sigma * sigma]])
    nis = update(P, H, y, Rm, gate, dx)
    if not nis <= gate:
        return 0
    inject(S, C, dx)
    return 1


NAV_OUT = N_VALUES + 37  # navigation_values, mass, com_B (3), inertia diagonal (3), then
INERTIA_AT = N_VALUES + 7  # the inertia as a 3 x 3 matrix (row-major, by nav_solution)
SOLUTION_AT = N_VALUES + 16  # and the filter's solution S (21,) at the output


@kernel
def nav_output(S, omega, station_B, table, m_full: float, m_empty: float, burnt: float, env,
               t: float, out) -> None:  # fmt: skip
    """The navigation solution of the CoM into ``out`` (NAV_OUT,): r2m2_pin.navigation's
    navigation_values (0..N_VALUES-1), then the bookkept mass (kg), the nominal CoM (m, body
    axes) and diagonal inertia (kg m^2) at that mass, interpolated in ``table`` (rows of
    mass decreasing, CoM, inertia: r2m2_pin.fsw.vehicle.mass_table; held past its ends);
    ``m_full``/``m_empty`` bound the mass (kg); ``burnt`` kg of propellant used."""
    mass = min(max(m_full - burnt, m_empty), m_full)
    com_B, inertia_B = np.empty(3), np.empty(3)
    n = table.shape[0]
    k, w = n - 1, 0.0
    if mass >= table[0, 0]:
        k = 0
    elif mass > table[n - 1, 0]:
        k = 0
        while table[k + 1, 0] > mass:
            k += 1
        w = (table[k, 0] - mass) / (table[k, 0] - table[k + 1, 0])
    k1 = min(k + 1, n - 1)
    for i in range(3):
        com_B[i] = table[k, 1 + i] + w * (table[k1, 1 + i] - table[k, 1 + i])
        inertia_B[i] = table[k, 4 + i] + w * (table[k1, 4 + i] - table[k, 4 + i])
    r, v, R = S[0:3], S[3:6], S[6:15].reshape(3, 3)
    base, com_W, h_lin, inertia_W = np.empty(3), np.empty(3), np.empty(3), np.empty((3, 3))
    com_frame(r, v, R, omega, station_B, com_B, inertia_B, mass, base, com_W, h_lin, inertia_W)
    navigation_values(env, t, base, com_W, h_lin, mass, R, inertia_W, out)
    out[N_VALUES] = mass
    for i in range(3):
        out[N_VALUES + 1 + i] = com_B[i]
        out[N_VALUES + 4 + i] = inertia_B[i]


@kernel
def com_frame(r, v, R, omega, station_B, com_B, inertia_B, mass: float, base, com_W, h_lin,
              inertia_W) -> None:  # fmt: skip
    """From the station's PCI position ``r`` (m), velocity ``v`` (m/s), attitude ``R`` and body
    rate ``omega`` (rad/s): the base origin ``base`` (m), the CoM offset ``com_W`` (m, PCI axes),
    the linear momentum ``h_lin`` (kg m/s) and the inertia ``inertia_W`` (kg m^2, PCI axes) of
    the nominal CoM ``com_B`` and diagonal inertia ``inertia_B`` (body axes)."""
    a0, a1, a2 = com_B[0] - station_B[0], com_B[1] - station_B[1], com_B[2] - station_B[2]
    wa = (omega[1] * a2 - omega[2] * a1, omega[2] * a0 - omega[0] * a2,
          omega[0] * a1 - omega[1] * a0)  # fmt: skip
    for i in range(3):
        com_W[i] = R[i, 0] * com_B[0] + R[i, 1] * com_B[1] + R[i, 2] * com_B[2]
        base[i] = r[i] - (R[i, 0] * station_B[0] + R[i, 1] * station_B[1] + R[i, 2] * station_B[2])
        h_lin[i] = mass * (v[i] + R[i, 0] * wa[0] + R[i, 1] * wa[1] + R[i, 2] * wa[2])
        for j in range(3):
            inertia_W[i, j] = (R[i, 0] * inertia_B[0] * R[j, 0] + R[i, 1] * inertia_B[1] * R[j, 1]
                               + R[i, 2] * inertia_B[2] * R[j, 2])  # fmt: skip


# ---------------------------------------------------------------------------- packed frame
# A compiled call pays about 0.1 us per array it is handed. The navigation task's arrays are
# therefore views of two buffers, the filter's W (fixed size) and the vehicle's V (rebuilt per
# vehicle data), each with its table of offsets, and one frame is two calls.

#: the filter buffer W: S, P (15 x 15), corrections C, the frame's mean specific force
#: (m/s^2, PCI) and body rate (rad/s), knowledge K (r2m2_pin.estimation.knowledge), process
#: noise q, bias time constants (s), history times, solutions (K x 15) and corrections (K x 9),
#: the last output (NAV_OUT) and scalars (mass correction time s, a last output exists 1/0)
W_FIELDS = ("S", "P", "C", "f_mean", "omega", "K", "q", "taus", "HT", "HS", "HC", "last",
            "scalars")  # fmt: skip
#: the vehicle buffer V: nominal mass flow (kg/s), propellant burnt (kg), throttle last held,
#: full thrust (N), per engine; the mass table (r2m2_pin.fsw.vehicle.mass_table, row-major),
#: the kernels' environment constants, (full, empty) mass (kg) and gravity (gm, radius, J2, J3)
V_FIELDS = ("mdot", "burnt", "held", "thrust_max", "table", "env", "masses", "gravity")


def filter_sizes(history: int) -> list[int]:
    """Sizes of the W_FIELDS for a history of ``history`` frames."""
    return [21, 225, 9, 3, 3, 5, 4, 2, history, 15 * history, 9 * history, NAV_OUT, 2]


def vehicle_sizes(engines: int, table_rows: int, env: int) -> list[int]:
    """Sizes of the V_FIELDS."""
    return [engines, engines, engines, engines, 7 * table_rows, env, 2, 4]


def packed_buffer(sizes) -> tuple[np.ndarray, np.ndarray]:
    """(zeroed buffer, offsets (n + 1,)) for fields of the given sizes."""
    offsets = np.zeros(len(sizes) + 1, np.int64)
    offsets[1:] = np.cumsum(sizes)
    return np.zeros(int(offsets[-1])), offsets


def unpack_views(buffer, offsets, names) -> dict[str, np.ndarray]:
    """The named fields of a packed buffer, as views (1-D)."""
    return {n: buffer[offsets[i] : offsets[i + 1]] for i, n in enumerate(names)}


def pack_aero(tables):
    """An AeroTables as r2m2_pin.forces.pack_arrays buffers (floats, ints, layout)."""
    arrays = [np.asarray(a) for a in tables]
    return pack_arrays(arrays, [a.dtype.kind == "i" for a in arrays])


@kernel
def unpack_aero(f, i, lay):
    """The AeroTables of :func:`pack_aero`'s buffers, as views."""
    return AeroTables(
        _f1(f, lay[0]), _f1(f, lay[1]), _f1(i, lay[2]), _f1(i, lay[3]), _f2(f, lay[4]),
        _f3(f, lay[5]), _f1(f, lay[6]), _f3(f, lay[7]),
    )  # fmt: skip


@kernel
def nav_frame(W, LW, V, LV, Hi, dtheta, dv, h: float, t: float, throttle, commanded: bool,
              aero_f, aero_i, aero_l, has_aero: bool) -> None:  # fmt: skip
    """One IMU frame on the packed buffers (W_FIELDS, V_FIELDS): :func:`frame_step`, the
    propellant flowing at the commanded ``throttle`` while the engines are believed firing,
    then r2m2_pin.estimation.knowledge (if ``commanded``: a throttle of this vehicle)."""
    S, P, C = W[LW[0] : LW[1]], W[LW[1] : LW[2]].reshape((15, 15)), W[LW[2] : LW[3]]
    f_mean, omega, K = W[LW[3] : LW[4]], W[LW[4] : LW[5]], W[LW[5] : LW[6]]
    q, taus, HT = W[LW[6] : LW[7]], W[LW[7] : LW[8]], W[LW[8] : LW[9]]
    nh = HT.size
    HS, HC = W[LW[9] : LW[10]].reshape((nh, 15)), W[LW[10] : LW[11]].reshape((nh, 9))
    last, scalars = W[LW[11] : LW[12]], W[LW[12] : LW[13]]
    mdot, burnt, held, thrust_max = (
        V[LV[0] : LV[1]],
        V[LV[1] : LV[2]],
        V[LV[2] : LV[3]],
        V[LV[3] : LV[4]],
    )
    masses, grav = V[LV[6] : LV[7]], V[LV[7] : LV[8]]
    flowing = commanded and K[0] > 0.5
    frame_step(S, P, dtheta, dv, h, grav, taus, q, t, f_mean, omega, HT, HS, HC, Hi, C,
               throttle, mdot, burnt, flowing)  # fmt: skip
    if commanded:
        total = 0.0
        for e in range(burnt.size):
            total += burnt[e]
        knowledge(K, held, throttle, thrust_max, S[6:15], f_mean, total, masses[0], masses[1], t,
                  h * dtheta.shape[0], scalars[0], last, scalars[1] > 0.5,
                  unpack_aero(aero_f, aero_i, aero_l), has_aero)  # fmt: skip


@kernel
def nav_solution(W, LW, V, LV, station_B, t: float, out) -> None:
    """:func:`nav_output` on the packed buffers, kept as the last output."""
    S, omega, K = W[LW[0] : LW[1]], W[LW[4] : LW[5]], W[LW[5] : LW[6]]
    last, scalars = W[LW[11] : LW[12]], W[LW[12] : LW[13]]
    burnt, table, env, masses = (
        V[LV[1] : LV[2]],
        V[LV[4] : LV[5]],
        V[LV[5] : LV[6]],
        V[LV[6] : LV[7]],
    )
    total = 0.0
    for e in range(burnt.size):
        total += burnt[e]
    nav_output(S, omega, station_B, table.reshape((table.size // 7, 7)), masses[0], masses[1],
               total - K[2], env, t, out)  # fmt: skip
    for i in range(9):
        out[INERTIA_AT + i] = out[N_VALUES + 4 + i // 3] if i % 4 == 0 else 0.0
    for i in range(21):
        out[SOLUTION_AT + i] = S[i]
    for i in range(out.size):
        last[i] = out[i]
    scalars[1] = 1.0
