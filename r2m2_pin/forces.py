"""Everything the plant applies besides Pinocchio's own dynamics, in one compiled kernel.

:func:`applied_forces` runs once per right-hand-side evaluation, between Pinocchio's kinematics
(which give the exact CoM position and velocity and each fin joint's velocity) and its dynamics
(RNEA, CRBA). It composes the domain kernels at the CoM: geodesy, atmosphere, gravity and the air
velocity (environment), body and fin loads (aero), engine dynamics, mass flow and the
variable-mass couples (propulsion, variable_mass), RCS thrust, and the servo laws of the driven
joints (actuators). All vectors are in body axes B (= the assembly frame A) unless named otherwise;
PCI is I. The results go into preallocated arrays whose layout is given below, so a call
allocates nothing.

``sc`` (N_SCALARS,), from the named offsets below:

===================  =====================================================================
WRENCH (6)           wrench on the base joint about the base origin, B: force (N), moment (N m)
GRAVITY (3)          gravitational acceleration at the CoM, I (m/s^2)
GEODETIC (3)         geodetic latitude, longitude (rad), altitude (m) of the CoM
ATMOSPHERE (5)       temperature (K), pressure (Pa), density (kg/m^3), speed of sound (m/s),
                     viscosity (Pa s)
AERO_STATE (9)       AeroState fields (airspeed, Mach, q, alpha, beta, alpha_tot, u, v, w);
                     AERO_SET: 1 (the air data are always evaluated)
LOADS (10)           BodyLoads: F_B (N), M_C_B (N m), M_O_B (N m), clamped flag
COM_B, COM_I (3)     CoM in B and in I (m); VCOM_I (3) inertial CoM velocity in I (m/s)
ATTITUDE (9)         R_IB, row-major
M_JET, M_IDOT (3+1)  jet-damping and -Idot w couples (N m), each followed by a 1 if applied
F_CORIOLIS (3+1)     Coriolis force at the CoM (N), then a 1 if applied
WIND_N (3)           the wind at the CoM (m/s, NED)
===================  =====================================================================

``engines_out`` (3, n_engines): applied thrust (N), vacuum thrust (N), mass flow (kg/s).
``fins_out`` (3, n_fins): normal force along z_F (N), hinge moment (N m), local alpha (rad);
zero for a fin without air.
"""

from __future__ import annotations

import math

import numpy as np

from .actuators import servo_accelerations
from .aero.loads import aero_state, body_loads_of, drag_force, fin_load
from .environment.atmosphere import coesa1976, vacuum
from .environment.frames import pci_to_geodetic
from .environment.gravity import gravity_xyz
from .environment.wind import wind_at
from .force_tables import ForceTables
from .force_unpack import unpack_tables
from .jit import kernel
from .packing import leaves
from .propulsion import ambient_thrust, engine_thrust
from .variable_mass import exhaust_terms, inertia_rate

#: the slots of ``sc`` (module docstring), in order: (name, length); each offset is the sum of
#: the lengths before it (module constants are compile-time constants in numba)
SC_LAYOUT = (
    ("WRENCH", 6), ("GRAVITY", 3), ("GEODETIC", 3), ("ATMOSPHERE", 5), ("AERO_STATE", 9),
    ("AERO_SET", 1), ("LOADS", 10), ("COM_B", 3), ("COM_I", 3), ("VCOM_I", 3), ("ATTITUDE", 9),
    ("M_JET", 4), ("M_IDOT", 4), ("F_CORIOLIS", 4), ("WIND_N", 3),
)  # fmt: skip
SC_OFFSETS = dict(zip([n for n, _ in SC_LAYOUT], np.cumsum([0] + [k for _, k in SC_LAYOUT])))
(WRENCH, GRAVITY, GEODETIC, ATMOSPHERE, AERO_STATE, AERO_SET, LOADS, COM_B, COM_I, VCOM_I,
 ATTITUDE, M_JET, M_IDOT, F_CORIOLIS, WIND_N) = (
    int(SC_OFFSETS[n]) for n, _ in SC_LAYOUT
)  # fmt: skip
N_SCALARS = int(sum(k for _, k in SC_LAYOUT))

