"""From a scenario file to a finished run: build the plant, the initial state, the GNC and the
integration settings, fly, and write results."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .actuators import ServoParams
from .aero.database import AeroDatabase, load_database
from .api import load_vehicle
from .dynamics import DragModel, Plant, PlantOptions
from .environment.frames import R_IE, InertialState, initial_state
from .environment.planet import PLANETS
from .environment.wind import DrydenTurbulence, Gust, Wind, WindProfile
from .errors import MISSING, SpecError, closest
from .fileio import is_file
from .fsw import FlightSoftware, VehicleData
from .fsw.shipped import OpenLoop, gnc_tasks
from .paths import resolve_spec
from .phases import build_phases
from .propulsion import EngineDynamics
from .results import Result
from .scenario import MissionSpec, ScenarioSpec, load_scenario
from .simulation import (
    AbortLimits,
    RunConfig,
    TimeEvent,
    initial_feet_height,
    simulate,
)
from .touchdown import Touchdown
from .vehicle.layout import VehicleLayout, with_mounting_errors


@dataclass
class Prepared:
    """Everything a run needs, built from a scenario (each run gets its own, never shared)."""

    scenario: ScenarioSpec
    source: Path
    layout: VehicleLayout
    plant: Plant
    initial: InertialState
    fsw: FlightSoftware
    config: RunConfig
    site: tuple | None = None  # landing site (lat rad, lon rad, alt m) of a mission

    @property
    def gnc(self):
        """The shipped flight software's parts (r2m2_pin.gnc.Gnc; None for open loop)."""
        return self.fsw.gnc

    @property
    def vehicle(self) -> VehicleData:
        """What the flight software knows of the vehicle (nominal, never the dispersed truth)."""
        return self.fsw.vehicle

    def run(
        self, progress: Callable[[float], None] | None = None, observer: Callable | None = None
    ) -> Result:
        result = simulate(
            self.plant, self.initial, self.fsw, self.config, progress, observer=observer
        )
        result.summary["scenario"] = self.scenario.name
        result.summary["vehicle"] = self.layout.name
        result.summary["site"] = {
            "latitude": self.scenario.initial.latitude,
            "longitude": self.scenario.initial.longitude,
            "altitude": self.scenario.initial.altitude,
        }
        planet = self.plant.options.planet
        result.summary["planet"] = {
            "body": self.scenario.planet.body,
            "shape": planet.shape,
            "rotating": planet.rotating,
        }
        lay = self.layout
        result.summary["parts"] = {
            "engines": [e.name for e in lay.engines],
            "gimballed": [e.gimballed for e in lay.engines],
            "exit_offset": [e.exit_offset for e in lay.engines],
            "exit_radius": [e.exit_radius for e in lay.engines],
            "fins": [f.name for f in lay.fins],
            "thrusters": [t.name for t in lay.thrusters],
            "legs": [g.name for g in lay.legs],
        }
        pj = self.plant.passive
        if pj is not None:  # the channels' joint order: slosh_angle rows, bending_angle
            result.summary["parts"]["slosh"] = [pj.names[s] for s in pj.slosh]
            result.summary["parts"]["bending"] = [pj.names[s] for s in pj.bending]
        result.vehicle_urdf = self.plant.vm.urdf
        guidance = getattr(self.gnc, "guidance", None)
        planner = next((t for t in self.fsw.tasks if t.name == "planner"), None)
        if planner is not None and hasattr(planner, "log"):
            solves = planner.log
            times = [s for cd in planner._problems.values() for s in cd.solve_times]
            result.summary["convex"] = {
                "plans": len(solves),
                "nodes": planner.params.convex_nodes,
                "solves": len(times),  # the programme's, over the final-time searches
                "failed": [e for e in solves if e["status"] != "optimal"],
                "fallback_frames": getattr(guidance, "fallback_frames", 0),
                "solve_time_median": float(np.median(times)) if times else None,
                "solve_time_p95": float(np.percentile(times, 95)) if times else None,
                "first_plan": solves[0] if solves else None,
                "target_T": [float(x) for x in getattr(guidance, "target_T", np.zeros(3))[:2]],
                "full_thrust_plans": getattr(planner, "full_thrust_plans", 0),
                "ignition_predictions": [list(x) for x in getattr(planner, "predictions", [])],
            }
            from .gnc.planner import gate_error, plans_record

            c = result.summary["convex"]
            c["plans_flown"] = plans_record(getattr(planner, "plans", []), c["target_T"])
            if "r_site_T" in result.channels and result.channels["t"].size:
                ch = result.channels
                c["gate_error"] = gate_error(c["plans_flown"], ch["t"], ch["r_site_T"],
                                             ch["v_site_T"])  # fmt: skip

        if hasattr(guidance, "ignitions"):
            result.summary["relights"] = dict(guidance.ignitions)
            if guidance.refused:
                result.summary["relights_refused"] = dict(guidance.refused)
        if self.site is not None:
            lat, lon, alt = self.site
            result.summary["landing_site"] = {
                "latitude": lat,
                "longitude": lon,
                "altitude": alt,
                "limits": dict((self.scenario.mission or MissionSpec()).touchdown.model_dump()),
                "azimuth": self.scenario.guidance.azimuth,  # rad: the down-range direction
            }
        return result


