"""Where shipped data lives and how a name like ``benchmark`` resolves to a file.

The repository keeps the shipped vehicles, scenarios, campaigns, tables and URDF at its top
(``vehicles/``, ``urdf/``); a wheel carries the same files inside the package as
``r2m2_pin/data/vehicles`` and ``r2m2_pin/data/urdf``. Both layouts resolve here, so every
shipped name works from any working directory after a normal install.
"""

from __future__ import annotations

import functools
import tomllib
from importlib.resources import files
from pathlib import Path

from .errors import FILE, MISSING, SpecError, closest, did_you_mean
from .fileio import is_dir, is_file

REPO_ROOT = Path(__file__).resolve().parent.parent


def _shipped(name: str) -> Path:
    """The shipped data folder ``name``: inside the installed package, else the checkout's."""
    installed = Path(str(files("r2m2_pin"))) / "data" / name
    return installed if installed.is_dir() else REPO_ROOT / name


VEHICLES_DIR = _shipped("vehicles")
KINDS = ("vehicle", "scenario", "campaign")
URDF_DIR = _shipped("urdf")


def resolve_spec(name_or_path: str | Path, kind: str = "vehicle") -> Path:
    """A path as given if it exists; otherwise ``vehicles/<name>.toml`` (cwd, then shipped)."""
    path = Path(name_or_path)
    if is_file(path):
        return _of_kind(path, kind)
    if is_dir(path):
        raise SpecError(str(path), FILE, MISSING, f"is a folder, not a {kind} file")
    for folder in (Path.cwd() / "vehicles", VEHICLES_DIR):
        candidate = folder / f"{name_or_path}.toml"
        if is_file(candidate):
            return _of_kind(_relative(candidate), kind)
    shipped = shipped_names(kind)
    raise SpecError(
        str(name_or_path),
        FILE,
        MISSING,
        f"no such {kind} file or shipped name{did_you_mean(name_or_path, shipped)}; shipped "
        f"{kind}s: {closest(name_or_path, shipped, 6)}",
    )


def spec_kind(path: Path, _seen: tuple = ()) -> str:
    """What a spec file is: "campaign" (a scenario and its dispersions or runs), "vehicle"
    (stages or engines) or "scenario" (initial state, integrator, phases, mission, end or a
    vehicle); a file that ``extends`` another is of its parent's kind."""
    try:
        raw = tomllib.loads(Path(path).read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return "unreadable"  # (the spec's own loader says what is wrong with it)
    if "scenario" in raw and ("dispersions" in raw or "runs" in raw):
        return "campaign"
    if "stages" in raw or "engines" in raw:
        return "vehicle"
    if any(k in raw for k in ("vehicle", "initial", "integrator", "phases", "mission", "end")):
        return "scenario"
    parent = raw.get("extends")
    if isinstance(parent, str):
        base = path.parent / (parent if parent.endswith(".toml") else f"{parent}.toml")
        if is_file(base) and base.resolve() not in _seen and len(_seen) < 20:  # (no cycle)
            return spec_kind(base, (*_seen, Path(path).resolve()))
        return "unreadable"
    return "vehicle"


@functools.cache
def shipped_names(kind: str) -> tuple[str, ...]:
    """The shipped specs of ``kind`` ("vehicle", "scenario", "campaign"), by name."""
    return tuple(sorted(p.stem for p in VEHICLES_DIR.glob("*.toml") if spec_kind(p) == kind))


def _of_kind(path: Path, kind: str) -> Path:
    """``path``, unless it is plainly another kind of spec than ``kind`` (a vehicle given for
    a scenario, ...): then a SpecError that says so and lists the shipped ones of ``kind``."""
    found = spec_kind(path) if kind in KINDS and is_file(path) else "unreadable"
    if found in KINDS and found != kind:
        raise SpecError(str(path), FILE, MISSING, f"is a {found}, not a {kind} (shipped "
                        f"{kind}s: {closest(path.stem, shipped_names(kind), 6)})")  # fmt: skip
    return path


def _relative(path: Path) -> Path:
    """``path`` relative to the working directory when it lies below it (shorter messages)."""
    try:
        return path.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return path
