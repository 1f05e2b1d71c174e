"""Predicted impact point against the simulated ballistic impact with the same models: a drag
sphere thrown over the rotating WGS-84 Earth (J2/J3 gravity, COESA 1976, drag exactly along the
air-relative velocity). The predictor is a point mass by RK4 at 0.5 s; the simulation is the
full multibody plant at 0.02 s with the ground located to 1e-9 s: they agree to < 1 m
(the issue's requirement) and in fact to centimetres."""

import numpy as np
import pytest

from r2m2_pin.gnc.impact import impact_point
from r2m2_pin.run import prepare


@pytest.mark.parametrize("velocity", [[150.0, 80.0, -20.0], [-60.0, 220.0, -150.0]])
def test_predicted_impact_matches_the_simulated_one(velocity):
    p = prepare(
        "dropped-sphere",
        overrides={"initial.velocity_N": velocity, "initial.altitude": 20000.0},
    )
    result = p.run()
    assert result.status == "impact"
    r_end = result.channels["r_I"][-1]
    hit = impact_point(
        p.vehicle.env, 0.0, p.initial.r_I, p.initial.v_I, 100.0, [0.0], [0.47 * 0.785398], 0.5
    )
    t_i, _, _, r_I, _ = hit
    assert abs(t_i - result.summary["t_final"]) < 1e-3
    assert np.linalg.norm(r_I - r_end) < 1.0
    # a coarse step for guidance stays within centimetres
    coarse = impact_point(
        p.vehicle.env,
        0.0,
        p.initial.r_I,
        p.initial.v_I,
        100.0,
        [0.0],
        [0.47 * 0.785398],
        0.5,
        step=2.0,
    )
    assert np.linalg.norm(coarse[3] - r_end) < 0.2


def test_no_impact_within_the_horizon_is_none():
    p = prepare("dropped-sphere")
    up = p.initial.r_I / np.linalg.norm(p.initial.r_I)
    assert impact_point(p.vehicle.env, 0.0, p.initial.r_I, up * 11200.0, 100.0, [0.0], [0.0], 0.0,
                        t_max=50.0) is None  # fmt: skip