def _aero(s: ScenarioSpec, layout: VehicleLayout, base: Path, source: str) -> AeroDatabase | None:
    if s.aero.table == "none":
        return None
    return _table(s.aero.table, "aero.table", layout, base, source)


def _table(name: str, field: str, layout: VehicleLayout, base: Path, source: str) -> AeroDatabase:
    """A coefficient table by the vehicle's name for it, or a file relative to the scenario."""
    if layout.aero is not None and name in layout.aero.tables:
        return load_database(layout.aero.tables[name])
    path = base / name
    if is_file(path):
        return load_database(path)
    have = sorted(layout.aero.tables) if layout.aero else []
    raise SpecError(
        source,
        field,
        name,
        f"neither a table of the vehicle ({', '.join(have) or 'none'}) nor a file",
    )


def _drag(s: ScenarioSpec, layout: VehicleLayout, source: str) -> DragModel | None:
    """The exact drag model of ``[aero]`` (constant C_D, or C_D against Mach), or None."""
    opt = s.aero
    given = [k for k in ("drag_coefficient", "drag_mach", "drag_cd") if getattr(opt, k) is not None]
    if not given:
        return None
    if opt.drag_coefficient is not None and len(given) > 1:
        raise SpecError(
            source,
            "aero.drag_mach",
            opt.drag_mach,
            "give drag_coefficient or drag_mach with drag_cd, not both",
        )
    if opt.drag_coefficient is not None:
        cd, mach = (opt.drag_coefficient,), (0.0,)
    else:
        if opt.drag_mach is None or opt.drag_cd is None or len(opt.drag_mach) != len(opt.drag_cd):
            raise SpecError(
                source,
                "aero.drag_cd",
                opt.drag_cd,
                "drag_mach and drag_cd need the same, non-zero length",
            )
        if any(b <= a for a, b in zip(opt.drag_mach, opt.drag_mach[1:])):
            raise SpecError(source, "aero.drag_mach", opt.drag_mach, "must increase strictly")
        cd, mach = tuple(opt.drag_cd), tuple(opt.drag_mach)
    area = opt.drag_area or (layout.aero.reference_area if layout.aero is not None else None)
    if area is None:
        raise SpecError(
            source,
            "aero.drag_area",
            MISSING,
            "give drag_area, or an [aero] reference_area in the vehicle spec",
        )
    return DragModel(area, cd, mach)


def _wind(s: ScenarioSpec, base: Path, source: str) -> Wind | None:
    w = s.wind
    profile = None
    if w.profile != "none":
        profile = WindProfile.from_csv(base / w.profile, w.scale, w.direction)
    gusts = tuple(Gust(g.amplitude, g.length, g.start, g.direction_N, g.trigger) for g in w.gusts)
    turb = None
    if w.turbulence is not None:
        t = w.turbulence
        turb = DrydenTurbulence(
            t.sigma_horizontal,
            t.sigma_vertical,
            t.length_horizontal,
            t.length_vertical,
            t.altitude_max,
            seed=t.seed,
        )
    if profile is None and not gusts and turb is None:
        return None
    from .environment.wind import CALM

    return Wind(profile or CALM, gusts, turb)


