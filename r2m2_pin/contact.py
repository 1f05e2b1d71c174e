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


def absorber_force(s: float, s_dot: float, k: float, c: float, stroke: float) -> float:
    """Normal force (N) of the shock absorber at stroke s (m) and stroke rate s_dot (m/s)."""
    if s <= 0.0:
        return 0.0
    spring = k * s if s <= stroke else k * stroke + BOTTOMING * k * (s - stroke)
    return max(spring + c * s_dot, 0.0)


def foot_force(p_I, v_I, n_I, anchor_I, k: float, c: float, stroke: float, mu: float,
               lateral: float = LATERAL):  # fmt: skip
    """Contact of one foot (module docstring): ``p_I`` foot relative to the plane point (m),
    ``v_I`` velocity relative to the ground (m/s), ``n_I`` the upward normal, ``anchor_I`` the
    friction anchor relative to the plane point or None (the first contact step: damping only);
    ``lateral`` the tangential spring as a fraction of k (the damper: sqrt of it, of c)."""
    px, py, pz = p_I
    nx, ny, nz = n_I
    s = -(px * nx + py * ny + pz * nz)
    if s <= 0.0:
        return NO_CONTACT
    vx, vy, vz = v_I
    vn = vx * nx + vy * ny + vz * nz
    normal = absorber_force(s, -vn, k, c, stroke)
    # contact point on the plane and tangential velocity
    tx, ty, tz = px + s * nx, py + s * ny, pz + s * nz
    ux, uy, uz = vx - vn * nx, vy - vn * ny, vz - vn * nz
    kt, ct = lateral * k, math.sqrt(lateral) * c
    fx, fy, fz = -ct * ux, -ct * uy, -ct * uz
    if anchor_I is not None:
        ax, ay, az = anchor_I
        dx, dy, dz = tx - ax, ty - ay, tz - az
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
    force = np.array((normal * nx + fx, normal * ny + fy, normal * nz + fz))
    return FootForce(force, np.array((fx, fy, fz)), normal, f, s, sliding, np.array((tx, ty, tz)))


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
