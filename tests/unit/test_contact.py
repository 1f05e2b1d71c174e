"""The foot contact law: a shock absorber that never pulls, bottoming beyond its stroke, and
elastic-plastic Coulomb friction that holds a sticking foot and lets a sliding one go."""

import numpy as np
import pytest

from r2m2_pin.contact import BOTTOMING, LATERAL, absorber_force, foot_force, slide_anchor

K, C, STROKE, MU = 4.0e5, 5.0e4, 0.5, 0.6
KT = LATERAL * K  # the foot's tangential spring
UP = np.array([0.0, 0.0, 1.0])


def test_the_absorber_pushes_and_never_pulls():
    assert absorber_force(-0.1, 5.0, K, C, STROKE) == 0.0  # off the ground
    assert absorber_force(0.2, 0.3, K, C, STROKE) == pytest.approx(K * 0.2 + C * 0.3)
    assert absorber_force(0.01, -2.0, K, C, STROKE) == 0.0  # rebounding fast: no pull
    bottomed = absorber_force(0.6, 0.0, K, C, STROKE)
    assert bottomed == pytest.approx(K * STROKE + BOTTOMING * K * 0.1)


def test_normal_force_along_the_ground_normal():
    c = foot_force(np.array([0.0, 0.0, -0.1]), np.array([0.0, 0.0, -1.0]), UP, None,
                   K, C, STROKE, MU)  # fmt: skip
    assert c.stroke == pytest.approx(0.1) and c.normal == pytest.approx(K * 0.1 + C * 1.0)
    np.testing.assert_allclose(c.force_I, [0.0, 0.0, c.normal])
    np.testing.assert_allclose(c.point_I, [0.0, 0.0, 0.0], atol=1e-15)
    above = foot_force(np.array([0.0, 0.0, 0.1]), np.zeros(3), UP, None, K, C, STROKE, MU)
    assert above.stroke == 0.0 and np.all(above.force_I == 0.0)


def test_a_sticking_foot_is_held_by_its_anchor_spring():
    """Displaced 1 cm from its anchor with N = 40 kN: the spring's 500 N < mu N, no sliding;
    the anchor stays where it is."""
    anchor = np.array([0.0, 0.0, 0.0])
    c = foot_force(np.array([0.01, 0.0, -0.1]), np.zeros(3), UP, anchor, K, C, STROKE, MU)
    np.testing.assert_allclose(c.friction_I, [-KT * 0.01, 0.0, 0.0])
    assert not c.sliding
    assert slide_anchor(c, KT, anchor) is anchor


def test_a_sliding_foot_carries_mu_n_and_drags_its_anchor():
    """Displaced 1 m (50 kN of spring force against mu N = 24 kN): the friction is mu N
    opposite the displacement and the anchor moves to where the spring carries mu N."""
    anchor = np.array([0.0, 0.0, 0.0])
    c = foot_force(np.array([1.0, 0.0, -0.1]), np.zeros(3), UP, anchor, K, C, STROKE, MU)
    assert c.sliding and c.friction == pytest.approx(MU * c.normal)
    np.testing.assert_allclose(c.friction_I, [-MU * c.normal, 0.0, 0.0])
    new = slide_anchor(c, KT, anchor)
    np.testing.assert_allclose(-KT * (c.point_I - new), c.friction_I)
    first = foot_force(np.array([0.2, 0.0, -0.1]), np.array([1.0, 0, 0]), UP, None, K, C,
                       STROKE, MU)  # fmt: skip
    np.testing.assert_allclose(slide_anchor(first, KT, None), first.point_I)  # set on contact
    off = foot_force(np.array([0.0, 0.0, 0.2]), np.zeros(3), UP, anchor, K, C, STROKE, MU)
    assert slide_anchor(off, KT, anchor) is None  # dropped once the foot lifts off