def plant_options(s: ScenarioSpec, layout: VehicleLayout, base: Path, source: str) -> PlantOptions:
    p = s.planet
    constants = {
        field: value
        for field, value in (
            ("gm", p.gm),
            ("radius_equatorial", p.radius_equatorial),
            ("flattening", p.flattening),
            ("omega", p.rotation_rate),
            ("j2", p.j2),
            ("j3", p.j3),
        )
        if value is not None
    }
    planet = PLANETS[p.body].with_options(
        shape=p.shape,
        rotating=p.rotating,
        gravity_terms="point" if p.gravity == "none" else p.gravity,
        **constants,
    )
    if p.gravity == "none":
        planet = planet.with_options(gm=0.0)
    prop = s.propulsion
    try:
        dynamics = EngineDynamics(
            prop.dynamics, prop.time_constant, tuple(prop.numerator), tuple(prop.denominator)
        )
        dynamics.state_space()
    except ValueError as exc:
        raise SpecError(source, "propulsion", prop.dynamics, str(exc)) from None
    a = s.actuators
    return PlantOptions(
        planet=planet,
        atmosphere=s.atmosphere.model,
        wind=_wind(s, base, source),
        aero=_aero(s, layout, base, source),
        drag=_drag(s, layout, source),
        fins_aero=s.aero.fins,
        cx_scale=s.aero.cx_scale,
        cn_scale=s.aero.cn_scale,
        gravity_gradient=p.gravity_gradient,
        engine_dynamics=dynamics,
        min_throttle=prop.min_throttle,
        pressure_correction=prop.pressure_correction,
        rcs_valve_time_constant=s.rcs.valve_time_constant,
        gimbal_servo=ServoParams(a.gimbal_wn, a.gimbal_zeta),
        fin_servo=ServoParams(a.fin_wn, a.fin_zeta),
        inertia_rate=s.variable_mass.inertia_rate,
        jet_damping=s.variable_mass.jet_damping,
        coriolis=s.variable_mass.coriolis,
    )


def build_flight_software(
    s: ScenarioSpec,
    vehicle: VehicleData,
    source: str,
    base: Path | None = None,
    phases: tuple = (),
) -> FlightSoftware:
    """The scenario's flight software: the shipped chain (or open-loop commands) at
    integrator.controller_dt, with its ``[[flight_software]]`` entries applied; ``phases``
    the built mission phases (the convex planner looks ahead to a predicted ignition)."""
    period = s.integrator.controller_dt
    gnc = None
    if s.controller.type == "open_loop":
        tasks = [OpenLoop(s.controller.throttle, period=period)]
    else:
        from .gnc import build_gnc

        gnc = build_gnc(s, vehicle, source)
        tasks = gnc_tasks(gnc, period)
        if s.navigation.type == "ekf":  # navigation on the sensors, not the truth
            from .estimation import InsNavigation
            from .sensors.build import sensor_tasks

            sensors, model = sensor_tasks(s, vehicle, period, source)
            nav = InsNavigation(model, vehicle.planet, period, gnc.rate_filter)
            tasks = [*sensors, nav, *tasks[1:]]
        if any(ph.guidance == "convex" for ph in s.phases):  # the on-board landing planner
            from .gnc.planner import ConvexPlanner

            mission = s.mission or MissionSpec()
            planner = ConvexPlanner(gnc.guidance, mission, s.propulsion.min_throttle,
                                    period=period, latency=mission.convex_latency,
                                    phases=tuple(phases))  # fmt: skip
            at = next(i for i, t in enumerate(tasks) if t.name == "guidance")
            tasks.insert(at, planner)
    from .fsw.user import apply_entries

    tasks = apply_entries(tasks, s.flight_software, period, source, base)
    try:
        return FlightSoftware(tasks, vehicle, gnc)
    except ValueError as exc:
        raise SpecError(source, "flight_software", [t.name for t in tasks], str(exc)) from None


