"""Mission phases as data: an ordered list, each with an entry condition and what it sets.

A phase begins when its condition is met, in order: a time (flight or since the previous phase
began; hit exactly by shortening the step), an event of the run (lift-off, separation,
depletion), or a state crossing. State crossings are event functions of the state like the
tank depletion and the ground: :func:`condition_value` is positive before the crossing and
reaches zero at it, and the simulation locates the root to 1e-9 s. The quantities that come
from a guidance law (ignition margin, impact error, attitude error) are asked of the
controller, evaluated at the trial state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SpecError, closest
from .propulsion import usable_propellant

TIME_CONDITIONS = ("time", "elapsed")
EVENT_NAMES = {
    "liftoff": "liftoff", "separation": "separate", "depletion": "depletion",
    "touchdown": "touchdown",
}  # fmt: skip
GUIDANCE_CONDITIONS = (
    "ignition_margin_below",
    "time_to_ignition_below",
    "impact_error_below",
    "attitude_error_below",
    "height_below",
    "convex_ignition_below",
)


@dataclass(frozen=True)
class Phase:
    """A validated phase (see :class:`~r2m2_pin.scenario.PhaseSpec`); ``condition`` is (kind,
    value) or None for the first phase, ``engines`` names or None for all, ``aero`` the table
    (an AeroDatabase) or None to keep the current one."""

    name: str
    condition: tuple | None
    guidance: str
    engines: tuple[str, ...] | None = None
    throttle: float | None = None
    kp: tuple | None = None
    kd: tuple | None = None
    rcs: bool = True
    fins: str | None = None
    aero: object | None = None
    aero_name: str | None = None
    separate: str | None = None
    slew_acceleration: float | None = None
    legs: str | None = None

    @property
    def kind(self) -> str | None:
        return self.condition[0] if self.condition else None

    def describe(self) -> str:
        """Why the phase began, for the summary: e.g. "altitude_below = 5000"."""
        if self.condition is None:
            return "start"
        kind, value = self.condition
        return f"{kind} = {value:g}" if isinstance(value, float) else f"{kind} = {value}"


def build_phases(scenario, layout, load_table, source: str) -> tuple[Phase, ...]:
    """Phases of a scenario, checked against its vehicle: engine names, tables, separable
    structures (the structures left after each separation), order of times.
    ``load_table(name, field)`` returns an AeroDatabase or raises SpecError."""
    phases = []
    structures = {s.name for s in layout.structures}
    engines = {e.name: e.stage for e in layout.engines}
    names = set()
    last_time: tuple[str, float] | None = None  # (name, s) of the latest time = ... so far
    for k, p in enumerate(scenario.phases):
        where = f"phases[{k}]"
        if p.name in names:
            raise SpecError(source, f"{where}.name", p.name, "phase names must be unique")
        names.add(p.name)
        condition = None
        if p.when is None and k > 0:
            raise SpecError(source, f"{where}.when", None, "every phase after the first needs one")
        if p.when is not None:
            if k == 0:
                raise SpecError(
                    source,
                    f"{where}.when",
                    p.when.model_dump(exclude_none=True),
                    "the first phase begins at the start of the run: give it no condition",
                )
            try:
                condition = p.when.condition()
            except ValueError as exc:
                raise SpecError(
                    source, f"{where}.when", p.when.model_dump(exclude_none=True), str(exc)
                ) from None
            if condition[0] == "time":
                if last_time is not None and condition[1] <= last_time[1]:
                    raise SpecError(
                        source, f"{where}.when.time", condition[1],
                        f"phases begin in order: not after phase {last_time[0]!r} "
                        f"(time = {last_time[1]:g} s)",
                    )  # fmt: skip
                last_time = (p.name, condition[1])
            if condition[0] == "convex_ignition_below" and p.guidance != "convex":
                raise SpecError(
                    source, f"{where}.when.convex_ignition_below", condition[1],
                    f"the convex planner predicts the ignition of a convex burn: this phase "
                    f"flies guidance {p.guidance!r}",
                )  # fmt: skip
        if p.separate is not None:
            dropped = {s.strip() for s in p.separate.split(",")}
            unknown = sorted(dropped - structures)
            if unknown:
                raise SpecError(
                    source,
                    f"{where}.separate",
                    p.separate,
                    f"no such structure (have {closest(unknown[0], sorted(structures))})",
                )
            structures -= dropped
            if not structures:
                raise SpecError(source, f"{where}.separate", p.separate, "would leave no vehicle")
        chosen = None
        if p.engines != "all":
            for name in p.engines:
                if name not in engines:
                    raise SpecError(
                        source,
                        f"{where}.engines",
                        name,
                        f"no such engine (have {closest(name, sorted(engines))})",
                    )
            chosen = tuple(p.engines)
        aero = load_table(p.aero_table, f"{where}.aero_table") if p.aero_table else None
        phases.append(
            Phase(
                p.name, condition, p.guidance, chosen, p.throttle,
                tuple(p.kp) if p.kp else None, tuple(p.kd) if p.kd else None,
                p.rcs, p.fins, aero, p.aero_table, p.separate, p.slew_acceleration, p.legs,
            )
        )  # fmt: skip
    return tuple(phases)


def condition_value(phase: Phase, nav, x_tanks, fsw, t: float) -> float:
    """Event function of a state condition: > 0 before it is met, <= 0 once it is (nav the
    truth sensor's state at the trial state, judged as the flight software ``fsw`` navigates
    it; x_tanks the tank masses)."""
    kind, value = phase.condition
    nav = fsw.sensed(nav)  # conditions are judged on the navigated state
    v_rel = nav.v_rel_N
    if kind == "altitude_below":
        return nav.alt - value
    if kind == "altitude_above":
        return value - nav.alt
    if kind in ("speed_below", "speed_above"):
        speed = math.sqrt(float(v_rel @ v_rel))
        return speed - value if kind == "speed_below" else value - speed
    if kind == "vertical_speed_below":
        return -float(v_rel[2]) - value
    if kind == "vertical_speed_above":
        return value + float(v_rel[2])
    if kind == "q_dyn_below":
        return nav.q_dyn - value
    if kind == "q_dyn_above":
        return value - nav.q_dyn
    if kind == "mach_below":
        return nav.mach - value
    if kind == "propellant_below":
        return float(np.sum(x_tanks)) - value
    if kind == "usable_propellant_below":
        vehicle = fsw.vehicle
        return usable_propellant(x_tanks, vehicle.residual, vehicle.feed) - value
    if kind in GUIDANCE_CONDITIONS:
        return fsw.condition(kind, t, nav, phase) - value
    raise ValueError(f"unknown phase condition {kind!r}")


def is_state_condition(phase: Phase | None) -> bool:
    return phase is not None and phase.kind not in (None, "event") + TIME_CONDITIONS


def condition_time(phase: Phase | None, t_previous_start: float) -> float:
    """Flight time at which a time condition is met (inf for other kinds)."""
    if phase is None or phase.kind not in TIME_CONDITIONS:
        return math.inf
    value = phase.condition[1]
    return value if phase.kind == "time" else t_previous_start + value
