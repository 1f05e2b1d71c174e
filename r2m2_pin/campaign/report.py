"""Campaign statistics and figures (read only the stored runs)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..fileio import read_json, write_atomic, write_text_atomic
from ..results import Result
from .runner import NORMAL, finished_runs

DEFAULT_OUTPUTS = (
    "altitude",
    "speed_relative",
    "mass",
    "max_q_dyn",
    "max_mach",
    "max_pitch_error",
    "max_roll_error",
    "max_yaw_error",
)


#: how an output is shown (figures, printed tables): unit and factor from SI; angles in degrees
DISPLAY = {
    "altitude": ("m", 1.0),
    "speed_relative": ("m/s", 1.0),
    "speed_inertial": ("m/s", 1.0),
    "mass": ("kg", 1.0),
    "max_q_dyn": ("Pa", 1.0),
    "max_mach": ("-", 1.0),
    "t_final": ("s", 1.0),
    "max_pitch_error": ("deg", 180.0 / np.pi),
    "max_roll_error": ("deg", 180.0 / np.pi),
    "max_yaw_error": ("deg", 180.0 / np.pi),
    "touchdown_vertical_speed": ("m/s", 1.0),
    "touchdown_horizontal_speed": ("m/s", 1.0),
    "touchdown_tilt": ("deg", 180.0 / np.pi),
    "touchdown_angular_rate": ("deg/s", 180.0 / np.pi),
    "touchdown_miss_distance": ("m", 1.0),
    "touchdown_propellant": ("kg", 1.0),
    "touchdown_propellant_margin": ("kg", 1.0),
    "touchdown_max_leg_force": ("kN", 1.0e-3),
    "touchdown_settled_time": ("s", 1.0),
}

#: the default outputs when the runs touch down: the mission's loads, then its touchdown
MISSION_OUTPUTS = ("t_final", "mass", "max_q_dyn", "max_mach")
TOUCHDOWN_OUTPUTS = (
    "touchdown_vertical_speed",
    "touchdown_horizontal_speed",
    "touchdown_tilt",
    "touchdown_angular_rate",
    "touchdown_miss_distance",
    "touchdown_propellant_margin",
    "touchdown_max_leg_force",
)


def _bins(values: np.ndarray, n: int = 20) -> int:
    """Histogram bins: ``n``, or one when the finite values span less than their spacing in
    floating point allows (runs that differ only by round-off)."""
    v = values[np.isfinite(values)]
    if v.size == 0:
        return 1
    span, scale = float(v.max() - v.min()), float(np.abs(v).max())
    return n if span > 1e3 * n * np.finfo(float).eps * max(scale, 1e-300) else 1


CHI2_2DOF_3SIGMA = 1.0 - np.exp(-4.5)  # share of a 2-D normal inside its 3-sigma ellipse


def display(name: str) -> tuple[str, float]:
    """(unit, factor from SI) to show output ``name`` in."""
    return DISPLAY.get(name, ("", 1.0))


def statistics(values: np.ndarray) -> dict[str, float]:
    """Mean, standard deviation (ddof = 1), percentiles 1/5/50/95/99, min and max."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"n": 0}
    out = {
        "n": int(v.size),
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
        "min": float(v.min()),
        "max": float(v.max()),
    }
    for p in (1, 5, 50, 95, 99):
        out[f"p{p}"] = float(np.percentile(v, p))
    return out


def dispersion_ellipse(points: np.ndarray, n_sigma: float = 3.0) -> dict:
    """The n-sigma dispersion ellipse of 2-D points (k, 2): the curve at Mahalanobis distance
    n_sigma from their mean under their sample covariance (ddof = 1); for normal scatter it
    holds 1 - exp(-n^2 / 2) of the points (98.9 % for 3 sigma). Returns mean, covariance,
    semi_axes (major, minor, same unit as the points) and angle (rad, of the major axis from
    the first coordinate towards the second)."""
    p = np.asarray(points, float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) < 3:
        return {"n": int(len(p))}
    mean = p.mean(axis=0)
    cov = np.cov(p.T, ddof=1)
    w, v = np.linalg.eigh(cov)  # ascending
    w = np.maximum(w, 0.0)
    major = v[:, 1]
    return {
        "n": int(len(p)),
        "mean": mean.tolist(),
        "covariance": cov.tolist(),
        "semi_axes": [float(n_sigma * np.sqrt(w[1])), float(n_sigma * np.sqrt(w[0]))],
        "angle": float(np.arctan2(major[1], major[0])),
        "n_sigma": n_sigma,
    }


def ellipse_curve(ellipse: dict, n: int = 181) -> np.ndarray:
    """Points (n, 2) on a :func:`dispersion_ellipse`."""
    a, b = ellipse["semi_axes"]
    th = np.linspace(0.0, 2.0 * np.pi, n)
    c, s = np.cos(ellipse["angle"]), np.sin(ellipse["angle"])
    x, y = a * np.cos(th), b * np.sin(th)
    return np.column_stack((c * x - s * y, s * x + c * y)) + np.asarray(ellipse["mean"])


