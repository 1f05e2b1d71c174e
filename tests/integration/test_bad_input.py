"""Hostile input, I/O faults and runaway runs: one clear line, never a traceback, nothing changed.

Every case builds its bad input in a fresh folder, runs the command line, and checks the exit
status (2 bad input, 3 I/O or system fault), that stderr is exactly one line naming the field or
file, that no traceback was printed, and that every file in the folder is byte-identical
afterwards (nothing created, nothing half-written). Most cases call ``r2m2_pin.cli.main`` in
this process (an escaping exception fails the test just as a traceback would); a subset runs
the installed entry point in a subprocess to check the same from outside.
"""

from __future__ import annotations

import contextlib
import io
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from r2m2_pin.cli import main

from ..conftest import ROOT, VEHICLES

R2M2 = [sys.executable, "-m", "r2m2_pin.cli"]


# ------------------------------------------------------------------------------ helpers
def run_cli(argv: list[str], cwd: Path) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``r2m2 argv`` run in this process from ``cwd``."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), contextlib.chdir(cwd):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every file (bytes) and folder (None) below ``folder``."""
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def benchmark_text(*replacements: tuple[str, str]) -> str:
    """The shipped benchmark spec with its aero tables by absolute path and each
    (old, new) line fragment replaced (each must occur)."""
    text = (VEHICLES / "benchmark.toml").read_text()
    text = text.replace('"aero/benchmark_', f'"{VEHICLES}/aero/benchmark_')
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def write(folder: Path, name: str, content: str | bytes) -> str:
    path = folder / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return str(path)


def folder(parent: Path, name: str) -> str:
    (parent / name).mkdir()
    return str(parent / name)


BINARY = bytes(range(256)) * 8
CAMPAIGN = """name = "tiny"
scenario = "dropped-sphere"
runs = {runs}
seed = 20231
overrides = {{ "end.time" = 2.0 }}
[[dispersions]]
path = "{path}"
distribution = "normal"
sigma_rel = 0.05
"""
TINY_CAMPAIGN = CAMPAIGN.format(runs=3, path="vehicle.stages.shell.dry_mass")


def aero_table(n_mach: int) -> str:
    mach = ", ".join(str(0.1 * k) for k in range(n_mach))
    rows = ",\n".join("[0.3, 0.3]" for _ in range(n_mach))
    lines = ["[header]", "reference_area = 1.0", "reference_length = 1.0"]
    lines += ['moment_reference = "com"', f"mach = [{mach}]"]
    for key, angle in (("cx", "alpha_tot"), ("cy", "beta"), ("cz", "alpha")):
        lines += [f"[{key}]", f'angle = "{angle}"', "angle_deg = [0.0, 10.0]", f"values = [{rows}]"]
    for key, angle in (("cl", "alpha_tot"), ("cm", "alpha"), ("cn", "beta")):
        lines += [f"[{key}]", f'angle = "{angle}"', "angle_deg = [0.0, 10.0]", f"values = [{rows}]"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def flown(tmp_path_factory) -> Path:
    """A short results folder of the dropped sphere (also compiles/loads the kernels)."""
    out = tmp_path_factory.mktemp("flown") / "sphere"
    code, _, err = run_cli(
        ["simulate", "dropped-sphere", "--set", "end.time=2", "--out", str(out), "--no-plots"],
        out.parent,
    )
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory) -> Path:
    """A finished three-run campaign, flown by the CLI in a subprocess: a successful campaign
    prints nothing on stderr (no Dask shutdown noise, no traceback)."""
    base = tmp_path_factory.mktemp("campaign")
    spec = write(base, "tiny.toml", TINY_CAMPAIGN)
    out = base / "out"
    cmd = [*R2M2, "montecarlo", spec, "--out", str(out), "--workers", "1", "--quiet", "--no-plots"]
    run = subprocess.run(cmd, cwd=base, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stderr == "", run.stderr
    return out


# ------------------------------------------------------------------------------ the cases
# Each case: tmp folder -> (argv, exit status, words the one stderr line must contain).
def _spec_case(content, words, command="build", code=2):
    def make(tmp):
        path = write(tmp, "spec.toml", content)
        extra = ["--out", str(tmp / "x.urdf")] if command == "build" else []
        return [command, path, *extra], code, words

    return make


def _simulate(*sets, scenario="benchmark-ascent", words=(), code=2):
    def make(tmp):
        argv = ["simulate", scenario, "--out", str(tmp / "out"), "--no-plots", "--quiet"]
        for item in sets:
            argv += ["--set", item(tmp) if callable(item) else item]
        return argv, code, words

    return make


def _file_override(key: str, name: str, content, scenario: str):
    """--set key="<tmp>/name" with ``content`` written there (None: a folder)."""

    def item(tmp):
        path = tmp / name
        if content is None:
            path.mkdir(exist_ok=True)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)
        return f'{key}="{path}"'

    return _simulate(item, scenario=scenario, words=(name,))


def _montecarlo(content, *extra, words=(), code=2):
    def make(tmp):
        spec = write(tmp, "c.toml", content) if content is not None else folder(tmp, "c.toml")
        argv = ["montecarlo", spec, "--out", str(tmp / "mc"), "--quiet", "--no-plots"]
        return argv + list(extra), code, words

    return make


def _with_copy(source: str, mutate, command, words):
    """Copy a fixture folder into the case's folder, damage it, run ``command(copy)``."""

    def make(tmp, fixtures):
        copy = tmp / "copy"
        shutil.copytree(fixtures[source], copy)
        mutate(copy)
        return command(copy), 2, words

    make.needs = source
    return make


