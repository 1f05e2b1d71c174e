"""Monte Carlo campaigns on a real Dask LocalCluster (2 workers), short runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from r2m2_pin.campaign import campaign_report, draw_case, execute_case, load_campaign
from r2m2_pin.campaign.runner import finished_runs, run_campaign, store_case
from r2m2_pin.errors import SpecError
from r2m2_pin.results import Result

from ..conftest import ROOT

pytestmark = pytest.mark.slow  # end-to-end: pytest -m "not slow" skips it

CAMPAIGN = """
name = "short"
scenario = "benchmark-ascent"
runs = {runs}
seed = 42
overrides = {{ "end.time" = {end}, "events" = [], "integrator.output_dt" = 0.4 }}

[[dispersions]]
path = "vehicle.engines[*].thrust_max"
distribution = "normal"
sigma_rel = 0.02

[[dispersions]]
path = "vehicle.tanks.oxidizer.initial_mass"
distribution = "uniform"
low_rel = 0.99
high_rel = 1.0

[[dispersions]]
path = "aero.cn_scale"
distribution = "normal"
mean = 1.0
sigma = 0.1
{extra}
"""


def write(tmp_path, runs=4, end=6.0, extra="") -> str:
    path = tmp_path / "short.toml"
    path.write_text(CAMPAIGN.format(runs=runs, end=end, extra=extra))
    return str(path)


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mc")
    campaign = load_campaign(write(tmp, runs=4))
    out = tmp / "out"
    rows = run_campaign(campaign, out, workers=2).rows
    return campaign, out, rows


def test_every_run_is_stored_and_reproducible_bit_for_bit(campaign_dir, tmp_path):
    campaign, out, rows = campaign_dir
    assert sorted(r["run"] for r in rows) == [0, 1, 2, 3]
    assert all(r["status"] == "ok" for r in rows)
    # run 2 again in this process (another "worker"): identical time series
    case = draw_case(campaign, 2)
    store_case(case, tmp_path, *execute_case(case))
    mine = Result.load(tmp_path / "runs" / "run_00002")
    theirs = Result.load(out / "runs" / "run_00002")
    for name in ("r_I", "quat_IB", "tvc", "propellant"):
        np.testing.assert_array_equal(mine[name], theirs[name])
    # the draws differ between runs and follow the master seed
    thrust = [
        json.loads((out / "runs" / f"run_{k:05d}" / "params.json").read_text())["draws"][
            "vehicle.engines[*].thrust_max"
        ]
        for k in range(4)
    ]
    assert len(set(thrust)) == 4
    assert draw_case(campaign, 3).draws == draw_case(load_campaign(campaign.source), 3).draws


def test_table_and_statistics_match_a_direct_computation(campaign_dir):
    _, out, rows = campaign_dir
    table = (out / "campaign.csv").read_text().splitlines()
    assert len(table) == 5 and table[0].startswith("run,status")
    report = campaign_report(out, criterion={"max_pitch_error": np.radians(0.5)})
    altitude = np.array([r["altitude"] for r in rows])
    stats = report["statistics"]["altitude"]
    assert stats["mean"] == pytest.approx(altitude.mean(), rel=1e-12)
    assert stats["std"] == pytest.approx(altitude.std(ddof=1), rel=1e-12)
    assert stats["p50"] == pytest.approx(np.median(altitude), rel=1e-12)
    assert report["failure_rate"] == 0.0
    strict = campaign_report(out, criterion={"max_roll_error": 0.0}, figures=False)
    assert strict["failure_rate"] == 1.0
    for name in ("envelopes.png", "histograms.png", "final_states.png", "report.json"):
        assert (out / name).stat().st_size > 0


def test_a_failing_run_is_recorded_and_the_campaign_goes_on(tmp_path):
    extra = """
