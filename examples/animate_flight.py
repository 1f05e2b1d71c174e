"""Fly a short benchmark ascent and export its Meshcat animation as a standalone HTML file.

Run: python examples/animate_flight.py [OUT_HTML]   (default: a new temporary folder)
"""

import sys
import tempfile
from pathlib import Path

from r2m2_pin.run import prepare
from r2m2_pin.viz import animate


def main(html: str | None = None) -> None:
    html = html or str(Path(tempfile.mkdtemp(prefix="r2m2-example-")) / "flight.html")
    result = prepare("benchmark-ascent", overrides={"end.time": 20.0, "events": []}).run()
    animate(result, html=html, max_frames=120)
    print(f"wrote {html}: open it in a browser (plays offline)")


if __name__ == "__main__":
    main(*sys.argv[1:])
