"""Replace the guidance with your own callable: hold the benchmark vertical for 20 s.

The shipped GNC (``prepared.gnc``) has three replaceable parts, each a callable; ``vehicle``
is the flight software's nominal vehicle data, never the plant:
  guidance(t, nav, vehicle) -> Reference(throttle, (roll, pitch, yaw), rate)
  controller(t, nav, reference, R_GB) -> (moment command, attitude error)
  allocator(t, nav, moment, vehicle, throttle) -> (gimbal angles, fin angles, rcs on/off)
(examples/own_flight_software.py replaces a whole task instead.)

Run: python examples/custom_controller.py
"""

import numpy as np

from r2m2_pin.gnc import Reference
from r2m2_pin.run import prepare


def main() -> None:
    prepared = prepare("benchmark-ascent", overrides={"end.time": 20.0, "events": []})
    standard = prepared.gnc.guidance

    def vertical(t, nav, vehicle):
        ref = standard(t, nav, vehicle)
        return Reference(ref.throttle, (0.0, np.pi / 2, 0.0), np.zeros(3))

    prepared.gnc.guidance = vertical
    result = prepared.run()
    print(
        f"pitch at 20 s: {np.degrees(result['euler_G'][-1, 1]):.3f} deg "
        f"(altitude {result.summary['altitude']:.0f} m)"
    )


if __name__ == "__main__":
    main()
