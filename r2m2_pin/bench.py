"""``r2m2 bench``: cost of one right-hand-side evaluation, broken down, and a scenario's
real-time factor. Timings are medians of repeated runs on this machine (one core). The domain
shares inside the compiled kernels are timed in compiled loops, so they carry no call overhead."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .aero.loads import aero_state, body_loads_of, fin_load
from .dynamics import Failures
from .environment.atmosphere import coesa1976
from .environment.frames import pci_to_geodetic
from .environment.gravity import gravity_xyz
from .flex import passive_solve
from .forces import (
    ANGLE0,
    COM_B,
    E2,
    GM,
    J2,
    J3,
    RADIUS,
    RATE,
    ForceTables,
    applied_forces_packed,
)
from .jit import kernel
from .model import BASE_JOINT, base_parameters, flex_parameters
from .propulsion import engine_thrust
from .run import Prepared
from .simulation import initial_configuration, navigation
from .variable_mass import exhaust_terms, inertia_rate


def _time(fn: Callable[[], object], repeat: int = 7, number: int = 2000) -> float:
    """Median microseconds per call."""
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(samples)


@kernel
def _loop_environment(n: int, tables: ForceTables, r) -> float:
    """Geodesy, atmosphere and gravity at r (PCI, m), n times (compiled: no call overhead)."""
    env = tables.env
    acc = 0.0
    for i in range(n):
        x = r[0] + 1e-3 * i
        lat, lon, alt = pci_to_geodetic(
            env[RADIUS], env[E2], env[RATE], env[ANGLE0], 0.0, x, r[1], r[2]
        )
        atm = coesa1976(alt)
        gx, gy, gz = gravity_xyz(env[GM], env[RADIUS], env[J2], env[J3], x, r[1], r[2])
        acc += lat + atm.density + gx
    return acc


@kernel
def _loop_aero(n: int, tables: ForceTables, v_air_B, com_B, omega_B) -> float:
    """Body loads (flight condition + lookup + eq. 6) and every fin's load, n times."""
    acc = 0.0
    for i in range(n):
        u = v_air_B[0] + 1e-3 * i
        state = aero_state(u, v_air_B[1], v_air_B[2], 0.4, 300.0)
        loads = body_loads_of(tables.aero, state, com_B, omega_B, 1.0, 1.0)
        acc += loads.F_B[0]
        for k in range(tables.fins.shape[0]):
            row = tables.fins[k]
            acc += fin_load((u, 2.0, -3.0), 0.4, row[13], row[14], (row[1], row[2], row[3])).force_z
    return acc


@kernel
def _loop_propulsion(n: int, tables: ForceTables, xe, thrust_cmd, on, out, xe_dot) -> float:
    """Engine dynamics of all engines, n times."""
    acc = 0.0
    for _ in range(n):
        engine_thrust(tables.A, tables.B, tables.C, tables.D, xe, thrust_cmd, on, out, xe_dot)
        acc += out[0]
    return acc


@kernel
def _loop_variable_mass(n: int, tables: ForceTables, mdot, q, states, tank_dot, mass, com_B):
    """Exhaust terms (jet damping, Coriolis) and the inertia rate, n times."""
    acc = 0.0
    h = (mass * com_B[0], mass * com_B[1], mass * com_B[2])
    for _ in range(n):
        m_jet, f_cor = exhaust_terms(tables.exhaust, mdot, q, com_B, (0.01, -0.02, 0.005))
        acc += m_jet[0] + f_cor[1] + inertia_rate(tables.tanks, states, tank_dot, mass, h)[0]
    return acc


@kernel
def _loop_tanks(n: int, params_dry, tanks, masses, params, states) -> float:
    """Tank models and the base's dynamic parameters, n times."""
    acc = 0.0
    for _ in range(n):
        base_parameters(params_dry, tanks, masses, params, states)
        acc += params[0]
    return acc


def _time_inside(loop: Callable[[int], float], n: int = 20000, repeat: int = 7) -> float:
    """Median microseconds per iteration of a compiled loop."""
    loop(10)  # compile or load
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        loop(n)
        samples.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(samples)


