"""Planet environment: frames and geodesy, gravity, atmosphere, wind (paper section 2.2)."""

from .atmosphere import ATMOSPHERES, AtmosphereState, coesa1976, vacuum
from .frames import (
    R_EN,
    R_IE,
    LaunchSite,
    R_to_euler321,
    euler321_to_R,
    geodetic_to_pcpf,
    initial_state,
    pcpf_to_geodetic,
    planet_relative,
)
from .gravity import gravity, gravity_gradient_torque, potential
from .planet import EARTH, MARS, MOON, PLANETS, Planet
from .wind import CALM, DrydenTurbulence, Gust, Wind, WindProfile, air_relative_velocity_I

__all__ = [
    "ATMOSPHERES",
    "AtmosphereState",
    "CALM",
    "DrydenTurbulence",
    "EARTH",
    "Gust",
    "LaunchSite",
    "MARS",
    "MOON",
    "PLANETS",
    "Planet",
    "R_EN",
    "R_IE",
    "R_to_euler321",
    "Wind",
    "WindProfile",
    "air_relative_velocity_I",
    "coesa1976",
    "euler321_to_R",
    "geodetic_to_pcpf",
    "gravity",
    "gravity_gradient_torque",
    "initial_state",
    "pcpf_to_geodetic",
    "planet_relative",
    "potential",
    "vacuum",
]
