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


def _cmd_aero(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .aero.database import database_to_toml
    from .aero.generator import body_geometry, generate_database
    from .api import load_vehicle

    layout = load_vehicle(args.spec)
    try:
        geometry = body_geometry(layout, args.regime, args.stage)
    except ValueError as exc:
        raise _usage(f"--stage: {exc}") from None
    name = f"{layout.name} {args.regime}" + (f" ({args.stage})" if args.stage else "")
    ref = layout.aero
    db = generate_database(geometry, args.regime, name,
                           ref.reference_area if ref else None, ref.reference_length if ref else None)
    out = Path(args.out) if args.out else Path("vehicles") / "aero" / f"{layout.name}_{args.regime}.toml"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(database_to_toml(db))
    c0 = db.lookup(0.5, 0.0, 0.0, 0.0)
    print(f"wrote {out}: {len(db.mach)} Mach x {len(db.tables['cz'].angles)} alpha points; "
          f"c_x(Ma 0.5, 0 deg) = {c0.cx:.3f}, moment reference x = {db.moment_reference[0]:.3f} m")
    return 0


def _usage(message: str):
    from .errors import R2M2Error

    return R2M2Error(message)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="r2m2", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("build", help="write a vehicle's URDF and print its mass properties")
    p.add_argument("spec", help="vehicle spec file, or a shipped name such as 'benchmark'")
    p.add_argument("--out", help="URDF file to write (default urdf/<name>.urdf)")
    p.set_defaults(func=_cmd_build)
    p = sub.add_parser("aero", help="generate a vehicle's aerodynamic database (semi-empirical)")
    p.add_argument("spec", help="vehicle spec file or shipped name")
    p.add_argument("--regime", choices=("ascent", "descent"), default="ascent",
                   help="nose first (ascent) or tail first (descent) for the beta tables")
    p.add_argument("--stage", help="use this stage alone (e.g. the first stage in descent)")
    p.add_argument("--out", help="file to write (default vehicles/aero/<name>_<regime>.toml)")
    p.set_defaults(func=_cmd_aero)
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