def landing_statistics(rows: list[dict]) -> dict | None:
    """Touchdown outcome of a campaign: counts by status, success rate (landed / runs), the
    footprint's 3-sigma ellipse (north, east m from the target) of every touchdown; None if
    no run touched down."""
    touched = [r for r in rows if r.get("touchdown_miss_distance") is not None]
    if not touched:
        return None
    landed = sum(r["status"] == "landed" for r in rows)
    points = np.array([[r["touchdown_north"], r["touchdown_east"]] for r in touched], float)
    # "no_touchdown": runs that never touched down (aborted, diverged before)
    return {
        "landed": landed,
        "crashed": sum(r["status"] == "crashed" for r in rows),
        "tipped_over": sum(r["status"] == "tipped_over" for r in rows),
        "no_touchdown": len(rows) - len(touched),
        "success_rate": landed / len(rows),
        "footprint_3sigma": dispersion_ellipse(points, 3.0),
    }


def criterion_failures(rows: list[dict], criterion: dict[str, float]) -> list[int]:
    """Runs that did not finish normally (landed, for a mission) or exceed any criterion
    limit."""
    bad = []
    for row in rows:
        if row["status"] not in NORMAL:
            bad.append(row["run"])
            continue
        for key, limit in criterion.items():
            if limit is not None and key in row and row[key] is not None and row[key] > limit:
                bad.append(row["run"])
                break
    return bad


def campaign_report(
    folder: str | Path,
    outputs=None,
    criterion: dict[str, float] | None = None,
    figures: bool = True,
) -> dict:
    """Statistics of ``outputs`` over the finished runs, the failure rate against ``criterion``
    (default: the campaign file's) and figures; writes ``report.json`` into the folder."""
    folder = Path(folder)
    damaged: list[tuple[str, str]] = []
    rows = sorted(finished_runs(folder, damaged).values(), key=lambda r: r["run"])
    meta = folder / "campaign.json"
    spec = {}
    if meta.is_file():
        try:
            spec = read_json(meta, "campaign record")["campaign"]
        except (SpecError, KeyError, TypeError) as exc:
            damaged.append(("campaign.json", str(exc)))
    planned = spec.get("runs")
    stored = {r["run"] for r in rows}
    missing = [k for k in range(int(planned)) if k not in stored] if planned else []
    if criterion is None:
        criterion = {
            k: v
            for k, v in spec.get("criterion", {}).items()
            if k != "after_time" and v is not None
        }
    landing = landing_statistics(rows)
    if outputs is None:  # a mission's attitude is not the ascent's Euler tracking
        outputs = MISSION_OUTPUTS + TOUCHDOWN_OUTPUTS if landing else DEFAULT_OUTPUTS
    stats = {name: statistics([r.get(name, np.nan) for r in rows]) for name in outputs}
    failing = criterion_failures(rows, criterion)
    report = {
        "runs": len(rows),
        "planned_runs": planned,
        "missing_runs": missing,
        "damaged_runs": damaged,
        "finished_normally": sum(r["status"] in NORMAL for r in rows),
        "criterion": criterion,
        "failed_runs": failing,
        "failure_rate": len(failing) / len(rows) if rows else float("nan"),
        "statistics": stats,
    }
    if landing is not None:
        report["landing"] = landing
    if figures and rows:
        written = _figures(folder, rows, outputs, damaged)
        if landing is not None:
            written.append(_landing_figure(folder, rows, landing, _limits(folder, rows)))
        report["figures"] = [str(p.name) for p in written]
    write_text_atomic(folder / "report.json", json.dumps(report, indent=2) + "\n")
    return report


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    try:
        write_atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=100))
    finally:
        plt.close(fig)