def prepare(
    scenario: str | Path,
    overrides: dict[str, Any] | None = None,
    spec: ScenarioSpec | None = None,
    vehicle_raw: dict | None = None,
    vehicle_dir: str | Path | None = None,
) -> Prepared:
    """Load a scenario (name in vehicles/ or path) and build its run. ``vehicle_raw`` replaces
    the vehicle spec file by an in-memory mapping (a Monte Carlo draw), validated the same way
    with paths relative to ``vehicle_dir``."""
    path = resolve_spec(scenario, "scenario")
    s = spec or load_scenario(path, overrides)
    base = path.parent
    vehicle = s.vehicle
    vehicle_path = (
        base / vehicle
        if is_file(base / vehicle)
        else (base / f"{vehicle}.toml" if is_file(base / f"{vehicle}.toml") else vehicle)
    )
    if vehicle_raw is not None:
        from .vehicle.layout import build_layout
        from .vehicle.spec import vehicle_spec_from_dict

        vdir = Path(vehicle_dir) if vehicle_dir is not None else base
        vspec = vehicle_spec_from_dict(vehicle_raw, f"{vehicle} (drawn)", vdir)
        layout = build_layout(vspec, f"{vehicle}.toml", vdir)
    else:
        layout = load_vehicle(vehicle_path)
    if s.mounting:
        try:
            layout = with_mounting_errors(
                layout, [(m.target, m.rotation, m.translation) for m in s.mounting]
            )
        except ValueError as exc:
            k = next(
                i
                for i, m in enumerate(s.mounting)
                if m.target not in {p.name for p in layout.engines + layout.fins}
            )
            raise SpecError(
                str(path), f"mounting[{k}].target", s.mounting[k].target, str(exc)
            ) from None
    options = plant_options(s, layout, base, str(path))
    plant = Plant(layout, options)
    i = s.initial
    initial = initial_state(
        options.planet,
        0.0,
        i.latitude,
        i.longitude,
        i.altitude,
        i.velocity_N,
        i.euler,
        i.omega,
        "E" if i.omega_relative_to == "planet" else "I",
    )
    if i.attitude == "launch_frame":  # body axes = guidance frame G (x up, z = -downrange)
        from .gnc import launch_frame

        R_IB = R_IE(options.planet, 0.0) @ launch_frame(i.latitude, i.longitude, s.guidance.azimuth)
        omega = np.asarray(i.omega, float)
        if i.omega_relative_to == "planet":
            omega = omega + R_IB.T @ np.array([0.0, 0.0, options.planet.rate])
        initial = InertialState(initial.r_I, initial.v_I, R_IB, omega)
    end = s.end
    phases = build_phases(
        s, layout, lambda name, field: _table(name, field, layout, base, str(path)), str(path)
    )
    touchdown, site = None, None
    if s.mission is not None:
        m = s.mission
        site = (
            i.latitude if m.target_latitude is None else m.target_latitude,
            i.longitude if m.target_longitude is None else m.target_longitude,
            i.altitude if m.target_altitude is None else m.target_altitude,
        )
        touchdown = Touchdown.build(
            options.planet, *site, layout, list(m.touchdown_points), m.touchdown.model_dump()
        )
        if m.convex_divert and any(ph.guidance == "convex" for ph in phases):
            az = s.guidance.azimuth  # the divert: right of the down-range direction
            d = m.convex_divert
            touchdown = replace(touchdown, target_T=(-d * math.sin(az), d * math.cos(az)))
    try:
        config = RunConfig(
            t_end=end.time,
            dt=s.integrator.dt,
            substeps=s.integrator.substeps,
            controller_dt=s.integrator.controller_dt,
            output_dt=s.integrator.output_dt,
            ground_altitude=end.ground_altitude if end.ground_detection else None,
            events=tuple(
                TimeEvent(e.time, e.action, e.target, e.value, e.continue_run) for e in s.events
            ),
            on_pad=i.on_pad,
            method=s.integrator.method,
            rtol=s.integrator.rtol,
            atol=s.integrator.atol,
            abort=AbortLimits(**s.abort.model_dump()),
            phases=phases,
            touchdown=touchdown,
            ground_slope=(s.mission.ground_slope, s.mission.ground_slope_azimuth)
            if s.mission
            else (0.0, 0.0),
        )
    except ValueError as exc:
        raise SpecError(str(path), "integrator", s.integrator.model_dump(), str(exc)) from None
    _check_event_targets(s, layout, str(path))
    low = initial_feet_height(plant, initial, touchdown, config.ground_slope)
    if low < 0.0:
        raise SpecError(
            str(path), "initial.altitude", i.altitude,
            f"the lowest foot starts {-low:.3g} m below the ground plane (the landing site's, "
            f"sloped {math.degrees(config.ground_slope[0]):g} deg): start higher or level it",
        )  # fmt: skip
    if config.method == "rk4":
        h = config.dt / config.substeps
        check_step(h, fastest_modes(s, layout, options), str(path))
        if plant.passive is not None:
            check_passive_step(config.dt, config.substeps, plant, str(path))
    if config.method == "adaptive" and (s.controller.type != "open_loop" or i.on_pad):
        raise SpecError(
            str(path),
            "integrator.method",
            "adaptive",
            "the adaptive integrator is for runs without a discrete controller "
            "(controller.type = open_loop) that start in flight",
        )
    if config.method == "adaptive":
        limits = s.abort.model_dump(exclude={"after_time"})
        for field, used, what in (
            ("mission", s.mission is not None, "a landing (touchdown, legs' contact)"),
            ("flight_software", bool(s.flight_software), "discrete flight software tasks"),
            ("abort", any(v is not None for v in limits.values()), "abort limits"),
        ):
            if used:
                raise SpecError(
                    str(path), "integrator.method", "adaptive",
                    f"the adaptive integrator cannot serve {what} ({field}): use rk4",
                )  # fmt: skip
    if phases and s.controller.type != "pd":
        raise SpecError(
            str(path), "controller.type", s.controller.type, "mission phases need the pd controller"
        )
    # the flight software's vehicle: the spec's nominal values (no draws, no mounting errors)
    same = vehicle_raw is None and not s.mounting
    nominal = layout if same else load_vehicle(vehicle_path)
    vehicle = VehicleData.build(nominal, options, plant.tables.env, plant.vm if same else None)
    fsw = build_flight_software(s, vehicle, str(path), base, tuple(phases))
    return Prepared(s, path, layout, plant, initial, fsw, config, site)


