"""Bad vehicle specs give one clear error naming the file, the field path and the value."""

from __future__ import annotations

import subprocess
import sys

import pytest

from r2m2_pin.errors import SpecError
from r2m2_pin.vehicle.spec import vehicle_spec_from_dict

from ..conftest import VEHICLES


def _error(raw: dict) -> SpecError:
    with pytest.raises(SpecError) as info:
        vehicle_spec_from_dict(raw, "bench.toml", VEHICLES)
    return info.value


def test_shipped_benchmark_is_valid(benchmark_raw):
    spec = vehicle_spec_from_dict(benchmark_raw, "bench.toml", VEHICLES)
    assert spec.engines[0].thrust_max == pytest.approx(561150.0)  # _kN converted to N
    assert spec.engines[0].gimbal_max == pytest.approx(0.0872664626)  # _deg converted to rad


@pytest.mark.parametrize(
    "mutate, field, value, words",
    [
        (lambda r: r["engines"][0].update(isp_s=-5.0), "engines[0].isp_s", -5.0, "greater than 0"),
        (lambda r: r["engines"][0].pop("isp_s"), "engines[0].isp_s", None, "missing"),
        (
            lambda r: r["engines"][0].update(isp=282.0),
            "engines[0].isp",
            282.0,
            "did you mean isp_s",
        ),
        (
            lambda r: r["stages"][0].update(dry_mass=0.0),
            "stages[0].dry_mass",
            0.0,
            "greater than 0",
        ),
        (lambda r: r["payload"].update(mass=-1.0), "payload.mass", -1.0, "greater than 0"),
        (
            lambda r: r["stages"][0].update(inertia=[1.0, -2.0, 3.0]),
            "stages[0].inertia",
            [1.0, -2.0, 3.0],
            "positive definite",
        ),
        (
            lambda r: r["stages"][0].update(inertia=[100.0, 10.0, 10.0]),
            "stages[0].inertia",
            [100.0, 10.0, 10.0],
            "triangle inequality",
        ),
        (lambda r: r["tanks"][0].update(burn="sideways"), "tanks[0].burn", "sideways", "uniform"),
        (
            lambda r: r["engines"][0].update(feeds=["fuel", "lox"]),
            "engines[0].feeds[1]",
            "lox",
            "no such tank",
        ),
        (
            lambda r: r["tanks"][1].update(residual_mass=70000.0),
            "tanks[1].residual_mass",
            70000.0,
            "smaller than the load",
        ),
        (lambda r: r["tanks"][0].update(radius=1.9), "tanks[0].radius", 1.9, "does not fit"),
        (
            lambda r: r["tanks"][0].update(initial_mass=40000.0),
            "tanks[0].initial_mass",
            40000.0,
            "more than the tank holds",
        ),
        (
            lambda r: r["engines"][0].update(thrust_max=5.0),
            "engines[0].thrust_max_kN",
            561.15,
            "given twice",
        ),
        (
            lambda r: r["engines"][0].update(gimbal_max_deg="five"),
            "engines[0].gimbal_max_deg",
            "five",
            "number",
        ),
        (lambda r: r["engines"][0].pop("of_ratio"), "engines[0].of_ratio", None, "liquid"),
        (lambda r: r["fins"][0].update(stage="stage9"), "fins[0].stage", "stage9", "no such stage"),
        (lambda r: r["tanks"][1].update(name="fuel"), "tanks[1].name", "fuel", "already used"),
        (lambda r: r["engines"][0].update(count=3), "engines[0].count", 3, "5 engines"),
        (
            lambda r: r["stages"][0].update(length=float("nan")),
            "stages[0].length",
            float("nan"),
            "finite",
        ),
    ],
)
def test_bad_field_is_named(benchmark_raw, mutate, field, value, words):
    mutate(benchmark_raw)
    err = _error(benchmark_raw)
    assert err.source == "bench.toml"
    assert err.field == field
    if value is not None and value == value:  # NaN compares unequal to itself
        assert err.value == value
    assert words.lower() in str(err).lower(), str(err)


LEG = {"name": "leg", "x": 1.0, "radius": 1.8, "length": 6.0, "mass": 500.0,
       "deployed_angle_deg": 135.0, "deploy_time": 3.0, "stiffness": 4e5, "damping": 5e4,
       "stroke": 0.5}  # fmt: skip


@pytest.mark.parametrize(
    "leg, field, value, words",
    [
        ({"deployed_angle_deg": 200.0}, "legs[0].deployed_angle", None, "within [0, 180]"),
        ({"stiffness": -1.0}, "legs[0].stiffness", -1.0, "greater than 0"),
        ({"radius": 9.0}, "legs[0].radius", 9.0, "leg hinge"),
        ({"name": "body"}, "legs[0].name", "body", "reserved"),
        ({"stroke": None}, "legs[0].stroke", None, "missing"),
    ],
)
def test_bad_leg_is_named(benchmark_raw, leg, field, value, words):
    spec = dict(LEG, **leg)
    spec = {k: v for k, v in spec.items() if v is not None}
    benchmark_raw["legs"] = [spec]
    err = _error(benchmark_raw)
    assert err.field == field and words in err.message, err
    if value is not None:
        assert err.value == value


def test_missing_stage_list(benchmark_raw):
    del benchmark_raw["stages"]
    err = _error(benchmark_raw)
    assert err.field == "stages" and "missing" in err.message


