"""Gimbal and fin actuators: second-order (PT-2) servo with rate and angle limits, and jams
(paper sections 2.6.1, 2.6.3).

Joints are driven kinematically: the actuator model gives each joint's acceleration, written as
a rate loop so that the rate limit is exact and not stiff,
    rate_cmd = clip(wn / (2 zeta) (clip(theta_cmd, +-theta_max) - theta), +-rate_max),
    a = 2 zeta wn (rate_cmd - theta_dot),
which is exactly a = wn^2 (theta_cmd - theta) - 2 zeta wn theta_dot while the rate is not
limited. This module holds the parameters and the law (:func:`servo_accelerations`, a compiled
kernel the plant's right-hand side calls). The angle limit acts on the
command; with zeta >= 0.7 the step overshoot stays below 5 % of the step. The multibody
dynamics then solve for the base: the vehicle feels the moving masses ("tail wags dog") and the
hinge torque each actuator needs is an output. A jammed joint has its rate set to zero at the
jam time and zero acceleration afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import kernel


@dataclass(frozen=True)
class ServoParams:
    """PT-2 servo: natural frequency ``wn`` rad/s and damping ratio ``zeta``."""

    wn: float = 40.0
    zeta: float = 0.8

    def __post_init__(self):
        if self.wn <= 0.0 or self.zeta <= 0.0:
            raise ValueError(f"servo wn and zeta must be > 0 (got {self.wn}, {self.zeta})")


@dataclass
class ActuatorBank:
    """All kinematically driven joints of a vehicle, in one vector (gimbals then fins)."""

    wn2: np.ndarray
    two_zeta_wn: np.ndarray
    angle_max: np.ndarray
    rate_max: np.ndarray
    jammed: np.ndarray  # bool

    @classmethod
    def build(
        cls, gimbal_max, gimbal_rate, fin_max, fin_rate, gimbal: ServoParams, fin: ServoParams
    ) -> ActuatorBank:
        ng, nf = len(gimbal_max), len(fin_max)
        wn = np.r_[np.full(ng, gimbal.wn), np.full(nf, fin.wn)]
        zeta = np.r_[np.full(ng, gimbal.zeta), np.full(nf, fin.zeta)]
        return cls(
            wn * wn,
            2.0 * zeta * wn,
            np.r_[gimbal_max, fin_max].astype(float),
            np.r_[gimbal_rate, fin_rate].astype(float),
            np.zeros(ng + nf, bool),
        )

    def table(self, joint_q, joint_v) -> np.ndarray:
        """(n_joints, 5) kernel table: q index, v index, rate-loop gain wn/(2 zeta) (1/s),
        damping 2 zeta wn (1/s), rate limit (rad/s)."""
        return np.column_stack(
            [
                np.asarray(joint_q, float),
                np.asarray(joint_v, float),
                self.wn2 / self.two_zeta_wn,
                self.two_zeta_wn,
                self.rate_max,
            ]
        ).reshape(-1, 5)


@kernel
def servo_accelerations(joints, targets, jammed, q, v, a) -> None:
    """Write each driven joint's acceleration (rad/s^2) into ``a`` at its v index: the rate loop
    of the module docstring toward ``targets`` (rad, already clipped to the angle limit); zero
    for a jammed joint (``jammed`` nonzero). ``joints`` is :meth:`ActuatorBank.table`."""
    for k in range(joints.shape[0]):
        iv = int(joints[k, 1])
        if jammed[k] != 0.0:
            a[iv] = 0.0
            continue
        rate_max = joints[k, 4]
        rate_cmd = joints[k, 2] * (targets[k] - q[int(joints[k, 0])])
        if rate_cmd > rate_max:
            rate_cmd = rate_max
        elif rate_cmd < -rate_max:
            rate_cmd = -rate_max
        a[iv] = joints[k, 3] * (rate_cmd - v[iv])
