"""The reusable first stage's whole mission: lift-off with its upper stage, separation, flip,
boostback, entry burn, fin-steered descent, landing burn and touchdown on four landing legs,
then the phases it flew, the touchdown record and the loads its legs took.

Run: python examples/return_mission.py
"""

import math

from r2m2_pin.run import prepare


def main() -> None:
    prepared = prepare("booster-return")
    result = prepared.run()
    print(f"{result.status}: {result.message}")
    for phase in result.summary["phases"]:
        print(f"  {phase['start']:8.2f} s  {phase['name']:<14} ({phase['reason']})")
    td = result.summary["touchdown"]
    print(
        f"first foot contact at {td['time']:.2f} s: {td['vertical_speed']:.2f} m/s down, "
        f"{td['horizontal_speed']:.2f} m/s across, tilt {math.degrees(td['tilt']):.2f} deg, "
        f"{td['miss_distance']:.2f} m from the pad, {td['propellant_margin']:.0f} kg usable left"
    )
    loads = ", ".join(f"{f / 1000:.0f}" for f in td["max_leg_force"])
    print(f"settled at {td['settled_time']:.2f} s; peak leg loads {loads} kN")


if __name__ == "__main__":
    main()
