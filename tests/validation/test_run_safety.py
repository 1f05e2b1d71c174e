"""What keeps a run honest: the RK4 step limit, the sensed acceleration, abort limits, a failure
inside a run as a result, and the divergence diagnosis.

- RK4 step limit: against the closed-form stability interval of classical RK4 on the real axis
  (2.785293563) and the imaginary axis (2 sqrt 2) (Hairer & Wanner, Solving ODEs II, IV.2), to
  the bisection's 1e-6; and against RK4 itself on a PT-2 servo at 2 % either side of the limit.
- Sensed specific force: constant thrust in empty space gives exactly T / m along the axis
  (1e-9 relative: the only error is round-off), free fall in vacuum gives zero (1e-9 g).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import r2m2_pin.run as run_module
from r2m2_pin.dynamics import PlantOptions
from r2m2_pin.environment import EARTH, initial_state
from r2m2_pin.environment.planet import G0
from r2m2_pin.integrator import rk4_amplification, rk4_max_step
from r2m2_pin.simulation import AbortLimits, OpenLoop, RunConfig, simulate

from ..helpers import cylinder_spec, layout_from, space_plant, space_state


def test_rk4_step_limit_matches_the_closed_form_stability_interval():
    assert rk4_max_step(-1.0) == pytest.approx(2.785293563, rel=2e-6)
    assert rk4_max_step(complex(-1e-12, 1.0)) == pytest.approx(2.0 * math.sqrt(2.0), rel=2e-6)
    assert rk4_max_step(-4.0) == pytest.approx(2.785293563 / 4.0, rel=2e-6)
    assert rk4_max_step(complex(0.1, 1.0)) == math.inf  # a growing mode: no stable step
    assert rk4_amplification(0.0) == 1.0


@pytest.mark.parametrize("zeta", [0.3, 0.8, 1.5])
def test_rk4_on_a_servo_decays_below_the_limit_and_grows_above(zeta):
    wn = 40.0
    A = np.array([[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]])
    h_max = min(rk4_max_step(lam) for lam in np.linalg.eigvals(A))

    def amplitude_after(h, steps=3000):
        x = np.array([1.0, 0.0])
        for _ in range(steps):
            k1 = A @ x
            k2 = A @ (x + 0.5 * h * k1)
            k3 = A @ (x + 0.5 * h * k2)
            k4 = A @ (x + h * k3)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return np.abs(x).max()

    assert amplitude_after(0.98 * h_max) < 1.0
    assert amplitude_after(1.02 * h_max) > 1.0


def test_sensed_specific_force_is_thrust_over_mass_in_empty_space():
    plant = space_plant(layout_from(cylinder_spec("uniform", thrust=30000.0)))
    result = simulate(
        plant, space_state(), OpenLoop(1.0), RunConfig(t_end=2.0, dt=0.01, output_dt=0.1)
    )
    assert result.status == "ok", result.message
    f = result["f_sensed_B"]
    expected = result["thrust"][:, 0] / result["mass"]
    np.testing.assert_allclose(f[:, 0], expected, rtol=1e-9)
    assert np.abs(f[:, 1:]).max() < 1e-9 * expected.max()
    np.testing.assert_allclose(result["load_factor"], expected / G0, rtol=1e-9)


def test_sensed_specific_force_is_zero_in_free_fall():
    layout = layout_from(cylinder_spec("uniform", thrust=30000.0))
    plant = run_module.Plant(layout, PlantOptions(planet=EARTH, atmosphere="vacuum"))
    state = initial_state(EARTH, 0.0, 0.3, 0.2, 2.0e5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    result = simulate(plant, state, OpenLoop(0.0), RunConfig(t_end=2.0, dt=0.01, output_dt=0.1))
    assert result.status == "ok", result.message
    assert result["load_factor"].max() < 1e-9


def _sample(**values):
    base = {
        "t": 10.0,
        "attitude_error": np.zeros(3),
        "omega_B": np.zeros(3),
        "load_factor": 1.0,
        "q_dyn": 1.0e4,
        "alpha_tot": 0.01,
    }
    return base | values


def test_abort_limits_name_the_limit_the_value_and_the_time():
    limits = AbortLimits(
        attitude_error=math.radians(10.0),
        angular_rate=math.radians(20.0),
        load_factor=6.0,
        q_alpha=math.radians(2.5e5),
        after_time=5.0,
    )
    assert limits.violated(_sample()) is None
    err = limits.violated(_sample(attitude_error=np.radians([0.0, 12.0, 0.0])))
    assert err.startswith("attitude error 12 deg exceeded the abort limit 10 deg at t = 10 s")
    assert "angular rate 30 deg/s" in limits.violated(_sample(omega_B=np.radians([30.0, 0, 0])))
    assert "load factor 7 g" in limits.violated(_sample(load_factor=7.0))
    assert "q x alpha" in limits.violated(_sample(q_dyn=5.0e4, alpha_tot=math.radians(6.0)))
    # before after_time nothing aborts
    assert limits.violated(_sample(t=1.0, load_factor=70.0)) is None


def test_an_exception_inside_a_run_ends_as_an_error_result():
    plant = space_plant(layout_from(cylinder_spec("uniform", thrust=30000.0)))
    calls = []

    class Failing(OpenLoop):
        def step(self, t, inputs):
            calls.append(t)
            if t > 1.0:
                raise RuntimeError("guidance lost its table")
            return super().step(t, inputs)

    result = simulate(
        plant, space_state(), Failing(1.0), RunConfig(t_end=3.0, dt=0.01, output_dt=0.1)
    )
    assert result.status == "error"
    assert "task 'open_loop' raised RuntimeError: guidance lost its table at t = 1.02 s" in (
        result.message
    )  # the first sample after 1 s on the task's grid, k 0.02 s
    assert result["t"][-1] == pytest.approx(1.02, abs=1e-12)  # the data up to the failure


def test_divergence_names_the_state_that_blew_up(monkeypatch):
    """A gimbal servo far too stiff for the step (the check bypassed): the run stops as
    "diverged" and names a gimbal joint's rate, not the base position that overflowed last."""
    monkeypatch.setattr(run_module, "check_step", lambda *args: None)
    prepared = run_module.prepare(
        "benchmark-ascent", {"actuators.gimbal_wn": 1000.0, "end.time": 5.0, "abort": {}}
    )
    result = prepared.run()
    assert result.status == "diverged", result.message
    assert "likely cause: joint 'main_" in result.message, result.message
    assert "_pitch' rate" in result.message or "_yaw' rate" in result.message


def test_the_step_check_refuses_the_stiff_servo_before_flying():
    with pytest.raises(run_module.SpecError, match=r"integrator\.dt.*gimbal_wn.*unstable"):
        run_module.prepare("benchmark-ascent", {"actuators.gimbal_wn": 1000.0})
    prepared = run_module.prepare("benchmark-ascent", {"end.time": 1.0})
    modes = run_module.fastest_modes(prepared.scenario, prepared.layout, prepared.plant.options)
    h = min(rk4_max_step(lam) for _, lam in modes)
    assert prepared.config.dt < h  # the shipped benchmark sits inside the limit
    assert dataclasses.is_dataclass(prepared.config)