# ForceTables.env: plant options and planet constants, and their indices.
ENV_FIELDS = (
    "gm radius_equatorial j2 j3 e2 rate rotation_angle0 coesa aero fins_aero cx_scale cn_scale "
    "jet_damping coriolis inertia_rate valve_time_constant pressure_correction drag drag_area"
).split()
(GM, RADIUS, J2, J3, E2, RATE, ANGLE0, COESA, AERO, FINS_AERO, CX_SCALE, CN_SCALE) = range(12)
(JET_DAMPING, CORIOLIS, INERTIA_RATE, VALVE_TAU, PRESSURE_CORRECTION, DRAG, DRAG_AREA) = range(
    12, 19
)


def fin_table(fins, fin_q) -> np.ndarray:
    """(n_fins, 15) kernel table: q index of the hinge angle, centre of pressure in the hinge
    frame F (m, 3), R_A_F row-major (9), planform area (m^2), c_N,max."""
    rows = [
        [
            float(qi),
            *(float(c) for c in f.cp_F),
            *np.asarray(f.R_A_F, float).ravel(),
            f.area,
            f.cn_max,
        ]
        for f, qi in zip(fins, fin_q)
    ]
    return np.array(rows, float).reshape(-1, 15)


@kernel
def _set3(out, i: int, x: float, y: float, z: float) -> None:
    out[i], out[i + 1], out[i + 2] = x, y, z


@kernel
def _add3(out, i: int, x: float, y: float, z: float) -> None:
    out[i] += x
    out[i + 1] += y
    out[i + 2] += z


@kernel
def _add_wrench(sc, scale: float, w) -> None:
    """Base wrench += scale * w (a 6-vector: force, moment)."""
    for i in range(6):
        sc[WRENCH + i] += scale * w[i]