def _truncate(path: Path, keep: int) -> None:
    path.write_bytes(path.read_bytes()[:keep])


def _resume(*extra, words, code=2):
    def make(tmp, fixtures):
        copy = tmp / "copy"
        shutil.copytree(fixtures["campaign"], copy)
        spec = write(tmp, "tiny.toml", TINY_CAMPAIGN)
        argv = ["montecarlo", spec, "--out", str(copy), "--quiet", "--no-plots", *extra]
        return argv, code, words

    make.needs = "campaign"
    return make


CASES = {
    # unreadable or wrong-kind files
    "spec-binary": _spec_case(BINARY, ("spec.toml", "UTF-8")),
    "spec-utf16": _spec_case('name = "x"\n'.encode("utf-16"), ("spec.toml", "UTF-8")),
    "spec-nul": _spec_case(b'name = "x"\x00\n', ("spec.toml", "NUL")),
    "spec-invalid-toml": _spec_case("name = \n", ("spec.toml", "not valid TOML")),
    "spec-folder": lambda tmp: (["build", folder(tmp, "v.toml")], 2, ("v.toml", "folder")),
    "scenario-binary": lambda tmp: (
        ["simulate", write(tmp, "s.toml", BINARY), "--out", str(tmp / "o")],
        2,
        ("s.toml", "UTF-8"),
    ),
    "scenario-folder": lambda tmp: (["simulate", folder(tmp, "s")], 2, ("folder",)),
    # a misspelt name: the closest shipped one suggested, only specs of the kind listed
    "scenario-misspelt": lambda tmp: (
        ["simulate", "booster_return"],
        2,
        ("no such scenario", "did you mean booster-return?", "shipped scenarios: "),
    ),  # fmt: skip
    "vehicle-for-scenario": lambda tmp: (
        ["simulate", "ring9_booster"],
        2,
        ("is a vehicle, not a scenario", "booster-return"),
    ),  # fmt: skip
    "scenario-for-campaign": lambda tmp: (
        ["montecarlo", "booster-return", "--quiet"],
        2,
        ("is a scenario, not a campaign", "booster-return-dispersions"),
    ),  # fmt: skip
    "campaign-binary": _montecarlo(BINARY, words=("c.toml", "UTF-8")),
    "campaign-folder": _montecarlo(None, words=("c.toml", "folder")),
    "aero-table-binary": _file_override("aero.table", "t.toml", BINARY, "benchmark-ascent"),
    "aero-table-folder": _file_override("aero.table", "t.toml", None, "benchmark-ascent"),
    "wind-binary": _file_override("wind.profile", "w.csv", BINARY, "dropped-sphere"),
    "wind-folder": _file_override("wind.profile", "w.csv", None, "dropped-sphere"),
    "wind-columns": _file_override(
        "wind.profile", "w.csv", "altitude_m,north_m_s\n0,1\n", "dropped-sphere"
    ),
    "wind-not-number": _file_override(
        "wind.profile",
        "w.csv",
        "altitude_m,north_m_s,east_m_s,down_m_s\n0,1,x,0\n",
        "dropped-sphere",
    ),
    # damaged result files
    "animate-summary-not-json": _with_copy(
        "flown",
        lambda d: _truncate(d / "summary.json", 40),
        lambda d: ["animate", str(d)],
        ("copy/summary.json", "damaged"),
    ),
    "animate-npz-truncated": _with_copy(
        "flown",
        lambda d: _truncate(d / "timeseries.npz", 300),
        lambda d: ["animate", str(d)],
        ("copy/timeseries.npz", "damaged"),
    ),
    "animate-npz-binary": _with_copy(
        "flown",
        lambda d: (d / "timeseries.npz").write_bytes(BINARY),
        lambda d: ["animate", str(d)],
        ("copy/timeseries.npz", "damaged"),
    ),
    "animate-fps-zero": _with_copy(  # a real results folder: refused, no animation.html
        "flown", lambda d: None, lambda d: ["animate", str(d), "--fps", "0"], ("--fps",)
    ),
    "animate-not-results": lambda tmp: (["animate", folder(tmp, "e")], 2, ("folder",)),
    "report-not-campaign": lambda tmp: (["montecarlo-report", folder(tmp, "e")], 2, ("folder",)),
    # output locations, checked before any work
    "simulate-out-is-file": lambda tmp: (
        ["simulate", "dropped-sphere", "--out", write(tmp, "f", "keep")],
        2,
        ("is a file",),
    ),
    "simulate-out-under-file": lambda tmp: (
        ["simulate", "dropped-sphere", "--out", write(tmp, "f", "keep") + "/sub"],
        2,
        ("/f", "file"),
    ),
    "build-out-under-file": lambda tmp: (
        ["build", "benchmark", "--out", write(tmp, "f", "keep") + "/x.urdf"],
        2,
        ("/f", "file"),
    ),
    "aero-out-under-file": lambda tmp: (
        ["aero", "benchmark", "--out", write(tmp, "f", "keep") + "/a.toml"],
        2,
        ("/f", "file"),
    ),
    "montecarlo-out-is-file": lambda tmp: (
        ["montecarlo", write(tmp, "c.toml", TINY_CAMPAIGN), "--out", write(tmp, "f", "keep")],
        2,
        ("is a file",),
    ),
    # values that make no sense
    "fin-hinge-far-above": _spec_case(
        benchmark_text(("x = 9.3 ", "x = 500.0 ")), ("fins[0].x", "outside")
    ),
    "fin-far-from-axis": _spec_case(
        benchmark_text(
            (
                "x = 9.3                  # CHOICE: hinge near the top of the first stage\n"
                "radius = 1.85",
                "x = 9.3\nradius = 20.0",
            )
        ),
        ("fins[0].radius", "not attached"),
    ),
    "rcs-ring-outside": _spec_case(benchmark_text(("x = 9.9 ", "x = 50.0 ")), ("rcs[0].x",)),
    "engine-pivot-outside": _spec_case(
        benchmark_text(("pivot_x = 0.9 ", "pivot_x = 30.0 ")), ("engines[0].pivot_x",)
    ),
    "engine-cluster-too-wide": _spec_case(
        benchmark_text(("pattern_radius = 1.05", "pattern_radius = 3.0")),
        ("engines[0].pattern_radius", "outside"),
    ),
    "quoted-number": _spec_case(
        benchmark_text(("dry_mass = 2750.0", 'dry_mass = "2750"')),
        ("stages[0].dry_mass", "number"),
    ),
    "number-too-large": _spec_case(  # 1e300 squared overflowed to inf in the URDF
        benchmark_text(("dry_mass = 2750.0", "dry_mass = 1e300")),
        ("stages[0].dry_mass", "not a physical value"),
    ),
    "set-number-too-large": _simulate("initial.altitude=1e20", words=("initial.altitude",)),
    "misspelt-required": _spec_case(
        benchmark_text(("dry_mass = 2750.0", "dry_mas = 2750.0")),
        ("stages[0].dry_mas", "did you mean dry_mass"),
    ),
    "latitude-123": _simulate("initial.latitude_deg=123.0", words=("latitude", "[-90, 90]")),
    "longitude-200": _simulate("initial.longitude_deg=200.0", words=("longitude", "[-180")),
    "step-too-large": _simulate(
        "integrator.dt=0.2",
        "integrator.controller_dt=0.2",
        "integrator.output_dt=0.2",
        words=("integrator.dt = 0.2", "gimbal", "use dt <="),
    ),
    "stiff-gimbal-servo": _simulate(
        "actuators.gimbal_wn=1000", words=("integrator.dt", "gimbal_wn", "unstable above")
    ),
    "stiff-engine-lag": _simulate(
        'propulsion.dynamics="first_order"',
        "propulsion.time_constant=0.001",
        words=("integrator.dt", "engine dynamics"),
    ),
    "stiff-rcs-valves": _simulate(
        "rcs.valve_time_constant=0.001", words=("integrator.dt", "RCS valves")
    ),
    "set-empty-path": _simulate("=5", words=("--set", "PATH=VALUE")),
    "set-no-equals": _simulate("end.time", words=("--set", "PATH=VALUE")),
    "set-bad-path": _simulate("end..time=5", words=("--set", "end..time")),
    "set-quoted-number": _simulate('end.time="30"', words=("end.time", "number")),
    "set-bool-as-number": _simulate("end.time=true", words=("end.time", "number")),
    "gains-beside-a-schedule": _simulate(
        "controller.kp=[1,1,1]", words=("controller.kp", "not used with controller.schedule")
    ),
    "set-misspelt-table": _simulate(
        "controler.kp=[1,1,1]", words=("controler", "did you mean controller")
    ),
    "dispersion-path-short-message": _montecarlo(
        CAMPAIGN.format(runs=2, path="vehicle.engines[0].thrust_maxx"),
        words=("dispersions[0].path",),
    ),
    "fps-zero": lambda tmp: (["animate", folder(tmp, "r"), "--fps", "0"], 2, ("--fps",)),
    "fps-negative": lambda tmp: (["animate", folder(tmp, "r"), "--fps", "-3"], 2, ("--fps",)),
    "max-frames-zero": lambda tmp: (
        ["animate", folder(tmp, "r"), "--max-frames", "0"],
        2,
        ("--max-frames",),
    ),
    "flights-zero": lambda tmp: (["bench", "--flights", "0"], 2, ("--flights",)),
    "linearize-negative-delay": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", "5", "--analysis", "--delay", "-1"],
        2,
        ("--delay",),
    ),
    "linearize-bad-times": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", "5,x", "--out", str(tmp / "o")],
        2,
        ("--times",),
    ),
    "linearize-analysis-open-loop": lambda tmp: (
        ["linearize", "dropped-sphere", "--times", "5", "--analysis", "--out", str(tmp / "o")],
        2,
        ("controller.type", "pd"),
    ),
    # resource limits, checked before anything is built
    "engine-ring-million": _spec_case(
        benchmark_text(('pattern = "cross5"', 'pattern = "ring"\ncount = 1000000')),
        ("engines[0].count", "64"),
    ),
    "rcs-stations-million": _spec_case(
        benchmark_text(("stations = 4", "stations = 1000000")), ("rcs[0].stations",)
    ),
    "fins-thousand": _spec_case(
        benchmark_text(("count = 4 ", "count = 1000 ")), ("fins[0].count",)
    ),
    "aero-table-huge": _file_override(
        "aero.table", "big.toml", aero_table(5000), "benchmark-ascent"
    ),
    "wind-rows-huge": _file_override(
        "wind.profile",
        "big.csv",
        "altitude_m,north_m_s,east_m_s,down_m_s\n"
        + "".join(f"{k},0,0,0\n" for k in range(200_001)),
        "dropped-sphere",
    ),
    "output-samples-huge": _simulate(
        "end.time=1e9", scenario="dropped-sphere", words=("output_dt", "output samples")
    ),
    # campaigns
    "workers-zero": _montecarlo(TINY_CAMPAIGN, "--workers", "0", words=("--workers",)),
    "workers-negative": _montecarlo(TINY_CAMPAIGN, "--workers", "-2", words=("--workers",)),
    "runs-zero": _montecarlo(TINY_CAMPAIGN, "--runs", "0", words=("--runs",)),
    "scheduler-unreachable": _montecarlo(
        TINY_CAMPAIGN,
        "--scheduler",
        "tcp://127.0.0.1:9",
        "--connect-timeout",
        "1",
        words=("tcp://127.0.0.1:9", "cannot reach"),
        code=3,
    ),
    "resume-other-seed": _resume("--set", "seed=1", words=("campaign.json", "seed: 20231 -> 1")),
    "resume-other-dispersion": _resume(
        "--set", "dispersions[0].sigma_rel=0.5", words=("campaign.json", "sigma_rel")
    ),
    "resume-fewer-runs": _resume("--runs", "2", words=("runs", "may only add runs", "or more")),
}