def rhs_breakdown(prepared: Prepared, t: float = 30.0) -> dict[str, float]:
    """Microseconds per call of the full RHS and of its parts, at a mid-flight-like state.

    ``pinocchio``: every Pinocchio call the RHS makes (inertia update, kinematics, CoM, reads of
    joint velocities, gravity and external-force assignments, RNEA, CRBA, the base solve),
    alone, through r2m2_pin.native when it is built (``pinocchio_from_python``: the same calls
    made one by one from Python, for comparison). ``force_kernel`` and ``mass_kernel``: the two
    compiled kernels called from Python.
    Inside them, each domain's share timed in a compiled loop: ``environment`` (geodesy,
    atmosphere, gravity), ``aero`` (body and fins), ``propulsion`` (engine dynamics),
    ``variable_mass`` (jet damping, Coriolis, inertia rate), ``tank_models``. With passive
    joints (slosh, bending) ``mass_kernel`` is the segments' and pendulums' update and
    ``passive_solve`` the compiled block solve (r2m2_pin.flex). ``python`` is the rest: the
    RHS's own Python lines. Where the whole RHS is one native call (``native_call``: the tank
    and force kernels called back from C++ between Pinocchio's algorithms), ``pinocchio`` and
    the kernels are still timed separately, and ``python`` is what the RHS adds around the call.
    """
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
    cmd = (prepared.gnc or (lambda t, n, v: _open_loop(prepared)))(0.0, nav, prepared.vehicle)
    failures = Failures(np.ones(plant.ne), np.ones(plant.ne, bool), np.zeros(plant.nr, bool))
    held = plant.hold(cmd, failures)
    # Engines burning at their commanded thrust (engine dynamics at steady state).
    prop = plant.prop
    if prop.n_states:
        x[plant.state_layout.engine] = np.linalg.solve(prop.A, -prop.B @ held.thrust_cmd)
    model, data, vm = plant.model, plant.data, plant.vm
    ql = plant.q_local
    ql[3:] = q[3:]
    fext = plant.fext
    a = np.zeros(plant.nv)
    out = {"rhs_total": _time(lambda: plant.rhs(t, q, v, x, held))}

    params = vm.params.copy()
    gravity = np.array([0.0, 0.0, -9.8])
    base_wrench = np.zeros(6)
    fin_v = np.zeros((plant.nf, 6))
    fins = list(zip(plant.fin_joints, plant.fin_unit))
    engine_joints = [j for j in plant.engine_yaw_joint if j is not None]

    flex, pj = vm.flex, plant.passive

    def inertia_updates():
        if flex is None:
            model.inertias[BASE_JOINT] = pin.Inertia.FromDynamicParameters(params)
            return
        for k, j in enumerate(flex.seg_joints):  # as FlexBodies.update
            model.inertias[j] = pin.Inertia.FromDynamicParameters(flex.params[k])
        for k, j in enumerate(flex.bob_joints):
            model.inertias[j] = pin.Inertia.FromDynamicParameters(flex.bob_params[k])
            flex.hinges[k].translation = flex._offsets[k]

    def set_forces():
        """Gravity and the thrust, fin and base entries of fext, as the RHS sets them."""
        model.gravity.linear = gravity
        for j in engine_joints:
            fext[j] = plant.unit_thrust * 1.0
        for j, unit in fins:
            fext[j] = unit * 1.0
        fext[BASE_JOINT] = pin.Force(base_wrench)

    def pinocchio_calls():
        """Every call the RHS makes into Pinocchio, with the same arguments, and nothing else."""
        inertia_updates()
        pin.forwardKinematics(model, data, ql, v)
        pin.centerOfMass(model, data, pin.KinematicLevel.VELOCITY, False)
        float(data.mass[0])
        data.com[0]
        data.vcom[0]
        for k, (j, _) in enumerate(fins):
            fin_v[k] = data.v[j].vector
        set_forces()
        tau = pin.rnea(model, data, ql, v, a, fext)
        if pj is not None:  # the mixed solve takes the whole joint-space inertia
            return tau, pin.crba(model, data, ql)
        pin.crba(model, data, ql)
        return data.Ycrb[BASE_JOINT].inverse() @ tau[:6]

    nat = plant._native

    def native_calls():
        """The same calls as the RHS makes them through r2m2_pin.native."""
        if flex is not None:
            inertia_updates()
        nat.kinematics(model, data, params if flex is None else plant._no_params, ql, v,
                       plant._fin_joint_ids, fin_v, plant._kin)  # fmt: skip
        if pj is not None:  # the passive path solves from Python
            set_forces()
            return pin.rnea(model, data, ql, v, a, fext), pin.crba(model, data, ql)
        nat.base_acceleration(
            model, data, ql, v, a, fext, plant._thrust_joint_ids, plant._thrust_engines,
            np.ones(plant.ne), plant._fin_joint_ids, plant._fin_units, np.ones(plant.nf),
            base_wrench, gravity,
        )  # fmt: skip

    out["pinocchio"] = _time(native_calls if nat is not None else pinocchio_calls)
    if nat is not None:
        out["pinocchio_from_python"] = _time(pinocchio_calls)
    if pj is not None:
        tau, M = pinocchio_calls()
        a_out = a.copy()
        out["passive_solve"] = _time(
            lambda: passive_solve(
                M,
                tau,
                True,
                pj.v_idx,
                pj.q_idx,
                pj.stiffness,
                pj.pendulum,
                pj.beta,
                flex.bob,
                flex.slosh,
                15.0,
                ql,
                v,
                a_out,
                plant._work,
                plant._rhs_u,
            )  # fmt: skip
        )

    # The kernels as the RHS calls them (the RHS above left Pinocchio's data at this state).
    tb = plant.tables
    com_W, vcom_W = data.com[0].copy(), data.vcom[0].copy()
    mass = float(data.mass[0])
    xdot = np.zeros(plant.state_layout.size)
    sc, eng, fo = plant._sc, plant._engines_out, plant._fins_out
    wind = np.zeros(3)

    floats, ints, layout = plant._packed
    kin = np.r_[com_W, vcom_W, mass]

    def force_kernel():  # as the RHS calls it: packed tables and held inputs
        applied_forces_packed(
            floats, ints, layout, plant._sizes, t, q, v, x, kin, fin_v, wind, held.packed,
            vm.tank_states, sc, eng, fo, a, xdot,
        )  # fmt: skip

    out["force_kernel"] = _time(force_kernel)
    masses = x[tanks].copy()
    scratch_params, scratch_states = np.empty(10), vm.tank_states.copy()
    if flex is None:
        out["mass_kernel"] = _time(
            lambda: base_parameters(vm.params_dry, tb.tanks, masses, scratch_params, scratch_states)
        )
    else:  # segments and pendulums (r2m2_pin.model.FlexBodies)
        seg, bob_p, bob = flex.params.copy(), flex.bob_params.copy(), flex.bob.copy()
        out["mass_kernel"] = _time(
            lambda: flex_parameters(flex.dry, flex.frames, flex.bounds, tb.tanks, masses,
                                    flex.slosh, seg, bob_p, bob, scratch_states)
        )  # fmt: skip
    r_I = q[:3] + com_W
    com_B = tuple(float(c) for c in sc[COM_B : COM_B + 3])
    out["environment"] = _time_inside(lambda n: _loop_environment(n, tb, r_I))
    if plant.options.aero is not None:
        out["aero"] = _time_inside(
            lambda n: _loop_aero(n, tb, (300.0, 2.0, -3.0), com_B, (0.01, -0.02, 0.005))
        )
    ns = prop.n_states
    xe = x[plant.state_layout.engine].copy()
    out["propulsion"] = _time_inside(
        lambda n: _loop_propulsion(
            n, tb, xe, held.thrust_cmd, held.engine_on, np.zeros(plant.ne), np.zeros(ns)
        )
    )
    mdot = eng[2].copy()
    tank_dot = xdot[: plant.nt].copy()
    out["variable_mass"] = _time_inside(
        lambda n: _loop_variable_mass(n, tb, mdot, q, vm.tank_states, tank_dot, mass, com_B)
    )
    out["tank_models"] = _time_inside(
        lambda n: _loop_tanks(n, vm.params_dry, tb.tanks, masses, scratch_params, scratch_states)
    )
    if plant._fast is not None:  # the whole RHS in one native call: Python is what's around it
        out["native_call"] = _time(
            lambda: plant._fast.evaluate(model, data, fext, t, q, ql, v, x, held.packed)
        )
        out["python"] = out["rhs_total"] - out["native_call"]
    else:
        out["python"] = (
            out["rhs_total"] - out["pinocchio"] - out["force_kernel"] - out["mass_kernel"]
            - out.get("passive_solve", 0.0)
        )  # fmt: skip
    out["ratio_total_to_pinocchio"] = out["rhs_total"] / out["pinocchio"]
    return out


