"""Spec -> URDF -> Pinocchio / yourdfpy for every shipped vehicle."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from r2m2_pin import load_vehicle
from r2m2_pin.paths import URDF_DIR
from r2m2_pin.vehicle.urdf import layout_to_urdf

from ..conftest import ROOT, SHIPPED_VEHICLES


@pytest.mark.parametrize("name", SHIPPED_VEHICLES)
def test_committed_urdf_is_up_to_date(name):
    committed = (URDF_DIR / f"{name}.urdf").read_text()
    assert committed == layout_to_urdf(load_vehicle(name)), (
        f"urdf/{name}.urdf is out of date with vehicles/{name}.toml: "
        f"run 'r2m2 build {name} --shipped'"
    )


@pytest.mark.parametrize("name", SHIPPED_VEHICLES)
def test_urdf_loads_in_yourdfpy_and_pinocchio(name):
    path = URDF_DIR / f"{name}.urdf"
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    layout = load_vehicle(name)
    gimballed = sum(e.gimballed for e in layout.engines)
    passive = 2 * sum(t.slosh.modes for t in layout.tanks if t.slosh is not None)
    passive += 2 * (layout.beam.segments - 1) if layout.beam is not None else 0
    joints = 2 * gimballed + len(layout.fins) + len(layout.legs) + passive
    assert len(robot.actuated_joints) == joints
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    assert model.nv == 6 + joints
    for thr in layout.thrusters:
        assert model.existFrame(thr.name)
    for leg in layout.legs:  # the foot is a frame at the end of the leg
        assert model.existFrame(f"{leg.name}_foot")


def test_benchmark_dimensions_and_limits():
    layout = load_vehicle("benchmark")
    model = pin.buildModelFromUrdf(str(URDF_DIR / "benchmark.urdf"), pin.JointModelFreeFlyer())
    assert model.nv == 6 + 2 * 5 + 4 == 20
    j = model.getJointId("main_0_pitch")
    assert model.upperPositionLimit[model.idx_qs[j]] == pytest.approx(np.deg2rad(5.0))
    assert model.velocityLimit[model.idx_vs[j]] == pytest.approx(np.deg2rad(20.0))
    jf = model.getJointId("fin_0_hinge")
    assert model.upperPositionLimit[model.idx_qs[jf]] == pytest.approx(np.deg2rad(35.0))
    assert len(layout.thrusters) == 8 and len(layout.fins) == 4


def test_emission_is_deterministic():
    a = layout_to_urdf(load_vehicle("benchmark"))
    b = layout_to_urdf(load_vehicle("benchmark"))
    assert a == b


def test_rcs_frames_point_outward_and_fins_follow_paper_convention():
    layout = load_vehicle("benchmark")
    for thr in layout.thrusters:
        z = thr.R_A_T[:, 2]
        radial = thr.position_A.copy()
        radial[0] = 0.0
        assert abs(z @ radial) < 1e-12, "tangential pairs: exhaust perpendicular to radius"
        assert abs(z[0]) < 1e-12
    for fin in layout.fins:
        y_out = fin.R_A_F[:, 1]
        radial = fin.hinge_A.copy()
        radial[0] = 0.0
        np.testing.assert_allclose(y_out, radial / np.linalg.norm(radial), atol=1e-12)
        np.testing.assert_allclose(fin.R_A_F[:, 0], [1, 0, 0], atol=1e-12)


def test_cli_build_writes_urdf_and_table(tmp_path):
    out = tmp_path / "b.urdf"
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "build", "benchmark", "--out", str(out)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert out.read_text() == (URDF_DIR / "benchmark.urdf").read_text()
    assert "140470.0" in run.stdout and "nv = 20" in run.stdout
    assert "empty" in run.stdout and "payload" in run.stdout


def test_build_with_tanks_that_empty_completely(tmp_path):
    """residual_mass = 0 (the default) used to raise KeyError in the mass table: the empty
    tank is a row of zero mass and the empty totals are the dry vehicle."""
    from ..conftest import VEHICLES

    text = (VEHICLES / "benchmark.toml").read_text()
    text = text.replace('"aero/benchmark_', f'"{VEHICLES}/aero/benchmark_')
    text = "\n".join(line for line in text.splitlines() if not line.startswith("residual_mass"))
    spec = tmp_path / "no_residual.toml"
    spec.write_text(text + "\n")
    out = tmp_path / "x.urdf"
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "build", str(spec), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    rows = [line.split() for line in run.stdout.splitlines()]
    empty_tanks = [r for r in rows if len(r) > 3 and r[1] == "tank" and r[3] == "empty"]
    assert [r[0] for r in empty_tanks] == ["fuel", "oxidizer"]
    assert all(float(r[4]) == 0.0 for r in empty_tanks)
    total_empty = next(r for r in rows if r[:2] == ["total", "total"] and r[2] == "empty")
    assert float(total_empty[3]) == pytest.approx(140470.0 - 25913.0 - 66337.0)