# ------------------------------------------------------------------------------ new features
# Phases, legs, slosh, the beam, linearize's arguments, the new dispersions and the native
# build's environment get the same treatment: one line naming the file and field, exit 2 (3
# for an I/O or system fault), nothing written.
def ring9_text(*replacements: tuple[str, str]) -> str:
    """The shipped ring9_booster spec with its aero tables by absolute path, each (old, new)
    fragment replaced (each must occur)."""
    text = (VEHICLES / "ring9_booster.toml").read_text()
    text = text.replace('"aero/ring9_', f'"{VEHICLES}/aero/ring9_')
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def flex_text(*extra: str) -> str:
    """benchmark_flex by absolute extends (its aero tables too), with ``extra`` TOML lines."""
    tables = ", ".join(f'{k} = "{VEHICLES}/aero/benchmark_{k}.toml"' for k in ("ascent", "descent"))
    head = (
        f'extends = "{VEHICLES}/benchmark_flex.toml"\nname = "f"\n[aero]\ntables = {{ {tables} }}\n'
    )
    return head + "\n".join(extra) + "\n"


def _return_set(*sets, words=(), code=2):
    return _simulate(*sets, scenario="booster-return", words=words, code=code)


def _scenario_extending(parent: str, body: str, words, code=2, command="simulate"):
    """A scenario file extending a shipped one by absolute path, with ``body`` appended."""

    def make(tmp):
        path = write(tmp, "s.toml", f'extends = "{VEHICLES}/{parent}.toml"\n{body}\n')
        argv = [command, path, "--out", str(tmp / "out")]
        return argv + (["--no-plots", "--quiet"] if command == "simulate" else []), code, words

    return make


