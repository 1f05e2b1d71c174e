"""Running a campaign on Dask distributed, with resumable, atomic per-run storage.

Folder layout: ``DIR/campaign.json`` (the campaign and its draws), ``DIR/runs/run_NNNNN/``
(``params.json``, ``summary.json``, ``timeseries.npz``) and ``DIR/campaign.csv`` (+ ``.parquet``)
with one row per run. A run folder is written under a temporary name and renamed into place
(atomic on POSIX), so a killed campaign loses no finished run and never leaves half a run;
re-running the same command skips the runs already there. A run that raises or diverges is
recorded with its status and message and the campaign goes on. Workers rebuild the Pinocchio
model from the (drawn) spec for every run: nothing mutable is shared between runs.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import time
import traceback
import uuid
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .spec import Campaign, Case, draw_case, validate_cases

SUMMARY_KEYS = (
    "t_final",
    "altitude",
    "speed_inertial",
    "speed_relative",
    "mass",
    "max_q_dyn",
    "max_mach",
    "wall_time",
    "real_time_factor",
    "rhs_evaluations",
)


def run_folder(root: Path, k: int) -> Path:
    return root / "runs" / f"run_{k:05d}"


def tracking_errors(result, after: float) -> dict[str, float]:
    """Largest roll and yaw tracking errors and pitch error after ``after`` s (rad)."""
    if "euler_cmd" not in result.channels or "euler_G" not in result.channels:
        return {}
    err = np.abs(result["euler_cmd"] - result["euler_G"])
    late = result["t"] > after
    return {
        "max_roll_error": float(err[:, 0].max()),
        "max_pitch_error": float(err[late, 1].max()) if late.any() else 0.0,
        "max_yaw_error": float(err[:, 2].max()),
    }


def execute_case(case: Case, root: str, after: float = 25.0) -> dict:
    """Fly one case and store it atomically; returns its campaign-table row. Runs on workers."""
    from ..run import prepare

    root_path = Path(root)
    final = run_folder(root_path, case.index)
    tmp = root_path / "runs" / f".tmp-{final.name}-{uuid.uuid4().hex[:8]}"
    tmp.mkdir(parents=True)
    row = {"run": case.index, "status": "error", "message": ""}
    t0 = time.perf_counter()
    try:
        prepared = prepare(
            case.scenario_path,
            case.scenario_overrides,
            vehicle_raw=case.vehicle_raw,
            vehicle_dir=case.vehicle_dir,
        )
        result = prepared.run()
        result.save(tmp, csv_export=False, mat_export=False)
        row.update(status=result.status, message=result.message)
        row.update({k: result.summary[k] for k in SUMMARY_KEYS})
        row.update(tracking_errors(result, after))
    except Exception as exc:  # noqa: BLE001 - recorded, the campaign goes on
        row["message"] = f"{type(exc).__name__}: {exc}"
        (tmp / "traceback.txt").write_text(traceback.format_exc())
        (tmp / "summary.json").write_text(
            json.dumps({"status": "error", "message": row["message"]}) + "\n"
        )
    row["worker_wall_time"] = time.perf_counter() - t0
    (tmp / "params.json").write_text(
        json.dumps({"run": case.index, "draws": case.draws, "row": row}, indent=1) + "\n"
    )
    try:
        os.replace(tmp, final)
    except OSError:  # another worker finished the same run first: keep theirs
        shutil.rmtree(tmp, ignore_errors=True)
    return row


def finished_runs(root: Path) -> dict[int, dict]:
    """Rows of the runs already stored under ``root``."""
    rows = {}
    runs = root / "runs"
    if not runs.is_dir():
        return rows
    for folder in sorted(runs.glob("run_*")):
        params = folder / "params.json"
        if params.is_file():
            data = json.loads(params.read_text())
            rows[int(data["run"])] = dict(data["row"], **_flat_draws(data["draws"]))
    return rows


def _flat_draws(draws: dict) -> dict:
    out = {}
    for key, value in draws.items():
        if isinstance(value, list):
            for i, v in enumerate(value):
                out[f"draw:{key}[{i}]"] = v
        else:
            out[f"draw:{key}"] = value
    return out


def write_table(root: Path, rows: list[dict]) -> Path:
    """campaign.csv (and campaign.parquet when pyarrow is installed), one row per run."""
    columns: list[str] = []
    for row in rows:
        for key in row:
            if key not in columns:
                columns.append(key)
    path = root / "campaign.csv"
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in sorted(rows, key=lambda r: r["run"]):
            writer.writerow(row)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist(
            [{c: r.get(c) for c in columns} for r in sorted(rows, key=lambda r: r["run"])]
        )
        pq.write_table(table, root / "campaign.parquet")
    except ImportError:
        pass
    return path


def run_campaign(
    campaign: Campaign,
    out: str | Path,
    workers: int = 2,
    scheduler: str | None = None,
    progress: Callable[[int, int, int, float], None] | None = None,
) -> list[dict]:
    """Draw, validate and fly every run not yet stored in ``out``; returns all rows.

    ``workers`` local Dask worker processes (one thread each) unless ``scheduler`` names an
    existing cluster. ``progress(done, failed, total, rate_per_min)`` is called as runs finish.
    """
    root = Path(out)
    (root / "runs").mkdir(parents=True, exist_ok=True)
    cases = [draw_case(campaign, k) for k in range(campaign.spec.runs)]
    validate_cases(campaign, cases)
    for stale in (root / "runs").glob(".tmp-*"):  # left by a killed campaign
        shutil.rmtree(stale, ignore_errors=True)
    (root / "campaign.json").write_text(
        json.dumps(
            {
                "campaign": campaign.spec.model_dump(),
                "source": campaign.source.name,
                "scenario": campaign.scenario_path.name,
                "draws": {c.index: c.draws for c in cases},
            },
            indent=1,
            default=str,
        )
        + "\n"
    )
    done = finished_runs(root)
    todo = [c for c in cases if c.index not in done]
    total = len(cases)
    failed = sum(1 for r in done.values() if r["status"] not in ("ok", "impact"))
    if todo:
        failed += _execute(
            todo,
            root,
            workers,
            scheduler,
            progress,
            len(done),
            failed,
            total,
            campaign.spec.criterion.after_time,
        )
    rows = list(finished_runs(root).values())
    write_table(root, rows)
    return rows


def _execute(
    todo: list[Case],
    root: Path,
    workers: int,
    scheduler: str | None,
    progress,
    already: int,
    failed: int,
    total: int,
    after: float,
) -> int:
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=40,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    start = time.perf_counter()
    new_failed = 0
    try:
        futures = [
            client.submit(
                execute_case,
                case,
                str(root),
                after,
                pure=False,
                key=f"r2m2-run-{case.index}-{uuid.uuid4().hex[:6]}",
            )
            for case in todo
        ]
        done = already
        for future in as_completed(futures):
            row = future.result()
            done += 1
            if row["status"] not in ("ok", "impact"):
                new_failed += 1
            if progress is not None:
                elapsed = time.perf_counter() - start
                progress(
                    done,
                    failed + new_failed,
                    total,
                    (done - already) / elapsed * 60.0 if elapsed > 0 else math.nan,
                )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return new_failed
