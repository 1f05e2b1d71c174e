"""The compiled kernels against independent references.

- ``inertia_rate`` (dI_C/dt from propellant flow) against a central finite difference of the
  whole vehicle's inertia about its CoM summed part by part (r2m2_pin.vehicle.massprops), for
  every burn type on the benchmark vehicle. Tolerance 1e-6 relative: the difference step
  (0.5 s of flow) leaves O(h^2) ~ 1e-9 truncation, and the tank formulas are exact.
- ``exhaust_terms`` (jet damping, Coriolis) against a direct average of (|r|^2 E - r r^T) over
  points of each nozzle-exit disk (polar midpoint rule, 400 x 64 points: 1e-5 relative).
- The force kernel run as compiled code and as plain Python (``NUMBA_DISABLE_JIT=1``) gives the
  same right-hand side (1e-12 relative): the kernels are exactly the Python they are written in.
- The stale-cache purge drops cached kernels when a source file changes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from r2m2_pin import load_vehicle
from r2m2_pin.jit import _purge_stale_cache
from r2m2_pin.model import VehicleModel
from r2m2_pin.variable_mass import exhaust_table, exhaust_terms, inertia_rate
from r2m2_pin.vehicle.massprops import combine, part_properties
from r2m2_pin.vehicle.tanks import BURN_TYPES, TankGeometry

from ..conftest import ROOT


def _inertia_about_com(layout, masses):
    total = combine(part_properties(layout, masses))
    return total.mass, total.com_A, total.inertia_C_A


@pytest.mark.parametrize("burn", BURN_TYPES)
def test_inertia_rate_is_the_time_derivative_of_the_centroidal_inertia(burn):
    layout = load_vehicle("benchmark")
    tanks = tuple(  # the same tanks, burning the given way
        replace(
            t, geometry=TankGeometry(burn, t.geometry.radius, t.geometry.length, t.geometry.density)
        )
        for t in layout.tanks
    )
    layout = replace(layout, tanks=tanks)
    vm = VehicleModel(layout)
    masses = np.array([0.6 * t.geometry.capacity for t in layout.tanks])
    mdots = np.array([-30.0, -75.0])[: len(masses)]
    vm.set_tank_masses(masses)
    mass, com, _ = _inertia_about_com(layout, masses)
    d = inertia_rate(vm.tank_table, vm.tank_states, mdots, mass, tuple(mass * com))
    got = np.array([[d[0], d[3], d[4]], [d[3], d[1], d[5]], [d[4], d[5], d[2]]])
    h = 0.5
    plus = _inertia_about_com(layout, masses + h * mdots)[2]
    minus = _inertia_about_com(layout, masses - h * mdots)[2]
    expected = (plus - minus) / (2 * h)
    assert np.abs(expected).max() > 1.0, "the test needs a non-trivial rate"
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6 * np.abs(expected).max())


def test_jet_damping_and_coriolis_against_an_average_over_the_exit_disks():
    layout = load_vehicle("benchmark")
    vm = VehicleModel(layout)
    q = vm.neutral()
    pitch_q = np.zeros(len(layout.engines), int)
    yaw_q = np.zeros(len(layout.engines), int)
    for k, joints in enumerate(vm.engine_joints):
        pitch_q[k], yaw_q[k] = vm.model.idx_qs[joints[0]], vm.model.idx_qs[joints[1]]
        q[pitch_q[k]], q[yaw_q[k]] = 0.05 * (k + 1), -0.03 * k
    table = exhaust_table(layout, pitch_q, yaw_q)
    mdot = np.linspace(40.0, 80.0, len(layout.engines))
    com = np.array([9.0, 0.05, -0.02])
    omega = np.array([0.3, -0.2, 0.1])
    m_jet, f_cor = exhaust_terms(table, mdot, q, tuple(com), tuple(omega))

    data = vm.model.createData()
    pin.forwardKinematics(vm.model, data, q)
    pin.updateFramePlacements(vm.model, data)
    nr, nt = 400, 64
    rho = (np.arange(nr) + 0.5) / nr
    th = (np.arange(nt) + 0.5) / nt * 2 * np.pi
    J_total = np.zeros((3, 3))
    s_total = np.zeros(3)
    for k, e in enumerate(layout.engines):
        M = data.oMf[vm.engine_frames[k]]  # nozzle frame: x along the thrust axis
        n = M.rotation[:, 0]
        centre = M.translation + e.exit_offset * n
        u, w = M.rotation[:, 1], M.rotation[:, 2]
        R_e = e.exit_radius
        pts = (
            centre
            + R_e * (rho[:, None, None] * np.cos(th)[None, :, None]) * u
            + R_e * (rho[:, None, None] * np.sin(th)[None, :, None]) * w
        ).reshape(-1, 3) - com
        weights = np.repeat(rho, nt) / np.sum(np.repeat(rho, nt))  # area element r dr dtheta
        r2 = np.einsum("ij,ij->i", pts, pts)
        J = np.einsum("i,i->", weights, r2) * np.eye(3) - np.einsum(
            "i,ij,ik->jk", weights, pts, pts
        )
        J_total += mdot[k] * J
        s_total += mdot[k] * (centre - com)
    np.testing.assert_allclose(m_jet, -J_total @ omega, rtol=1e-5)
    np.testing.assert_allclose(f_cor, -2.0 * np.cross(omega, s_total), rtol=1e-12)


def test_compiled_and_python_kernels_agree():
    script = (
        "import json, numpy as np\n"
        "from r2m2_pin.run import prepare\n"
        "from r2m2_pin.dynamics import Failures, Detail\n"
        "from r2m2_pin.simulation import initial_configuration, navigation\n"
        "p = prepare('benchmark-ascent'); plant = p.plant\n"
        "q, v, x = initial_configuration(plant, p.initial)\n"
        "v[:3] += [250.0, 3.0, -4.0]; v[3:6] += [0.02, -0.01, 0.03]; q[plant.gimbal_q] = 0.02\n"
        "x[plant.state_layout.engine] = 1.0e6\n"
        "cmd = p.gnc(0.0, navigation(plant, 0.0, q, v, x), p.vehicle)\n"
        "f = Failures(np.ones(plant.ne), np.ones(plant.ne, bool), np.zeros(plant.nr, bool))\n"
        "d = Detail(); a, xdot = plant.rhs(30.0, q, v, x, plant.hold(cmd, f), False, d)\n"
        "print(json.dumps({'a': a.tolist(), 'xdot': xdot.tolist(),"
        " 'wrench': d.values['base_wrench'].tolist(), 'fins': d.values['fin_force'].tolist()}))\n"
    )
    out = {}
    for jit in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=jit)
        run = subprocess.run(
            [sys.executable, "-c", script],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert run.returncode == 0, run.stderr[-2000:]
        out[jit] = json.loads(run.stdout.strip().splitlines()[-1])
    for key in out["0"]:
        compiled, python = np.array(out["0"][key]), np.array(out["1"][key])
        assert np.abs(compiled).max() > 0.0, key
        np.testing.assert_allclose(compiled, python, rtol=1e-12, atol=1e-12 * np.abs(python).max())


def test_warm_up_leaves_no_trace():
    from r2m2_pin.dynamics import Failures
    from r2m2_pin.run import prepare
    from r2m2_pin.simulation import initial_configuration, navigation

    outs = []
    for warm in (False, True):
        prepared = prepare("benchmark-ascent")
        plant = prepared.plant
        if warm:
            assert plant.warm_up() >= 0.0
        q, v, x = initial_configuration(plant, prepared.initial)
        v[:3] += [250.0, 3.0, -4.0]
        x[plant.state_layout.engine] = 4.0e5
        cmd = prepared.gnc(0.0, navigation(plant, 0.0, q, v, x), prepared.vehicle)
        f = Failures(np.ones(plant.ne), np.ones(plant.ne, bool), np.zeros(plant.nr, bool))
        outs.append(plant.rhs(30.0, q, v, x, plant.hold(cmd, f)))
    for before, after in zip(outs[0], outs[1]):
        np.testing.assert_array_equal(before, after)


def test_stale_kernel_cache_is_purged_when_a_source_changes(tmp_path):
    src = tmp_path / "module.py"
    src.write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    index = cache / "module.kernel-12.py311.nbi"
    index.write_text("cached")
    _purge_stale_cache(tmp_path)  # no stamp yet: everything cached is dropped
    assert not index.exists() and (cache / "kernels.sha256").is_file()
    index.write_text("cached")
    _purge_stale_cache(tmp_path)  # sources unchanged: the cache stays
    assert index.exists()
    src.write_text("x = 2\n")
    _purge_stale_cache(tmp_path)
    assert not index.exists()
