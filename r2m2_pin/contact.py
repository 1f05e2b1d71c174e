"""Ground contact of the landing legs' feet: a one-sided shock absorber and Coulomb friction.

Frames: PCI axes; the ground is the plane through the landing site's point ``r_E`` with the
upward unit normal ``n_E`` (PCPF, fixed to the planet: the site's tangent plane, or a sloped
pad), turned into PCI at time t.

Per foot, with p the foot's position relative to the plane point and v its velocity relative to
the ground (inertial velocity minus omega_E x r):

* stroke s = -n . p (compression of the absorber, > 0 in contact), s_dot = -n . v;
* normal force N = max(0, F_s(s) + c s_dot), F_s = k s up to ``stroke``, 100 k beyond it (the
  strut bottoms out): a spring-damper that never pulls;
* friction: an elastic-plastic Coulomb model. The foot's contact point on the plane is tied to
  an anchor fixed to the ground by a tangential spring-damper, k_t = LATERAL k (the leg bends
  sideways far more easily than its strut compresses) and c_t = sqrt(LATERAL) c (the same
  damping ratio as the strut's); its force
  is limited to mu N, and a foot whose spring force would exceed it slides, its anchor
  following (:func:`slide_anchor`, after each accepted step). A foot that sticks is held
  exactly (no creep), a foot on a slope steeper than mu slides.

The absorber acts along the ground normal at the foot (a massless element in series with the
rigid leg), and the foot is a point: its pad radius is drawn, not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .jit import kernel

BOTTOMING = 100.0  # stiffness factor of a strut compressed beyond its stroke
LATERAL = 0.125  # the foot's tangential stiffness as a fraction of the strut's


@dataclass(frozen=True)
class GroundPlane:
    """The ground: point ``r_E`` (m) and upward unit normal ``n_E``, both PCPF; the point's
    geodetic ``altitude`` (m)."""

    r_E: np.ndarray
    n_E: np.ndarray
    altitude: float = 0.0


@dataclass(frozen=True)
class FootForce:
    """One foot's contact: total force and its friction part (N, PCI axes), normal force N
    and friction magnitude (N), stroke (m, > 0 in contact), whether it slides, and the contact
    point on the plane relative to the plane point (m, PCI)."""

    force_I: np.ndarray
    friction_I: np.ndarray
    normal: float
    friction: float
    stroke: float
    sliding: bool
    point_I: np.ndarray


NO_CONTACT = FootForce(np.zeros(3), np.zeros(3), 0.0, 0.0, 0.0, False, np.zeros(3))


@kernel
def absorber_force(s: float, s_dot: float, k: float, c: float, stroke: float) -> float:
    """Normal force (N) of the shock absorber at stroke s (m) and stroke rate s_dot (m/s)."""
    if s <= 0.0:
        return 0.0
    spring = k * s if s <= stroke else k * stroke + BOTTOMING * k * (s - stroke)
    return max(spring + c * s_dot, 0.0)


@kernel
def contact_law(p, u, n, anchored: bool, anchor, k, c, stroke, mu, lateral):
    """The law of one foot in contact (module docstring), on 3-sequences in one frame: ``p``
    foot relative to the plane point (m), ``u`` its velocity relative to the ground (m/s), ``n``
    the upward normal, ``anchor`` the friction anchor relative to the plane point (used if
    ``anchored``). Returns (stroke, normal, friction magnitude, sliding, contact point (3),
    friction force (3)); stroke <= 0: no contact, nothing else computed."""
    nx, ny, nz = n[0], n[1], n[2]
    s = -(p[0] * nx + p[1] * ny + p[2] * nz)
    if s <= 0.0:
        return s, 0.0, 0.0, False, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    vn = u[0] * nx + u[1] * ny + u[2] * nz
    normal = absorber_force(s, -vn, k, c, stroke)
    tx, ty, tz = p[0] + s * nx, p[1] + s * ny, p[2] + s * nz  # contact point on the plane
    ux, uy, uz = u[0] - vn * nx, u[1] - vn * ny, u[2] - vn * nz  # tangential velocity
    kt, ct = lateral * k, math.sqrt(lateral) * c
    fx, fy, fz = -ct * ux, -ct * uy, -ct * uz
    if anchored:
        dx, dy, dz = tx - anchor[0], ty - anchor[1], tz - anchor[2]
        dn = dx * nx + dy * ny + dz * nz  # the anchor lies on the plane: keep d tangential
        fx -= kt * (dx - dn * nx)
        fy -= kt * (dy - dn * ny)
        fz -= kt * (dz - dn * nz)
    f = math.sqrt(fx * fx + fy * fy + fz * fz)
    limit = mu * normal
    sliding = f > limit
    if sliding and f > 0.0:
        scale = limit / f
        fx, fy, fz, f = fx * scale, fy * scale, fz * scale, limit
    return s, normal, f, sliding, (tx, ty, tz), (fx, fy, fz)


def foot_force(p_I, v_I, n_I, anchor_I, k: float, c: float, stroke: float, mu: float,
               lateral: float = LATERAL):  # fmt: skip
    """Contact of one foot (:func:`contact_law`) as a :class:`FootForce`: ``p_I`` foot relative
    to the plane point (m), ``v_I`` velocity relative to the ground (m/s), ``n_I`` the upward
    normal, ``anchor_I`` the friction anchor relative to the plane point or None (the first
    contact step: damping only); ``lateral`` the tangential spring as a fraction of k (the
    damper: sqrt of it, of c)."""
    anchored = anchor_I is not None
    anchor = np.asarray(anchor_I, float) if anchored else np.zeros(3)
    s, normal, f, sliding, point, friction = contact_law(
        np.asarray(p_I, float), np.asarray(v_I, float), np.asarray(n_I, float), anchored,
        anchor, k, c, stroke, mu, lateral,
    )  # fmt: skip
    if s <= 0.0:
        return NO_CONTACT
    fr = np.array(friction)
    n = np.asarray(n_I, float)
    return FootForce(normal * n + fr, fr, normal, f, s, bool(sliding), np.array(point))


def slide_anchor(contact: FootForce, k_t: float, anchor_I):
    """The friction anchor after an accepted step (relative to the plane point, PCI): set at
    the contact point on first contact, moved with a sliding foot so that its spring (k_t, N/m)
    carries the friction limit, dropped when the foot leaves the ground (None)."""
    if contact.stroke <= 0.0:
        return None
    if anchor_I is None:
        return contact.point_I.copy()
    if not contact.sliding:
        return anchor_I
    return contact.point_I + contact.friction_I / k_t


LEG_FIELDS = 17  # hinge_A (3), R_A_L row-major (9), length, stiffness, damping, stroke, friction


def leg_table(legs) -> np.ndarray:
    """(n, LEG_FIELDS) kernel table of the legs (:class:`~r2m2_pin.vehicle.layout.Leg`)."""
    rows = [
        (*g.hinge_A, *np.asarray(g.R_A_L).ravel(), g.length, g.stiffness, g.damping, g.stroke,
         g.friction)
        for g in legs
    ]  # fmt: skip
    return np.array(rows, float).reshape(-1, LEG_FIELDS)


@kernel
def feet_contact(table, q, v, q_idx, v_idx, o_I, n_I, rate, anchors, wrench, info) -> None:
    """Every foot's contact from the configuration and velocity alone (the legs are rigid
    links on their deploy joints), as :func:`foot_force` does it for one foot.

    ``table`` the :func:`leg_table`; ``q``/``v`` Pinocchio's configuration (base position in
    PCI, quaternion x y z w) and velocity (base twist in body axes, joint rates); ``q_idx`` /
    ``v_idx`` each deploy joint's indices; ``o_I``/``n_I`` the ground point and upward normal
    (PCI); ``rate`` the planet's rotation (rad/s, about PCI z); ``anchors`` (n, 4): a flag and
    the friction anchor relative to the ground point (PCI). Out: ``wrench`` (n, 6) force and
    moment on each leg joint in its local frame (Pinocchio's order), ``info`` (n, 12): normal
    force, friction magnitude, stroke (0 off the ground), sliding (0/1), contact point
    relative to the ground point (3, PCI), friction force (3, PCI), then for every foot the
    signed stroke (m, minus its height above the plane) and its rate (m/s, > 0 closing)."""
    if info.shape[0] < table.shape[0] or info.shape[1] < 12 or wrench.shape[0] < table.shape[0]:
        raise ValueError("feet_contact: info needs a row of 12 columns per foot")
    qx, qy, qz, qw = q[3], q[4], q[5], q[6]
    R = np.empty((3, 3))  # R_IB from the unit quaternion
    R[0, 0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    R[0, 1] = 2.0 * (qx * qy - qz * qw)
    R[0, 2] = 2.0 * (qx * qz + qy * qw)
    R[1, 0] = 2.0 * (qx * qy + qz * qw)
    R[1, 1] = 1.0 - 2.0 * (qx * qx + qz * qz)
    R[1, 2] = 2.0 * (qy * qz - qx * qw)
    R[2, 0] = 2.0 * (qx * qz - qy * qw)
    R[2, 1] = 2.0 * (qy * qz + qx * qw)
    R[2, 2] = 1.0 - 2.0 * (qx * qx + qy * qy)
    vx, vy, vz, wx, wy, wz = v[0], v[1], v[2], v[3], v[4], v[5]
    nx, ny, nz = n_I[0], n_I[1], n_I[2]
    for k in range(table.shape[0]):
        row = table[k]
        L, kk, cc, stroke, mu = row[12], row[13], row[14], row[15], row[16]
        th, thd = q[q_idx[k]], v[v_idx[k]]
        ct, st = math.cos(th), math.sin(th)
        fl0, fl1 = L * ct, L * st  # foot in the leg frame L, and its rate
        dl0, dl1 = -L * st * thd, L * ct * thd
        a = np.empty(3)
        da = np.empty(3)
        for i in range(3):  # into A: hinge + R_A_L (.)
            a[i] = row[i] + row[3 + 3 * i] * fl0 + row[4 + 3 * i] * fl1
            da[i] = row[3 + 3 * i] * dl0 + row[4 + 3 * i] * dl1
        ub0 = vx + wy * a[2] - wz * a[1] + da[0]  # foot velocity, body axes
        ub1 = vy + wz * a[0] - wx * a[2] + da[1]
        ub2 = vz + wx * a[1] - wy * a[0] + da[2]
        r = np.empty(3)
        u = np.empty(3)
        for i in range(3):
            r[i] = q[i] + R[i, 0] * a[0] + R[i, 1] * a[1] + R[i, 2] * a[2]
            u[i] = R[i, 0] * ub0 + R[i, 1] * ub1 + R[i, 2] * ub2
        u[0] += rate * r[1]  # relative to the ground: minus omega x r
        u[1] -= rate * r[0]
        for i in range(3):
            r[i] -= o_I[i]  # now relative to the plane point
        for i in range(6):
            wrench[k, i] = 0.0
        for i in range(10):
            info[k, i] = 0.0
        info[k, 10] = -(r[0] * nx + r[1] * ny + r[2] * nz)  # stroke, < 0: the foot's height
        info[k, 11] = -(u[0] * nx + u[1] * ny + u[2] * nz)  # its rate (> 0 closing)
        s, normal, f, sliding, point, fr = contact_law(
            r, u, n_I, anchors[k, 0] != 0.0, anchors[k, 1:], kk, cc, stroke, mu, LATERAL
        )
        if s <= 0.0:
            continue
        fx, fy, fz = fr
        Fx, Fy, Fz = normal * nx + fx, normal * ny + fy, normal * nz + fz
        # into the joint frame J: R_IJ = R_IB R_A_L Rz(theta)
        b0 = R[0, 0] * Fx + R[1, 0] * Fy + R[2, 0] * Fz  # R_IB^T F
        b1 = R[0, 1] * Fx + R[1, 1] * Fy + R[2, 1] * Fz
        b2 = R[0, 2] * Fx + R[1, 2] * Fy + R[2, 2] * Fz
        l0 = row[3] * b0 + row[6] * b1 + row[9] * b2  # R_A_L^T
        l1 = row[4] * b0 + row[7] * b1 + row[10] * b2
        l2 = row[5] * b0 + row[8] * b1 + row[11] * b2
        j0, j1 = ct * l0 + st * l1, -st * l0 + ct * l1  # Rz(theta)^T
        wrench[k, 0], wrench[k, 1], wrench[k, 2] = j0, j1, l2
        wrench[k, 3], wrench[k, 4], wrench[k, 5] = 0.0, -L * l2, L * j1  # (L, 0, 0) x f
        info[k, 0], info[k, 1], info[k, 2] = normal, f, s
        info[k, 3] = 1.0 if sliding else 0.0
        info[k, 4], info[k, 5], info[k, 6] = point
        info[k, 7], info[k, 8], info[k, 9] = fx, fy, fz