def fastest_modes(
    s: ScenarioSpec, layout: VehicleLayout, options: PlantOptions
) -> list[tuple[str, complex]]:
    """The modelled linear modes the fixed step must resolve: (what, eigenvalue 1/s) for the
    gimbal and fin servos (PT-2: -zeta wn +- j wn sqrt(1 - zeta^2)), the engine dynamics (poles
    of the thrust transfer function) and the RCS valves (-1 / time constant)."""
    modes = []

    def pt2(what: str, wn: float, zeta: float) -> None:
        root = np.sqrt(complex(zeta * zeta - 1.0))
        for lam in (-zeta * wn + wn * root, -zeta * wn - wn * root):
            modes.append((f"{what} (wn = {wn:g} rad/s, zeta = {zeta:g})", complex(lam)))

    a = s.actuators
    if any(e.gimballed for e in layout.engines):
        pt2("the gimbal servos, actuators.gimbal_wn", a.gimbal_wn, a.gimbal_zeta)
    if layout.fins:
        pt2("the fin servos, actuators.fin_wn", a.fin_wn, a.fin_zeta)
    if layout.engines and s.propulsion.dynamics != "none":
        A = options.engine_dynamics.state_space()[0]
        for pole in np.linalg.eigvals(A) if A.size else ():
            modes.append((f"the engine dynamics, propulsion (pole {pole:.4g} 1/s)", complex(pole)))
    if layout.thrusters and s.rcs.valve_time_constant > 0.0:
        tau = s.rcs.valve_time_constant
        modes.append((f"the RCS valves, rcs.valve_time_constant = {tau:g} s", complex(-1.0 / tau)))
    return modes