LANDER = """name = "lander"
[[stages]]
name = "hull"
x_bottom = 0.0
length = 4.0
radius = 1.0
dry_mass = 20000.0
com = [2.0, 0.0, 0.0]
inertia = [1.0e4, 3.0e4, 3.0e4]
[[legs]]
name = "leg"
count = {count}
x = 0.5
radius = 1.0
length = {length}
mass = 100.0
stowed_angle_deg = {stowed}
deployed_angle_deg = 120.0
deploy_time = 1.0
stiffness = 2.0e5
damping = 2.0e4
stroke = 0.5
"""
DROP = """name = "drop"
vehicle = "lander.toml"
[planet]
shape = "sphere"
rotating = false
gravity = "point"
[atmosphere]
model = "vacuum"
[aero]
table = "none"
[initial]
latitude_deg = 0.0
longitude_deg = 0.0
altitude = {alt}
velocity_N = [0.0, 0.0, 1.0]
euler_deg = [0.0, 90.0, 0.0]
[mission]
target_altitude = 0.0
ground_slope_deg = {slope}
[integrator]
dt = 0.01
controller_dt = 0.01
output_dt = 0.01
[end]
time = 2.0
ground_detection = false
"""


def _drop(alt=1.5, slope=0.0, count=4, length=3.0, stowed=120.0, words=(), code=2):
    def make(tmp):
        write(tmp, "lander.toml", LANDER.format(count=count, length=length, stowed=stowed))
        path = write(tmp, "drop.toml", DROP.format(alt=alt, slope=slope))
        return ["simulate", path, "--out", str(tmp / "out"), "--no-plots", "--quiet"], code, words

    return make


