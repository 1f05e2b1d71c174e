"""A separation that continues the run hands the remaining stage its state: tank loads, the
engines' response states (burning engines go on without a new transient), the RCS valves,
and its actual mass in the event record."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin.dynamics import Failures
from r2m2_pin.navigation import navigation
from r2m2_pin.recording import Recorder
from r2m2_pin.run import prepare
from r2m2_pin.simulation import TimeEvent, _apply_time_event, _Run, initial_configuration


def test_separation_carries_the_state_and_reports_the_mass_left():
    p = prepare("booster-return")
    plant = p.plant
    q, v, x = initial_configuration(plant, p.initial)
    lay = plant.state_layout
    x[lay.tanks] *= 0.3  # part of the ascent's propellant burnt
    x[lay.engine] = np.arange(1.0, lay.n_engine_states + 1.0)  # distinct response states
    run = _Run(plant, q, v, x.copy(), Failures(np.ones(plant.ne), np.ones(plant.ne, bool),
                                               np.zeros(plant.nr, bool)), held=False,
               config=p.config, fsw=p.fsw, recorder=Recorder())  # fmt: skip
    run.cmd = p.gnc(0.0, navigation(plant, 0.0, q, v, x), p.vehicle)
    run.cmd.throttle[:] = np.linspace(0.3, 0.9, plant.ne)  # distinct per engine
    plant.vm.set_tank_masses(x[lay.tanks])
    before = plant.vm.centroidal(plant.q_local).mass
    (upper,) = [s for s in p.layout.structures if s.name == "upper"]  # no tanks on it
    dropped = upper.mass
    out = _apply_time_event(run, TimeEvent(67.0, "separate", "upper", 0.0, True))
    assert out["remaining_mass"] == pytest.approx(before - dropped, rel=1e-12)
    new = run.plant
    assert new is not plant
    np.testing.assert_array_equal(run.x[new.state_layout.tanks], x[lay.tanks])
    names = [e.name for e in plant.layout.engines]
    per = lay.n_engine_states // plant.ne
    for k, e in enumerate(new.layout.engines):
        j = names.index(e.name)
        np.testing.assert_array_equal(
            run.x[new.state_layout.engine][k * per : (k + 1) * per],
            x[lay.engine][j * per : (j + 1) * per],
        )
    # the flight software's nominal vehicle follows, and the engines keep their commands
    assert [s.name for s in run.fsw.vehicle.layout.structures] == [
        s.name for s in new.layout.structures
    ]
    throttle = np.linspace(0.3, 0.9, plant.ne)
    for k, e in enumerate(new.layout.engines):
        assert run.cmd.throttle[k] == throttle[names.index(e.name)]
