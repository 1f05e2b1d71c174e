"""Central bodies: shape, rotation and gravity constants (paper section 2.2).

Frames: I (planet-centred inertial, PCI) and E (planet-centred planet-fixed, PCPF) share the
origin and the z-axis; E rotates about z at ``omega`` rad/s (no precession or nutation, as in the
paper), with the prime meridian on I's x-axis at t = 0 unless ``rotation_angle0`` says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

#: Standard gravity for specific impulse, m/s^2 (exact by definition).
G0 = 9.80665


@dataclass(frozen=True)
class Planet:
    """A central body.

    ``gm`` m^3/s^2; ``radius_equatorial`` a (m); ``flattening`` f; ``omega`` rad/s; ``j2``, ``j3``
    unnormalised zonal coefficients referred to ``radius_equatorial``; ``shape`` selects the
    ellipsoid or a sphere of radius a for geodesy; ``rotating`` switches the rotation off;
    ``gravity_terms`` is "point", "j2" or "j2j3"; ``rotation_angle0`` is E's angle at t = 0 (rad).
    """

    name: str
    gm: float
    radius_equatorial: float
    flattening: float
    omega: float
    j2: float = 0.0
    j3: float = 0.0
    shape: Literal["ellipsoid", "sphere"] = "ellipsoid"
    rotating: bool = True
    gravity_terms: Literal["point", "j2", "j2j3"] = "j2j3"
    rotation_angle0: float = 0.0

    @property
    def f(self) -> float:
        """Flattening used for geodesy (0 for the spherical shape)."""
        return self.flattening if self.shape == "ellipsoid" else 0.0

    @property
    def e2(self) -> float:
        """First eccentricity squared of the shape used for geodesy."""
        f = self.f
        return f * (2.0 - f)

    @property
    def radius_polar(self) -> float:
        return self.radius_equatorial * (1.0 - self.f)

    @property
    def rate(self) -> float:
        """Rotation rate actually applied, rad/s (0 when rotation is off)."""
        return self.omega if self.rotating else 0.0

    def with_options(self, **changes) -> Planet:
        """A copy with some fields changed, e.g. ``EARTH.with_options(shape="sphere")``."""
        return replace(self, **changes)


#: WGS-84 ellipsoid (NIMA TR8350.2) with EGM96 zonal terms J2 = 1.08262668e-3 (derived from the
#: normalised C20 = -4.84165371736e-4) and J3 = -2.53265649e-6.
EARTH = Planet(
    name="Earth",
    gm=3.986004418e14,
    radius_equatorial=6378137.0,
    flattening=1.0 / 298.257223563,
    omega=7.292115e-5,
    j2=1.08262668e-3,
    j3=-2.53265649e-6,
)

#: Moon: IAU 2015 mean radius 1737.4 km as a sphere, GM from GRAIL (GL0660B), J2 = 2.0330e-4,
#: J3 = 8.4759e-6 (GRAIL, unnormalised); sidereal rotation 2.6617e-6 rad/s.
MOON = Planet(
    name="Moon",
    gm=4.9028001e12,
    radius_equatorial=1737400.0,
    flattening=0.0,
    omega=2.6617073e-6,
    j2=2.0330e-4,
    j3=8.4759e-6,
)

#: Mars: IAU 2015 ellipsoid (3396.19 km, 1/f = 169.894), GM and J2 = 1.96045e-3,
#: J3 = 3.1450e-5 (MRO120D), sidereal rotation 7.088218e-5 rad/s.
MARS = Planet(
    name="Mars",
    gm=4.282837e13,
    radius_equatorial=3396190.0,
    flattening=1.0 / 169.894,
    omega=7.088218e-5,
    j2=1.96045e-3,
    j3=3.1450e-5,
)

PLANETS = {"earth": EARTH, "moon": MOON, "mars": MARS}
