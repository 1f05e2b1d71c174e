"""Draw the documentation's figures from flights of the shipped scenarios: the benchmark
ascent's trajectory and the convex landing burn's plans against the flight.

Run: python examples/docs_figures.py [OUT_DIR]   (the docs use docs/figures; default: a new
temporary folder)
"""

import sys
import tempfile
from pathlib import Path

import r2m2_pin as r2
from r2m2_pin.plots import landing_plan, trajectory


def main(out: str | None = None) -> None:
    folder = Path(out or tempfile.mkdtemp(prefix="r2m2-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    ascent = r2.simulate("benchmark-ascent", {"integrator.output_dt": 0.4})
    landing = r2.simulate("booster-return-convex", {"integrator.output_dt": 0.2})
    files = [
        trajectory(ascent, folder / "benchmark_ascent_trajectory.png"),
        landing_plan(landing, folder / "convex_landing_plan.png"),
    ]
    print(f"{ascent.status}, {landing.status}: wrote {', '.join(str(f) for f in files)}")


if __name__ == "__main__":
    main(*sys.argv[1:])