def _figures(folder: Path, rows: list[dict], outputs, damaged: list) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    written = []
    stored = [
        folder / "runs" / f"run_{row['run']:05d}"
        for row in rows
        if (folder / "runs" / f"run_{row['run']:05d}" / "timeseries.npz").is_file()
    ]  # none when the campaign kept summaries only (--outputs summary): no envelopes
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for run in stored:
        try:
            r = Result.load(run)
        except SpecError as exc:
            damaged.append((run.name, str(exc)))
            continue
        t = r["t"]
        ax[0].plot(t, r["altitude"] / 1000.0, lw=0.6, alpha=0.6)
        if "euler_cmd" in r.channels:
            ax[1].plot(t, np.degrees(r["euler_cmd"][:, 1] - r["euler_G"][:, 1]), lw=0.6, alpha=0.6)
        if r["tvc"].size:
            ax[2].plot(t, np.degrees(r["tvc"][:, 0]), lw=0.6, alpha=0.6)
    ax[0].set_ylabel("altitude [km]")
    ax[1].set_ylabel("pitch error [deg]")
    ax[2].set_ylabel("TVC engine 0 pitch [deg]")
    ax[2].set_xlabel("time [s]")
    fig.suptitle(f"Envelopes of {len(stored)} runs")
    fig.tight_layout()
    path = folder / "envelopes.png"
    if stored:
        _save(fig, path)
        written.append(path)
    else:
        plt.close(fig)

    names = [n for n in outputs if any(np.isfinite(r.get(n, np.nan) or np.nan) for r in rows)]
    cols = 3
    rows_n = max(1, int(np.ceil(len(names) / cols)))
    fig, axes = plt.subplots(rows_n, cols, figsize=(11, 3 * rows_n))
    for a, name in zip(np.ravel(axes), names):
        unit, factor = display(name)
        values = np.array([r.get(name, np.nan) for r in rows], float) * factor
        a.hist(values[np.isfinite(values)], bins=_bins(values))
        a.set_title(f"{name} [{unit}]" if unit else name, fontsize=9)
        a.set_ylabel("runs", fontsize=8)
        a.yaxis.set_major_locator(MaxNLocator(integer=True))  # (runs are counted)
    for a in np.ravel(axes)[len(names) :]:
        a.axis("off")
    fig.tight_layout()
    path = folder / "histograms.png"
    _save(fig, path)
    written.append(path)

    fig, a = plt.subplots(figsize=(6, 5))
    ok = [r for r in rows if r["status"] in NORMAL]
    a.scatter([r["speed_relative"] for r in ok], [r["altitude"] / 1000.0 for r in ok], s=10)
    bad = [r for r in rows if r["status"] not in NORMAL and "altitude" in r]
    if bad:
        a.scatter(
            [r["speed_relative"] for r in bad],
            [r["altitude"] / 1000.0 for r in bad],
            s=14,
            c="red",
            label="not ok",
        )
        a.legend()
    a.set_xlabel("final planet-relative speed [m/s]")
    a.set_ylabel("final altitude [km]")
    a.set_title("Final states")
    fig.tight_layout()
    path = folder / "final_states.png"
    _save(fig, path)
    written.append(path)
    return written


def _limits(folder: Path, rows: list[dict]) -> dict:
    """The touchdown limits (SI) of the campaign, from the first stored run that has them."""
    for row in rows:
        path = folder / "runs" / f"run_{row['run']:05d}" / "summary.json"
        try:
            site = read_json(path, "run summary").get("landing_site") or {}
        except (SpecError, AttributeError):
            continue
        if site.get("limits"):
            return site["limits"]
    return {}


def _landing_figure(folder: Path, rows: list[dict], landing: dict, limits: dict) -> Path:
    """landing.png: the footprint (touchdown points east/north of the target, landed and
    crashed, the 3-sigma ellipse, the miss-distance limit), the touchdown speed histograms with
    their limits and the propellant margin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    touched = [r for r in rows if r.get("touchdown_miss_distance") is not None]
    legs = any(r.get("touchdown_max_leg_force") is not None for r in touched)
    fig, ax = plt.subplots(2, 3 if legs else 2, figsize=(16 if legs else 11, 9))
    a = ax[0, 0]
    for status, colour in (("landed", "tab:green"), ("crashed", "tab:red"),
                           ("tipped_over", "tab:purple")):  # fmt: skip
        pts = [r for r in touched if r["status"] == status]
        if pts:
            a.scatter(
                [r["touchdown_east"] for r in pts],
                [r["touchdown_north"] for r in pts],
                s=12,
                c=colour,
                label=f"{status} ({len(pts)})",
            )
    ell = landing["footprint_3sigma"]
    if "semi_axes" in ell:
        curve = ellipse_curve(ell)
        a.plot(curve[:, 1], curve[:, 0], "k-", lw=1.2, label="3-sigma ellipse")
    if limits.get("miss_distance"):
        th = np.linspace(0.0, 2.0 * np.pi, 181)
        rad = limits["miss_distance"]
        a.plot(rad * np.cos(th), rad * np.sin(th), "r--", lw=1.0, label="miss-distance limit")
    a.plot([0.0], [0.0], "k+", ms=12)
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("east of the target [m]")
    a.set_ylabel("north of the target [m]")
    a.set_title(f"Landing footprint: {landing['success_rate'] * 100:.1f} % landed")
    a.legend(fontsize=8)
    panels = (
        (ax[0, 1], "touchdown_vertical_speed", "vertical_speed", "touchdown vertical speed [m/s]"),
        (ax[1, 0], "touchdown_horizontal_speed", "horizontal_speed",
         "touchdown horizontal speed [m/s]"),
        (ax[1, 1], "touchdown_propellant_margin", None, "propellant margin at touchdown [kg]"),
    )  # fmt: skip
    if legs:
        panels += ((ax[0, 2], "touchdown_max_leg_force", None, "peak leg load [N]"),)
        ax[1, 2].axis("off")
    for a, column, limit, label in panels:
        values = np.array([r.get(column, np.nan) for r in touched], float)
        values = values[np.isfinite(values)]
        if values.size:
            a.hist(values, bins=_bins(values), color="tab:blue")
        if limit and limits.get(limit):
            a.axvline(limits[limit], color="r", ls="--", label="limit")
            a.legend(fontsize=8)
        a.set_xlabel(label)
        a.set_ylabel("runs")
        a.yaxis.set_major_locator(MaxNLocator(integer=True))
    fig.suptitle(f"Touchdown of {len(touched)} of {len(rows)} runs")
    fig.tight_layout()
    path = folder / "landing.png"
    _save(fig, path)
    return path
