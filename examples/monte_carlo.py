"""A small Monte Carlo campaign on a local Dask cluster (2 workers), then its statistics.

Run: python examples/monte_carlo.py [OUT_DIR]   (default: a new temporary folder)
"""

import sys
import tempfile

from r2m2_pin.campaign import campaign_report, load_campaign, run_campaign


def main(out: str | None = None) -> None:
    out = out or tempfile.mkdtemp(prefix="r2m2-example-")
    campaign = load_campaign(
        "benchmark-dispersions",
        runs=4,
        overrides={"overrides.end.time": 15.0, "overrides.events": []},
    )
    rows = run_campaign(campaign, out, workers=2).rows
    report = campaign_report(out, figures=False)
    stats = report["statistics"]["altitude"]
    print(
        f"{len(rows)} runs; altitude at 15 s: mean {stats['mean']:.1f} m, "
        f"sigma {stats['std']:.1f} m (min {stats['min']:.1f}, max {stats['max']:.1f})"
    )


if __name__ == "__main__":
    main(*sys.argv[1:])
