"""Compiled guidance and control arithmetic against the Python definitions it replaces."""

from __future__ import annotations

import math

import numpy as np
import pytest

from r2m2_pin.gnc import PdInversion, Profile, ProfileGuidance, Reference, attitude_G
from r2m2_pin.gnc.profiles import guidance_attitude


class _Plant:
    ne = 3


def test_profiles_equal_the_tables_definition():
    """Roll, pitch, yaw, the common and per-engine throttles and the pitch-rate feed-forward,
    exactly as Profile.__call__ and the central difference define them (the same operations:
    equal to the last bit), at the ends, on knots, inside and on a repeated time (a step)."""
    pitch = Profile((0.0, 8.0, 12.0, 12.0, 30.0), (1.5, 1.5, 1.4, 1.3, 1.0))
    roll, yaw = Profile((0.0,), (0.0,)), Profile((0.0, 50.0), (0.0, 0.1))
    thr, own = Profile((0.0, 90.0, 110.0), (0.84, 0.84, 0.3)), Profile((5.0, 6.0), (0.2, 0.9))
    g = ProfileGuidance(thr, {2: own}, pitch, yaw, roll)
    for t in (0.0, 0.01, 7.99, 8.0, 10.0, 12.0, 12.03, 29.99, 30.0, 95.0, 200.0):
        ref = g(t, None, _Plant())
        h = 0.05
        rate = (pitch(t + h) - pitch(max(t - h, 0.0))) / (t + h - max(t - h, 0.0))
        assert ref.attitude == (roll(t), pitch(t), yaw(t))
        assert list(ref.rate) == [0.0, -rate, 0.0]
        assert list(ref.throttle) == [thr(t), thr(t), own(t)]
    g.throttle = None  # a change of profile is seen: full throttle without a common one
    assert list(g(95.0, None, _Plant()).throttle) == [1.0, 1.0, own(95.0)]


def test_guidance_attitude_equals_the_frame_product():
    rng = np.random.default_rng(2)
    for _ in range(20):
        R_EG = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R_IB = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        theta = rng.uniform(-4.0, 4.0)
        c, s = math.cos(theta), math.sin(theta)
        R_IE = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        want = R_EG.T @ R_IE.T @ R_IB
        R_GB, euler = np.empty((3, 3)), np.empty(3)
        guidance_attitude(R_EG, theta, R_IB, R_GB, euler)
        np.testing.assert_allclose(R_GB, want, rtol=0, atol=1e-15)
        np.testing.assert_allclose(euler, attitude_G(want), rtol=0, atol=1e-12)


class _Nav:
    omega_B = np.array([0.01, -0.02, 0.005])
    omega_planet_B = np.array([0.0, 0.0, 7.29e-5])
    inertia_C_B = np.diag([1e5, 4e6, 4e6])
    mass = 90000.0


@pytest.mark.parametrize("schedule", [False, True])
def test_pd_law_takes_its_gains_and_inertia_as_defined(schedule):
    """The law with its gain table interpolated and its inertia scaled inside the kernel gives
    the moment of the same law with the gains of PdInversion.gains and the inertia of
    PdInversion.inertia (M = I alpha + w x I w, checked by hand), and follows an override."""
    times = np.array([0.0, 10.0, 20.0])
    kp, kd = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [3.0, 3.0, 3.0]]), np.full((3, 3), 2.0)
    law = PdInversion(np.array([6.25, 9.0, 9.0]), np.array([4.0, 4.8, 4.8]),
                      np.array([2e5, 8e6, 8e6]), np.array([1e5, 3e6, 3e6]), 140000.0, 50000.0,
                      max_rate=10.0, schedule=(times, kp, kd) if schedule else None)  # fmt: skip
    nav = _Nav()
    R_GB = np.eye(3)
    angle = 0.01  # a small error about y: well inside the rate limit
    R_cmd = np.array([[math.cos(angle), 0, math.sin(angle)], [0, 1, 0],
                      [-math.sin(angle), 0, math.cos(angle)]])  # fmt: skip
    ref = Reference(np.ones(1), (0.0, 0.0, 0.0), np.zeros(3), R_GB=R_cmd)
    for t, override in ((15.0, None), (3.0, (np.full(3, 7.0), np.full(3, 3.0)))):
        law.override = override
        M, err = law(t, nav, ref, R_GB)
        gp, gd = law.gains(t)
        inertia = law.inertia(nav.mass)
        e = np.array([0.0, angle, 0.0])
        np.testing.assert_allclose(err, e, atol=1e-15)
        alpha = gd * (gp / gd * e - (nav.omega_B - nav.omega_planet_B))
        w = nav.omega_B
        want = inertia * alpha + np.cross(w, inertia * w)
        np.testing.assert_allclose(M, want, rtol=1e-12)
