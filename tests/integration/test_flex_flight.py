"""benchmark-ascent-flex: the benchmark ascent with sloshing tanks and a bending structure, the
gyro on the bending structure, gain-stabilised by a low-pass on the gyro rate."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from r2m2_pin.errors import SpecError
from r2m2_pin.run import prepare


@pytest.fixture(scope="module")
def flights():
    flex = prepare("benchmark-ascent-flex").run()
    rigid = prepare("benchmark-ascent").run()
    return flex, rigid


def test_flies_the_benchmark_with_slosh_and_bending(flights):
    flex, rigid = flights
    assert flex.status == "ok" and flex.summary["t_final"] == pytest.approx(112.0)
    # the flexible vehicle flies the rigid one's trajectory: 112 s of the same guidance
    assert flex.summary["altitude"] == pytest.approx(rigid.summary["altitude"], abs=50.0)
    assert flex.summary["speed_inertial"] == pytest.approx(rigid.summary["speed_inertial"], abs=1.0)
    n = len(flex["t"])
    assert flex["slosh_angle"].shape == (n, 2, 2)  # fuel, oxidizer: about y and z
    assert flex["slosh_force"].shape == (n, 2, 2)
    assert flex["bending_angle"].shape == (n, 4) and flex["bending_modes"].shape == (n, 4)
    assert flex["tip_deflection"].shape == (n, 2)
    assert flex.summary["parts"]["bending"] == ["bend1_y", "bend1_z", "bend2_y", "bend2_z"]
    # the pitch-over excites the pitch-plane slosh (a few degrees) and bending (centimetres)
    t = flex["t"]
    late = t > 30.0
    assert 0.5 < np.degrees(np.abs(flex["slosh_angle"][:, :, 0]).max()) < 15.0
    assert np.abs(flex["tip_deflection"][late]).max() < 0.01
    assert (
        np.abs(flex["tip_deflection"][:, 1]).max() > 10 * np.abs(flex["tip_deflection"][:, 0]).max()
    )


def test_slosh_force_is_the_pendulum_reaction(flights):
    """In the slow, quasi-steady swing at 50 s the lateral force on the LOX tank is the rod's
    tension m1 a times sin(theta), m1 the analog's mass at the tank's fill level then and a
    the sensed axial acceleration (5 %: the swing's own dynamics, the bending)."""
    from r2m2_pin.api import load_vehicle
    from r2m2_pin.vehicle.slosh import XI, pendulum_analog

    flex, _ = flights
    k = int(np.argmin(np.abs(flex["t"] - 50.0)))
    tank = load_vehicle("benchmark_flex").tanks[1]
    g = tank.geometry
    mass = flex["propellant"][k, 1]
    fraction, _, _ = pendulum_analog(XI[0], g.radius, mass / (g.density * math.pi * g.radius**2))
    theta = flex["slosh_angle"][k, 1, 0]  # about y: the mass moves along z
    expected = fraction * mass * flex["f_sensed_B"][k, 0] * math.sin(theta)
    assert abs(theta) > math.radians(0.5)
    assert flex["slosh_force"][k, 1, 1] == pytest.approx(expected, rel=0.05)


def test_without_the_gyro_filter_the_second_bending_mode_goes_unstable(flights):
    """The gyro senses the bending rotation: flown without the low-pass, the loop drives the
    second bending mode near burn-out (the tip oscillation grows to centimetres by cut-off);
    with it, the tip stays within 2 mm after 90 s."""
    flex, _ = flights
    bare = prepare("benchmark-ascent-flex", {"controller.gyro_filters": []}).run()
    late = (flex["t"] > 90.0) & (flex["t"] < 110.0)
    assert np.abs(flex["tip_deflection"][late]).max() < 2e-3
    late = (bare["t"] > 90.0) & (bare["t"] < 110.0)
    assert np.abs(bare["tip_deflection"][late]).max() > 0.02


def test_a_step_too_large_for_the_bending_modes_is_refused(tmp_path):
    with pytest.raises(SpecError) as info:
        prepare("benchmark-ascent-flex", {"integrator.substeps": 2})
    err = info.value
    assert err.field == "integrator.substeps" and err.value == 2
    assert "substeps >= 3" in err.message and "Hz" in err.message
    run = subprocess.run(
        [sys.executable, "-m", "r2m2_pin.cli", "simulate", "benchmark-ascent-flex",
         "--set", "integrator.substeps=1", "--out", str(tmp_path / "x")],
        capture_output=True, text=True,
        timeout=600,
    )  # fmt: skip
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "integrator.substeps" in run.stderr
    with pytest.raises(SpecError) as info:  # a filter the controller cannot sample
        prepare("benchmark-ascent-flex",
                {"controller.gyro_filters": [{"type": "notch", "frequency_hz": 20.0}]})  # fmt: skip
    assert info.value.field == "controller.gyro_filters[0].frequency_hz"
    assert "Nyquist" in info.value.message


def test_figures_and_animation_pose_the_passive_joints(flights, tmp_path):
    from r2m2_pin.plots import plot_result
    from r2m2_pin.viz import _joint_setter

    flex, _ = flights
    files = [p.name for p in plot_result(flex, tmp_path)]
    assert "flex.png" in files and (tmp_path / "flex.png").stat().st_size > 20_000
    model = pin.buildModelFromXML(flex.vehicle_urdf, pin.JointModelFreeFlyer())
    joints = _joint_setter(model, flex.summary["parts"])
    k = int(np.argmax(np.abs(flex["bending_angle"][:, 0])))
    rows = {
        "tvc": flex["tvc"][k],
        "fins": flex["fins"][k],
        "slosh": flex["slosh_angle"][k].ravel(),
        "bending": 20.0 * flex["bending_angle"][k],
    }
    q7 = joints(rows)
    for name, value in zip(flex.summary["parts"]["bending"], rows["bending"]):
        assert q7[model.idx_qs[model.getJointId(name)] - 7] == pytest.approx(value)
    for name, value in zip(flex.summary["parts"]["slosh"], rows["slosh"]):
        assert q7[model.idx_qs[model.getJointId(name)] - 7] == pytest.approx(value)


def test_the_documented_mode_frequencies_are_the_models(flights):
    """The figures benchmark-ascent-flex.toml and the README state: the step rule's fastest
    mode (Hz and rad/s), and the bending modes at lift-off and at the cut-off loads (110 s of
    the flight), to the digits they are written with."""
    import re

    from r2m2_pin.flex import modal_frequencies
    from r2m2_pin.paths import resolve_spec
    from r2m2_pin.run import fastest_passive_mode

    flex, _ = flights
    p = prepare("benchmark-ascent-flex")
    plant = p.plant
    vm, pj = plant.vm, plant.passive
    omega = fastest_passive_mode(plant)
    comment = resolve_spec("benchmark-ascent-flex", "scenario").read_text()
    hz, rad = re.search(
        r"full thrust \(([\d.]+) Hz, ([\d.]+) rad/s; ([\d.]+) Hz at the cut", comment
    ).groups()[:2]
    assert omega / (2 * math.pi) == pytest.approx(float(hz), abs=0.05)
    assert omega == pytest.approx(float(rad), abs=0.05)
    cut = re.search(r"rad/s; ([\d.]+) Hz at the cut-off loads", comment).group(1)
    readme = (Path(__file__).resolve().parents[2] / "docs" / "slosh-bending.md").read_text()
    lift = re.search(
        r"EI = 2e9 N m\^2: ([\d.]+) and ([\d.]+) Hz at lift-off, "
        r"([\d.]+) and ([\d.]+) Hz at cut-off",
        readme,
    )
    assert lift, "the docs' bending frequencies"
    f_lift = modal_frequencies(vm, pj, pj.bending)[::2] / (2 * math.pi)  # y and z planes equal
    i = int(np.searchsorted(flex["t"], 110.0 - 1e-9))
    vm.set_tank_masses(flex["propellant"][i])
    f_cut = modal_frequencies(vm, pj, pj.bending)[::2] / (2 * math.pi)
    np.testing.assert_allclose(f_lift, [float(lift.group(1)), float(lift.group(2))], atol=0.005)
    np.testing.assert_allclose(f_cut, [float(lift.group(3)), float(lift.group(4))], atol=0.005)
    assert f_cut[1] == pytest.approx(float(cut), abs=0.05)