def check_step(dt: float, modes: list[tuple[str, complex]], source: str) -> None:
    """Refuse a fixed step at which RK4 is unstable for the fastest modelled mode, naming it
    and the largest stable step."""
    from .integrator import rk4_max_step

    limits = [(rk4_max_step(lam), what) for what, lam in modes]
    if not limits:
        return
    h_max, what = min(limits)
    if dt > h_max:
        raise SpecError(
            source,
            "integrator.dt",
            dt,
            f"step too large for {what}: RK4 is unstable above {h_max:.4g} s; "
            f"use dt <= {h_max:.3g} s",
        )


def fastest_passive_mode(plant: Plant) -> float:
    """The step rule's fastest coupled mode of slosh and bending (rad/s): the highest natural
    frequency over the flight's range of propellant loads (full, and down to the residuals)
    and of axial specific force (up to full thrust on the residual mass)."""
    from .flex import modal_frequencies

    vm, pj = plant.vm, plant.passive
    loads = [[t.initial_mass for t in plant.layout.tanks], list(plant.residual)]
    omega = 0.0
    for masses in loads:
        vm.set_tank_masses(masses)
        accel = float(np.sum(plant.prop.thrust_max)) / vm.centroidal(vm.neutral()).mass
        w = modal_frequencies(vm, pj, np.arange(len(pj.names)), accel)
        omega = max(omega, float(w[-1]) if w.size else 0.0)
    vm.set_tank_masses(loads[0])
    return omega


def check_passive_step(dt: float, substeps: int, plant: Plant, source: str) -> None:
    """Refuse a dynamics step dt / substeps beyond the passive joints' rule (r2m2_pin.flex):
    h omega_max <= MAX_H_OMEGA for the fastest coupled mode of slosh and bending, over the
    flight's range of propellant loads (full, and down to the residuals) and of axial specific
    force (up to full thrust on the residual mass)."""
    from .flex import MAX_H_OMEGA, max_step

    omega = fastest_passive_mode(plant)
    h, h_max = dt / substeps, max_step(omega) if omega > 0.0 else np.inf
    if h > h_max * (1.0 + 1e-9):
        need = int(np.ceil(dt / h_max))
        raise SpecError(
            source, "integrator.substeps", substeps,
            f"the dynamics step dt / substeps = {h:.4g} s is too large for the slosh and "
            f"bending modes: the fastest is {omega / (2 * np.pi):.3g} Hz ({omega:.4g} rad/s) "
            f"and RK4 needs h omega <= {MAX_H_OMEGA:g}; use substeps >= {need} "
            f"(h <= {h_max:.3g} s)",
        )  # fmt: skip


def _check_event_targets(s: ScenarioSpec, layout: VehicleLayout, source: str) -> None:
    pools = {
        "engine_failure": layout.engines,
        "cutoff": layout.engines,
        "tvc_jam": layout.engines,
        "fin_jam": layout.fins,
        "rcs_stuck": layout.thrusters,
        "separate": layout.structures,
    }
    for k, e in enumerate(s.events):
        if e.action == "end" or e.target == "all":
            continue
        names = [p.name for p in pools[e.action]]
        targets = [t.strip() for t in e.target.split(",")] if e.action == "separate" else [e.target]
        for target in targets:
            if target not in names:
                raise SpecError(
                    source,
                    f"events[{k}].target",
                    e.target,
                    f"no such part for {e.action} (have {closest(target, names)})",
                )


def run_scenario(
    scenario: str | Path,
    out: str | Path | None = None,
    overrides: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """Prepare, fly and (if ``out``) save a scenario."""
    prepared = prepare(scenario, overrides)
    result = prepared.run(progress)
    if out is not None:
        opts = prepared.scenario.output
        result.save(out, csv_export=opts.csv, mat_export=opts.mat)
    return result