FEATURE_CASES = {
    # phases
    "phase-unknown-guidance": _return_set(
        'phases[1].guidance="bogus"', words=("phases[1].guidance",)
    ),
    "phase-unknown-engine": _return_set(
        'phases[10].engines=["e_99"]', words=("phases[10].engines", "e_99")
    ),
    "phase-throttle-above-one": _return_set(
        "phases[4].throttle=1.5", words=("phases[4].throttle",)
    ),
    "phase-kp-two-values": _return_set("phases[9].kp=[1,2]", words=("phases[9].kp",)),
    "phase-kp-by-name-two-values": _return_set(
        "phases.landing_burn.kp=[1,2]", words=("phases", "kp")
    ),
    "phase-by-unknown-name": _return_set(
        "phases.landing_brun.kp=[1,2,3]", words=("landing_brun", "landing_burn")
    ),
    "phase-unknown-condition": _return_set(
        "phases[2].when={ altitude_belo = 5.0 }", words=("phases[2].when", "altitude_belo")
    ),
    "phase-two-conditions": _return_set(
        "phases[2].when={ altitude_below = 5.0, elapsed = 3.0 }", words=("phases[2].when",)
    ),
    "phase-negative-elapsed": _return_set(
        "phases[2].when.elapsed=-3.0", words=("phases[2].when.elapsed",)
    ),
    "phase-unknown-event": _return_set(
        'phases[2].when={ event = "landing" }', words=("phases[2].when.event", "landing")
    ),
    "phase-unknown-aero-table": _return_set(
        'phases[7].aero_table="cruise"', words=("phases[7].aero_table", "cruise")
    ),
    "phase-separate-unknown": _return_set(
        'phases[2].separate="payload"', words=("phases[2].separate", "payload")
    ),
    "phase-legs-retract": _return_set('phases[10].legs="retract"', words=("phases[10].legs",)),
    "phase-times-out-of-order": _scenario_extending(
        "benchmark-ascent",
        '[[phases]]\nname = "a"\nguidance = "profile"\n'
        '[[phases]]\nname = "b"\nguidance = "hold"\nwhen = { time = 50.0 }\n'
        '[[phases]]\nname = "c"\nguidance = "vertical"\nwhen = { time = 20.0 }',
        ("phases[2].when.time", "20", "after"),
    ),
    "phase-slew-zero": _return_set(
        "phases[3].slew_acceleration_deg_s2=0", words=("phases[3].slew_acceleration",)
    ),
    "mission-slope-too-steep": _return_set(
        "mission.ground_slope_deg=75", words=("ground_slope", "60")
    ),
    "mission-gate-speed-zero": _return_set("mission.gate_speed=0", words=("mission.gate_speed",)),
    # legs
    "legs-negative-stiffness": _spec_case(
        ring9_text(("stiffness = 420000.0", "stiffness = -1.0")), ("legs[0].stiffness",)
    ),
    "legs-zero-stroke": _spec_case(
        ring9_text(("stroke = 0.6", "stroke = 0.0")), ("legs[0].stroke",)
    ),
    "legs-negative-friction": _spec_case(
        ring9_text(("friction = 0.6", "friction = -0.1")), ("legs[0].friction",)
    ),
    "legs-zero-deploy-time": _spec_case(
        ring9_text(("deploy_time = 4.0", "deploy_time = 0.0")), ("legs[0].deploy_time",)
    ),
    "legs-count-zero": _spec_case(
        ring9_text(
            (
                "count = 4\nazimuth_deg = 0.0                # between",
                "count = 0\nazimuth_deg = 0.0                # between",
            )
        ),
        ("legs[0].count",),
    ),
    "legs-longer-than-stage": _spec_case(
        ring9_text(("length = 7.0", "length = 60.0")), ("legs[0].length", "nose")
    ),
    "legs-unknown-stage": _spec_case(
        ring9_text(
            (
                'name = "leg"                     # swung down and out to 135 deg for landing\n'
                'stage = "core"',
                'name = "leg"\nstage = "cor"',
            )
        ),
        ("legs[0].stage", "cor"),
    ),
    "legs-deployed-angle-beyond": _spec_case(
        ring9_text(("deployed_angle_deg = 135.0", "deployed_angle_deg = 400.0")),
        ("legs[0].deployed_angle",),
    ),
    "legs-two-feet": _drop(count=2, words=("legs", "three")),
    "feet-start-inside-ground": _drop(
        alt=0.5, words=("initial.altitude", "foot", "below the ground")
    ),
    "feet-inside-sloped-ground": _drop(
        alt=1.5, slope=45.0, words=("initial.altitude", "foot", "below the ground", "45 deg")
    ),
    # slosh
    "slosh-damping-above-one": lambda tmp: (
        [
            "build",
            write(
                tmp,
                "f.toml",
                flex_text(
                    '[[tanks]]\nname = "fuel"\n'
                    'slosh = { model = "pendulum", modes = 1, damping_ratio = 1.5 }'
                ),
            ),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("tanks[0].slosh.damping_ratio",),
    ),
    "slosh-three-modes": lambda tmp: (
        [
            "build",
            write(
                tmp,
                "f.toml",
                flex_text('[[tanks]]\nname = "fuel"\nslosh = { model = "pendulum", modes = 3 }'),
            ),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("tanks[0].slosh.modes",),
    ),
    "slosh-unknown-model": lambda tmp: (
        [
            "build",
            write(
                tmp, "f.toml", flex_text('[[tanks]]\nname = "fuel"\nslosh = { model = "spring" }')
            ),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("tanks[0].slosh.model",),
    ),
    # beam
    "beam-one-segment": lambda tmp: (
        [
            "build",
            write(tmp, "f.toml", flex_text("[structure]\nsegments = 1")),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("structure.segments",),
    ),
    "beam-negative-ei": lambda tmp: (
        [
            "build",
            write(tmp, "f.toml", flex_text("[structure]\nei = -2e9")),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("structure.ei",),
    ),
    "beam-ei-table-unsorted": lambda tmp: (
        [
            "build",
            write(
                tmp, "f.toml", flex_text("[structure]\nei = { x = [5.0, 1.0], value = [2e9, 2e9] }")
            ),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("structure.ei",),
    ),
    "beam-ei-table-ragged": lambda tmp: (
        [
            "build",
            write(tmp, "f.toml", flex_text("[structure]\nei = { x = [1.0, 5.0], value = [2e9] }")),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("structure.ei",),
    ),
    "beam-gyro-outside": lambda tmp: (
        [
            "build",
            write(tmp, "f.toml", flex_text("[structure]\ngyro_x = 300.0")),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("structure.gyro_x",),
    ),
    "beam-32-segments-massless": lambda tmp: (
        [
            "build",
            write(tmp, "f.toml", flex_text("[structure]\nsegments = 32")),
            "--out",
            str(tmp / "x.urdf"),
        ],
        2,
        ("structure.segments", "massless"),
    ),  # fmt: skip
    "flex-substeps-zero": _simulate(
        "integrator.substeps=0", scenario="benchmark-ascent-flex", words=("integrator.substeps",)
    ),
    # linearize
    "linearize-times-empty": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", ",", "--out", str(tmp / "o")],
        2,
        ("--times",),
    ),
    "linearize-times-negative": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", "-5", "--out", str(tmp / "o")],
        2,
        ("--times",),
    ),
    "linearize-times-beyond-end": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", "500", "--out", str(tmp / "o")],
        2,
        ("--times", "500"),
    ),
    "linearize-times-inf": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", "inf", "--out", str(tmp / "o")],
        2,
        ("--times",),
    ),
    "linearize-delay-fraction": lambda tmp: (
        ["linearize", "benchmark-ascent", "--times", "5", "--analysis", "--delay", "0.5"],
        2,
        ("--delay",),
    ),
    # dispersions and campaigns
    "dispersion-phase-by-name-unknown": _montecarlo(
        CAMPAIGN.format(runs=2, path="phases.landing_brun.kp[1]").replace(
            "dropped-sphere", "booster-return"
        ),
        words=("dispersions[0].path", "landing_brun"),
    ),
    "dispersion-sigma-negative": _montecarlo(
        TINY_CAMPAIGN.replace("sigma_rel = 0.05", "sigma_rel = -0.05"),
        words=("dispersions[0].sigma_rel",),
    ),
    "dispersion-unknown-distribution": _montecarlo(
        TINY_CAMPAIGN.replace('"normal"', '"cauchy"'), words=("dispersions[0].distribution",)
    ),
    "campaign-runs-billion": _montecarlo(
        CAMPAIGN.format(runs=10**9, path="vehicle.stages.shell.dry_mass"), words=("runs",)
    ),
    "drawn-slope-beyond-limit": _montecarlo(
        'name = "tiny"\nscenario = "booster-return"\nruns = 2\nseed = 1\n[[dispersions]]\n'
        'path = "mission.ground_slope"\ndistribution = "uniform"\nlow = 1.2\nhigh = 1.4\n',
        words=("run 0", "ground_slope"),
    ),
    "connect-timeout-inf": _montecarlo(
        TINY_CAMPAIGN,
        "--scheduler",
        "tcp://127.0.0.1:9",
        "--connect-timeout",
        "inf",
        words=("--connect-timeout",),
    ),
    "connect-timeout-negative": _montecarlo(
        TINY_CAMPAIGN,
        "--scheduler",
        "tcp://127.0.0.1:9",
        "--connect-timeout",
        "-1",
        words=("--connect-timeout",),
    ),
    # the native build's environment
    "native-env-not-boolean": lambda tmp: _with_env(
        {"R2M2_NATIVE": "yes"},
        ["simulate", "dropped-sphere", "--out", str(tmp / "o")],
        ("R2M2_NATIVE", "0 or 1"),
    ),
    "native-retry-not-boolean": lambda tmp: _with_env(
        {"R2M2_NATIVE_RETRY": "always"},
        ["bench", "dropped-sphere", "--flights", "1"],
        ("R2M2_NATIVE_RETRY", "0 or 1"),
    ),
    "native-cache-empty": lambda tmp: _with_env(
        {"R2M2_NATIVE_CACHE": " "},
        ["linearize", "benchmark-ascent", "--times", "5", "--out", str(tmp / "o")],
        ("R2M2_NATIVE_CACHE", "empty"),
    ),
    # nesting
    "extends-chain-deep": lambda tmp: _deep_extends(tmp),
    "array-nested-deep": _spec_case(
        "x = " + "[" * 100_000 + "]" * 100_000 + "\n", ("spec.toml", "nested")
    ),
    "extends-cycle": lambda tmp: (
        ["simulate", _cycle(tmp), "--out", str(tmp / "o")],
        2,
        ("extends", "cycle"),
    ),
}


def _with_env(env: dict, argv: list, words):
    """A case run with ``env`` set in the environment (restored after it)."""
    return argv, 2, words, env


def _deep_extends(tmp):
    write(tmp, "s0.toml", f'extends = "{VEHICLES}/dropped-sphere.toml"\n')
    for k in range(1, 1500):
        write(tmp, f"s{k}.toml", f'extends = "s{k - 1}.toml"\n')
    return ["simulate", str(tmp / "s1499.toml"), "--out", str(tmp / "o")], 2, ("extends", "deep")


def _cycle(tmp):
    write(tmp, "a.toml", 'extends = "b.toml"\n')
    return write(tmp, "b.toml", 'extends = "a.toml"\n')


CASES.update(FEATURE_CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_is_one_line_and_changes_nothing(name, tmp_path, flown, request):
    make = CASES[name]
    needs = getattr(make, "needs", None)
    if needs is not None:
        fixtures = {"flown": flown}
        if needs == "campaign":
            fixtures["campaign"] = request.getfixturevalue("campaign_dir")
        made = make(tmp_path, fixtures)
    else:
        made = make(tmp_path)
    argv, code, words = made[:3]
    env = made[3] if len(made) > 3 else {}  # environment variables of the case
    before = snapshot(tmp_path)
    with pytest.MonkeyPatch.context() as patch:
        for key, value in env.items():
            patch.setenv(key, value)
        status, _, err = run_cli(argv, tmp_path)
    lines = err.strip().splitlines()
    assert status == code, f"{name}: exit {status}, stderr {err!r}"
    assert len(lines) == 1, f"{name}: stderr is not one line: {err!r}"
    assert "Traceback" not in err and "internal error" not in err, err
    assert len(lines[0]) < 320, f"{name}: message too long ({len(lines[0])}): {lines[0]}"
    for word in words:
        assert word in lines[0], f"{name}: {word!r} not in {lines[0]!r}"
    assert snapshot(tmp_path) == before, f"{name}: files changed on disk"


def test_there_are_enough_cases():
    assert len(CASES) >= 40
    assert len(FEATURE_CASES) >= 40  # phases, legs, slosh, beam, linearize, dispersions


@pytest.mark.parametrize(
    "name", ["spec-binary", "misspelt-required", "fps-zero", "workers-zero", "set-empty-path"]
)
def test_the_entry_point_behaves_the_same_from_outside(name, tmp_path):
    argv, code, words = CASES[name](tmp_path)
    before = snapshot(tmp_path)
    run = subprocess.run([*R2M2, *argv], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == code, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr, run.stderr
    assert all(w in lines[0] for w in words), lines[0]
    assert snapshot(tmp_path) == before


def test_shipped_files_are_untouched_by_these_tests():
    """The cases above never write into the repository's vehicles/ or urdf/."""
    for top in ("vehicles", "urdf"):
        tracked = subprocess.run(
            ["git", "status", "--porcelain", top],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=600,
        )
        if tracked.returncode == 0:  # a git checkout
            assert tracked.stdout == "", tracked.stdout


# ------------------------------------------------------------------------------ I/O faults
def _limit_file_size(limit_bytes: int):
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return preexec


def test_disk_full_leaves_no_half_written_result(tmp_path, flown):
    """With a 16 kB file-size limit the time series cannot be written: exit 3, one line, and
    no summary.json (which would claim a whole result) nor any temporary file is left."""
    out = tmp_path / "out"
    cmd = [*R2M2, "simulate", "dropped-sphere", "--set", "end.time=20"]
    cmd += ["--set", "integrator.output_dt=0.02", "--out", str(out), "--no-plots", "--quiet"]
    warm = [
        *R2M2,
        "simulate",
        "dropped-sphere",
        "--set",
        "end.time=1",
        "--out",
        str(tmp_path / "w"),
    ]
    subprocess.run(
        [*warm, "--no-plots", "--quiet"], check=True, capture_output=True, timeout=600
    )  # cached
    shutil.rmtree(tmp_path / "w")
    run = subprocess.run(
        cmd,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        preexec_fn=_limit_file_size(16384),
        timeout=600,
    )
    assert run.returncode == 3, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "could not write" in lines[0] and "Traceback" not in run.stderr
    assert not (out / "summary.json").exists()
    assert list(out.iterdir()) == [], list(out.iterdir())


def test_build_into_a_folder_writes_name_urdf(tmp_path):
    code, out, err = run_cli(["build", "benchmark", "--out", str(tmp_path)], tmp_path)
    assert code == 0, err
    urdf = (tmp_path / "benchmark.urdf").read_text()
    assert urdf.startswith("<?xml") and "main_0_pitch" in urdf
    assert [p.name for p in tmp_path.iterdir()] == ["benchmark.urdf"]


@contextlib.contextmanager
def read_only_folder(base: Path, fill=None):
    """A folder nobody may write into: permission bits for a normal user; for root (who
    ignores them) a read-only bind mount. ``fill(folder)`` puts files in it first."""
    ro = base / "ro"
    ro.mkdir()
    if fill is not None:
        fill(ro)
    os.chmod(ro, 0o555)
    if os.geteuid() != 0:
        yield ro
        return
    mnt = base / "ro-mount"
    mnt.mkdir()
    bind = subprocess.run(["mount", "--bind", str(ro), str(mnt)], capture_output=True, timeout=600)
    if bind.returncode != 0:
        pytest.skip("root without mount rights: no way to make a read-only folder")
    try:
        remount = subprocess.run(
            ["mount", "-o", "remount,ro,bind", str(mnt)], capture_output=True, timeout=600
        )
        if remount.returncode != 0:
            pytest.skip("root without remount rights: no way to make a read-only folder")
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True, timeout=600)


def test_read_only_output_folder_is_refused(tmp_path):
    """A read-only --out folder is refused before any work, for build and simulate."""
    with read_only_folder(tmp_path) as ro:
        for argv in (
            ["build", "benchmark", "--out", str(ro)],
            ["simulate", "dropped-sphere", "--out", str(ro / "run"), "--quiet"],
        ):
            code, _, err = run_cli(argv, tmp_path)
            lines = err.strip().splitlines()
            assert code == 2, err
            assert len(lines) == 1 and str(ro) in lines[0], lines
            assert "not writable" in lines[0] or "cannot be created" in lines[0], lines
            assert list(ro.iterdir()) == []


def test_a_read_only_installation_without_any_cache_folder_says_what_to_set(tmp_path):
    """The package installed read-only with HOME and the XDG cache read-only too: no folder
    for numba's cache. Importing and running a kernel works (compiled in memory), with one
    line on stderr naming NUMBA_CACHE_DIR (it was a traceback at import, "no locator")."""
    import r2m2_pin

    package = Path(r2m2_pin.__file__).resolve().parent

    def fill(folder: Path) -> None:
        shutil.copytree(package, folder / "r2m2_pin", ignore=shutil.ignore_patterns("__pycache__"))

    with read_only_folder(tmp_path, fill) as ro:
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
        env.update(PYTHONPATH=str(ro), HOME=str(ro), XDG_CACHE_HOME=str(ro / "cache"),
                   R2M2_NATIVE="0")  # fmt: skip
        code = (
            "import r2m2_pin.jit as j, r2m2_pin.environment.atmosphere as a; "
            f"assert j.__file__.startswith({str(ro)!r}); print(j.CACHE, a.coesa1976(1000.0)[0])"
        )
        run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                             capture_output=True, text=True, timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.split()[0] == "False", run.stdout
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "NUMBA_CACHE_DIR" in lines[0], run.stderr


# ------------------------------------------------------------------------------ runs
def test_a_tumbling_vehicle_is_aborted_with_the_limit_named(tmp_path):
    """kp = 1e6, kd = 1e4 (the controller saturates and the vehicle tumbles) used to end "ok";
    the benchmark's abort limits end it as "aborted", exit 1, results written."""
    out = tmp_path / "out"
    argv = ["simulate", "benchmark-ascent", "--out", str(out), "--no-plots", "--quiet"]
    argv += ["--set", "controller.schedule={time=[0.0], kp=[[1e6,1e6,1e6]], kd=[[1e4,1e4,1e4]]}"]
    code, _, err = run_cli(argv, tmp_path)
    assert code == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "aborted" in lines[0] and "abort limit" in lines[0], lines
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "aborted" and "at t = " in summary["message"]
    assert summary["t_final"] < 112.0


def test_campaign_report_lists_missing_and_damaged_runs(campaign_dir, tmp_path):
    """A partial campaign reports its missing runs; a damaged run is named and skipped."""
    copy = tmp_path / "copy"
    shutil.copytree(campaign_dir, copy)
    shutil.rmtree(copy / "runs" / "run_00001")
    _truncate(copy / "runs" / "run_00002" / "params.json", 10)
    code, out, err = run_cli(["montecarlo-report", str(copy), "--no-plots"], tmp_path)
    assert code == 0, err
    assert "1 runs of 3 planned" in out, out
    assert "missing runs (2): 1, 2" in out, out
    assert "damaged: run_00002" in out and "params.json" in out, out


def test_campaign_with_io_faults_is_completed_on_resume(campaign_dir, tmp_path):
    """Runs that could not be stored (file-size limit) are not kept as finished runs: the
    campaign exits 3 naming the fault, and the same command then completes it, bit-identical
    to a campaign that never failed."""
    spec = write(
        tmp_path,
        "tiny.toml",
        TINY_CAMPAIGN.replace(
            '"end.time" = 2.0', '"end.time" = 2.0, "integrator.output_dt" = 0.02'
        ),
    )
    out = tmp_path / "out"
    cmd = [*R2M2, "montecarlo", spec, "--out", str(out), "--workers", "1", "--quiet", "--no-plots"]
    first = subprocess.run(
        cmd,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=_limit_file_size(12000),
    )
    assert first.returncode == 3, first.stderr
    lines = first.stderr.strip().splitlines()
    assert len(lines) == 1 and "could not be stored" in lines[0] and "resume" in lines[0], lines
    assert not list((out / "runs").glob("run_*")), "no run is stored half-written"
    second = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert second.returncode == 0, second.stderr
    clean = tmp_path / "clean"
    third = subprocess.run(
        [*cmd[:6], str(clean), *cmd[7:]], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert third.returncode == 0, third.stderr
    for k in range(3):
        a = np.load(out / "runs" / f"run_{k:05d}" / "timeseries.npz")
        b = np.load(clean / "runs" / f"run_{k:05d}" / "timeseries.npz")
        assert a.files == b.files
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name])


def test_a_scheduler_address_that_is_not_dask_is_refused_in_time(tmp_path):
    """--scheduler pointed at an HTTP server (it accepts and never speaks Dask) used to hang;
    the connection and the handshake are now bounded by --connect-timeout: exit 3, one line."""
    import http.server
    import threading
    import time

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        spec = write(tmp_path, "c.toml", TINY_CAMPAIGN)
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        argv = ["montecarlo", spec, "--out", str(tmp_path / "mc"), "--quiet", "--no-plots",
                "--scheduler", address, "--connect-timeout", "2"]  # fmt: skip
        t0 = time.perf_counter()
        code, _, err = run_cli(argv, tmp_path)
        took = time.perf_counter() - t0
    finally:
        server.shutdown()
        server.server_close()
    lines = err.strip().splitlines()
    assert code == 3, err
    assert len(lines) == 1 and address in lines[0] and "cannot reach" in lines[0], lines
    assert took < 120.0  # the timeout and the handshake margin (and a first compile), not forever
    assert not (tmp_path / "mc").exists()


def test_an_empty_list_in_a_spec_that_extends_removes_the_parents(tmp_path):
    """phases = [] in a scenario extending booster-return flies without phases (it used to
    keep the parent's silently); a list of named parts still merges by name."""
    from r2m2_pin.scenario import load_scenario

    path = write(tmp_path, "s.toml", f'extends = "{VEHICLES}/booster-return.toml"\nphases = []\n')
    assert load_scenario(path).phases == []
    kept = write(tmp_path, "k.toml", f'extends = "{VEHICLES}/booster-return.toml"\n'
                 '[[phases]]\nname = "terminal"\nthrottle = 0.5\n')  # fmt: skip
    phases = load_scenario(kept).phases
    assert len(phases) == 12 and phases[10].name == "terminal" and phases[10].throttle == 0.5
