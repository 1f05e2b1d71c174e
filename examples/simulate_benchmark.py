"""Fly the R2M2 ascent benchmark from Python, save results and figures, inspect a few channels.

Run: python examples/simulate_benchmark.py [OUT_DIR]   (default: a new temporary folder)
"""

import sys
import tempfile

import numpy as np

from r2m2_pin.plots import plot_result
from r2m2_pin.run import prepare


def main(out: str | None = None) -> None:
    out = out or tempfile.mkdtemp(prefix="r2m2-example-")
    prepared = prepare("benchmark-ascent", overrides={"integrator.output_dt": 0.4})
    result = prepared.run()
    result.save(out)
    figures = plot_result(result, out)
    err = np.degrees(result["euler_cmd"] - result["euler_G"])
    late = result["t"] > 25.0
    print(f"{result.status}: {result.message}")
    print(
        f"altitude {result.summary['altitude'] / 1e3:.1f} km, "
        f"speed {result.summary['speed_relative']:.0f} m/s, "
        f"max q {result.summary['max_q_dyn'] / 1e3:.1f} kPa, "
        f"real-time factor {result.summary['real_time_factor']:.0f}"
    )
    print(
        f"max pitch error after 25 s {np.abs(err[late, 1]).max():.2f} deg; "
        f"{len(figures)} figures in {out}"
    )


if __name__ == "__main__":
    main(*sys.argv[1:])
