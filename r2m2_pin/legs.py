"""Landing legs on the multibody model: driven deployment joints and foot contact forces.

Each leg is a URDF link on a revolute joint ``<leg>_deploy`` (:mod:`r2m2_pin.vehicle.urdf`),
so stowed or deployed it carries its mass and inertia where it is. The deployment is a driven
joint like the fins': from the command time t0 its angle follows the smooth profile
a(tau) = a_s + (a_d - a_s) (1 - cos(pi tau / T)) / 2 over the deploy time T (zero rate at both
ends), tracked by a stiff critically damped servo (natural frequency ``SERVO_WN``) so the
integrated angle cannot drift from it.

The feet's ground forces (:mod:`r2m2_pin.contact`) enter Pinocchio as ``fext`` of each leg's
joint, in its local frame, at the foot (length, 0, 0). Pinocchio's world is PCI-parallel with the
base at the origin: a foot's PCI position is the base position plus its world position.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .contact import (
    BOTTOMING,
    LATERAL,
    NO_CONTACT,
    FootForce,
    GroundPlane,
    feet_contact,
    leg_table,
    slide_anchor,
)  # fmt: skip
from .environment.frames import R_IE

SERVO_WN = 20.0  # rad/s, deployment servo (critically damped)
STEP_RATE = 2.5  # |lambda| h of the stiffest contact mode per RK4 substep: RK4 is stable to
# 2.785 on the real axis (|R(-2.5)| = 0.65), where the fast, overdamped contact modes lie
BOTTOMED_STEP_RATE = 0.25  # |lambda| h while a strut may bottom: the short, hard pulse of a
# bottomed strut (BOTTOMING times stiffer) resolved, its peak force sampled within 1 %
CONTACT_RANGE = 200.0  # m: feet further than this above the ground are not checked


class LegSystem:
    """The legs of one plant: joint indices, deployment state, ground and friction anchors.

    ``deploy_at`` the deployment command time (s, None: stowed); ``ground`` the
    :class:`~r2m2_pin.contact.GroundPlane` (None: no contact); ``anchors_E`` each foot's
    friction anchor relative to the ground point, PCPF axes (None when not in contact);
    ``last`` each foot's :class:`~r2m2_pin.contact.FootForce` of the latest evaluation."""

    def __init__(self, layout, model, planet):
        self.legs = layout.legs
        self.planet = planet
        self.joints = [model.getJointId(f"{g.name}_deploy") for g in self.legs]
        self.q_idx = np.array([model.idx_qs[j] for j in self.joints], int)
        self.v_idx = np.array([model.idx_vs[j] for j in self.joints], int)
        self.foot_J = [g.foot_J for g in self.legs]
        self.deploy_at: float | None = None
        self.ground: GroundPlane | None = None
        self.anchors_E: list = [None] * len(self.legs)
        self.reach = max(g.length for g in self.legs) + 50.0
        self._zero = pin.Force.Zero()
        self._loaded = False  # fext of the leg joints set since the last far-from-ground call
        n = len(self.legs)
        self.table = leg_table(self.legs)
        self._anchors = np.zeros((n, 4))
        self._wrench = np.zeros((n, 6))
        self._info = np.zeros((n, 12))
        self._last: list | None = [NO_CONTACT] * n
        self.ground_normal = np.zeros(3)
        self.contact_on = True  # off while the first contact is located (contact-free state)

    # ------------------------------------------------------------------ deployment
    def reference(self, k: int, t: float) -> tuple[float, float, float]:
        """(angle rad, rate rad/s, acceleration rad/s^2) of leg k's deployment at time t."""
        g = self.legs[k]
        if self.deploy_at is None or t <= self.deploy_at:
            return g.stowed_angle, 0.0, 0.0
        tau, T = t - self.deploy_at, g.deploy_time
        if tau >= T:
            return g.deployed_angle, 0.0, 0.0
        d = g.deployed_angle - g.stowed_angle
        w = math.pi / T
        return (
            g.stowed_angle + 0.5 * d * (1.0 - math.cos(w * tau)),
            0.5 * d * w * math.sin(w * tau),
            0.5 * d * w * w * math.cos(w * tau),
        )

    def set_accelerations(self, t: float, q, v, a) -> None:
        """Joint accelerations of the deployment servos into ``a`` (nv,); stowed legs (never
        commanded) rest exactly at their stowed angle: zero, nothing computed."""
        if self.deploy_at is None:  # the entries stay zero: nothing else writes them
            return
        wn = SERVO_WN
        for k, (iq, iv) in enumerate(zip(self.q_idx, self.v_idx)):
            ang, rate, acc = self.reference(k, t)
            a[iv] = acc + wn * wn * (ang - q[iq]) + 2.0 * wn * (rate - v[iv])

    def idle(self, altitude: float, margin: float = 0.0) -> bool:
        """Whether the legs add nothing to an evaluation with the CoM at ``altitude`` (m) or
        anywhere within ``margin`` (m) below it: stowed (no deployment commanded), no contact
        force set, and above the height where :meth:`apply` looks for the ground."""
        if self.deploy_at is not None or self._loaded:
            return False
        return self.ground is None or (
            altitude - margin - self.ground.altitude > self.reach + CONTACT_RANGE
        )

    # ------------------------------------------------------------------ contact
    def plane_I(self, t: float):
        """(ground point m, upward normal) in PCI at time t."""
        R = R_IE(self.planet, t)
        n = R @ self.ground.n_E
        self.ground_normal = n
        return R @ self.ground.r_E, n

    def foot_positions(self, data) -> list:
        """Foot positions (world axes, relative to the base origin) from ``data``'s kinematics."""
        out = []
        for j, f in zip(self.joints, self.foot_J):
            M = data.oMi[j]
            out.append(M.translation + M.rotation @ f)
        return out

    def heights(self, t: float, q, data) -> list[float]:
        """Each foot's height above the ground plane (m), kinematics in ``data`` at q."""
        o, n = self.plane_I(t)
        base = n @ (q[:3] - o)
        return [float(base + n @ p) for p in self.foot_positions(data)]

    def apply(self, t: float, q, v, fext, altitude: float) -> None:
        """Set each leg joint's ``fext`` from its foot's contact at (q, v) (compiled:
        :func:`~r2m2_pin.contact.feet_contact`); ``altitude`` (m) the CoM's geodetic altitude
        (nothing is computed higher than the legs' reach plus CONTACT_RANGE above the ground)."""
        far = self.ground is None or altitude - self.ground.altitude > self.reach + CONTACT_RANGE
        if far or not self.contact_on:
            if self._loaded:
                for j in self.joints:
                    fext[j] = self._zero
                self._info[:] = 0.0
                self._last = None
                self._loaded = False
            return
        o, n = self.plane_I(t)
        anchors = self._anchors
        R = None
        for k, a in enumerate(self.anchors_E):
            if a is None:
                anchors[k, 0] = 0.0
            else:
                R = R_IE(self.planet, t) if R is None else R
                anchors[k, 0] = 1.0
                anchors[k, 1:] = R @ a
        feet_contact(self.table, q, v, self.q_idx, self.v_idx, o, n, self.planet.rate,
                     anchors, self._wrench, self._info)  # fmt: skip
        info = self._info
        for k, j in enumerate(self.joints):
            fext[j] = pin.Force(self._wrench[k]) if info[k, 2] > 0.0 else self._zero
        self._last = None
        self._loaded = True

    @property
    def last(self) -> list[FootForce]:
        """Each foot's contact of the latest :meth:`apply`."""
        if self._last is None:
            out = []
            for row in self._info:
                if row[2] <= 0.0:
                    out.append(NO_CONTACT)
                    continue
                n = self.ground_normal
                fr = row[7:10].copy()
                out.append(FootForce(row[0] * n + fr, fr, float(row[0]), float(row[1]),
                                     float(row[2]), bool(row[3]), row[4:7].copy()))  # fmt: skip
            self._last = out
        return self._last

    def commit(self, t: float) -> None:
        """After an accepted step: move the friction anchors (from the latest evaluation, which
        the caller makes at the step's end state)."""
        R = R_IE(self.planet, t)
        for k, c in enumerate(self.last):
            anchor = R @ self.anchors_E[k] if self.anchors_E[k] is not None else None
            new = slide_anchor(c, LATERAL * self.legs[k].stiffness, anchor)
            self.anchors_E[k] = None if new is None else R.T @ new

    def absorbable_energy(self, speed: float) -> float:
        """Energy (J) the struts take up within 1.5 times their stroke s at a closing ``speed``
        (m/s): per strut the spring k s^2 / 2 over its stroke, then bottomed (BOTTOMING k)
        over half a stroke more, 13.5 k s^2 in all, and the damper c speed 1.5 s (its force
        at the first contact, an upper bound). A first contact beyond it is a crash, not a
        landing (the ground is the pad's plane everywhere, so a fall far from it meets it too)."""
        extra = 0.5
        total = 0.0
        for g in self.legs:
            s = g.stroke
            spring = 0.5 * g.stiffness * s * s * (1.0 + 2.0 * extra) + (
                0.5 * BOTTOMING * g.stiffness * (extra * s) ** 2
            )
            total += spring + g.damping * speed * (1.0 + extra) * s
        return total

    def peak_normal(self, peak: np.ndarray) -> None:
        """``peak`` (n,) raised to each foot's normal force (N) of the latest evaluation."""
        np.maximum(peak, self._info[:, 0], out=peak)

    def may_bottom(self, h: float) -> bool:
        """Whether a strut may pass its stroke within ``h`` seconds of the latest evaluation:
        some foot's signed stroke plus its closing rate times 2 h (a margin for the rate's
        growth over the step) reaches its stroke."""
        info = self._info
        for k, g in enumerate(self.legs):
            if info[k, 10] + 2.0 * h * max(info[k, 11], 0.0) >= g.stroke:
                return True
        return False

    def in_contact(self) -> bool:
        return any(c.stroke > 0.0 for c in self.last)


