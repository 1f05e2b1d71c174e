"""Your own flight software task: a PD attitude controller at 50 Hz with one sample of latency.

A task declares its rate (period, offset, latency) and the messages it reads and publishes;
``step(t, inputs)`` gets only those messages (here the navigation solution, the guidance
reference and the nominal vehicle data), never the plant. This one replaces the shipped
"control" task of the benchmark ascent; allocation runs at its rate too.

Run: python examples/own_flight_software.py
"""

import numpy as np
import pinocchio as pin

from r2m2_pin.environment.frames import R_IE
from r2m2_pin.fsw import MomentCommand, VehicleData
from r2m2_pin.gnc import R_GB_from, Reference, attitude_G
from r2m2_pin.navigation import NavState
from r2m2_pin.run import prepare


class PdAttitude:
    """M = I (kp e - kd w): e the attitude error (rotation vector, body axes) to the guidance
    attitude, w the body rate relative to the planet, I the inertia scaled with the mass."""

    name, inputs, output = "control", (NavState, Reference, VehicleData), MomentCommand

    def __init__(self, R_EG, kp=(6.25, 9.0, 9.0), kd=(4.0, 4.8, 4.8), period=0.02, latency=0.02):
        self.R_EG, self.kp, self.kd = R_EG, np.array(kp), np.array(kd)
        self.period, self.offset, self.latency = period, 0.0, latency

    def step(self, t, inputs):
        nav, ref, vehicle = inputs[NavState], inputs[Reference], inputs[VehicleData]
        R_GB = (R_IE(vehicle.planet, t) @ self.R_EG).T @ nav.R_IB  # body in the guidance frame
        R_cmd = ref.R_GB if ref.R_GB is not None else R_GB_from(*ref.attitude)
        error = pin.log3(R_GB.T @ R_cmd)  # rad, body axes
        rate = nav.omega_B - nav.omega_planet_B - ref.rate
        w = (nav.mass - vehicle.mass_empty) / (vehicle.mass_full - vehicle.mass_empty)
        inertia = vehicle.inertia_empty + np.clip(w, 0, 1) * (
            vehicle.inertia_full - vehicle.inertia_empty
        )
        M = inertia * (self.kp * error - self.kd * rate)
        throttle = np.clip(ref.throttle, 0.0, 1.0)
        return MomentCommand(M, error, throttle, euler_G=np.array(attitude_G(R_GB)))


def main(end_time: float = 112.0):
    prepared = prepare("benchmark-ascent", overrides={"end.time": end_time})
    prepared.fsw.replace("control", PdAttitude(prepared.gnc.R_EG))
    prepared.fsw.set_rate("allocation", 0.02)
    result = prepared.run()
    error = np.degrees(np.abs(result["attitude_error"][result["t"] > 5.0, 1]).max())
    print(f"{result.status}: altitude {result.summary['altitude']:.0f} m at "
          f"{result.summary['t_final']:.0f} s, largest pitch error {error:.2f} deg")  # fmt: skip
    return prepared, result


if __name__ == "__main__":
    main()