[[failures]]
probability = 0.3
action = "engine_failure"
targets = ["main_9"]
time = [1.0, 2.0]
"""
    campaign = load_campaign(write(tmp_path, runs=4, end=3.0, extra=extra))
    rows = run_campaign(campaign, tmp_path / "out", workers=2).rows
    status = {r["run"]: r["status"] for r in rows}
    failing = [k for k in range(4) if draw_case(campaign, k).draws["failures"]]
    assert failing and len(failing) < 4, "the seed gives both kinds"
    for k in range(4):
        assert status[k] == ("error" if k in failing else "ok")
    message = next(r["message"] for r in rows if r["status"] == "error")
    assert "main_9" in message


def test_summary_outputs_keep_rows_and_summaries_without_time_series(campaign_dir, tmp_path):
    """--outputs summary: the same table rows (they are computed from the time series before
    these are dropped), a summary per run, no timeseries.npz, and a report without
    envelopes."""
    campaign, _, rows = campaign_dir
    out = tmp_path / "summary"
    summary_rows = run_campaign(campaign, out, serial=True, outputs="summary").rows
    timing = {"worker_wall_time", "wall_time", "real_time_factor", "startup_time"}

    def physics(row):
        return {k: v for k, v in row.items() if k not in timing}

    by_run = {r["run"]: r for r in rows}
    for row in summary_rows:
        assert physics(row) == physics(by_run[row["run"]])
    for k in range(4):
        run = out / "runs" / f"run_{k:05d}"
        assert (run / "summary.json").is_file() and (run / "params.json").is_file()
        assert not (run / "timeseries.npz").exists()
    report = campaign_report(out)
    assert report["finished_normally"] == 4
    assert not (out / "envelopes.png").exists() and (out / "histograms.png").is_file()


def test_killed_campaign_resumes_without_losing_runs(tmp_path):
    n = 40  # 100 s flights, about 6 s on two workers: the kill lands mid-campaign
    path = write(tmp_path, runs=n, end=100.0)
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "r2m2_pin.cli",
        "montecarlo",
        path,
        "--out",
        str(out),
        "--workers",
        "2",
        "--quiet",
        "--no-plots",
    ]
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True
    )
    deadline = time.time() + 240
    while time.time() < deadline and len(finished_runs(out)) < 2:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    before = finished_runs(out)
    assert 2 <= len(before) < n, f"{len(before)} runs were done when killed"
    stamps = {
        k: (out / "runs" / f"run_{k:05d}" / "timeseries.npz").stat().st_mtime_ns for k in before
    }
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    after = finished_runs(out)
    assert sorted(after) == list(range(n))
    for k, stamp in stamps.items():  # finished runs were kept, not flown again
        assert (out / "runs" / f"run_{k:05d}" / "timeseries.npz").stat().st_mtime_ns == stamp
    assert not list((out / "runs").glob(".tmp-*"))


def test_bad_campaigns_are_refused_before_any_run(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        CAMPAIGN.format(runs=2, end=3.0, extra="").replace(
            "vehicle.engines[*]", "vehicle.enginez[*]"
        )
    )
    with pytest.raises(SpecError, match=r"dispersions\[0\]\.path.*no table 'enginez'"):
        load_campaign(bad)
    both = tmp_path / "both.toml"
    both.write_text(
        CAMPAIGN.format(runs=2, end=3.0, extra="").replace(
            "sigma_rel = 0.02", "sigma_rel = 0.02\nsigma = 1000.0"
        )
    )
    with pytest.raises(SpecError, match="exactly one of sigma"):
        load_campaign(both)
    invalid = tmp_path / "invalid.toml"
    invalid.write_text(
        CAMPAIGN.format(runs=3, end=3.0, extra="").replace(
            "low_rel = 0.99\nhigh_rel = 1.0", "low_rel = 1.5\nhigh_rel = 1.6"
        )
    )
    with pytest.raises(SpecError, match=r"run 0.*more than the tank holds"):
        run_campaign(load_campaign(invalid), tmp_path / "never", workers=1)
    assert not (tmp_path / "never" / "runs").exists() or not list(
        (tmp_path / "never" / "runs").iterdir()
    )
