"""A rigid body without engines from spec files: a sphere dropped from 10 km over the rotating
WGS-84 Earth, once with the fixed-step integrator and once with the adaptive one.

Run: python examples/dropped_sphere.py
"""

from r2m2_pin.run import run_scenario


def main() -> None:
    fixed = run_scenario("dropped-sphere")
    adaptive = run_scenario("dropped-sphere", overrides={"integrator.method": "adaptive"})
    for name, r in (("RKMK4 20 ms", fixed), ("DOP853", adaptive)):
        print(
            f"{name:>12}: {r.message}, impact speed {r.summary['speed_relative']:.3f} m/s, "
            f"{r.summary['rhs_evaluations']} RHS evaluations"
        )
    import math

    radius = 6.378e6 * math.cos(fixed["latitude"][0])  # distance to the spin axis, m
    drift = (fixed["longitude"][-1] - fixed["longitude"][0]) * radius
    print(f"eastward Coriolis drift during the fall: {drift:.2f} m")


if __name__ == "__main__":
    main()
