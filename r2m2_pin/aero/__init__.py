"""Aerodynamics: coefficient database, semi-empirical generator, body and fin loads."""

from .database import AeroDatabase, Coefficients, load_database
from .generator import BodyGeometry, body_geometry, generate_database
from .loads import AeroState, BodyLoads, FinLoad, aero_state, body_loads, fin_load

__all__ = [
    "AeroDatabase",
    "AeroState",
    "BodyGeometry",
    "BodyLoads",
    "Coefficients",
    "FinLoad",
    "aero_state",
    "body_geometry",
    "body_loads",
    "fin_load",
    "generate_database",
    "load_database",
]
