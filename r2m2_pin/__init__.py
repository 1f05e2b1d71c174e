"""r2m2-pin: VTVL reusable launch vehicles as articulated, variable-mass multibody systems on
Pinocchio.

Entry points, one per command of the CLI: :func:`simulate` (returns a :class:`Result`),
:func:`montecarlo`, :func:`linearize`, :func:`animate`; and for the vehicle itself
:func:`load_vehicle`, :func:`build_urdf`, :func:`vehicle_model`.

The names below are imported on first use, so ``import r2m2_pin`` (and the command line's
``--help``) does not load Pinocchio, the URDF parser or the plotting stack until needed.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from .errors import R2M2Error, SpecError

_LAZY = {
    "ChannelError": "results",
    "Result": "results",
    "animate": "api",
    "linearize": "api",
    "montecarlo": "api",
    "simulate": "api",
    "Centroidal": "model",
    "VehicleModel": "model",
    "build_urdf": "api",
    "load_vehicle": "api",
    "vehicle_model": "api",
}

__all__ = [
    "Centroidal",
    "ChannelError",
    "R2M2Error",
    "Result",
    "SpecError",
    "VehicleModel",
    "animate",
    "build_urdf",
    "linearize",
    "load_vehicle",
    "montecarlo",
    "simulate",
    "vehicle_model",
]
__version__ = "0.1.0"

if TYPE_CHECKING:  # pragma: no cover
    from .api import (
        animate,
        build_urdf,
        linearize,
        load_vehicle,
        montecarlo,
        simulate,
        vehicle_model,
    )
    from .model import Centroidal, VehicleModel
    from .results import ChannelError, Result


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'r2m2_pin' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
