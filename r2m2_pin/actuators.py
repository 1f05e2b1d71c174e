"""Gimbal and fin actuators: second-order (PT-2) servo with rate and angle limits, and jams
(paper sections 2.6.1, 2.6.3).

Joints are driven kinematically: the actuator model gives each joint's acceleration
    a = wn^2 (clip(theta_cmd, -theta_max, theta_max) - theta) - 2 zeta wn theta_dot,
and the multibody dynamics then solve for the base (see r2m2_pin.dynamics), so the vehicle feels
the moving masses ("tail wags dog") and the hinge torque each actuator needs is an output.
Rate limit: once |theta_dot| reaches the limit, the acceleration that would exceed it is replaced
by a stiff return -k_rate (theta_dot - rate_max sign). Angle limit: past the stop a stiff
spring-damper pushes back (the command is clipped, so this only acts on overshoot). A jammed joint
has its rate set to zero at the jam time and zero acceleration afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    def build(cls, gimbal_max, gimbal_rate, fin_max, fin_rate, gimbal: ServoParams,
              fin: ServoParams) -> ActuatorBank:
        ng, nf = len(gimbal_max), len(fin_max)
        wn = np.r_[np.full(ng, gimbal.wn), np.full(nf, fin.wn)]
        zeta = np.r_[np.full(ng, gimbal.zeta), np.full(nf, fin.zeta)]
        return cls(wn * wn, 2.0 * zeta * wn, np.r_[gimbal_max, fin_max].astype(float),
                   np.r_[gimbal_rate, fin_rate].astype(float), np.zeros(ng + nf, bool))

    def acceleration(self, command: np.ndarray, angle: np.ndarray, rate: np.ndarray) -> np.ndarray:
        """Joint accelerations (rad/s^2) for commands, angles (rad) and rates (rad/s)."""
        limit = self.angle_max
        target = np.clip(command, -limit, limit)
        acc = self.wn2 * (target - angle) - self.two_zeta_wn * rate
        stiff = 10.0 * self.two_zeta_wn
        over = np.abs(rate) - self.rate_max
        push = (over > 0.0) & (acc * rate > 0.0)
        if push.any():
            acc = np.where(push, -stiff * np.sign(rate) * over, acc)
        beyond = np.abs(angle) - limit
        stop = beyond > 0.0
        if stop.any():
            acc = np.where(stop, -np.sign(angle) * (100.0 * self.wn2 * beyond) - stiff * rate, acc)
        if self.jammed.any():
            acc = np.where(self.jammed, 0.0, acc)
        return acc
