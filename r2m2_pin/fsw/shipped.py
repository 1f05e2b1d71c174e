"""The shipped flight software as tasks: navigation, guidance, control, allocation.

Each task wraps one part of an :class:`~r2m2_pin.gnc.Gnc` (looked up at every sample, so a
part replaced on the Gnc takes effect) and reads only its declared messages:

======================  ==================================  ======================
task                    inputs                              output
======================  ==================================  ======================
``navigation``          TruthView                           NavState
``guidance``            NavState, VehicleData, DescentPlan  Reference
``control``             NavState, Reference, VehicleData    MomentCommand
``allocation``          NavState, MomentCommand, VehicleData Commands
``open_loop``           VehicleData                         Commands
======================  ==================================  ======================

A task whose inputs are not all published yet (an upstream task's first output still in its
latency) publishes nothing; until the first commands arrive the plant holds idle ones (engines
at zero throttle, no deflection, RCS closed). The navigation task is the "truth" sensor:
perfect navigation (r2m2_pin.navigation) with the scenario's gyro model, constant errors and
rate filter on top, for design work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics import Commands
from ..gnc import Reference
from ..gnc.planner import DescentPlan
from ..navigation import NavState
from .messages import MomentCommand, TruthView
from .vehicle import VehicleData


@dataclass
class _Rate:
    period: float | None = None  # s (None: the run's integrator.controller_dt)
    offset: float = 0.0
    latency: float = 0.0


@dataclass
class NavigationTask(_Rate):
    """Truth-sensor navigation: the perfect state through the scenario's navigation models."""

    gnc: object = None
    name: str = "navigation"
    inputs: tuple = (TruthView,)
    output: type = NavState

    def step(self, t: float, inputs: dict) -> NavState:
        return self.gnc.navigate(t, inputs[TruthView].navigation())


@dataclass
class GuidanceTask(_Rate):
    """The scenario's guidance law (profiles, or a mission's phase laws)."""

    gnc: object = None
    name: str = "guidance"
    inputs: tuple = (NavState, VehicleData, DescentPlan)
    output: type = Reference
    _plan: object = None

    def step(self, t: float, inputs: dict) -> Reference | None:
        if NavState not in inputs:  # nothing navigated yet (a delayed navigation)
            return None
        plan = inputs.get(DescentPlan)
        if plan is not None and plan is not self._plan:  # a new convex plan
            self._plan = plan
            take = getattr(self.gnc.guidance, "take_plan", None)
            if take is not None:
                take(plan)
        return self.gnc.guidance(t, inputs[NavState], inputs[VehicleData])

    def enter_phase(self, phase, t: float, inputs: dict) -> None:
        self.gnc.enter_guidance(phase, t, inputs[NavState], inputs[VehicleData])

    def condition(self, kind: str, t: float, nav, vehicle, phase) -> float:
        return self.gnc.condition(kind, t, nav, vehicle, phase)


@dataclass
class ControlTask(_Rate):
    """PD + dynamic inversion on the guidance reference."""

    gnc: object = None
    name: str = "control"
    inputs: tuple = (NavState, Reference, VehicleData)
    output: type = MomentCommand

    def step(self, t: float, inputs: dict) -> MomentCommand | None:
        if NavState not in inputs or Reference not in inputs:
            return None
        return self.gnc.control(t, inputs[NavState], inputs[Reference], inputs[VehicleData])

    def enter_phase(self, phase, t: float, inputs: dict) -> None:
        self.gnc.enter_control(phase, t)


@dataclass
class AllocationTask(_Rate):
    """TVC, fins and RCS for the moment command."""

    gnc: object = None
    name: str = "allocation"
    inputs: tuple = (NavState, MomentCommand, VehicleData)
    output: type = Commands

    def step(self, t: float, inputs: dict) -> Commands | None:
        if NavState not in inputs or MomentCommand not in inputs:
            return None
        return self.gnc.allocate(t, inputs[NavState], inputs[MomentCommand], inputs[VehicleData])

    def enter_phase(self, phase, t: float, inputs: dict) -> None:
        self.gnc.enter_allocation(phase)


class OpenLoop:
    """Constant commands: throttle per engine (or one for all), zero deflections unless given
    (gimbal and fin angles, rad); ``period`` None takes the run's controller_dt.
    ``OpenLoop(0.5)`` flies half throttle; ``simulate`` takes it as the whole flight software."""

    def __init__(self, throttle: float | list = 1.0, gimbal: list | None = None,
                 fins: list | None = None, period: float | None = None):  # fmt: skip
        self.throttle, self.gimbal, self.fins = throttle, gimbal, fins
        self.period, self.offset, self.latency = period, 0.0, 0.0
        self.name, self.inputs, self.output = "open_loop", (VehicleData,), Commands

    def step(self, t: float, inputs: dict) -> Commands:
        v = inputs[VehicleData]
        return Commands(
            np.broadcast_to(np.asarray(self.throttle, float), (v.ne,)).copy(),
            np.zeros(v.ng) if self.gimbal is None else np.asarray(self.gimbal, float),
            np.zeros(v.nf) if self.fins is None else np.asarray(self.fins, float),
            np.zeros(v.nr, bool),
        )


def gnc_tasks(gnc, period: float) -> list:
    """The shipped chain on a Gnc, every task at ``period`` s, no offset or latency."""
    return [
        NavigationTask(period, gnc=gnc),
        GuidanceTask(period, gnc=gnc),
        ControlTask(period, gnc=gnc),
        AllocationTask(period, gnc=gnc),
    ]
