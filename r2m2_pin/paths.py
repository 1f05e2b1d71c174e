"""Where shipped data lives and how a name like ``benchmark`` resolves to a file."""

from __future__ import annotations

from pathlib import Path

from .errors import MISSING, SpecError, closest

REPO_ROOT = Path(__file__).resolve().parent.parent
VEHICLES_DIR = REPO_ROOT / "vehicles"
URDF_DIR = REPO_ROOT / "urdf"


def resolve_spec(name_or_path: str | Path, kind: str = "vehicle") -> Path:
    """A path as given if it exists; otherwise ``vehicles/<name>.toml`` (cwd, then shipped)."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    if path.is_dir():
        raise SpecError(str(path), "<file>", MISSING, f"is a folder, not a {kind} file")
    for folder in (Path.cwd() / "vehicles", VEHICLES_DIR):
        candidate = folder / f"{name_or_path}.toml"
        if candidate.is_file():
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
