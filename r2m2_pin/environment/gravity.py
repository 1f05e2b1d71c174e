"""Gravity: point mass + J2 + J3 zonal harmonics (paper section 2.2) and the gravity-gradient
torque.

Potential (zonal harmonics, Markley & Crassidis 2014, section 10.1; Vallado, *Fundamentals of
Astrodynamics*, 4th ed., eq. 8-27):

    V(r) = mu/r [1 - J2 (a/r)^2 P2(z/r) - J3 (a/r)^3 P3(z/r)],  g = grad V,

with P2(s) = (3 s^2 - 1)/2 and P3(s) = (5 s^3 - 3 s)/2. The zonal terms are symmetric about the
planet's spin axis, which PCI and PCPF share, so g can be evaluated directly in PCI components.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from .planet import Planet


def zonal_terms(planet: Planet) -> tuple[float, float]:
    """(J2, J3) the planet's gravity model uses (zero for the terms it leaves out)."""
    j2 = planet.j2 if planet.gravity_terms in ("j2", "j2j3") else 0.0
    j3 = planet.j3 if planet.gravity_terms == "j2j3" else 0.0
    return j2, j3


def potential(planet: Planet, r) -> float:
    """Gravitational potential V at r (m, PCI or PCPF), m^2/s^2 (positive, V -> 0 at infinity)."""
    x, y, z = (float(c) for c in r)
    rn = math.sqrt(x * x + y * y + z * z)
    s = z / rn
    j2, j3 = zonal_terms(planet)
    ar = planet.radius_equatorial / rn
    return (
        planet.gm
        / rn
        * (1.0 - j2 * ar * ar * 0.5 * (3 * s * s - 1) - j3 * ar**3 * 0.5 * (5 * s**3 - 3 * s))
    )


@kernel
def gravity_xyz(
    gm: float, radius: float, j2: float, j3: float, x: float, y: float, z: float
) -> tuple[float, float, float]:
    """Gravitational acceleration (m/s^2) at (x, y, z) (m) as floats: the hot-path kernel."""
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    inv_r2 = 1.0 / r2
    mu_r3 = gm / (r2 * r)
    gx, gy, gz = -mu_r3 * x, -mu_r3 * y, -mu_r3 * z
    if j2 != 0.0 or j3 != 0.0:
        zz = z * z * inv_r2  # (z/r)^2
        a2 = radius * radius * inv_r2
        k2 = -1.5 * j2 * mu_r3 * a2
        f2 = k2 * (1.0 - 5.0 * zz)
        gx += f2 * x
        gy += f2 * y
        gz += k2 * (3.0 - 5.0 * zz) * z
        if j3 != 0.0:
            k3 = -2.5 * j3 * mu_r3 * a2 * radius / r
            sz = z / r
            f3 = k3 * (3.0 * sz - 7.0 * sz * zz)
            gx += f3 * x
            gy += f3 * y
            gz += k3 * r * (6.0 * zz - 7.0 * zz * zz - 0.6)
    return gx, gy, gz


def gravity(planet: Planet, r) -> np.ndarray:
    """Gravitational acceleration at r (m), same axes as r (PCI), m/s^2."""
    j2, j3 = zonal_terms(planet)
    return np.array(
        gravity_xyz(
            planet.gm, planet.radius_equatorial, j2, j3, float(r[0]), float(r[1]), float(r[2])
        )
    )


def gravity_gradient_torque(gm: float, r_com, inertia_C) -> np.ndarray:
    """Gravity-gradient torque about the CoM, N m: 3 mu / r^5 (r x I_C r).

    ``r_com`` CoM position relative to the planet centre and ``inertia_C`` the inertia about the
    CoM, both in the same axes; the torque comes out in those axes. Point-mass field; the J2
    correction to the gradient is of relative order J2 (1e-3) of an already small torque.
    (Markley & Crassidis 2014, eq. 3.156.)
    """
    r = np.asarray(r_com, float)
    rn2 = float(r @ r)
    Ir = np.asarray(inertia_C) @ r
    k = 3.0 * gm / (rn2 * rn2 * math.sqrt(rn2))
    return k * np.array(
        [r[1] * Ir[2] - r[2] * Ir[1], r[2] * Ir[0] - r[0] * Ir[2], r[0] * Ir[1] - r[1] * Ir[0]]
    )
