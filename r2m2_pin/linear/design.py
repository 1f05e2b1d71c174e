"""Gain scheduling of the PD + dynamic-inversion autopilot from frozen-time linear models.

With the dynamic inversion M = I_hat alpha_des, each attitude axis closes as
theta'' = kp e - kd theta' + M_alpha theta: the aerodynamic stiffness M_alpha (1/s^2, > 0
unstable, from :func:`~r2m2_pin.linear.analysis.rigid_body_figures`) acts against the
proportional gain. Scheduling kp = omega_n^2 + max(M_alpha, 0), kd = 2 zeta omega_n holds the
closed-loop natural frequency omega_n and damping zeta along the flight, and keeps the
gain-reduction margin at 20 log10(kp / M_alpha) dB (at least 9.4 dB for omega_n = 2.5 rad/s at
the benchmark's max q, M_alpha = 3.2 1/s^2). Roll (no aerodynamic stiffness, RCS) keeps its
constant gains.
"""

from __future__ import annotations

from .analysis import analyse


def pd_schedule(prepared, times, bandwidth: float, damping: float, roll=(None, None)) -> dict:
    """A ``[controller.schedule]`` (time, kp rows, kd rows) for ``prepared``'s scenario from
    its linear models at ``times``: pitch and yaw to natural frequency ``bandwidth`` (rad/s)
    and damping ratio ``damping``; roll gains ``roll`` (kp, kd), default the scenario's."""
    c = prepared.scenario.controller
    gains = prepared.gnc.controller.gains
    kp_now, kd_now = gains(0.0) if c.schedule is not None else (c.kp, c.kd)
    kp_roll = float(kp_now[0]) if roll[0] is None else roll[0]
    kd_roll = float(kd_now[0]) if roll[1] is None else roll[1]
    _, rows = analyse(prepared, times)
    stiffness = {}
    for r in rows:
        if r.axis == "pitch":
            stiffness.setdefault(r.time, [0.0, 0.0])[0] = max(r.m_alpha, 0.0)
            stiffness[r.time][1] = max(r.n_beta, 0.0)
    base = bandwidth**2
    kd = 2.0 * damping * bandwidth
    schedule = {"time": [], "kp": [], "kd": []}
    for t_req, t in zip(sorted(times), sorted(stiffness)):
        m_alpha, n_beta = stiffness[t]
        schedule["time"].append(round(float(t_req), 6))
        schedule["kp"].append([kp_roll, round(base + m_alpha, 4), round(base + n_beta, 4)])
        schedule["kd"].append([kd_roll, round(kd, 4), round(kd, 4)])
    return schedule


def schedule_toml(schedule: dict) -> str:
    """The schedule as a TOML ``[controller.schedule]`` table."""

    def rows(values):
        return (
            "[\n" + "".join(f"    [{', '.join(f'{v:g}' for v in row)}],\n" for row in values) + "]"
        )

    times = ", ".join(f"{t:g}" for t in schedule["time"])
    return (
        "[controller.schedule]\n"
        f"time = [{times}]\n"
        f"kp = {rows(schedule['kp'])}\n"
        f"kd = {rows(schedule['kd'])}\n"
    )
