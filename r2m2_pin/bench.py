"""``r2m2 bench``: cost of one right-hand-side evaluation, broken down, and a scenario's
real-time factor. Timings are medians of repeated runs on this machine (one core)."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .aero.loads import aero_state, body_loads
from .environment.atmosphere import coesa1976
from .environment.frames import pcpf_to_geodetic
from .environment.gravity import gravity_xyz
from .model import BASE_JOINT
from .run import Prepared
from .simulation import initial_configuration, navigation
from .vehicle.tanks import tank_state


def _time(fn: Callable[[], object], repeat: int = 7, number: int = 2000) -> float:
    """Median microseconds per call."""
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(samples)


def rhs_breakdown(prepared: Prepared, t: float = 30.0) -> dict[str, float]:
    """Microseconds per call of the full RHS and of its parts, at a mid-flight-like state."""
    plant = prepared.plant
    q, v, x = initial_configuration(plant, prepared.initial)
    # A representative state: moving, rotating, deflected, tanks half full.
    v = v.copy()
    v[:3] += np.array([300.0, 2.0, -3.0])
    v[3:6] += np.array([0.01, -0.02, 0.005])
    q[plant.gimbal_q] = 0.01
    x = x.copy()
    tanks = plant.state_layout.tanks
    x[tanks] = [0.5 * (tk.initial_mass + tk.residual_mass) for tk in plant.layout.tanks]
    nav = navigation(plant, 0.0, q, v, x)
    cmd = prepared.controller(0.0, nav, plant)
    from .dynamics import Failures

    failures = Failures(np.ones(plant.ne), np.ones(plant.ne, bool), np.zeros(plant.nr, bool))
    held = plant.hold(cmd, failures)
    model, data, vm = plant.model, plant.data, plant.vm
    ql = plant.q_local
    ql[3:] = q[3:]
    fext = plant.fext
    a = np.zeros(plant.nv)
    masses = x[tanks].tolist()
    out = {"rhs_total": _time(lambda: plant.rhs(t, q, v, x, held))}

    params = np.zeros(10)
    params[:] = vm.inertia_dry.toDynamicParameters()
    gravity = np.array([0.0, 0.0, -9.8])
    base_wrench = np.zeros(6)
    fin_joints = plant.fin_joints
    engine_joints = [j for j in plant.engine_yaw_joint if j is not None]

    def pinocchio_calls():
        """Every call the RHS makes into Pinocchio, with the same arguments, and nothing else."""
        model.inertias[BASE_JOINT] = pin.Inertia.FromDynamicParameters(params)
        pin.forwardKinematics(model, data, ql, v)
        pin.centerOfMass(model, data, pin.KinematicLevel.VELOCITY, False)
        data.com[0].tolist()
        data.vcom[0].tolist()
        model.gravity.linear = gravity
        for k, j in enumerate(fin_joints):
            data.v[j].vector.tolist()
            fext[j] = plant.fin_unit[k] * 1.0
        for j in engine_joints:
            fext[j] = plant.unit_thrust * 1.0
        fext[BASE_JOINT] = pin.Force(base_wrench)
        tau = pin.rnea(model, data, ql, v, a, fext)
        pin.crba(model, data, ql)
        return data.Ycrb[BASE_JOINT].inverse() @ tau[:6]

    out["pinocchio"] = _time(pinocchio_calls)
    planet = plant.options.planet
    r = q[:3].tolist()
    wind = plant.options.wind

    def environment():
        lat, lon, alt = pcpf_to_geodetic(planet, r)
        coesa1976(alt)
        gravity_xyz(*plant._gravity_args, *r)
        if wind is not None:
            wind(alt, t)

    out["environment"] = _time(environment)
    if plant.options.aero is not None:
        db = plant.options.aero

        def aero():
            s = aero_state(300.0, 2.0, -3.0, 0.4, 300.0)
            body_loads(db, s, (8.0, 0.0, 0.0), (0.01, -0.02, 0.005))

        out["aero_body"] = _time(aero)
    out["tank_models"] = _time(
        lambda: [tank_state(tk.geometry, m) for tk, m in zip(plant.layout.tanks, masses)]
    )
    out["ratio_total_to_pinocchio"] = out["rhs_total"] / out["pinocchio"]
    return out


def real_time_factor(prepared_factory: Callable[[], Prepared], flights: int = 3) -> dict:
    """Fly the scenario ``flights`` times (fresh builds) and report the median wall time and
    real-time factor, with the range (wall times vary with the host)."""
    walls = []
    for _ in range(max(flights, 1)):
        prepared = prepared_factory()
        t0 = time.perf_counter()
        result = prepared.run()
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    return {
        "flight_time_s": result.summary["t_final"],
        "wall_time_s": wall,
        "real_time_factor": result.summary["t_final"] / wall,
        "real_time_factor_range": (
            result.summary["t_final"] / max(walls),
            result.summary["t_final"] / min(walls),
        ),
        "flights": len(walls),
        "rhs_evaluations": result.summary["rhs_evaluations"],
        "us_per_rhs_in_flight": wall / max(result.summary["rhs_evaluations"], 1) * 1e6,
        "status": result.status,
        "dt": prepared.config.dt,
    }


def convergence_study(
    scenario: str, overrides: dict | None = None, steps: tuple[float, ...] | None = None
) -> list[dict]:
    """Fly the scenario with the step dt, dt/2, dt/4 (controller rate unchanged) and report each
    run's differences to the finest one: final position (m), velocity (m/s), attitude (deg),
    propellant (kg) and the largest attitude difference along the flight (deg)."""
    from .run import prepare

    overrides = dict(overrides or {})
    base = prepare(scenario, overrides)
    dt = base.config.dt
    steps = steps or (dt, dt / 2, dt / 4)
    runs = []
    for h in steps:
        ov = dict(overrides, **{"integrator.dt": h})
        t0 = time.perf_counter()
        result = prepare(scenario, ov).run()
        runs.append((h, result, time.perf_counter() - t0))
    ref = runs[-1][1]
    rows = []
    for h, r, wall in runs:
        n = min(len(r["t"]), len(ref["t"]))
        common = np.isclose(r["t"][:n], ref["t"][:n])
        euler = "euler_G" if "euler_G" in r.channels else "euler_NB"
        rows.append(
            {
                "dt": h,
                "wall_s": wall,
                "status": r.status,
                "d_position_m": float(np.linalg.norm(r["r_I"][-1] - ref["r_I"][-1])),
                "d_velocity_m_s": float(np.linalg.norm(r["v_I"][-1] - ref["v_I"][-1])),
                "d_attitude_deg": float(np.degrees(np.abs(r[euler][-1] - ref[euler][-1]).max())),
                "d_attitude_max_deg": float(
                    np.degrees(np.abs(r[euler][:n][common] - ref[euler][:n][common]).max())
                ),
                "d_propellant_kg": float(np.abs(r["propellant"][-1] - ref["propellant"][-1]).max()),
            }
        )
    return rows