def deployed_feet_A(layout) -> np.ndarray:
    """(n, 3) positions of the feet with every leg deployed, assembly frame (m)."""
    feet = []
    for g in layout.legs:
        a = g.deployed_angle
        foot_L = np.array([g.length * math.cos(a), g.length * math.sin(a), 0.0])
        feet.append(g.hinge_A + g.R_A_L @ foot_L)
    return np.array(feet).reshape(-1, 3)


def stability_angle(plant) -> float:
    """Static stability angle (rad) of the vehicle on its deployed legs: the tilt at which the
    CoM passes over the nearest edge of the feet's support polygon, atan(d / h) with d the
    CoM's distance to that edge across the body axis and h its height above the feet."""
    feet = deployed_feet_A(plant.layout)
    com = plant.vm.centroidal(plant.q_local).com_A
    yz = feet[:, 1:] - com[1:]
    if len(yz) < 3:
        return 0.0
    ring = yz[np.argsort(np.arctan2(yz[:, 1], yz[:, 0]))]
    d = math.inf
    for k in range(len(ring)):
        p0, p1 = ring[k], ring[(k + 1) % len(ring)]
        e = p1 - p0
        normal = np.array([e[1], -e[0]]) / max(float(np.linalg.norm(e)), 1e-12)
        d = min(d, abs(float(normal @ p0)))
    return math.atan2(d, float(com[0] - feet[:, 0].min()))


