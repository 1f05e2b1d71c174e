"""Running a campaign on Dask distributed, with resumable, atomic per-run storage.

Folder layout: ``DIR/campaign.json`` (the campaign and its draws), ``DIR/runs/run_NNNNN/``
(``params.json``, ``summary.json``, ``timeseries.npz``) and ``DIR/campaign.csv`` (+ ``.parquet``)
with one row per run. A run folder is written under a temporary name and renamed into place
(atomic on POSIX), so a killed campaign loses no finished run and never leaves half a run;
re-running the same command skips the runs already there, after checking that the folder holds
the same campaign (a hash of its resolved definition). A run that raises or diverges is
recorded with its status and message and the campaign goes on; a run that an I/O fault kept
from being stored is flown again on resume. Workers fly and return results; the client writes.
Workers rebuild the Pinocchio model from the (drawn) spec for every run: nothing mutable is
shared between runs.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import logging
import math
import os
import shutil
import threading
import time
import traceback
import uuid
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MISSING, ClusterError, OutputError, SpecError, short
from ..fileio import provided, read_json, recording, write_atomic, write_text_atomic
from ..results import Result
from .spec import Campaign, Case, draw_case, validate_cases

UNSTORED = "unstored"  # status of a run that an I/O fault kept from being stored
NORMAL = ("ok", "impact", "landed")  # statuses of a run that ended as its scenario intends

#: the touchdown record's scalars as campaign-table columns (``touchdown_<name>``), SI
TOUCHDOWN_KEYS = (
    "time", "vertical_speed", "horizontal_speed", "tilt", "angular_rate", "miss_distance",
    "propellant", "propellant_margin", "settled_time",
)  # fmt: skip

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


def touchdown_columns(record: dict | None) -> dict[str, float]:
    """The campaign-table columns of a touchdown record (none without a touchdown): its
    scalars and the touchdown point north/east of the target (m, landing-site frame)."""
    if not record:
        return {}
    out = {f"touchdown_{k}": float(record[k]) for k in TOUCHDOWN_KEYS if record.get(k) is not None}
    if record.get("max_leg_force"):  # legs: the most loaded leg's peak normal force (N)
        out["touchdown_max_leg_force"] = float(max(record["max_leg_force"]))
    if "position_T" in record:
        out["touchdown_north"], out["touchdown_east"] = map(float, record["position_T"])
    return out


def phase_columns(summary: dict) -> dict[str, float]:
    """The propellant (kg) each mission phase burnt, ``propellant_<phase>``: the propellant at
    its start less that at the next phase's start (or at the end of the run)."""
    phases = summary.get("phases") or []
    if not isinstance(phases, list):
        return {}
    out = {}
    for k, ph in enumerate(phases):
        if ph.get("propellant") is None:
            continue
        if k + 1 < len(phases):
            end = phases[k + 1].get("propellant")
        else:  # the tanks at the end, per tank
            left = summary.get("propellant")
            end = sum(left.values()) if isinstance(left, dict) else left
        if end is not None:
            out[f"propellant_{ph['name']}"] = float(ph["propellant"]) - float(end)
    return out


def prepare_case(case: Case):
    """The prepared run of a case (from the files of the current context: disk, or the
    mapping a worker was sent)."""
    from ..run import prepare

    return prepare(
        case.scenario_path,
        case.scenario_overrides,
        vehicle_raw=case.vehicle_raw,
        vehicle_dir=case.vehicle_dir,
    )


def case_files(case: Case) -> dict[str, bytes]:
    """Every file a run of ``case`` reads (scenario, tables, wind profile), absolute path ->
    bytes: what the client sends the workers, which then read nothing from disk."""
    with recording() as files:
        prepare_case(case)
    return files


def case_files_of_run(campaign: Campaign, case: Case) -> dict[str, bytes]:
    """:func:`case_files`, a bad input found while preparing named with its run and draws."""
    try:
        return case_files(case)
    except SpecError as exc:
        raise SpecError(
            f"{campaign.source} (run {case.index})", exc.field, exc.value,
            f"{exc.message} (in {exc.source}; drawn: {case.draws})",
        ) from None  # fmt: skip


