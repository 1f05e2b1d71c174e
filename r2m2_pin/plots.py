"""Figures of a run (read only the results): the paper's Figs. 20 and 23-25 and the trajectory.

Each function takes a :class:`~r2m2_pin.results.Result` and writes one PNG; channels that a run
did not record (no guidance, no fins...) are skipped rather than drawn empty.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import ticker  # noqa: E402

from .fileio import write_atomic  # noqa: E402
from .results import Result  # noqa: E402

DEG = 180.0 / np.pi


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    try:
        write_atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    finally:
        plt.close(fig)
    return path


def _names(r: Result, kind: str, n: int, prefix: str) -> list[str]:
    """Part names of a run for legends (``summary["parts"]``), or numbered ones."""
    names = r.summary.get("parts", {}).get(kind, [])
    return list(names) if len(names) == n else [f"{prefix} {k}" for k in range(n)]


def _legend(ax, n: int) -> None:
    if n:
        ax.legend(fontsize=7, ncol=min(n, 5), loc="best")


def reference_profiles(r: Result, path: Path) -> Path:
    """Fig. 20: throttle per engine and the commanded roll, pitch, yaw against time; an attitude
    command that stays zero all flight gets no panel (named in the title as not used)."""
    t = r["t"]
    used = []
    if "euler_cmd" in r.channels:
        used = [k for k in range(3) if np.any(np.abs(r["euler_cmd"][:, k]) > 1e-12)]
    fig, ax = plt.subplots(1 + len(used), 1, figsize=(8, 2 + 2 * len(used)), sharex=True,
                           squeeze=False)  # fmt: skip
    ax = ax[:, 0]
    names = _names(r, "engines", r["throttle"].shape[1], "engine")
    styles = ("-", "--", "-.", ":")
    for k, name in enumerate(names):
        ax[0].plot(t, r["throttle"][:, k], styles[(k // 10) % 4], label=name)
    _legend(ax[0], len(names))
    ax[0].set_ylabel("throttle [-]")
    axis_names = ("roll", "pitch", "yaw")
    for a, k in zip(ax[1:], used):
        a.plot(t, r["euler_cmd"][:, k] * DEG)
        a.set_ylabel(f"{axis_names[k]} cmd [deg]")
    ax[-1].set_xlabel("time [s]")
    idle = [axis_names[k] for k in range(3) if k not in used] if "euler_cmd" in r.channels else []
    fig.suptitle("Reference profiles" + (f" ({', '.join(idle)} command not used: zero)"
                                         if idle else ""))  # fmt: skip
    return _save(fig, path)


def mass_properties(r: Result, path: Path) -> Path:
    """Fig. 23: mass, CoM position and moments of inertia against time (I_yy solid, I_zz
    dashed on top of it, so both show when they coincide)."""
    t = r["t"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, r["mass"] / 1000.0)
    ax[0].set_ylabel("mass [t]")
    ax[1].plot(t, r["com_B"][:, 0])
    ax[1].set_ylabel("CoM x [m]")
    inertia = r["inertia_C_B"]
    for k, (name, style) in enumerate((("I_xx", "-"), ("I_yy", "-"), ("I_zz", "--"))):
        ax[2].plot(t, inertia[:, k, k], style, lw=2.5 if name == "I_yy" else 1.2, label=name)
    ax[2].set_yscale("log")
    ax[2].yaxis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    ax[2].yaxis.set_major_formatter(ticker.LogFormatterSciNotation(labelOnlyBase=False))
    ax[2].set_ylabel("MoI [kg m^2]")
    ax[2].legend()
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("Mass, CoM and inertia")
    return _save(fig, path)


def tracking(r: Result, path: Path) -> Path:
    """Fig. 24: commanded and actual roll, pitch, yaw, and their errors."""
    t = r["t"]
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        ax[k, 0].plot(t, r["euler_cmd"][:, k] * DEG, "--", label="command")
        ax[k, 0].plot(t, r["euler_G"][:, k] * DEG, label="actual")
        ax[k, 0].set_ylabel(f"{name} [deg]")
        ax[k, 1].plot(t, (r["euler_cmd"][:, k] - r["euler_G"][:, k]) * DEG)
        ax[k, 1].set_ylabel(f"{name} error [deg]")
    ax[0, 0].legend()
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    fig.suptitle("Tracking performance")
    return _save(fig, path)


def actuators(r: Result, path: Path) -> Path:
    """Fig. 25: TVC pitch and yaw of every gimballed engine, fins, each fin's local angle of
    attack (what nulling drives to zero), RCS thrust per thruster; commands dashed and wider
    under the actual values (solid), legends beside the panels."""
    t = r["t"]
    fig, ax = plt.subplots(5, 1, figsize=(9, 12), sharex=True)
    tvc, tvc_cmd = r["tvc"], r["tvc_cmd"]
    if tvc.size:
        n = tvc.shape[1] // 2
        gimballed = r.summary.get("parts", {}).get("gimballed") or [True] * n
        names = _names(r, "engines", n, "engine")
        engines = [e for e in range(n) if e < len(gimballed) and gimballed[e]] or list(range(n))
        colours = _phase_colours(len(engines))
        for c, axis in enumerate(("pitch", "yaw")):
            a = ax[c]
            for k, e in enumerate(engines):
                a.plot(t, tvc_cmd[:, 2 * e + c] * DEG, "--", color=colours[k], lw=2.2,
                       alpha=0.5)  # fmt: skip
                a.plot(t, tvc[:, 2 * e + c] * DEG, color=colours[k], lw=1.0, label=names[e])
            a.set_ylabel(f"TVC {axis} [deg]\n(-- command)")
            _side_legend(a, len(engines))
    fins = r["fins"]
    names = _names(r, "fins", fins.shape[1] if fins.ndim == 2 else 0, "fin")
    colours = _phase_colours(len(names))
    for k, name in enumerate(names):
        ax[2].plot(t, r["fins_cmd"][:, k] * DEG, "--", color=colours[k], lw=2.2, alpha=0.5)
        ax[2].plot(t, fins[:, k] * DEG, color=colours[k], lw=1.0, label=f"{name}")
        if "fin_alpha" in r.channels:  # where the fins are in an airflow (q > 100 Pa)
            shown = np.where(r["q_dyn"] > 100.0, r["fin_alpha"][:, k] * DEG, np.nan)
            ax[3].plot(t, shown, color=colours[k], label=name)
    _side_legend(ax[2], len(names))
    _side_legend(ax[3], len(names))
    ax[2].set_ylabel("fins [deg]\n(-- command)")
    ax[3].set_ylabel("fin local AoA [deg]\n(q > 100 Pa)")
    rcs = r["rcs_thrust"] if "rcs_thrust" in r.channels else r["rcs"]
    names = _names(r, "thrusters", rcs.shape[1] if rcs.ndim == 2 else 0, "RCS")
    colours = _phase_colours(len(names))
    for k, name in enumerate(names):
        ax[4].step(t, rcs[:, k] / 1000.0, where="post", color=colours[k], label=name)
    _side_legend(ax[4], len(names))
    ax[4].set_ylabel("RCS thrust [kN]")
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("Actuator actions")
    return _save(fig, path)


def _side_legend(ax, n: int) -> None:
    """A legend beside the panel (right of it), never over the data."""
    if n:
        ax.legend(fontsize=7, ncol=1 if n <= 12 else 2, loc="upper left",
                  bbox_to_anchor=(1.0, 1.0))  # fmt: skip


def trajectory(r: Result, path: Path) -> Path:
    """Altitude, speeds, Mach, dynamic pressure, angle of attack and sideslip, thrust."""
    t = r["t"]
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    ax[0, 0].plot(t, r["altitude"] / 1000.0)
    ax[0, 0].set_ylabel("altitude [km]")
    ax[0, 1].plot(t, np.linalg.norm(r["v_rel_N"], axis=1), label="relative")
    ax[0, 1].plot(t, np.linalg.norm(r["v_I"], axis=1), label="inertial")
    ax[0, 1].set_ylabel("speed [m/s]")
    ax[0, 1].legend()
    ax[1, 0].plot(t, r["mach"])
    ax[1, 0].set_ylabel("Mach [-]")
    ax[1, 1].plot(t, r["q_dyn"] / 1000.0)
    ax[1, 1].set_ylabel("dynamic pressure [kPa]")
    ax[2, 0].plot(t, r["alpha"] * DEG, label="alpha")
    ax[2, 0].plot(t, r["beta"] * DEG, label="beta")
    ax[2, 0].set_ylabel("angle of attack,\nsideslip [deg]")
    ax[2, 0].legend()
    ax[2, 1].plot(t, r["thrust"].sum(axis=1) / 1000.0 if r["thrust"].size else 0 * t)
    ax[2, 1].set_ylabel("total thrust [kN]")
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    fig.suptitle("Trajectory")
    return _save(fig, path)


def _phase_spans(r: Result) -> list[tuple[str, float, float]]:
    """(name, start s, end s) of each phase the run entered."""
    phases = r.summary.get("phases") or []
    end = float(r["t"][-1])
    starts = [float(p["start"]) for p in phases] + [end]
    return [(p["name"], starts[k], starts[k + 1]) for k, p in enumerate(phases)]


def _phase_colours(n: int) -> list:
    """A distinct colour per phase: the default cycle up to 10, tab20 up to 20, then a
    continuous map."""
    if n <= 10:
        return plt.rcParams["axes.prop_cycle"].by_key()["color"][: max(n, 1)]
    if n <= 20:
        return list(plt.get_cmap("tab20").colors[:n])
    return [plt.get_cmap("turbo")(k / (n - 1)) for k in range(n)]


def _shade_phases(ax, spans) -> None:
    for k, (_, a, b) in enumerate(spans):
        if k % 2:
            ax.axvspan(a, b, color="0.92", lw=0)


def _site_axes(r: Result) -> tuple[np.ndarray, np.ndarray]:
    """(down-range, cross-range) m of the CoM from the landing site, along the launch azimuth
    and 90 deg to its right, from the ``r_site_T`` channel (site NED)."""
    az = float(r.summary.get("landing_site", {}).get("azimuth", 0.0))
    n, e = r["r_site_T"][:, 0], r["r_site_T"][:, 1]
    return n * np.cos(az) + e * np.sin(az), -n * np.sin(az) + e * np.cos(az)


def mission_trajectory(r: Result, path: Path) -> Path:
    """Altitude against down-range and against cross-range (from the landing site) with a
    marker and the name of each phase where it begins, and the ground track."""
    t = r["t"]
    down, cross = _site_axes(r)
    alt = -r["r_site_T"][:, 2] / 1000.0
    fig, ax = plt.subplots(1, 3, figsize=(15, 5.5))
    ax[0].plot(down / 1000.0, alt, "k-", lw=1.0)
    ax[1].plot(cross, alt, "k-", lw=1.0)
    ax[2].plot(cross / 1000.0, down / 1000.0, "k-", lw=1.0)
    spans = _phase_spans(r)
    colours = _phase_colours(len(spans))
    placed: list[tuple[float, float]] = []  # labelled markers, in axes fractions
    x0, x1 = float(np.min(down)) / 1000.0, float(np.max(down)) / 1000.0
    y0, y1 = float(np.min(alt)), float(np.max(alt))
    for k, (name, start, _) in enumerate(spans):
        i = min(int(np.searchsorted(t, start)), len(t) - 1)
        c = colours[k]
        ax[0].plot(down[i] / 1000.0, alt[i], "o", color=c, label=f"{name} ({start:.0f} s)")
        where = ((down[i] / 1000.0 - x0) / max(x1 - x0, 1e-9), (alt[i] - y0) / max(y1 - y0, 1e-9))
        if all(math.hypot(where[0] - a, where[1] - b) > 0.06 for a, b in placed):
            ax[0].annotate(name, (down[i] / 1000.0, alt[i]), fontsize=7, xytext=(4, 3),
                           textcoords="offset points")  # fmt: skip
            placed.append(where)  # (close to a labelled one: the legend names it)
        ax[1].plot(cross[i], alt[i], "o", color=c)
        ax[2].plot(cross[i] / 1000.0, down[i] / 1000.0, "o", color=c)
    ax[0].set_xlabel("down-range from the landing site [km]")
    ax[0].set_ylabel("altitude above the site [km]")
    ax[0].legend(fontsize=7, loc="best")
    ax[1].set_xlabel("cross-range from the landing site [m]")
    ax[1].set_ylabel("altitude above the site [km]")
    ax[2].set_xlabel("cross-range [km]")
    ax[2].set_ylabel("down-range [km]")
    ax[2].set_title("ground track", fontsize=9)
    for a in ax:
        a.plot([0.0], [0.0], "k+", ms=12)
        a.grid(True, lw=0.3)
    fig.suptitle("Mission trajectory (markers: phase starts)")
    return _save(fig, path)


def mission_timeline(r: Result, path: Path) -> Path:
    """Phase timeline, throttle per engine, total angle of attack, dynamic pressure and axial
    load factor against time (alternate phases shaded)."""
    t = r["t"]
    spans = _phase_spans(r)
    fig, ax = plt.subplots(5, 1, figsize=(10, 12), sharex=True,
                           gridspec_kw={"height_ratios": [1.2, 2, 1.5, 1.5, 1.5]})  # fmt: skip
    colours = _phase_colours(len(spans))
    for k, (name, a, b) in enumerate(spans):
        ax[0].barh(k, b - a, left=a, color=colours[k])
        ax[0].text(b, k, f" {name}", va="center", fontsize=7)
    ax[0].set_yticks([])
    ax[0].invert_yaxis()
    ax[0].set_ylabel("phase")
    names = _names(r, "engines", r["throttle"].shape[1], "engine")
    styles = ("-", "--", ":", "-.")
    for k, name in enumerate(names):  # engines that share a throttle draw on top of each other
        ax[1].plot(t, r["throttle"][:, k], styles[k % 4], lw=2.2 - 1.6 * k / max(len(names), 1),
                   label=name)  # fmt: skip
    if names:
        ax[1].legend(fontsize=7, ncol=1, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax[1].set_ylabel("throttle per engine [-]")
    ax[2].plot(t, r["alpha_tot"] * DEG)
    ax[2].set_ylabel("total angle of\nattack [deg]")
    ax[3].plot(t, r["q_dyn"] / 1000.0)
    ax[3].set_ylabel("dynamic pressure [kPa]")
    axial = r["f_sensed_B"][:, 0] / 9.80665 if "f_sensed_B" in r.channels else r["load_factor"]
    ax[4].plot(t, r["load_factor"], label="total |f| / g0")
    ax[4].plot(t, axial, "--", label="axial f_x / g0 (+ under thrust)")
    ax[4].set_ylabel("load factor [-]")
    ax[4].legend(fontsize=7)
    for a in ax[1:]:
        _shade_phases(a, spans)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("Mission timeline")
    return _save(fig, path)


def touchdown_state(r: Result, path: Path) -> Path:
    """The last 40 s before touchdown: height of the CoM above the pad, vertical and
    horizontal speed, tilt, and the track over the pad, with the touchdown limits and the
    touchdown record."""
    td = r.summary["touchdown"]
    lim = r.summary.get("landing_site", {}).get("limits", {})
    t = r["t"]
    sel = t >= td["time"] - 40.0
    ts = t[sel]
    r_T, v_T = r["r_site_T"][sel], r["v_site_T"][sel]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    ax[0, 0].plot(ts, -r_T[:, 2])
    ax[0, 0].set_ylabel("CoM height above the pad [m]")
    ax[0, 1].plot(ts, v_T[:, 2], label="down")
    ax[0, 1].plot(ts, np.hypot(v_T[:, 0], v_T[:, 1]), label="horizontal")
    for key, style in (("vertical_speed", "r--"), ("horizontal_speed", "m:")):
        if lim.get(key):
            ax[0, 1].axhline(lim[key], color=style[0], ls=style[1:], lw=0.8, label=f"{key} limit")
    ax[0, 1].set_ylim(0.0, max(5.0, 2.0 * lim.get("vertical_speed", 2.0)))
    ax[0, 1].set_ylabel("speed [m/s]")
    ax[0, 1].legend(fontsize=7)
    # body x-axis in N: (cos p cos y, cos p sin y, -sin p), so the tilt from the local up is
    # 90 deg - pitch of the Euler 3-2-1 angles relative to N
    tilt = 90.0 - np.degrees(r["euler_NB"][sel][:, 1])
    ax[1, 0].plot(ts, tilt, label="from the local vertical")
    if lim.get("tilt"):
        ax[1, 0].axhline(np.degrees(lim["tilt"]), color="r", ls="--", lw=0.8, label="limit")
    ax[1, 0].set_ylim(0.0, max(10.0, 3.0 * np.degrees(lim.get("tilt", 0.0))))
    ax[1, 0].set_ylabel("tilt [deg]")
    ax[1, 0].legend(fontsize=7)
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.axvline(td["time"], color="k", lw=0.8)
        a.set_xlabel("time [s]")
    ax[1, 1].plot(r_T[:, 1], r_T[:, 0], "-", lw=1.0)
    e, n = td["position_T"][1], td["position_T"][0]
    ax[1, 1].plot([e], [n], "kx", ms=10, label="touchdown")
    if lim.get("miss_distance"):
        th = np.linspace(0.0, 2.0 * np.pi, 181)
        m = lim["miss_distance"]
        ax[1, 1].plot(m * np.cos(th), m * np.sin(th), "r--", lw=0.8, label="miss limit")
    ax[1, 1].set_xlim(-4 * lim.get("miss_distance", 5.0), 4 * lim.get("miss_distance", 5.0))
    ax[1, 1].set_ylim(-4 * lim.get("miss_distance", 5.0), 4 * lim.get("miss_distance", 5.0))
    ax[1, 1].set_aspect("equal")
    ax[1, 1].set_xlabel("east of the target [m]")
    ax[1, 1].set_ylabel("north of the target [m]")
    ax[1, 1].legend(fontsize=7)
    margin = td.get("propellant_margin", td.get("propellant", 0.0))
    ax[1, 1].set_title(
        f"{r.status}: {td['vertical_speed']:.2f} m/s down, {td['horizontal_speed']:.2f} m/s "
        f"across,\ntilt {np.degrees(td['tilt']):.2f} deg, {np.degrees(td['angular_rate']):.2f} "
        f"deg/s, miss {td['miss_distance']:.2f} m, {margin:.0f} kg usable left",
        fontsize=8,
    )
    fig.suptitle(f"Touchdown at t = {td['time']:.2f} s")
    return _save(fig, path)


def slosh_and_bending(r: Result, path: Path) -> Path:
    """Slosh and bending: each pendulum's two angles and the lateral force it exerts on its
    tank, the bending angles and the tip's deflection from the base segment's axis."""
    t = r["t"]
    slosh = "slosh_angle" in r.channels
    bending = "bending_angle" in r.channels
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), squeeze=False)
    if slosh:
        names = r.summary.get("parts", {}).get("slosh", [])
        angle = r["slosh_angle"].reshape(len(t), -1)
        force = r["slosh_force"].reshape(len(t), -1)
        for k in range(angle.shape[1]):
            label = names[k] if k < len(names) else f"pendulum {k // 2} {'yz'[k % 2]}"
            ax[0, 0].plot(t, angle[:, k] * DEG, lw=0.8, label=label)
            ax[1, 0].plot(t, force[:, k] / 1e3, lw=0.8, label=f"{label[: label.rfind('_')]} "
                          f"{'yz'[k % 2]}")  # fmt: skip
        ax[0, 0].set_ylabel("slosh pendulum angle [deg]")
        ax[1, 0].set_ylabel("lateral slosh force on the tank [kN]")
        _legend(ax[0, 0], angle.shape[1])
        _legend(ax[1, 0], angle.shape[1])
    if bending:
        names = r.summary.get("parts", {}).get("bending", [])
        b = r["bending_angle"]
        for k in range(b.shape[1]):
            ax[0, 1].plot(t, b[:, k] * DEG, lw=0.8, label=names[k] if k < len(names) else None)
        tip = r["tip_deflection"]
        ax[1, 1].plot(t, tip[:, 0] * 1e3, lw=0.8, label="y")
        ax[1, 1].plot(t, tip[:, 1] * 1e3, lw=0.8, label="z")
        ax[0, 1].set_ylabel("bending hinge angle [deg]")
        ax[1, 1].set_ylabel("tip deflection [mm] (base axes)")
        _legend(ax[0, 1], b.shape[1])
        _legend(ax[1, 1], 2)
    for a in ax.ravel():
        a.set_xlabel("time [s]")
        a.grid(alpha=0.3)
    fig.suptitle("Propellant slosh and structural bending")
    return _save(fig, path)


def navigation(r: Result, path: Path) -> Path:
    """Navigation errors (estimate minus truth, north-east-down axes) with the filter's +-3
    sigma, per axis: position (m), velocity (m/s), attitude (deg)."""
    t = r["t"]
    fig, ax = plt.subplots(3, 3, figsize=(12, 8), sharex=True, squeeze=False)
    rows = (("nav_error_r_N", "nav_sigma_r_N", 1.0, "position error [m]"),
            ("nav_error_v_N", "nav_sigma_v_N", 1.0, "velocity error [m/s]"),
            ("nav_error_att", "nav_sigma_att", DEG, "attitude error [deg]"))  # fmt: skip
    for i, (err, sig, k, label) in enumerate(rows):
        e, s3 = r[err] * k, 3.0 * r[sig] * k
        for j, axis in enumerate(("north", "east", "down")):
            a = ax[i, j]
            a.fill_between(t, -s3[:, j], s3[:, j], color="C0", alpha=0.2, lw=0, label="±3σ")
            a.plot(t, e[:, j], color="C3", lw=0.8, label="error")
            a.set_title(f"{label.split(' [')[0]}, {axis}", fontsize=9)
            a.grid(alpha=0.3)
            if j == 0:
                a.set_ylabel(label)
            if i == 2:
                a.set_xlabel("time [s]")
    ax[0, 0].legend(fontsize=7, loc="upper left")
    nav = r.summary.get("navigation", {})
    sensors = ", ".join(nav.get("sensors", []))
    fig.suptitle(
        f"Navigation errors and the filter's ±3σ ({sensors}); NEES inside its 95 % "
        f"bounds in {100 * nav.get('nees_inside_95', float('nan')):.0f} % of samples"
    )
    return _save(fig, path)


def landing_plan(r: Result, path: Path) -> Path:
    """The convex landing burn: each re-plan's trajectory (altitude against down-range and
    cross-range from the site) and thrust profile, coloured by its solve time, against the
    flown ones (black); the target (a divert's) and the gate marked."""
    c = r.summary["convex"]
    plans = c["plans_flown"]
    az = float(r.summary.get("landing_site", {}).get("azimuth", 0.0))
    ca, sa = math.cos(az), math.sin(az)
    t0, t1 = plans[0]["t0"], plans[-1]["t0"] + plans[-1]["t"][-1]
    t = r["t"]
    sel = (t >= t0 - 1.0) & (t <= t1 + 1.0)
    down, cross = _site_axes(r)
    alt = -r["r_site_T"][:, 2]
    fig, ax = plt.subplots(1, 3, figsize=(15, 5.2))
    cmap = plt.get_cmap("viridis")
    for k, pl in enumerate(plans):
        col = cmap(k / max(len(plans) - 1, 1))
        rr = np.asarray(pl["r_T"])
        d, x = rr[:, 0] * ca + rr[:, 1] * sa, -rr[:, 0] * sa + rr[:, 1] * ca
        ax[0].plot(d, -rr[:, 2], "-", color=col, lw=0.8)
        ax[1].plot(x, -rr[:, 2], "-", color=col, lw=0.8)
        tt = pl["t0"] + np.asarray(pl["t"])
        ax[2].step(tt[:-1], np.asarray(pl["thrust"]) / 1e3, where="post", color=col, lw=0.8)
    ax[0].plot(down[sel], alt[sel], "k-", lw=1.6, label="flown")
    ax[1].plot(cross[sel], alt[sel], "k-", lw=1.6)
    ax[2].plot(t[sel], r["thrust"][sel].sum(axis=1) / 1e3, "k-", lw=1.6, label="flown")
    n, e = c.get("target_T", [0.0, 0.0])
    for a, x0 in ((ax[0], n * ca + e * sa), (ax[1], -n * sa + e * ca)):
        a.plot([x0], [0.0], "r+", ms=12, label="target")
    ax[0].set_xlabel("down-range from the site [m]")
    ax[1].set_xlabel("cross-range from the site [m]")
    for a in ax[:2]:
        a.set_ylabel("altitude of the CoM above the site [m]")
    ax[2].set_xlabel("time [s]")
    ax[2].set_ylabel("thrust [kN]")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(plans[0]["t0"], plans[-1]["t0"]))
    fig.colorbar(sm, ax=ax[2], label="plan solved at [s]")
    ax[0].legend(fontsize=8, loc="upper left")
    ax[2].legend(fontsize=8, loc="lower left")
    for a in ax:
        a.grid(True, lw=0.3)
    g = c.get("gate_error") or {}
    extra = (f"; at the plan's end the flight is {g['position']:.2f} m, {g['velocity']:.2f} m/s "
             f"from it" if g else "")  # fmt: skip
    fig.suptitle(f"Convex landing burn: {len(plans)} plans (thin, by solve time) and the "
                 f"flight (black){extra}", fontsize=10)  # fmt: skip
    return _save(fig, path)


