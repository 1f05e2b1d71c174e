"""Frozen-time stability analysis along the flight: aerodynamic stiffness, control
effectiveness, static margin, and the margins of each attitude loop closed by the scenario's
controller (python-control for the frequency-domain work).

Rigid-body figures from a linear model (body axes, x up the vehicle; the velocity states are
the base point's): pitch stiffness M_alpha = V dq_dot/dw (1/s^2, > 0 unstable: a positive
alpha pitches the nose further up), yaw stiffness N_beta = -V dr_dot/dv, time to double
ln 2 / sqrt(M_alpha) of the unstable pitch mode, TVC effectiveness M_delta = sum over engines
of dq_dot/d(pitch gimbal angle) with the engine held at its angle (1/s^2 per rad: the
joint-angle column of A less the servo's tail-wags-dog reaction, d q_dot/d a_joint taken from
the command column of B), static margin (x_CoM - x_cp) / L_ref in
calibers (> 0 stable) with x_cp - x_CoM = -dM_y/dF_z, the force from the CoM's acceleration
(the base's less the lever arm x_CoM times dq_dot/dw).

Loop margins. The controller is linearized about the same point (central differences through
navigation, guidance, the PD law and the allocation): commands u = F_x x + F_M M_cmd with
M_cmd = K x. Each axis i is broken at its moment command with the other two closed; the plant
is discretized with the controller's zero-order hold (period T) and ``delay`` whole samples of
computation delay are added. From L_i(z) = -K_i (zI - Phi_cl)^-1 Gamma F_M e_i: gain margins
below and above (dB, the gain reduction and increase that reach -1), phase margin (deg), delay
margin (s) = phase margin / crossover, crossover frequency and closed-loop bandwidth (rad/s,
where |L/(1+L)| falls below -3 dB above a tenth of the crossover), all NaN on an axis without a
linear actuator (roll on RCS alone, any axis after cut-off), and the fastest growth rate of the
full closed loop (1/s: the attitude loops are stable when only the slow drift of the
trajectory, which guidance and not the attitude loop corrects, remains above zero).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from ..navigation import navigation
from .linearize import LinearModel, flight_points, linearize_state

AXES = ("roll", "pitch", "yaw")
STEP = 1e-6


@dataclass(frozen=True)
class AxisMargins:
    """Margins of one attitude loop at one frozen time (dB, deg, s, rad/s)."""

    time: float
    axis: str
    gain_margin_low_db: float  # reduction that destabilises (negative dB), -inf if none
    gain_margin_high_db: float  # increase that destabilises, inf if none
    phase_crossover_low_rad_s: float  # where the loop crosses -180 deg for each gain margin
    phase_crossover_high_rad_s: float
    phase_margin_deg: float
    delay_margin_s: float
    crossover_rad_s: float
    bandwidth_rad_s: float
    closed_loop_growth: float  # 1/s, fastest closed-loop growth (slow trajectory drift > 0)
    mach: float
    q_dyn: float
    m_alpha: float
    n_beta: float
    time_to_double_s: float  # of the uncontrolled pitch divergence, ln 2 / sqrt(M_alpha)
    m_delta_tvc: float
    static_margin_cal: float


def rigid_body_figures(lm: LinearModel, plant) -> dict:
    """M_alpha, N_beta (1/s^2), time to double (s), TVC M_delta (1/s^2/rad, sum over the
    engines' pitch gimbals), static margin (calibers) of a linear model (module notes)."""
    s = lm.states
    A = lm.A
    nv = plant.nv
    speed = lm.condition["airspeed"]
    m_alpha = speed * A[s.index("q"), s.index("w")]
    n_beta = -speed * A[s.index("r"), s.index("v")]
    # rigid TVC effectiveness: the joint-angle column less the tail-wags-dog reaction of the
    # servo pulling the engine back, d q_dot/d a_joint (from the command column) x d a_joint/d angle
    m_delta = 0.0
    iq = s.index("q")
    for k, name in enumerate(s[:nv]):
        if name.endswith("_pitch_angle"):
            joint = name[: -len("_angle")]
            rate, cmd = s.index(f"{joint}_rate"), lm.inputs.index(f"{joint}_cmd")
            twd = lm.B[iq, cmd] / lm.B[rate, cmd] if lm.B[rate, cmd] else 0.0
            m_delta += A[iq, k] - twd * A[rate, k]
    inertia = lm.condition.get("inertia_yy", np.nan)
    mass = lm.condition["mass"]
    dM_dw = inertia * A[s.index("q"), s.index("w")]
    dF_dw = mass * (
        A[s.index("w"), s.index("w")] - lm.condition["com_x"] * A[s.index("q"), s.index("w")]
    )
    dx_cp = -dM_dw / dF_dw if dF_dw != 0 else np.nan  # x_cp - x_CoM (m)
    length = plant.options.aero.reference_length if plant.options.aero is not None else np.nan
    return {
        "m_alpha": float(m_alpha),
        "n_beta": float(n_beta),
        "time_to_double": math.log(2.0) / math.sqrt(m_alpha) if m_alpha > 0 else math.inf,
        "m_delta_tvc": m_delta,
        "static_margin_cal": float(-dx_cp / length),  # (x_CoM - x_cp) / L
    }


def control_law(gnc, vehicle, plant, t, q, v, x, held_in):
    """(K (3, n), F_x (m, n), F_M (m, 3)): the linearized controller about a state, by central
    differences through navigation, guidance, the PD law and the allocation (RCS frozen); the
    flight software's ``vehicle`` data, the plant's state."""
    nv = plant.nv
    dyn = slice(plant.state_layout.n_tanks, plant.state_layout.size)
    n = 2 * nv + (dyn.stop - dyn.start)
    ng, nf, ne, nr = len(plant.gimbal_q), plant.nf, plant.ne, plant.nr
    nu = ng + nf + ne + nr
    allocator = gnc.allocator
    active = allocator._axis_active.copy()

    def nav_at(z):
        qq = pin.integrate(plant.model, q, z[:nv])
        xx = x.copy()
        xx[dyn] += z[2 * nv :]
        nav = navigation(plant, t, qq, v + z[nv : 2 * nv], xx)
        return gnc.navigation(nav) if gnc.navigation is not None else nav

    def commands(nav, M=None):
        M_cmd, _, _, throttle = gnc.moment_command(t, nav, vehicle)
        M_use = M_cmd if M is None else M
        allocator._axis_active = active.copy()
        gimbal, fins, _ = allocator(t, nav, M_use, vehicle, throttle)
        u = np.zeros(nu)
        u[:ng], u[ng : ng + nf] = gimbal, fins
        return M_cmd, u

    nav0 = nav_at(np.zeros(n))
    M0, _ = commands(nav0)
    K, F_x = np.zeros((3, n)), np.zeros((nu, n))
    for k in range(n):
        h = STEP * (max(1.0, abs(v[k - nv])) if nv <= k < 2 * nv else 1.0)
        e = np.zeros(n)
        e[k] = h
        (Mp, up), (Mm, um) = (commands(nav_at(e), M0), commands(nav_at(-e), M0))
        K[:, k] = (Mp - Mm) / (2 * h)
        F_x[:, k] = (up - um) / (2 * h)
    F_M = np.zeros((nu, 3))
    for i in range(3):
        h = 1e-3 * max(1.0, np.abs(M0).max())
        dM = np.zeros(3)
        dM[i] = h
        F_M[:, i] = (commands(nav0, M0 + dM)[1] - commands(nav0, M0 - dM)[1]) / (2 * h)
    allocator._axis_active = active
    return K, F_x, F_M


def loop_margins(lm, K, F_x, F_M, period: float, delay: int = 0, loops=None) -> list[dict]:
    """Margins of the roll, pitch and yaw loops (module notes), with ``delay`` samples;
    ``loops`` (a dict), if given, receives each loop's python-control system L(z)."""
    loops = {} if loops is None else loops
    import control
    from scipy.linalg import expm

    n, m = lm.A.shape[0], lm.B.shape[1]
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = lm.A * period, lm.B * period
    Phi_Gamma = expm(big)
    Phi, Gamma = Phi_Gamma[:n, :n], Phi_Gamma[:n, n:]
    # augmented state [x; u delayed by 1..delay samples]
    na = n + delay * m

    def closed(K_closed):
        Ad = np.zeros((na, na))
        law = F_x + F_M @ K_closed
        if delay == 0:
            Ad[:n, :n] = Phi + Gamma @ law
        else:
            Ad[:n, :n] = Phi
            Ad[:n, n + (delay - 1) * m : n + delay * m] = Gamma  # the oldest command acts
            Ad[n : n + m, :n] = law
            for d in range(1, delay):
                Ad[n + d * m : n + (d + 1) * m, n + (d - 1) * m : n + d * m] = np.eye(m)
        return Ad

    growth = float(np.log(np.abs(np.linalg.eigvals(closed(K)))).max() / period)  # 1/s
    rows = []
    for i, axis in enumerate(AXES):
        if not np.any(F_M[:, i]):  # no linear actuator on this axis (RCS only, engines off)
            nan = math.nan
            margins = dict.fromkeys(
                (
                    "gain_margin_low_db",
                    "gain_margin_high_db",
                    "phase_crossover_low_rad_s",
                    "phase_crossover_high_rad_s",
                    "phase_margin_deg",
                ),
                nan,
            )
            margins.update(delay_margin_s=nan, crossover_rad_s=nan, bandwidth_rad_s=nan)
            rows.append(dict(axis=axis, closed_loop_growth=growth, **margins))
            continue
        K_closed = K.copy()
        K_closed[i] = 0.0
        Ad = closed(K_closed)
        Bd = np.zeros((na, 1))
        if delay == 0:
            Bd[:n, 0] = Gamma @ F_M[:, i]
        else:
            Bd[n : n + m, 0] = F_M[:, i]
        Cd = np.zeros((1, na))
        Cd[0, :n] = -K[i]  # L = -K_i (...) : negative feedback convention
        L = control.ss(Ad, Bd, Cd, 0.0, dt=period)
        rows.append(dict(axis=axis, closed_loop_growth=growth, **_margins(L, period)))
        loops[axis] = L
    return rows


def loop_response(lm, K, F_x, F_M, period: float, axis: str, delay: int = 0):
    """(frequency rad/s, complex L(e^{j w T})) of one attitude loop, for Bode/Nichols plots."""
    loops: dict = {}
    loop_margins(lm, K, F_x, F_M, period, delay, loops)
    w = np.logspace(-2, math.log10(math.pi / period) - 1e-3, 800)
    return w, np.squeeze(loops[axis](np.exp(1j * w * period)))


def _margins(L, period: float) -> dict:
    """Gain margins below/above, phase and delay margins, crossover and bandwidth of L(z),
    from its frequency response on 4000 points up to the Nyquist frequency (python-control's
    FRD margins: the state-space root finding is ill-conditioned at this order)."""
    import control

    w = np.logspace(-3, math.log10(math.pi / period) - 1e-3, 4000)
    resp = np.squeeze(L(np.exp(1j * w * period)))
    gm, pm, _, w180, wc, _ = control.stability_margins(control.frd(resp, w), returnall=True)
    gm, pm, wc = np.atleast_1d(gm), np.atleast_1d(pm), np.atleast_1d(wc)
    w180 = np.atleast_1d(w180)
    low = [(g, f) for g, f in zip(gm, w180) if 0 < g < 1.0]
    high = [(g, f) for g, f in zip(gm, w180) if g > 1.0]
    if pm.size:
        k = int(np.argmin(pm))
        phase, cross = float(pm[k]), float(wc[k])
    else:
        phase, cross = math.inf, math.nan
    closed = np.abs(resp / (1.0 + resp))
    below = np.flatnonzero(
        (w > cross / 10 if cross == cross else w > 0) & (closed < 1 / math.sqrt(2))
    )
    g_low, w_low = max(low) if low else (0.0, math.nan)
    g_high, w_high = min(high) if high else (math.inf, math.nan)
    return {
        "gain_margin_low_db": 20 * math.log10(g_low) if low else -math.inf,
        "gain_margin_high_db": 20 * math.log10(g_high) if high else math.inf,
        "phase_crossover_low_rad_s": float(w_low),
        "phase_crossover_high_rad_s": float(w_high),
        "phase_margin_deg": phase,
        "delay_margin_s": math.radians(phase) / cross if cross and cross > 0 else math.inf,
        "crossover_rad_s": cross,
        "bandwidth_rad_s": float(w[below[0]]) if below.size else math.nan,
    }


def analyse(prepared, times, delay: int = 0, laws: list | None = None):
    """Fly the nominal run, linearize at ``times`` and tabulate margins per time and axis:
    (models, margins). ``laws``, if given, receives the linearized controller (K, F_x, F_M)
    of each time (for :func:`loop_response`)."""

    def law(t, plant, q, v, x, held_in):  # the controller as it is at that sample
        return control_law(prepared.gnc, prepared.vehicle, plant, t, q, v, x, held_in)

    captured = flight_points(prepared, times, law)
    period = prepared.config.controller_dt
    models, table = [], []
    for t, plant, q, v, x, held_in, (K, F_x, F_M) in captured:
        lm = linearize_state(plant, t, q, v, x, held_in)
        lm.condition["inertia_yy"] = _iyy(plant, q, v, x)
        models.append(lm)
        if laws is not None:
            laws.append((K, F_x, F_M))
        figures = rigid_body_figures(lm, plant)
        for row in loop_margins(lm, K, F_x, F_M, period, delay):
            table.append(
                AxisMargins(
                    time=t,
                    mach=lm.condition["mach"],
                    q_dyn=lm.condition["q_dyn"],
                    m_alpha=figures["m_alpha"],
                    n_beta=figures["n_beta"],
                    time_to_double_s=figures["time_to_double"],
                    m_delta_tvc=figures["m_delta_tvc"],
                    static_margin_cal=figures["static_margin_cal"],
                    **row,
                )
            )
    return models, table


def _iyy(plant, q, v, x) -> float:
    """I_yy about the CoM in body axes (kg m^2), from Pinocchio's centroidal inertia."""
    plant.vm.set_tank_masses(x[: plant.nt])
    ql = plant.q_local
    ql[3:] = q[3:]
    pin.ccrba(plant.model, plant.data, ql, v)
    R = plant.data.oMi[1].rotation
    return float((R.T @ plant.data.Ig.inertia @ R)[1, 1])


def margins_table(rows: list[AxisMargins]) -> list[dict]:
    return [asdict(r) for r in rows]


def write_margins_csv(rows: list[AxisMargins], path) -> None:
    """``margins.csv``: one row per frozen time and axis (SI, dB, deg)."""
    import csv

    from ..fileio import write_atomic

    table = margins_table(rows)

    def write(tmp):
        with tmp.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(table[0]))
            writer.writeheader()
            writer.writerows(table)

    write_atomic(path, write)