def execute_case(
    case: Case, after: float = 25.0, files: dict[str, bytes] | None = None, outputs: str = "all"
) -> tuple[dict, Result | None, str | None]:
    """Fly one case on a worker: (campaign-table row, result or None, traceback text or None).

    With ``files`` (:func:`case_files`) the run reads only that mapping, never the worker's
    disk; the worker writes nothing either: the client stores what comes back
    (:func:`store_case`), so workers need not share the client's files. A run that raises is an
    "error" row with its message; an I/O fault while reading its inputs is an "unstored" row,
    flown again on resume. ``outputs`` "summary" sends back the result without its time
    series (the row and the summary are computed from them first).
    """
    row = {"run": case.index, "status": "error", "message": ""}
    t0 = time.perf_counter()
    result, trace = None, None
    try:
        with provided(files) if files is not None else contextlib.nullcontext():
            prepared = prepare_case(case)
        result = prepared.run()
        row.update(status=result.status, message=result.message)
        row.update({k: result.summary[k] for k in SUMMARY_KEYS})
        row.update(touchdown_columns(result.summary.get("touchdown")))
        row.update(tracking_errors(result, after))
        row.update(phase_columns(result.summary))
        if outputs == "summary":
            result.channels = {}
            result.summary.get("convex", {}).pop("plans_flown", None)  # (the figure's data)
    except OSError as exc:  # the machine, not the run: fly it again on resume
        row.update(status=UNSTORED, message=f"I/O error: {exc}")
    except Exception as exc:  # noqa: BLE001 - recorded, the campaign goes on
        row["message"] = f"{type(exc).__name__}: {exc}"
        trace = traceback.format_exc()
    row["worker_wall_time"] = time.perf_counter() - t0
    return row, result, trace


def store_case(case: Case, root: str | Path, row: dict, result, trace) -> dict:
    """Write a flown case into ``root/runs/run_NNNNN`` atomically (a temporary folder renamed
    into place). An I/O fault leaves nothing behind and returns the row as "unstored"."""
    root_path = Path(root)
    final = run_folder(root_path, case.index)
    if row["status"] == UNSTORED:
        return row
    tmp = root_path / "runs" / f".tmp-{final.name}-{uuid.uuid4().hex[:8]}"
    try:
        tmp.mkdir(parents=True)
        if result is not None and not result.channels:  # --outputs summary
            result.save_summary(tmp)
        elif result is not None:
            result.save(tmp, csv_export=False, mat_export=False)
        else:
            if trace:
                write_text_atomic(tmp / "traceback.txt", trace)
            write_text_atomic(
                tmp / "summary.json",
                json.dumps({"status": "error", "message": row["message"]}) + "\n",
            )
        write_text_atomic(
            tmp / "params.json",
            json.dumps({"run": case.index, "draws": case.draws, "row": row}, indent=1) + "\n",
        )
        try:
            os.replace(tmp, final)
        except OSError:
            if not final.is_dir():
                raise
            shutil.rmtree(tmp, ignore_errors=True)  # stored already (a resumed twin): keep it
    except (OSError, OutputError) as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        reason = exc.reason if isinstance(exc, OutputError) else (exc.strerror or str(exc))
        return dict(row, status=UNSTORED, message=f"{final.name} not stored: {reason}")
    return row


def finished_runs(root: Path, damaged: list | None = None) -> dict[int, dict]:
    """Rows of the runs already stored under ``root``; a run folder whose params.json is
    damaged is left out (and listed in ``damaged`` as (run, reason) when given)."""
    rows = {}
    runs = Path(root) / "runs"
    if not runs.is_dir():
        return rows
    for folder in sorted(runs.glob("run_*")):
        params = folder / "params.json"
        if not params.is_file():
            continue
        try:
            data = read_json(params, "run record")
            index = int(data["run"])
            rows[index] = dict(data["row"], **_flat_draws(data["draws"]))
        except (SpecError, KeyError, TypeError, ValueError) as exc:
            if damaged is not None:
                damaged.append(
                    (
                        folder.name,
                        str(exc) if isinstance(exc, SpecError) else f"{params}: damaged run record",
                    )
                )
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
    ordered = sorted(rows, key=lambda r: r["run"])

    def write_csv(tmp: Path) -> None:
        with tmp.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=columns)
            writer.writeheader()
            for row in ordered:
                writer.writerow(row)

    path = write_atomic(root / "campaign.csv", write_csv)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return path
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in ordered])
    write_atomic(root / "campaign.parquet", lambda tmp: pq.write_table(table, str(tmp)))
    return path


@dataclass
class CampaignOutcome:
    """What :func:`run_campaign` did: every stored row, the runs it could not store (I/O
    faults: they are flown again on resume) with the first reason, and its wall time (s)."""

    rows: list[dict]
    unstored: list[int] = field(default_factory=list)
    unstored_reason: str = ""
    wall_time: float = 0.0


def definition(campaign: Campaign, files: dict[str, bytes] | None = None) -> dict:
    """The resolved campaign a folder's runs were drawn from (all but the number of runs):
    campaign, scenario and vehicle specs, and the digests of every file a run reads."""
    spec = campaign.spec.model_dump(mode="json")
    spec.pop("runs")
    digests = sorted(
        f"{Path(k).name}:{hashlib.sha256(v).hexdigest()[:16]}" for k, v in (files or {}).items()
    )
    return {
        "campaign": spec,
        "scenario": campaign.scenario_raw,
        "vehicle": campaign.vehicle_raw,
        "files": digests,
    }