def plot_result(r: Result, folder: str | Path, prepared=None) -> list[Path]:
    """All figures that the recorded channels allow; returns the files written (a vehicle
    without engines or actuators gets no reference-profile or actuator figure)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = [trajectory(r, folder / "trajectory.png"), mass_properties(r, folder / "mci.png")]
    if r["throttle"].size or "euler_cmd" in r.channels:
        out.append(reference_profiles(r, folder / "reference_profiles.png"))
    if r["tvc"].size or r["fins"].size or r["rcs"].size:
        out.append(actuators(r, folder / "actuators.png"))
    if "euler_cmd" in r.channels and "euler_G" in r.channels:
        out.append(tracking(r, folder / "tracking.png"))
    if r.summary.get("phases") and "r_site_T" in r.channels:  # a mission
        out.append(mission_trajectory(r, folder / "mission_trajectory.png"))
        out.append(mission_timeline(r, folder / "mission_timeline.png"))
        if r.summary.get("touchdown"):
            out.append(touchdown_state(r, folder / "touchdown.png"))
    if "slosh_angle" in r.channels or "bending_angle" in r.channels:
        out.append(slosh_and_bending(r, folder / "flex.png"))
    if "nav_error_r_N" in r.channels and "nav_sigma_r_N" in r.channels:
        out.append(navigation(r, folder / "navigation.png"))
    if r.summary.get("convex", {}).get("plans_flown") and "r_site_T" in r.channels:
        out.append(landing_plan(r, folder / "landing_plan.png"))
    return out


def stability_figures(rows, folder: Path, nichols=None) -> list[Path]:
    """``margins.png``: gain margins (reduction and increase, dB), phase and delay margins of
    the pitch and yaw loops against flight time, with the 6 dB and 30 deg requirements;
    ``nichols.png``: the Nichols chart of the loops ``nichols`` (a list of (label, frequency
    rad/s, complex L); one tuple is taken as a list of one) with the -1 point and marks at
    1, 3, 10 and 30 rad/s."""
    folder = Path(folder)
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for axis, style in (("pitch", "-o"), ("yaw", "--s")):
        sel = [r for r in rows if r.axis == axis]
        t = [r.time for r in sel]
        ax[0].plot(t, [-r.gain_margin_low_db for r in sel], style, label=f"{axis}: reduction")
        ax[0].plot(
            t, [r.gain_margin_high_db for r in sel], style, alpha=0.5, label=f"{axis}: increase"
        )
        ax[1].plot(t, [r.phase_margin_deg for r in sel], style, label=axis)
        ax[2].plot(t, [r.delay_margin_s for r in sel], style, label=axis)
    ax[0].axhline(6.0, color="k", lw=0.8, ls=":", label="6 dB requirement")
    ax[1].axhline(30.0, color="k", lw=0.8, ls=":", label="30 deg requirement")
    ax[0].set_ylabel("gain margin [dB]\n(reduction, increase: both > 0)")
    ax[1].set_ylabel("phase margin [deg]")
    ax[2].set_ylabel("delay margin [s]")
    ax[0].legend(fontsize=7, ncol=2)
    ax[1].legend(fontsize=7)
    ax[2].legend(fontsize=7)
    ax[-1].set_xlabel("flight time [s]")
    fig.suptitle("Attitude-loop stability margins (frozen time; roll on the on-off RCS alone "
                 "has no linear loop to analyse)")  # fmt: skip
    out = [_save(fig, folder / "margins.png")]
    if nichols is not None:
        loops = [nichols] if isinstance(nichols, tuple) else list(nichols)
        fig, a = plt.subplots(figsize=(8, 6.5))
        colours = _phase_colours(len(loops))
        marks = (1.0, 3.0, 10.0, 30.0)
        for k, (label, w, resp) in enumerate(loops):
            phase = np.degrees(np.unwrap(np.angle(resp)))
            phase -= 360.0 * np.round((phase[-1] + 180.0) / 360.0)  # the -180 deg line in view
            gain = 20 * np.log10(np.abs(resp))
            style = "-" if label.startswith("pitch") else "--"
            a.plot(phase, gain, style, color=colours[k], lw=1.2, label=label)
            for f in marks:  # frequency marks along the curve
                if w[0] <= f <= w[-1]:
                    i = int(np.argmin(np.abs(np.asarray(w) - f)))
                    a.plot(phase[i], gain[i], "o", color=colours[k], ms=3)
                    if k == 0:
                        a.annotate(f"{f:g} rad/s", (phase[i], gain[i]), fontsize=7,
                                   xytext=(4, 2), textcoords="offset points")  # fmt: skip
        a.plot([-180.0], [0.0], "r+", ms=14, mew=2, label="-1")
        a.set_xlabel("open-loop phase [deg]")
        a.set_ylabel("open-loop gain [dB]")
        a.grid(True, lw=0.4)
        a.legend(fontsize=7, ncol=2)
        a.set_title(f"Nichols chart (dots at {', '.join(f'{f:g}' for f in marks)} rad/s)")
        out.append(_save(fig, folder / "nichols.png"))
    return out
