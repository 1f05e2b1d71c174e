"""Vehicle description: spec schema, layout, tank models, URDF emission, mass properties."""

from .layout import VehicleLayout, build_layout
from .spec import VehicleSpec, load_vehicle_spec, vehicle_spec_from_dict
from .urdf import layout_to_urdf

__all__ = [
    "VehicleLayout",
    "VehicleSpec",
    "build_layout",
    "layout_to_urdf",
    "load_vehicle_spec",
    "vehicle_spec_from_dict",
]
