"""Campaigns on a real Dask cluster: a scheduler and two workers started as separate processes,
as a user would (``dask scheduler``, ``dask worker`` from another directory), on 127.0.0.1.

The same campaign (the flexible vehicle, whose substeps take the Python RK4 step) flown through
``--scheduler`` on a worker with two threads, on a LocalCluster and serially gives bit-identical
time series; workers read no project file (everything a run reads is sent by the
client) and write nothing (results come back to the client, which writes the folder).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from r2m2_pin.campaign import draw_case, execute_case, load_campaign
from r2m2_pin.campaign.runner import case_files

from ..conftest import VEHICLES

pytestmark = pytest.mark.slow  # end-to-end: pytest -m "not slow" skips it

CAMPAIGN = """
name = "cluster"
scenario = "benchmark-ascent-flex"
runs = 4
seed = 11
overrides = { "end.time" = 2.0, "events" = [], "integrator.output_dt" = 0.2 }

[[dispersions]]
path = "vehicle.engines[*].thrust_max"
distribution = "normal"
sigma_rel = 0.02

[[dispersions]]
path = "aero.cn_scale"
distribution = "normal"
mean = 1.0
sigma = 0.1
"""
DASK = Path(sys.executable).with_name("dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """Address of a scheduler with two single-threaded workers, each started as its own
    process group in a folder of its own; all stopped afterwards."""
    elsewhere = tmp_path_factory.mktemp("workers-cwd")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = []

    def start(args):
        procs.append(
            subprocess.Popen(
                [str(DASK), *args],
                cwd=elsewhere,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        )

    try:
        start(["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"])
        # one worker process with two threads: two runs fly at once in one process, as on a
        # bare `dask worker` (one thread per core); they must not share any scratch
        start(["worker", address, "--nworkers", "1", "--nthreads", "2", "--no-dashboard"])
        from distributed import Client

        deadline = time.time() + 120
        while True:
            try:
                with Client(address, timeout="5s") as client:
                    client.wait_for_workers(1, timeout=120)
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.5)
        yield address
    finally:
        for proc in procs:
            with_pg = proc.poll() is None
            if with_pg:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=60)


def _campaign(tmp_path, out: Path, *extra) -> subprocess.CompletedProcess:
    spec = tmp_path / "cluster.toml"
    spec.write_text(CAMPAIGN)
    cmd = [sys.executable, "-m", "r2m2_pin.cli", "montecarlo", str(spec), "--out", str(out)]
    return subprocess.run(
        [*cmd, "--quiet", "--no-plots", *extra],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )


def _same_runs(a: Path, b: Path, runs: int = 4) -> None:
    for k in range(runs):
        x = np.load(a / "runs" / f"run_{k:05d}" / "timeseries.npz")
        y = np.load(b / "runs" / f"run_{k:05d}" / "timeseries.npz")
        assert x.files == y.files
        for name in x.files:
            np.testing.assert_array_equal(x[name], y[name], err_msg=f"run {k} {name}")


def test_external_cluster_local_cluster_and_serial_agree_bit_for_bit(scheduler, tmp_path):
    external = _campaign(tmp_path, tmp_path / "external", "--scheduler", scheduler)
    assert external.returncode == 0, external.stderr
    assert external.stderr == "", external.stderr  # no Dask noise on success
    local = _campaign(tmp_path, tmp_path / "local", "--workers", "2")
    assert local.returncode == 0, local.stderr
    serial = _campaign(tmp_path, tmp_path / "serial", "--serial")
    assert serial.returncode == 0, serial.stderr
    _same_runs(tmp_path / "external", tmp_path / "local")
    _same_runs(tmp_path / "external", tmp_path / "serial")
    for folder in ("external", "local", "serial"):
        assert (
            "4 finished normally"
            in {"external": external, "local": local, "serial": serial}[folder].stdout
        )


def test_a_worker_reads_no_project_file(tmp_path):
    """The files a run reads, gathered on the client, are all a worker needs: with the
    scenario, vehicle and tables deleted, the run flies the same, bit for bit."""
    project = tmp_path / "project"
    project.mkdir()
    for name in ("benchmark-ascent.toml", "benchmark.toml"):
        shutil.copy(VEHICLES / name, project / name)
    shutil.copytree(VEHICLES / "aero", project / "aero")
    spec = project / "cluster.toml"
    spec.write_text(CAMPAIGN.replace('"benchmark-ascent-flex"', '"benchmark-ascent.toml"'))
    campaign = load_campaign(spec)
    case = draw_case(campaign, 1)
    files = case_files(case)
    assert any(k.endswith("benchmark_ascent.toml") for k in files), sorted(files)
    on_disk = execute_case(case, files=None)
    shutil.rmtree(project)
    sent = execute_case(case, files=files)
    assert on_disk[0]["status"] == sent[0]["status"] == "ok", sent[0]["message"]
    for name in ("r_I", "quat_IB", "tvc", "propellant"):
        np.testing.assert_array_equal(on_disk[1][name], sent[1][name])
    missing = execute_case(case, files={})
    assert missing[0]["status"] == "error", "nothing sent, nothing read from disk"
    assert "project/benchmark-ascent.toml" in missing[0]["message"]
