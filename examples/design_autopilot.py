"""Schedule the benchmark autopilot's pitch and yaw gains from frozen-time linear models, and
print the stability margins they give along the flight.

Run: python examples/design_autopilot.py [BANDWIDTH_RAD_S [TIMES...]]
(the shipped schedule: 3.0 rad/s at 2, 5, 10, ..., 110 s; the default here is a short grid)
"""

import sys

from r2m2_pin.linear.analysis import analyse
from r2m2_pin.linear.design import pd_schedule, schedule_toml
from r2m2_pin.run import prepare


def main(bandwidth: str = "3.0", *times: str) -> None:
    grid = [float(t) for t in times] or [10.0, 45.0, 90.0]
    schedule = pd_schedule(prepare("benchmark-ascent"), grid, float(bandwidth), 0.8)
    print(schedule_toml(schedule))
    overrides = {"controller.schedule": schedule}
    _, rows = analyse(prepare("benchmark-ascent", overrides), grid)
    for r in rows:
        if r.axis != "roll":
            print(
                f"t = {r.time:6.1f} s {r.axis:<5}: gain margin {-r.gain_margin_low_db:5.1f} dB "
                f"(reduction), phase margin {r.phase_margin_deg:5.1f} deg, "
                f"M_alpha {r.m_alpha:5.2f} 1/s^2"
            )


if __name__ == "__main__":
    main(*sys.argv[1:])
