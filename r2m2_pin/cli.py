"""Command line: ``r2m2 build SPEC|NAME [--out FILE]``.

Errors in user input print one line on stderr and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import sys

from .errors import R2M2Error


def _cmd_build(args: argparse.Namespace) -> int:
    from .api import build_urdf
    from .model import VehicleModel
    from .vehicle.massprops import mass_table

    path, layout = build_urdf(args.spec, args.out)
    model = VehicleModel(layout, path.read_text())
    print(mass_table(layout))
    print(f"\nwrote {path}  (Pinocchio: nq = {model.model.nq}, nv = {model.model.nv}, "
          f"{len(layout.engines)} engines, {len(layout.fins)} fins, "
          f"{len(layout.thrusters)} RCS thrusters, {len(layout.tanks)} tanks)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="r2m2", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("build", help="write a vehicle's URDF and print its mass properties")
    p.add_argument("spec", help="vehicle spec file, or a shipped name such as 'benchmark'")
    p.add_argument("--out", help="URDF file to write (default urdf/<name>.urdf)")
    p.set_defaults(func=_cmd_build)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except R2M2Error as exc:
        print(f"r2m2: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("r2m2: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
