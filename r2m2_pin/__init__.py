"""r2m2-pin: VTVL reusable launch vehicles as articulated, variable-mass multibody systems on
Pinocchio. Entry points: :func:`load_vehicle`, :func:`build_urdf`, :func:`vehicle_model`."""

from .api import build_urdf, load_vehicle, vehicle_model
from .errors import R2M2Error, SpecError
from .model import Centroidal, VehicleModel

__all__ = [
    "Centroidal",
    "R2M2Error",
    "SpecError",
    "VehicleModel",
    "build_urdf",
    "load_vehicle",
    "vehicle_model",
]
__version__ = "0.1.0"