@kernel
def applied_forces(
    tb: ForceTables,
    t: float,
    q,
    v,
    x,
    mass: float,
    com_W,
    vcom_W,
    fin_v,
    wind_N,
    table_wind,
    thrust_cmd,
    engine_on,
    targets,
    jammed,
    rcs_open,
    rcs_ok,
    rcs_wrench,
    tank_states,
    sc,
    engines_out,
    fins_out,
    a,
    xdot,
) -> None:
    """Loads, flows and servo accelerations at state (t s, q, v, x) into ``sc``, ``engines_out``,
    ``fins_out`` (module docstring), ``a`` (base part zeroed, driven joints set) and ``xdot``.

    ``mass`` (kg), ``com_W``/``vcom_W`` Pinocchio's CoM relative to the base origin and inertial
    CoM velocity, world (PCI-parallel) axes; ``fin_v`` (n_fins, 6) each hinge joint's spatial
    velocity [linear, angular] in its local frame; ``wind_N`` wind (m/s, NED) at the CoM, or
    with ``table_wind`` the scenario's wind at the CoM from the tables instead; the
    held inputs: commanded thrust (N), engines on, joint targets (rad), jams, RCS valves
    commanded open, thrusters not stuck, the held RCS wrench; ``tank_states`` (n_tanks, 7).
    """
    env = tb.env
    w_e = env[RATE]
    cwx, cwy, cwz = com_W[0], com_W[1], com_W[2]
    rx, ry, rz = q[0] + cwx, q[1] + cwy, q[2] + cwz  # CoM in PCI
    qx, qy, qz, qw = q[3], q[4], q[5], q[6]
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qz * qw)
    r02 = 2.0 * (qx * qz + qy * qw)
    r10 = 2.0 * (qx * qy + qz * qw)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qx * qw)
    r20 = 2.0 * (qx * qz - qy * qw)
    r21 = 2.0 * (qy * qz + qx * qw)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    cbx = r00 * cwx + r10 * cwy + r20 * cwz  # CoM in body axes
    cby = r01 * cwx + r11 * cwy + r21 * cwz
    cbz = r02 * cwx + r12 * cwy + r22 * cwz

    # ------------------------------------------------------------ environment at the CoM
    lat, lon, alt = pci_to_geodetic(env[RADIUS], env[E2], w_e, env[ANGLE0], t, rx, ry, rz)
    atm = coesa1976(alt) if env[COESA] != 0.0 else vacuum(alt)
    gx, gy, gz = gravity_xyz(env[GM], env[RADIUS], env[J2], env[J3], rx, ry, rz)
    ux, uy, uz = -w_e * ry, w_e * rx, 0.0  # the air moves with the planet ...
    if table_wind:
        wn, we, wd = wind_at(
            tb.wind_profile, tb.wind_gusts, tb.wind_turbulence, tb.wind_params, alt, t
        )
    else:
        wn, we, wd = wind_N[0], wind_N[1], wind_N[2]
    _set3(sc, WIND_N, wn, we, wd)
    if wn != 0.0 or we != 0.0 or wd != 0.0:  # ... plus the wind, N -> E -> I
        theta = env[ANGLE0] + w_e * t
        ct, st = math.cos(theta), math.sin(theta)
        sp, cp, sl, cl = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
        ex = -sp * cl * wn - sl * we - cp * cl * wd
        ey = -sp * sl * wn + cl * we - cp * sl * wd
        ux += ct * ex - st * ey
        uy += st * ex + ct * ey
        uz += cp * wn - sp * wd
    vax, vay, vaz = vcom_W[0] - ux, vcom_W[1] - uy, vcom_W[2] - uz
    wbx, wby, wbz = v[3], v[4], v[5]

    # ------------------------------------------------------------ body aerodynamics
    # The air data are properties of the flight: always evaluated (zero in vacuum).
    fx = fy = fz = mx = my = mz = 0.0
    rho = atm.density
    for i in range(AERO_STATE, COM_B):
        sc[i] = 0.0
    state = aero_state(
        r00 * vax + r10 * vay + r20 * vaz,
        r01 * vax + r11 * vay + r21 * vaz,
        r02 * vax + r12 * vay + r22 * vaz,
        rho,
        atm.speed_of_sound,
    )
    for i in range(9):
        sc[AERO_STATE + i] = state[i]
    sc[AERO_SET] = 1.0
    mcx = mcy = mcz = 0.0
    if env[AERO] != 0.0 and rho > 0.0:
        loads = body_loads_of(
            tb.aero,
            state,
            (cbx, cby, cbz),
            (wbx - r20 * w_e, wby - r21 * w_e, wbz - r22 * w_e),
            env[CX_SCALE],
            env[CN_SCALE],
        )
        fx, fy, fz = loads.F_B
        mx, my, mz = loads.M_O_B
        mcx, mcy, mcz = loads.M_C_B
        sc[LOADS + 9] = 1.0 if loads.clamped else 0.0
    if env[DRAG] != 0.0 and rho > 0.0:  # exact drag at the CoM: no moment about it
        dx, dy, dz = drag_force(tb.drag, env[DRAG_AREA], state)
        fx, fy, fz = fx + dx, fy + dy, fz + dz
        mx += cby * dz - cbz * dy
        my += cbz * dx - cbx * dz
        mz += cbx * dy - cby * dx
    _set3(sc, LOADS, fx, fy, fz)
    _set3(sc, LOADS + 3, mcx, mcy, mcz)
    _set3(sc, LOADS + 6, mx, my, mz)

    _set3(sc, WRENCH, fx, fy, fz)  # more is added below
    _set3(sc, WRENCH + 3, mx, my, mz)

    # ------------------------------------------------------------ fins (eq. 13-15)
    # Each fin's air-relative velocity is Pinocchio's joint velocity (base motion + the fin's own
    # rate) minus the air, in fin axes; the air velocity is taken at the CoM
    # (omega_E x (r_fin - r_com) < 1e-3 m/s is neglected).
    nf = tb.fins.shape[0]
    rho_f = rho if env[FINS_AERO] != 0.0 else 0.0
    ubx = r00 * ux + r10 * uy + r20 * uz
    uby = r01 * ux + r11 * uy + r21 * uz
    ubz = r02 * ux + r12 * uy + r22 * uz
    for k in range(nf):
        row = tb.fins[k]
        if rho_f == 0.0:
            for i in range(3):
                fins_out[i, k] = 0.0
            continue
        lx, ly, lz = fin_v[k, 0], fin_v[k, 1], fin_v[k, 2]
        ax, ay, az = fin_v[k, 3], fin_v[k, 4], fin_v[k, 5]
        px, py, pz = row[1], row[2], row[3]
        d = q[int(row[0])]
        cd, sd = math.cos(d), math.sin(d)
        a0 = row[4] * ubx + row[7] * uby + row[10] * ubz
        a1 = row[5] * ubx + row[8] * uby + row[11] * ubz
        a2 = row[6] * ubx + row[9] * uby + row[12] * ubz
        velocity = (
            lx + ay * pz - az * py - (cd * a0 - sd * a2),
            ly + az * px - ax * pz - a1,
            lz + ax * py - ay * px - (sd * a0 + cd * a2),
        )
        load = fin_load(velocity, rho_f, row[13], row[14], (px, py, pz))
        fins_out[0, k] = load.force_z
        fins_out[1, k] = load.hinge_moment
        fins_out[2, k] = load.alpha

    # ------------------------------------------------------------ propulsion
    nt = tb.tanks.shape[0]
    ns = tb.A.shape[0]
    thrust_vac = engines_out[1]
    engine_thrust(
        tb.A, tb.B, tb.C, tb.D, x[nt : nt + ns], thrust_cmd, engine_on, thrust_vac, xdot[nt:]
    )
    ne = thrust_cmd.shape[0]
    p_a = atm.pressure
    any_flow = False
    for e in range(ne):
        fv = thrust_vac[e]
        f = ambient_thrust(fv, p_a, tb.exit_area[e]) if env[PRESSURE_CORRECTION] != 0.0 else fv
        engines_out[0, e] = f
        engines_out[2, e] = fv / tb.g0_isp[e]
        if fv != 0.0:
            any_flow = True
        if f != 0.0:  # fixed engines merged into the base: thrust at the pivot
            _add_wrench(sc, f, tb.fixed_wrench[e])

    # ------------------------------------------------------------ RCS
    nr = tb.rcs_wrench.shape[0]
    if env[VALVE_TAU] > 0.0:  # first-order valves: thrust follows the valve state
        v0 = nt + ns
        for r in range(nr):
            s_open = x[v0 + r] * rcs_ok[r]
            xdot[v0 + r] = (rcs_open[r] - x[v0 + r]) / env[VALVE_TAU]
            if s_open != 0.0:
                _add_wrench(sc, s_open, tb.rcs_wrench[r])
    else:
        _add_wrench(sc, 1.0, rcs_wrench)

    # ------------------------------------------------------------ variable mass (eq. 7-11)
    # No clipping at the residual here: the depletion event stops the engines at the exact time.
    mdot = engines_out[2]
    for tnk in range(nt):
        flow = 0.0
        for e in range(ne):
            flow += tb.feed[tnk, e] * mdot[e]
        xdot[tnk] = -flow
    for i in range(M_JET, WIND_N):
        sc[i] = 0.0
    if any_flow:
        if env[JET_DAMPING] != 0.0 or env[CORIOLIS] != 0.0:
            m_jet, f_cor = exhaust_terms(tb.exhaust, mdot, q, (cbx, cby, cbz), (wbx, wby, wbz))
            if env[JET_DAMPING] != 0.0:
                _add3(sc, WRENCH + 3, m_jet[0], m_jet[1], m_jet[2])
                _set3(sc, M_JET, m_jet[0], m_jet[1], m_jet[2])
                sc[M_JET + 3] = 1.0
            if env[CORIOLIS] != 0.0:  # F_C2 acts at the CoM
                c0, c1, c2 = f_cor
                _add3(sc, WRENCH, c0, c1, c2)
                _add3(sc, WRENCH + 3, cby * c2 - cbz * c1, cbz * c0 - cbx * c2, cbx * c1 - cby * c0)
                _set3(sc, F_CORIOLIS, c0, c1, c2)
                sc[F_CORIOLIS + 3] = 1.0
        if env[INERTIA_RATE] != 0.0:
            i00, i11, i22, i01, i02, i12 = inertia_rate(
                tb.tanks, tank_states, xdot[:nt], mass, (mass * cbx, mass * cby, mass * cbz)
            )
            m0 = -(i00 * wbx + i01 * wby + i02 * wbz)
            m1 = -(i01 * wbx + i11 * wby + i12 * wbz)
            m2 = -(i02 * wbx + i12 * wby + i22 * wbz)
            _add3(sc, WRENCH + 3, m0, m1, m2)
            _set3(sc, M_IDOT, m0, m1, m2)
            sc[M_IDOT + 3] = 1.0

    # ------------------------------------------------------------ driven joints
    for i in range(6):
        a[i] = 0.0
    servo_accelerations(tb.joints, targets, jammed, q, v, a)

    # ------------------------------------------------------------ outputs
    _set3(sc, GRAVITY, gx, gy, gz)
    _set3(sc, GEODETIC, lat, lon, alt)
    for i in range(5):
        sc[ATMOSPHERE + i] = atm[i]
    _set3(sc, COM_B, cbx, cby, cbz)
    _set3(sc, COM_I, rx, ry, rz)
    _set3(sc, VCOM_I, vcom_W[0], vcom_W[1], vcom_W[2])
    _set3(sc, ATTITUDE, r00, r01, r02)
    _set3(sc, ATTITUDE + 3, r10, r11, r12)
    _set3(sc, ATTITUDE + 6, r20, r21, r22)


