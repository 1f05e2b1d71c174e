"""Scenario files end to end: the simple rigid bodies, outputs on disk, overrides and errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from fluids.atmosphere import ATMOSPHERE_1976
from scipy.integrate import solve_ivp
from scipy.io import loadmat

from r2m2_pin.errors import SpecError
from r2m2_pin.results import CHANNELS, Result
from r2m2_pin.run import prepare, run_scenario

from ..conftest import ROOT

SPHERE_PLANET = {"planet.rotating": False, "planet.shape": "sphere", "planet.gravity": "point"}


def test_dropped_sphere_matches_an_independent_point_mass_integration():
    """Vertical fall on a non-rotating spherical Earth with point-mass gravity: the 6-DoF run
    equals a 1-D ODE built from textbook formulas with fluids' COESA 1976 density (scipy
    DOP853, rtol 1e-11). Impact time within 2e-6 relative, impact speed 1e-6."""
    result = run_scenario("dropped-sphere", overrides=SPHERE_PLANET)
    assert result.status == "impact", result.message
    mu, a = 3.986004418e14, 6378137.0
    m, cd, area = 100.0, 0.47, 0.785398

    def f(t, y):
        h, vz = y  # vz up
        rho = ATMOSPHERE_1976(max(h, -500.0)).rho
        return [vz, -mu / (a + h) ** 2 + 0.5 * rho * vz * vz * cd * area / m]

    hit = lambda t, y: y[0] - 0.5  # noqa: E731
    hit.terminal = True
    ref = solve_ivp(f, (0, 400), [10000.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-9, events=hit)
    assert result.summary["t_final"] == pytest.approx(ref.t_events[0][0], rel=2e-6)
    assert result.summary["speed_inertial"] == pytest.approx(abs(ref.y_events[0][0][1]), rel=1e-6)


def test_dropped_sphere_on_the_rotating_earth_drifts_and_lands(tmp_path):
    result = run_scenario("dropped-sphere", out=tmp_path)
    assert result.status == "impact"
    # Coriolis: a body falling from rest relative to the Earth drifts east.
    assert result["longitude"][-1] > result["longitude"][0]
    assert result.summary["altitude"] == pytest.approx(0.5, abs=1e-6)
    loaded = Result.load(tmp_path)
    np.testing.assert_array_equal(loaded["r_I"], result["r_I"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "status",
        "message",
        "t_final",
        "altitude",
        "speed_inertial",
        "speed_relative",
        "mass",
        "propellant",
        "max_q_dyn",
        "max_mach",
        "wall_time",
        "real_time_factor",
        "startup_time",
        "rhs_evaluations",
    ):
        assert key in summary, key
    mat = loadmat(tmp_path / "timeseries.mat")
    np.testing.assert_allclose(mat["altitude"].ravel(), result["altitude"])
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert "t" in header and "r_I[2]" in header


def test_every_channel_is_documented():
    result = run_scenario("tumbling-brick", overrides={"end.time": 1.0})
    undocumented = set(result.channels) - set(CHANNELS)
    assert not undocumented, undocumented
    for name in (
        "t",
        "latitude",
        "longitude",
        "altitude",
        "r_I",
        "v_I",
        "v_rel_N",
        "quat_IB",
        "euler_NB",
        "omega_B",
        "mass",
        "com_B",
        "inertia_C_B",
        "density",
        "pressure",
        "mach",
        "q_dyn",
        "alpha",
        "beta",
        "thrust",
        "throttle",
        "tvc",
        "fins",
        "rcs",
        "hinge_torque",
        "propellant",
        "F_aero_B",
        "M_aero_B",
    ):
        assert name in result.channels, name
    assert result["inertia_C_B"].shape == (len(result["t"]), 3, 3)


def test_intermediate_axis_tumble_flips():
    result = run_scenario("tumbling-brick")
    wy = result["omega_B"][:, 1]
    assert wy.min() < -0.9 * wy.max(), "rotation about the intermediate axis reverses"


def test_overrides_and_errors():
    with pytest.raises(SpecError, match=r"integrator\.dtt.*did you mean dt"):
        prepare("dropped-sphere", overrides={"integrator.dtt": 0.1})
    with pytest.raises(SpecError, match="whole multiple"):
        prepare("dropped-sphere", overrides={"integrator.controller_dt": 0.03})
    with pytest.raises(SpecError, match=r"initial\.latitude_deg"):
        prepare("dropped-sphere", overrides={"initial.latitude_deg": "north"})


def test_cli_simulate_bad_override_one_line(tmp_path):
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "r2m2_pin.cli",
            "simulate",
            "dropped-sphere",
            "--out",
            str(tmp_path),
            "--set",
            "planet.bodyy=mars",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "planet.bodyy" in run.stderr and "did you mean body" in run.stderr


def test_separation_continues_with_the_upper_part():
    """The benchmark coasting in vacuum separates its first stage and the run goes on with the
    payload alone (mass 43 t, base motion carried over)."""
    from r2m2_pin import load_vehicle
    from r2m2_pin.simulation import OpenLoop, RunConfig, TimeEvent, simulate

    from ..helpers import space_plant, space_state

    plant = space_plant(load_vehicle("benchmark"))
    event = TimeEvent(1.0, "separate", "stage1", continue_run=True)
    result = simulate(
        plant,
        space_state(omega=(0.0, 0.01, 0.0), velocity=(0.0, 100.0, 0.0)),
        OpenLoop(0.0),
        RunConfig(t_end=2.0, dt=0.01, output_dt=0.1, events=(event,)),
    )
    assert result.status == "ok"
    after = result["t"] > 1.0 + 1e-9
    np.testing.assert_allclose(result["mass"][after], 43000.0)
    assert result["mass"][0] == pytest.approx(140470.0)
    speed = np.linalg.norm(result["v_I"], axis=1)
    assert np.all(np.abs(speed - speed[0]) < 0.5)
    assert math.isfinite(result.summary["t_final"])


def test_ground_event_after_climbing_then_falling():
    """A sphere thrown up at 100 m/s from 1 km (no air, point-mass gravity, non-rotating
    sphere): the impact is found after the apex, at the time of a 1-D ODE to 1e-7 relative."""
    over = {
        **SPHERE_PLANET,
        "aero.drag_coefficient": None,
        "atmosphere.model": "vacuum",
        "initial.altitude": 1000.0,
        "initial.velocity_N": [0.0, 0.0, -100.0],
        "end.ground_altitude": 0.0,
    }
    result = run_scenario("dropped-sphere", overrides=over)
    assert result.status == "impact"
    mu, a = 3.986004418e14, 6378137.0

    def f(t, y):
        return [y[1], -mu / (a + y[0]) ** 2]

    hit = lambda t, y: y[0]  # noqa: E731
    hit.terminal, hit.direction = True, -1
    ref = solve_ivp(
        f, (0, 100), [1000.0, 100.0], method="DOP853", rtol=1e-12, atol=1e-9, events=hit
    )
    assert result.summary["t_final"] == pytest.approx(ref.t_events[0][0], rel=1e-7)


def test_bench_command_reports_breakdown_rtf_and_convergence():
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "r2m2_pin.cli",
            "bench",
            "benchmark-ascent",
            "--set",
            "end.time=2",
            "--set",
            "events=[]",
            "--flights",
            "1",
            "--convergence",
            "--json",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    out = run.stdout
    for words in (
        "rhs_total",
        "pinocchio",
        "ratio_total_to_pinocchio",
        "real-time factor",
        "convergence",
        "dt 0.0100 s",
    ):
        assert words in out, words
    report = json.loads(out[out.index("{") :])
    # Both are timed separately and the native path makes them nearly equal, so only their
    # presence and sign are checked here; their ratio is a benchmark figure, not a test.
    times = report["rhs_us"]
    assert times["rhs_total"] > 0 and times["pinocchio"] > 0
    assert times["ratio_total_to_pinocchio"] == pytest.approx(
        times["rhs_total"] / times["pinocchio"]
    )
    assert len(report["convergence"]) == 3 and report["convergence"][-1]["d_position_m"] == 0.0


def test_readme_documents_every_channel():
    from r2m2_pin.results import channel_table

    from ..conftest import ROOT

    page = (ROOT / "docs" / "scenarios.md").read_text()
    assert channel_table() in page, "the channel table of docs/scenarios.md is stale"
