"""Friendly entry points: load a vehicle by name or path, build its URDF and model."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import MISSING, SpecError
from .fileio import ensure_folder, write_text_atomic
from .model import VehicleModel
from .paths import URDF_DIR, resolve_spec
from .vehicle.layout import VehicleLayout, build_layout
from .vehicle.spec import load_vehicle_spec
from .vehicle.urdf import layout_to_urdf


def load_vehicle(name_or_path: str | Path) -> VehicleLayout:
    """Validated, expanded layout of a vehicle spec (``benchmark`` or a path to a TOML file)."""
    path = resolve_spec(name_or_path)
    spec = load_vehicle_spec(path)
    return build_layout(spec, source=str(path), base_dir=path.parent)


def build_urdf(
    name_or_path: str | Path, out: str | Path | None = None, shipped: bool = False
) -> tuple[Path, VehicleLayout]:
    """Write the vehicle's URDF to ``out`` (a file, or a folder for ``<name>.urdf``; default
    ``./<name>.urdf``), or regenerate the shipped ``urdf/<name>.urdf`` if ``shipped``;
    returns (path, layout)."""
    layout = load_vehicle(name_or_path)
    default = URDF_DIR / f"{layout.name}.urdf" if shipped else Path(f"{layout.name}.urdf")
    path = output_file(None if shipped else out, f"{layout.name}.urdf", default)
    text = layout_to_urdf(layout)
    VehicleModel(layout, text)  # the model must build (e.g. no massless beam segment) first
    write_text_atomic(path, text)
    return path, layout


def output_file(out: str | Path | None, name: str, default: Path | None = None) -> Path:
    """The file to write for ``--out``: ``out`` itself, or ``out/<name>`` when ``out`` is a
    folder (or ends with a slash); ``default`` without ``out``. Its folder is created and
    checked for writing before any work, so a bad location fails early with a clear message."""
    if out is None:
        path = default if default is not None else Path(name)
    else:
        text = str(out)
        path = Path(out)
        if path.is_dir() or text.endswith(("/", os.sep)):
            path = path / name
    ensure_folder(path.parent)
    if path.is_dir():
        raise SpecError(str(path), "<file>", MISSING, "is a folder: cannot write a file there")
    return path


def vehicle_model(name_or_path: str | Path) -> VehicleModel:
    """A fresh Pinocchio model of a vehicle for one run."""
    return VehicleModel(load_vehicle(name_or_path))