class _Timers:
    """Exclusive wall time per named part (a part's time leaves out the parts it calls)."""

    def __init__(self):
        self.total: dict[str, float] = {}
        self._stack: list[list] = []

    def wrap(self, name: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            frame = [time.perf_counter(), 0.0]
            self._stack.append(frame)
            try:
                return fn(*args, **kwargs)
            finally:
                self._stack.pop()
                spent = time.perf_counter() - frame[0]
                self.total[name] = self.total.get(name, 0.0) + spent - frame[1]
                if self._stack:
                    self._stack[-1][1] += spent

        return timed


#: the parts of a step, and the functions of r2m2_pin.simulation they are made of
STEP_PARTS = {
    "integrator": ("rkmk4_step", "_substeps", "_contact_step"),
    "navigation": ("navigation",),
    "events": ("_event_values", "_state_events", "check_state", "_liftoff_margin"),
}


def _open_loop(prepared: Prepared):
    """The commands of an open-loop flight software at t = 0."""
    task = prepared.fsw.tasks[0]
    return task.step(0.0, {type(prepared.vehicle): prepared.vehicle})


def step_breakdown(prepared: Prepared) -> dict[str, float]:
    """Microseconds per step (dt) of one flight, by part: ``rhs`` (every right-hand side,
    outputs' included), ``integrator`` (RKMK4's own work), ``task <name>`` each flight
    software task's own work (navigation's truth sensor apart), ``scheduler`` the flight
    software's scheduling and messages, ``rhs_integrator_native`` (a whole RKMK4 step, its
    four RHS included, in one native call where the vehicle allows), ``navigation``,
    ``events`` (state events, their location and the state checks),
    ``outputs`` (recording, besides its RHS and navigation), ``hold`` (preparing the held
    inputs) and ``loop`` (the step loop itself). Timing wrappers add about 0.3 us per call."""
    from . import simulation

    simulation.warm_up(prepared.plant, prepared.initial)  # kernels loaded before the timing
    timers = _Timers()
    saved = {}
    for part, names in STEP_PARTS.items():
        for name in names:
            saved[name] = getattr(simulation, name)
            setattr(simulation, name, timers.wrap(part, saved[name]))
    record = simulation.Recorder.record
    simulation.Recorder.record = timers.wrap("outputs", record)
    plant = prepared.plant
    plant.rhs = timers.wrap("rhs", plant.rhs)
    plant.native_step = timers.wrap("rhs_integrator_native", plant.native_step)
    plant.hold = timers.wrap("hold", plant.hold)
    fsw = prepared.fsw
    steps = {task.name: task.step for task in fsw.tasks}
    for task in fsw.tasks:  # each task apart; "scheduler" is the flight software's own work
        task.step = timers.wrap(f"task {task.name}", task.step)
    fsw_run = fsw.run
    fsw.run = timers.wrap("scheduler", fsw_run)
    try:
        t0 = time.perf_counter()
        result = prepared.run()
        wall = time.perf_counter() - t0 - result.summary["startup_time"]
    finally:
        for name, fn in saved.items():
            setattr(simulation, name, fn)
        simulation.Recorder.record = record
        for task in fsw.tasks:
            task.step = steps[task.name]
        fsw.run = fsw_run
    steps = result.summary["t_final"] / prepared.config.dt
    out = {k: v / steps * 1e6 for k, v in sorted(timers.total.items())}
    out["loop"] = wall / steps * 1e6 - sum(out.values())
    out["step_total"] = wall / steps * 1e6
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
        "convex": convex_solves(result.summary),
    }


def convex_solves(summary: dict) -> dict | None:
    """The convex planner's solves of a flight (None without one): how many, the nodes, and
    the median and 95th percentile of one solve (s: cvxpy's parameter update, Clarabel and
    the unpacking, as flown)."""
    c = summary.get("convex")
    if not c or not c.get("solves"):
        return None
    return {"solves": c["solves"], "plans": c.get("plans"), "nodes": c.get("nodes"),
            "median_s": c["solve_time_median"], "p95_s": c["solve_time_p95"]}  # fmt: skip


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
