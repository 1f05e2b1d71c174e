"""Two landing campaigns side by side (``r2m2 montecarlo-report A --compare B``): the same
outputs' statistics over each one's landed runs, and run for run where both drew the same
dispersions (the same seed and draws: the run numbers match) and both landed, the difference.

Compared outputs: the landing burn's propellant (kg), the miss distance (m) and the
touchdown's vertical and horizontal speeds (m/s). Run-for-run pairs are only formed when the
two campaign records share a seed; otherwise the runs are independent samples and only the
per-campaign statistics are given.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import MISSING, SpecError
from ..fileio import read_json
from .report import statistics
from .runner import finished_runs

COMPARED = (
    ("propellant_landing_burn", "kg", "landing-burn propellant"),
    ("touchdown_miss_distance", "m", "miss distance"),
    ("touchdown_vertical_speed", "m/s", "touchdown vertical speed"),
    ("touchdown_horizontal_speed", "m/s", "touchdown horizontal speed"),
)


def _landed(folder: Path) -> tuple[dict[int, dict], int, int | None]:
    """(landed runs by number, runs stored, the campaign's seed or None) of ``folder``."""
    if not (folder / "runs").is_dir():
        raise SpecError(str(folder), "<folder>", MISSING, "not a campaign folder (no runs/)")
    rows = finished_runs(folder, [])
    seed = None
    meta = folder / "campaign.json"
    if meta.is_file():
        try:
            seed = read_json(meta, "campaign record")["campaign"].get("seed")
        except (SpecError, KeyError, TypeError, AttributeError):
            seed = None
    return {k: r for k, r in rows.items() if r["status"] == "landed"}, len(rows), seed


def compare_campaigns(folder_a: str | Path, folder_b: str | Path) -> dict:
    """Each campaign's landed count and per-output statistics (r2m2_pin.campaign.report
    statistics) over its landed runs, and (same seed) the run-for-run difference A - B over
    the runs both landed."""
    a, n_a, seed_a = _landed(Path(folder_a))
    b, n_b, seed_b = _landed(Path(folder_b))
    out = {
        "a": {"folder": str(folder_a), "runs": n_a, "landed": len(a)},
        "b": {"folder": str(folder_b), "runs": n_b, "landed": len(b)},
        "paired": seed_a is not None and seed_a == seed_b,
        "outputs": {},
    }
    both = sorted(set(a) & set(b)) if out["paired"] else []
    out["both_landed"] = len(both)
    for name, unit, label in COMPARED:
        entry = {"unit": unit, "label": label}
        for key, rows in (("a", a), ("b", b)):
            entry[key] = statistics([_value(r, name) for r in rows.values()])
        if both:
            diff = [_value(a[k], name) - _value(b[k], name) for k in both]
            entry["difference"] = statistics(diff)
        out["outputs"][name] = entry
    return out


def _value(row: dict, name: str) -> float:
    value = row.get(name)
    try:
        return float(value) if value is not None else math.nan
    except (TypeError, ValueError):
        return math.nan


def comparison_lines(cmp: dict) -> list[str]:
    """The comparison as text lines for the terminal."""
    a, b = cmp["a"], cmp["b"]
    lines = [
        f"A {a['folder']}: landed {a['landed']} of {a['runs']}",
        f"B {b['folder']}: landed {b['landed']} of {b['runs']}",
    ]
    if cmp["paired"]:
        lines.append(f"the same seed: {cmp['both_landed']} runs landed in both, compared run "
                     "for run (A - B)")  # fmt: skip
    else:
        lines.append("different seeds: the runs are not paired")
    head = f"{'output':<28}{'unit':<5}{'A mean':>10}{'A p95':>10}{'B mean':>10}{'B p95':>10}"
    if cmp["paired"] and cmp["both_landed"]:
        head += f"{'A-B mean':>10}{'A-B min':>10}{'A-B max':>10}"
    lines.append(head)
    for entry in cmp["outputs"].values():
        sa, sb = entry["a"], entry["b"]
        text = (f"{entry['label']:<28}{entry['unit']:<5}{_num(sa, 'mean')}{_num(sa, 'p95')}"
                f"{_num(sb, 'mean')}{_num(sb, 'p95')}")  # fmt: skip
        if "difference" in entry:
            d = entry["difference"]
            text += f"{_num(d, 'mean')}{_num(d, 'min')}{_num(d, 'max')}"
        lines.append(text)
    return lines


def _num(stats: dict, key: str) -> str:
    value = stats.get(key, math.nan) if stats.get("n") else math.nan
    return f"{value:>10.4g}" if np.isfinite(value) else f"{'-':>10}"
