"""Gimbal and fin actuators: second-order (PT-2) servo with rate and angle limits, and jams
(paper sections 2.6.1, 2.6.3).

Joints are driven kinematically: the actuator model gives each joint's acceleration, written as
a rate loop so that the rate limit is exact and not stiff,
    rate_cmd = clip(wn / (2 zeta) (clip(theta_cmd, +-theta_max) - theta), +-rate_max),
    a = 2 zeta wn (rate_cmd - theta_dot),
which is exactly a = wn^2 (theta_cmd - theta) - 2 zeta wn theta_dot while the rate is not
limited. The angle limit acts on the command; with zeta >= 0.7 the step overshoot stays below
5 % of the step. The multibody dynamics then solve for the base (r2m2_pin.dynamics): the vehicle
feels the moving masses ("tail wags dog") and the hinge torque each actuator needs is an output.
A jammed joint has its rate set to zero at the jam time and zero acceleration afterwards.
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

    def acceleration(self, command: np.ndarray, angle: np.ndarray, rate: np.ndarray) -> np.ndarray:
        """Joint accelerations (rad/s^2) for commands, angles (rad) and rates (rad/s)."""
        target = np.clip(command, -self.angle_max, self.angle_max)
        rate_cmd = np.clip(
            self.wn2 / self.two_zeta_wn * (target - angle), -self.rate_max, self.rate_max
        )
        return np.where(self.jammed, 0.0, self.two_zeta_wn * (rate_cmd - rate))
