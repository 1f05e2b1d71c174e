"""Where shipped data lives and how a name like ``benchmark`` resolves to a file.

The repository keeps the shipped vehicles, scenarios, campaigns, tables and URDF at its top
(``vehicles/``, ``urdf/``); a wheel carries the same files inside the package as
``r2m2_pin/data/vehicles`` and ``r2m2_pin/data/urdf``. Both layouts resolve here, so every
shipped name works from any working directory after a normal install.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from .errors import MISSING, SpecError, closest
from .fileio import is_dir, is_file

REPO_ROOT = Path(__file__).resolve().parent.parent


def _shipped(name: str) -> Path:
    """The shipped data folder ``name``: inside the installed package, else the checkout's."""
    installed = Path(str(files("r2m2_pin"))) / "data" / name
    return installed if installed.is_dir() else REPO_ROOT / name


VEHICLES_DIR = _shipped("vehicles")
URDF_DIR = _shipped("urdf")


def resolve_spec(name_or_path: str | Path, kind: str = "vehicle") -> Path:
    """A path as given if it exists; otherwise ``vehicles/<name>.toml`` (cwd, then shipped)."""
    path = Path(name_or_path)
    if is_file(path):
        return path
    if is_dir(path):
        raise SpecError(str(path), "<file>", MISSING, f"is a folder, not a {kind} file")
    for folder in (Path.cwd() / "vehicles", VEHICLES_DIR):
        candidate = folder / f"{name_or_path}.toml"
        if is_file(candidate):
            return _relative(candidate)
    shipped = sorted(p.stem for p in VEHICLES_DIR.glob("*.toml"))
    raise SpecError(
        str(name_or_path),
        "<file>",
        MISSING,
        f"no such {kind} file or shipped name (shipped: {closest(name_or_path, shipped, 6)})",
    )


def _relative(path: Path) -> Path:
    """``path`` relative to the working directory when it lies below it (shorter messages)."""
    try:
        return path.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return path
