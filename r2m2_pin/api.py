"""Friendly entry points: load a vehicle by name or path, build its URDF and model."""

from __future__ import annotations

from pathlib import Path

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
    name_or_path: str | Path, out: str | Path | None = None
) -> tuple[Path, VehicleLayout]:
    """Write the vehicle's URDF (default ``urdf/<name>.urdf``); returns (path, layout)."""
    layout = load_vehicle(name_or_path)
    out = Path(out) if out is not None else URDF_DIR / f"{layout.name}.urdf"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(layout_to_urdf(layout))
    return out, layout


def vehicle_model(name_or_path: str | Path) -> VehicleModel:
    """A fresh Pinocchio model of a vehicle for one run."""
    return VehicleModel(load_vehicle(name_or_path))