# ---------------------------------------------------------------------------- packed call
# Unboxing the 23 arguments of applied_forces (the tables a tuple of 24 arrays) costs numba
# about 7 us per call against 3 us of work. The right-hand side therefore calls
# applied_forces_packed with the tables in two flat buffers and the held inputs in one, and
# unpacks them as views inside compiled code (no copy).

#: ForceTables leaves in packing order, (dotted name, ndim, integer): from its declaration
TABLE_LEAVES = leaves(ForceTables)


def pack_arrays(arrays, integer) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(floats, integers, layout): ``arrays`` (up to three dimensions each) flattened in order
    into one float64 buffer and one int64 buffer (those flagged ``integer``); ``layout`` (n, 4)
    each one's offset in its buffer and its three dimensions (1 past its own)."""
    floats, ints, layout = [], [], []
    nf = ni = 0
    for arr, is_int in zip(arrays, integer):
        arr = np.asarray(arr)
        shape = list(arr.shape) + [1] * (3 - arr.ndim)
        if is_int:
            layout.append([ni, *shape])
            ints.append(arr.astype(np.int64).ravel())
            ni += arr.size
        else:
            layout.append([nf, *shape])
            floats.append(arr.astype(np.float64).ravel())
            nf += arr.size
    return (
        np.concatenate(floats) if floats else np.zeros(0),
        np.concatenate(ints) if ints else np.zeros(0, np.int64),
        np.array(layout, np.int64),
    )


