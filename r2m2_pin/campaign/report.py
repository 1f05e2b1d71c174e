"""Campaign statistics and figures (read only the stored runs)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..fileio import read_json, write_atomic, write_text_atomic
from ..results import Result
from .runner import finished_runs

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
}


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


def criterion_failures(rows: list[dict], criterion: dict[str, float]) -> list[int]:
    """Runs that did not finish normally or exceed any criterion limit."""
    bad = []
    for row in rows:
        if row["status"] not in ("ok", "impact"):
            bad.append(row["run"])
            continue
        for key, limit in criterion.items():
            if limit is not None and key in row and row[key] is not None and row[key] > limit:
                bad.append(row["run"])
                break
    return bad


def campaign_report(
    folder: str | Path,
    outputs=DEFAULT_OUTPUTS,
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
    stats = {name: statistics([r.get(name, np.nan) for r in rows]) for name in outputs}
    failing = criterion_failures(rows, criterion)
    report = {
        "runs": len(rows),
        "planned_runs": planned,
        "missing_runs": missing,
        "damaged_runs": damaged,
        "finished_normally": sum(r["status"] in ("ok", "impact") for r in rows),
        "criterion": criterion,
        "failed_runs": failing,
        "failure_rate": len(failing) / len(rows) if rows else float("nan"),
        "statistics": stats,
    }
    if figures and rows:
        report["figures"] = [str(p.name) for p in _figures(folder, rows, outputs, damaged)]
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

    written = []
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for row in rows:
        run = folder / "runs" / f"run_{row['run']:05d}"
        if not (run / "timeseries.npz").is_file():
            continue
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
    fig.suptitle(f"Envelopes of {len(rows)} runs")
    fig.tight_layout()
    path = folder / "envelopes.png"
    _save(fig, path)
    written.append(path)

    names = [n for n in outputs if any(np.isfinite(r.get(n, np.nan) or np.nan) for r in rows)]
    cols = 3
    rows_n = max(1, int(np.ceil(len(names) / cols)))
    fig, axes = plt.subplots(rows_n, cols, figsize=(11, 3 * rows_n))
    for a, name in zip(np.ravel(axes), names):
        unit, factor = display(name)
        values = np.array([r.get(name, np.nan) for r in rows], float) * factor
        a.hist(values[np.isfinite(values)], bins=20)
        a.set_title(f"{name} [{unit}]" if unit else name, fontsize=9)
        a.set_ylabel("runs", fontsize=8)
    for a in np.ravel(axes)[len(names) :]:
        a.axis("off")
    fig.tight_layout()
    path = folder / "histograms.png"
    _save(fig, path)
    written.append(path)

    fig, a = plt.subplots(figsize=(6, 5))
    ok = [r for r in rows if r["status"] in ("ok", "impact")]
    a.scatter([r["speed_relative"] for r in ok], [r["altitude"] / 1000.0 for r in ok], s=10)
    bad = [r for r in rows if r["status"] not in ("ok", "impact") and "altitude" in r]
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