def test_aero_table_must_exist(benchmark_raw, tmp_path):
    benchmark_raw["aero"]["tables"] = {"ascent": "nowhere.csv"}
    with pytest.raises(SpecError, match=r"aero\.tables\.ascent.*not found"):
        vehicle_spec_from_dict(benchmark_raw, "bench.toml", tmp_path)


def test_cli_reports_one_line_without_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "x"\n[[stages]]\nname = "s"\nlength = 1.0\nradius = 1.0\n'
        "dry_mass = -3.0\ncom = [0.5, 0, 0]\ninertia = [1.0, 1.0, 1.0]\n"
    )
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "build", str(bad)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "stages[0].dry_mass = -3.0" in lines[0], run.stderr


def test_cli_unknown_name_lists_shipped():
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "build", "no_such_vehicle"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 2 and "benchmark" in run.stderr and "Traceback" not in run.stderr


def test_cli_invalid_toml(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("name = \n")
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "build", str(bad)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 2 and "not valid TOML" in run.stderr


def test_cli_folder_commands_refuse_wrong_folders(tmp_path):
    for command in (["animate", str(tmp_path)], ["montecarlo-report", str(tmp_path)]):
        run = subprocess.run(
            [sys.executable, "-m", "r2m2_pin.cli", *command],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert run.returncode == 2 and "Traceback" not in run.stderr
        assert str(tmp_path) in run.stderr and "folder" in run.stderr


def test_cli_campaign_unknown_dispersion_path(tmp_path):
    bad = tmp_path / "c.toml"
    bad.write_text(
        'name = "c"\nscenario = "dropped-sphere"\nruns = 2\nseed = 1\n'
        '[[dispersions]]\npath = "vehicle.stages.shell.dry_mas"\n'
        'distribution = "normal"\nsigma = 1.0\n'
    )
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "r2m2_pin.cli",
            "montecarlo",
            str(bad),
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "dispersions[0].path" in run.stderr and "dry_mas" in run.stderr


@pytest.mark.parametrize(
    "mutate, field, words",
    [
        (lambda r: r["tanks"][0].update(slosh={"modes": 3}), "tanks[0].slosh.modes", "less than"),
        (lambda r: r["tanks"][0].update(slosh={"model": "spring"}), "tanks[0].slosh.model",
         "pendulum"),
        (lambda r: r["tanks"][0].update(slosh={}, burn="uniform"), "tanks[0].slosh",
         "draining to its aft end"),
        (lambda r: r.update(structure={"segments": 1, "ei": 1e9}), "structure.segments",
         "greater than or equal to 2"),
        (lambda r: r.update(structure={"segments": 3, "ei": {"x": [0, 5], "value": [1e9]}}),
         "structure.ei", "same"),
        (lambda r: r.update(structure={"segments": 3, "ei": {"x": [5, 0], "value": [1, 2]}}),
         "structure.ei.x", "increasing"),
        (lambda r: r.update(structure={"segments": 3, "ei": {"x": [0, 5], "value": [1e9, 0]}}),
         "structure.ei.value", "> 0"),
        (lambda r: r.update(structure={"segments": 3, "ei": 1e9, "gyro_x": 40.0}),
         "structure.gyro_x", "on the vehicle"),
        (lambda r: (r.update(structure={"segments": 3, "ei": 1e9}),
                    r["payload"].update(inertia=[4e4, 1e5, 1e5])), "payload.inertia",
         "spread along its length"),
        (lambda r: (r.update(structure={"segments": 3, "ei": 1e9}),
                    r["payload"].update(com=[25.0, 0, 0])), "payload.com", "inside the part"),
    ],
)  # fmt: skip
def test_bad_slosh_or_structure_is_named(benchmark_raw, mutate, field, words):
    mutate(benchmark_raw)
    err = _error(benchmark_raw)
    assert err.field == field and words in str(err), str(err)


def test_extends_merges_named_parts_and_refuses_cycles(tmp_path):
    from r2m2_pin.vehicle.spec import load_vehicle_spec

    base = (VEHICLES / "benchmark.toml").read_text()
    (tmp_path / "aero").mkdir()
    for f in (VEHICLES / "aero").glob("benchmark_*.toml"):
        (tmp_path / "aero" / f.name).write_text(f.read_text())
    (tmp_path / "base.toml").write_text(base)
    (tmp_path / "child.toml").write_text(
        'extends = "base.toml"\nname = "child"\n[[tanks]]\nname = "fuel"\n'
        'residual_mass = 50.0\n[[fins]]\nname = "vane"\nx = 2.0\nradius = 1.85\narea = 0.2\n'
        "cn_max = 2.0\nmax_deflection_deg = 20.0\nrate_max_deg_s = 30.0\nmass = 5.0\n"
        "chord = 0.4\nspan = 0.5\nthickness = 0.02\n"
    )
    spec = load_vehicle_spec(tmp_path / "child.toml")
    assert spec.name == "child" and len(spec.tanks) == 2
    assert spec.tanks[0].residual_mass == 50.0 and spec.tanks[0].initial_mass == 25913.0
    assert [f.name for f in spec.fins] == ["fin", "vane"]
    (tmp_path / "a.toml").write_text('extends = "b.toml"\n')
    (tmp_path / "b.toml").write_text('extends = "a.toml"\n')
    with pytest.raises(SpecError, match="cycle"):
        load_vehicle_spec(tmp_path / "a.toml")
    (tmp_path / "c.toml").write_text('extends = "nowhere.toml"\n')
    with pytest.raises(SpecError, match="no such file"):
        load_vehicle_spec(tmp_path / "c.toml")