def pack_tables(tb: ForceTables) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(floats, integers, layout) of :func:`pack_arrays` for the tables' arrays in
    TABLE_LEAVES order."""
    arrays = []
    for name, ndim, _ in TABLE_LEAVES:
        value = tb
        for part in name.split("."):
            value = getattr(value, part)
        arr = np.asarray(value)
        if arr.ndim != ndim:
            raise ValueError(f"table {name}: {arr.ndim} dimensions, expected {ndim}")
        arrays.append(arr)
    return pack_arrays(arrays, [integer for _, _, integer in TABLE_LEAVES])


#: ``held`` of applied_forces_packed: per-engine, per-joint and per-thruster slices of the
#: held inputs, in this order (thrust_cmd, engine_on: n_engines; targets, jammed: n_joints;
#: rcs_open, rcs_ok: n_thrusters; rcs_wrench: 6)
HELD_FIELDS = ("thrust_cmd", "engine_on", "targets", "jammed", "rcs_open", "rcs_ok", "rcs_wrench")


@kernel
def held_bounds(ne: int, nj: int, nr: int):
    """Where each of HELD_FIELDS starts in the held-input buffer, then its length (8 ints), for
    ne engines, nj driven joints and nr thrusters."""
    o = 2 * ne + 2 * nj
    return 0, ne, 2 * ne, 2 * ne + nj, o, o + nr, o + 2 * nr, o + 2 * nr + 6


@kernel
def unpack_held(held, ne: int, nj: int, nr: int):
    """The HELD_FIELDS of the buffer ``held`` as views, in that order."""
    b = held_bounds(ne, nj, nr)
    return (
        held[b[0] : b[1]], held[b[1] : b[2]], held[b[2] : b[3]], held[b[3] : b[4]],
        held[b[4] : b[5]], held[b[5] : b[6]], held[b[6] : b[7]],
    )  # fmt: skip


@kernel
def applied_forces_packed(
    floats, ints, layout, sizes, t: float, q, v, x, kin, fin_v, wind_N, held, tank_states, sc,
    engines_out, fins_out, a, xdot,
) -> None:  # fmt: skip
    """:func:`applied_forces` with the tables packed (:func:`pack_tables`), the held inputs in
    one buffer (HELD_FIELDS; ``sizes`` = n_engines, n_joints, n_thrusters, 1 for the tables'
    wind instead of ``wind_N``) and the CoM in ``kin`` = (com_W (3), vcom_W (3), mass) as the
    native kinematics write it."""
    tb = unpack_tables(floats, ints, layout)
    thrust_cmd, engine_on, targets, jammed, rcs_open, rcs_ok, rcs_wrench = unpack_held(
        held, sizes[0], sizes[1], sizes[2]
    )
    applied_forces(
        tb, t, q, v, x, kin[6], kin[0:3], kin[3:6], fin_v, wind_N, sizes[3] != 0, thrust_cmd,
        engine_on,
        targets, jammed, rcs_open, rcs_ok, rcs_wrench, tank_states, sc, engines_out, fins_out,
        a, xdot,
    )  # fmt: skip