def contact_substeps(plant, dt: float) -> tuple[int, int]:
    """RK4 substeps per step of ``dt`` (s) for the vehicle standing on its feet, with the
    struts within their stroke and with every strut bottomed (its stiffness BOTTOMING k): the
    stiffest mode of the rigid vehicle on its struts (vertical n k / M, lateral n k_t / M, roll
    about its axis n k_t r^2 / I_xx on the feet's tangential springs, rocking
    (n k r^2 / 2 + n k_t h^2) / I_yy; r the feet's distance from the axis, h their depth below
    the CoM, k_t = LATERAL k), and the dampers' rates likewise (c_t = sqrt(LATERAL) c), held
    to |lambda| h <= STEP_RATE within the stroke (stability: the contact modes are fast and
    overdamped) and to BOTTOMED_STEP_RATE bottomed (accuracy: a lightly damped, hard pulse).
    Returns (substeps within the stroke, substeps while a strut may bottom)."""
    lay = plant.layout
    c = plant.vm.centroidal(plant.q_local)
    m = c.mass
    inertia = np.diag(c.inertia_G_A)
    n = len(lay.legs)
    k0 = sum(g.stiffness for g in lay.legs) / n
    d = sum(g.damping for g in lay.legs) / n
    feet = deployed_feet_A(lay) - c.com_A
    r2 = float(np.mean(feet[:, 1] ** 2 + feet[:, 2] ** 2))
    h2 = float(np.mean(feet[:, 0] ** 2))
    kt, ct = LATERAL * k0, math.sqrt(LATERAL) * d
    rock = min(inertia[1], inertia[2])
    counts = []
    for k, limit in ((k0, STEP_RATE), (BOTTOMING * k0, BOTTOMED_STEP_RATE)):  # k_t stays
        stiff = (n * k / m, n * kt * r2 / inertia[0], (n * k * r2 / 2 + n * kt * h2) / rock)
        damp = (n * d / m, n * ct * r2 / inertia[0], (n * d * r2 / 2 + n * ct * h2) / rock)
        rate = max(max(math.sqrt(s) for s in stiff), max(damp))
        counts.append(max(1, math.ceil(rate * dt / limit)))
    return counts[0], counts[1]
