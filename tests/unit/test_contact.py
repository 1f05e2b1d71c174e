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


def test_the_compiled_feet_contact_is_the_reference_law():
    """feet_contact (compiled, from q and v alone) against foot_force on the kinematics that
    Pinocchio computes for the same state, and its joint wrench against the world force moved
    into the leg joint's frame (1e-9 relative)."""
    import pinocchio as pin

    from r2m2_pin.api import load_vehicle
    from r2m2_pin.contact import feet_contact, leg_table
    from r2m2_pin.model import VehicleModel

    lay = load_vehicle("ring9_booster")
    vm = VehicleModel(lay)
    model, data = vm.model, vm.data
    rng = np.random.default_rng(5)
    joints = [model.getJointId(f"{g.name}_deploy") for g in lay.legs]
    q_idx = np.array([model.idx_qs[j] for j in joints])
    v_idx = np.array([model.idx_vs[j] for j in joints])
    pin.seed(5)  # a reproducible attitude
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    q[:3] = [6.4e6, 1.0e3, -2.0e3]
    q[q_idx] = rng.uniform(1.5, 2.4, len(joints))
    v = rng.normal(size=model.nv)
    foot_J = np.array([lay.legs[0].length, 0.0, 0.0])
    ql = q.copy()
    ql[:3] = 0.0
    pin.forwardKinematics(model, data, ql, v)
    rate = 7.29e-5
    pos = [data.oMi[j].translation + data.oMi[j].rotation @ foot_J for j in joints]
    n_I = np.array([0.6, 0.0, 0.8])
    o_I = q[:3] + pos[0] + 0.2 * n_I  # the first foot 0.2 m below the plane, others wherever
    anchors = np.zeros((len(joints), 4))
    anchors[0] = [1.0, 0.01, 0.02, 0.0]
    wrench, info = np.zeros((len(joints), 6)), np.zeros((len(joints), 12))
    feet_contact(leg_table(lay.legs), q, v, q_idx, v_idx, o_I, n_I, rate, anchors, wrench, info)
    with pytest.raises(ValueError, match="12 columns"):  # never a write past the buffer
        feet_contact(leg_table(lay.legs), q, v, q_idx, v_idx, o_I, n_I, rate, anchors, wrench,
                     np.zeros((len(joints), 10)))  # fmt: skip
    hit = 0
    for k, j in enumerate(joints):
        M, nu = data.oMi[j], data.v[j]
        v_I = M.rotation @ (nu.linear + np.cross(nu.angular, foot_J))
        r_I = q[:3] + pos[k]
        v_rel = v_I - np.cross([0.0, 0.0, rate], r_I)
        anchor = anchors[k, 1:] if anchors[k, 0] else None
        g = lay.legs[k]
        ref = foot_force(r_I - o_I, v_rel, n_I, anchor, g.stiffness, g.damping, g.stroke,
                         g.friction)  # fmt: skip
        # positions are PCI (6.4e6 m): a height differs by round-off of eps |r| ~ 1.4e-9 m
        assert info[k, 2] == pytest.approx(ref.stroke, rel=1e-9, abs=1e-8)
        # every foot, in contact or not: its signed stroke (minus its height) and its rate
        assert info[k, 10] == pytest.approx(-float(n_I @ (r_I - o_I)), rel=1e-9, abs=1e-8)
        assert info[k, 11] == pytest.approx(-float(n_I @ v_rel), rel=1e-9, abs=1e-9)
        if ref.stroke <= 0.0:
            assert np.all(wrench[k] == 0.0)
            continue
        hit += 1
        assert info[k, 0] == pytest.approx(ref.normal, rel=1e-9)
        np.testing.assert_allclose(info[k, 7:10], ref.friction_I, rtol=1e-9, atol=1e-6)
        f_J = M.rotation.T @ ref.force_I
        np.testing.assert_allclose(wrench[k, :3], f_J, rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(wrench[k, 3:], np.cross(foot_J, f_J), rtol=1e-9, atol=1e-6)
    assert hit >= 1
