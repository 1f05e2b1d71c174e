"""Figures of a run (read only the results): the paper's Figs. 20 and 23-25 and the trajectory.

Each function takes a :class:`~r2m2_pin.results.Result` and writes one PNG; channels that a run
did not record (no guidance, no fins...) are skipped rather than drawn empty.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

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


def reference_profiles(r: Result, path: Path) -> Path:
    """Fig. 20: throttle and commanded roll, pitch, yaw against time."""
    t = r["t"]
    fig, ax = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, r["throttle"])
    ax[0].set_ylabel("throttle [-]")
    if "euler_cmd" in r.channels:
        for k, name in enumerate(("roll", "pitch", "yaw")):
            ax[k + 1].plot(t, r["euler_cmd"][:, k] * DEG)
            ax[k + 1].set_ylabel(f"{name} cmd [deg]")
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("Reference profiles")
    return _save(fig, path)


def mass_properties(r: Result, path: Path) -> Path:
    """Fig. 23: mass, CoM position and moments of inertia against time."""
    t = r["t"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, r["mass"] / 1000.0)
    ax[0].set_ylabel("mass [t]")
    ax[1].plot(t, r["com_B"][:, 0])
    ax[1].set_ylabel("CoM x [m]")
    inertia = r["inertia_C_B"]
    for k, name in enumerate(("I_xx", "I_yy", "I_zz")):
        ax[2].plot(t, inertia[:, k, k], label=name)
    ax[2].set_yscale("log")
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
    """Fig. 25: TVC deflections (centre engine), fin deflections, RCS on/off."""
    t = r["t"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    tvc = r["tvc"]
    if tvc.size:
        ax[0].plot(t, tvc[:, 0] * DEG, label="delta_Y (pitch)")
        ax[0].plot(t, tvc[:, 1] * DEG, label="delta_Z (yaw)")
        ax[0].legend()
    ax[0].set_ylabel("TVC engine 0 [deg]")
    if r["fins"].size:
        ax[1].plot(t, r["fins"] * DEG)
    ax[1].set_ylabel("fins [deg]")
    if r["rcs"].size:
        ax[2].step(t, r["rcs"] + np.arange(r["rcs"].shape[1]) * 1.2, where="post")
    ax[2].set_ylabel("RCS on/off (stacked)")
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("Actuator actions")
    return _save(fig, path)


def trajectory(r: Result, path: Path) -> Path:
    """Altitude, speeds, Mach, dynamic pressure and angle of attack."""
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
    ax[2, 0].set_ylabel("[deg]")
    ax[2, 0].legend()
    ax[2, 1].plot(t, r["thrust"].sum(axis=1) / 1000.0 if r["thrust"].size else 0 * t)
    ax[2, 1].set_ylabel("total thrust [kN]")
    for a in ax[-1]:
        a.set_xlabel("time [s]")
    fig.suptitle("Trajectory")
    return _save(fig, path)


def plot_result(r: Result, folder: str | Path, prepared=None) -> list[Path]:
    """All figures that the recorded channels allow; returns the files written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = [
        trajectory(r, folder / "trajectory.png"),
        mass_properties(r, folder / "mci.png"),
        reference_profiles(r, folder / "reference_profiles.png"),
        actuators(r, folder / "actuators.png"),
    ]
    if "euler_cmd" in r.channels and "euler_G" in r.channels:
        out.append(tracking(r, folder / "tracking.png"))
    return out