def definition_hash(campaign: Campaign, files: dict[str, bytes] | None = None) -> str:
    text = json.dumps(definition(campaign, files), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def check_resume(campaign: Campaign, out: str | Path, files: dict | None = None) -> None:
    """Refuse to resume ``out`` with another campaign than the one its runs were drawn from
    (``files``: what its runs read, :func:`case_files`), naming what differs; only the number of
    runs may grow. Creates and changes nothing."""
    if files is None:
        first = draw_case(campaign, 0)
        validate_cases(campaign, [first])  # a bad draw names its run, before anything else
        files = case_files_of_run(campaign, first)
    root = Path(out)
    meta = root / "campaign.json"
    if not meta.exists():
        if any((root / "runs").glob("run_*")):
            raise SpecError(str(root), "<folder>", MISSING, "holds runs but no campaign.json")
        return
    stored = read_json(meta, "campaign record")
    if not isinstance(stored, dict) or "definition_hash" not in stored:
        raise SpecError(str(meta), "<file>", MISSING, "not a campaign record of this version")
    if stored["definition_hash"] != definition_hash(campaign, files):
        old = _flat(stored.get("definition", {}))
        new = _flat(json.loads(json.dumps(definition(campaign, files), default=str)))
        diffs = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
        shown = "; ".join(
            f"{k}: {short(old.get(k, '<unset>'), 30)} -> {short(new.get(k, '<unset>'), 30)}"
            for k in diffs[:3]
        )
        raise SpecError(
            str(meta),
            "<definition>",
            MISSING,
            f"the folder holds another campaign ({shown}"
            + (f"; {len(diffs) - 3} more" if len(diffs) > 3 else "")
            + "): use another --out",
        )
    if campaign.spec.runs < int(stored["campaign"]["runs"]):
        raise SpecError(
            "--runs",
            "runs",
            campaign.spec.runs,
            f"the folder's campaign has {stored['campaign']['runs']} runs; a resume may only add "
            f"runs to them (give --runs {stored['campaign']['runs']} or more, or another --out)",
        )


def _flat(tree, prefix: str = "") -> dict:
    """{'a': {'b': [1, {'c': 2}]}} -> {'a.b[0]': 1, 'a.b[1].c': 2}."""
    if isinstance(tree, dict):
        out = {}
        for k, v in tree.items():
            out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if isinstance(tree, list) and tree:
        out = {}
        for i, v in enumerate(tree):
            out.update(_flat(v, f"{prefix}[{i}]"))
        return out
    return {prefix: tree}


def run_campaign(
    campaign: Campaign,
    out: str | Path,
    workers: int = 2,
    scheduler: str | None = None,
    progress: Callable[[int, int, int, float], None] | None = None,
    connect_timeout: float = 10.0,
    serial: bool = False,
    outputs: str = "all",
) -> CampaignOutcome:
    """Draw, validate and fly every run not yet stored in ``out``.

    ``workers`` local Dask worker processes (one thread each) unless ``scheduler`` names an
    existing cluster (waited for ``connect_timeout`` s), or in this process one after the other
    if ``serial``. The client reads every file the runs need and sends it with them (workers read
    no project file and write nothing); results come back and the client stores them. Run k's
    result is bit-identical whichever way it is flown. ``progress(done, failed, total,
    rate_per_min)`` is called as runs finish. Resuming a folder checks that it holds the same
    campaign (:func:`check_resume`). ``outputs`` "summary" stores each run's summary and table
    row without its time series (about 1 % of the disk; no envelope figure).
    """
    wall0 = time.perf_counter()
    root = Path(out)
    cases = [draw_case(campaign, k) for k in range(campaign.spec.runs)]
    validate_cases(campaign, cases)
    files = case_files_of_run(campaign, cases[0])
    _compile_here(cases[0])
    check_resume(campaign, root, files)
    damaged: list[tuple[str, str]] = []
    done = finished_runs(root, damaged)
    todo = [c for c in cases if c.index not in done]
    outcome = CampaignOutcome([])
    failed = sum(1 for r in done.values() if r["status"] not in NORMAL)
    counts = (len(done), failed, len(cases))
    after = campaign.spec.criterion.after_time
    if serial or not todo:
        _start_folder(campaign, cases, root, [name for name, _ in damaged], files)
        results = ((c, execute_case(c, after, files, outputs)) for c in todo)
        _store(results, root, progress, counts, outcome)
    else:
        with _quiet_dask():
            client, cluster = _client(workers, scheduler, connect_timeout)
            try:
                _start_folder(campaign, cases, root, [name for name, _ in damaged], files)
                [sent] = client.scatter([files], broadcast=True, hash=False)  # once, not per run
                by_key = {f"r2m2-run-{c.index}-{uuid.uuid4().hex[:6]}": c for c in todo}
                futures = [
                    client.submit(execute_case, case, after, sent, outputs, pure=False, key=key)
                    for key, case in by_key.items()
                ]
                _store(_arrivals(futures, by_key), root, progress, counts, outcome)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    outcome.rows = list(finished_runs(root).values())
    write_table(root, outcome.rows)
    outcome.wall_time = time.perf_counter() - wall0
    return outcome


def _compile_here(case: Case) -> None:
    """Compile (or load) every kernel a run of ``case`` calls, in this process and before any
    worker flies: the workers of this installation then load them from numba's on-disk cache
    and never compile."""
    from ..simulation import warm_up

    prepared = prepare_case(case)
    warm_up(prepared.plant, prepared.initial)


def _arrivals(futures, by_key):
    """(case, execute_case's answer) as runs finish on the cluster."""
    from distributed import as_completed

    for future in as_completed(futures):
        answer = future.result()
        future.release()
        yield by_key[future.key], answer


def _store(results, root, progress, counts, outcome) -> None:
    """Store each (case, answer) as it comes (client side), counting for ``progress``."""
    already, failed, total = counts
    done = already
    start = time.perf_counter()
    for case, answer in results:
        row = store_case(case, root, *answer)
        if row["status"] == UNSTORED:
            outcome.unstored.append(case.index)
            outcome.unstored_reason = outcome.unstored_reason or row["message"]
            continue
        done += 1
        if row["status"] not in NORMAL:
            failed += 1
        if progress is not None:
            elapsed = time.perf_counter() - start
            rate = (done - already) / elapsed * 60.0 if elapsed > 0 else math.nan
            progress(done, failed, total, rate)


def _start_folder(campaign: Campaign, cases: list[Case], root: Path, damaged: list[str], files):
    """Create the folder (once the cluster answers), drop temporary run folders of a killed
    campaign, set damaged run folders aside as ``damaged-run_NNNNN-*`` (they are flown again),
    write campaign.json (same definition as before on a resume: :func:`check_resume`)."""
    runs = root / "runs"
    try:
        runs.mkdir(parents=True, exist_ok=True)
        for name in damaged:
            os.replace(runs / name, runs / f"damaged-{name}-{uuid.uuid4().hex[:6]}")
    except OSError as exc:
        raise OutputError(str(runs), exc.strerror or str(exc)) from None
    for stale in runs.glob(".tmp-*"):
        shutil.rmtree(stale, ignore_errors=True)
    record = {
        "campaign": campaign.spec.model_dump(mode="json"),
        "source": campaign.source.name,
        "scenario": campaign.scenario_path.name,
        "definition_hash": definition_hash(campaign, files),
        "definition": definition(campaign, files),
        "draws": {c.index: c.draws for c in cases},
    }
    text = json.dumps(record, indent=1, default=str) + "\n"
    meta = root / "campaign.json"
    if not meta.is_file() or meta.read_text() != text:
        write_text_atomic(meta, text)


def _client(workers: int, scheduler: str | None, timeout: float):
    """(client, local cluster or None); an unreachable scheduler is one ClusterError."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        )
        return Client(cluster), cluster
    # Dask's own timeout covers the connection, not the handshake: a service that is not a
    # Dask scheduler (an HTTP server, say) accepts and never answers. The client is made in a
    # daemon thread and given up on after the same timeout (plus a margin for the handshake).
    made: dict = {}

    def connect() -> None:
        try:
            made["client"] = Client(scheduler, timeout=f"{timeout}s")
        except BaseException as exc:  # noqa: BLE001 - handed to the caller below
            made["error"] = exc

    thread = threading.Thread(target=connect, name="r2m2-connect", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    exc = made.get("error")
    if thread.is_alive() or isinstance(exc, (OSError, TimeoutError)):
        reason = type(exc).__name__ if exc is not None else "no Dask handshake"
        raise ClusterError(
            f"--scheduler {scheduler}: cannot reach the Dask scheduler within {timeout:g} s "
            f"({reason}); start one with 'dask scheduler' or check the address"
        ) from None
    if isinstance(exc, (ValueError, TypeError)):
        raise SpecError(
            "--scheduler", "address", scheduler, f"not a scheduler address ({exc})"
        ) from None
    if exc is not None:
        raise exc
    return made["client"], None


@contextlib.contextmanager
def _quiet_dask():
    """Dask's own log lines (connection retries, shutdown heartbeats) off the user's terminal:
    what goes wrong is reported by r2m2 itself."""
    loggers = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        with warnings.catch_warnings():  # e.g. "Hosting the HTTP server on port ... instead"
            warnings.simplefilter("ignore")
            yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)
