"""Propellant tank models for the five burn types of paper Fig. 6 (section 2.5.2).

A tank is a cylinder of radius R and length L along its own x-axis, from x = 0 (aft end, the
nozzle side) to x = L, filled with propellant of density rho. Its state is the remaining mass m;
everything else is a closed-form function of m (Gäßler et al., EUCASS 2022, ref. [16] of the paper):

=============  ======================================  =====================================
burn type      remaining propellant                    use
=============  ======================================  =====================================
uniform        full cylinder, density m / (pi R^2 L)   liquid, pump/pressure fed (idealised)
end            top slab [L - h, L], h = m/(rho pi R^2)  solid, cigarette burn from the aft face
inverse_end    bottom slab [0, h]                       liquid draining under acceleration
centripetal    solid cylinder of radius r, shrinking    solid, burning inward from the case
centrifugal    hollow cylinder, bore r growing to R     solid, internal bore burning outward
=============  ======================================  =====================================

Each function returns the CoM position along the tank axis (m, from the aft end), the axial and
transverse moments of inertia about the tank's own CoM (kg m^2), and their derivatives with
respect to m. The inertia's time derivative is dI/dt = dI/dm * mdot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from ..jit import kernel

BURN_TYPES = ("uniform", "end", "inverse_end", "centripetal", "centrifugal")


class TankState(NamedTuple):
    """Mass properties of the propellant in one tank, tank axes (x along the axis).

    ``com_x`` m from the aft end; ``i_axial``, ``i_transverse`` kg m^2 about the propellant CoM;
    ``d*_dm`` their derivatives with respect to the propellant mass (per kg).
    """

    mass: float
    com_x: float
    i_axial: float
    i_transverse: float
    dcom_x_dm: float
    di_axial_dm: float
    di_transverse_dm: float


@dataclass(frozen=True)
class TankGeometry:
    """Cylinder of ``radius`` and ``length`` (m), propellant ``density`` (kg/m^3)."""

    burn: str
    radius: float
    length: float
    density: float
    capacity: float = field(init=False)  # mass of a completely full tank, kg
    burn_code: int = field(init=False)  # index of ``burn`` in BURN_TYPES (for the kernels)

    def __post_init__(self):
        if self.burn not in BURN_TYPES:
            raise ValueError(f"unknown burn type {self.burn!r} (one of {', '.join(BURN_TYPES)})")
        object.__setattr__(self, "capacity", self.density * math.pi * self.radius**2 * self.length)
        object.__setattr__(self, "burn_code", BURN_TYPES.index(self.burn))


def tank_state(geometry: TankGeometry, mass: float) -> TankState:
    """Closed-form mass properties of ``mass`` kg of propellant left in the tank (see
    :func:`tank_state_of`)."""
    g = geometry
    return tank_state_of(g.burn_code, g.radius, g.length, g.density, g.capacity, float(mass))


@kernel
def tank_state_of(
    burn_code: int, R: float, L: float, rho: float, capacity: float, mass: float
) -> TankState:
    """Mass properties of ``mass`` kg left in a tank of burn type ``BURN_TYPES[burn_code]``,
    radius ``R``, length ``L`` (m), propellant density ``rho`` (kg/m^3), ``capacity`` (kg).

    ``mass`` is clipped to [0, capacity]; the formulas are exact cylinder / hollow-cylinder
    results (e.g. centrifugal: I_axial = m (R^2 + r^2)/2,
    I_transverse = m ((R^2 + r^2)/4 + L^2/12)).
    """
    m = min(max(mass, 0.0), capacity)
    R2 = R * R
    if burn_code == 0:  # uniform
        k = R2 / 4.0 + L * L / 12.0
        return TankState(m, 0.5 * L, 0.5 * m * R2, m * k, 0.0, 0.5 * R2, k)
    if burn_code == 1 or burn_code == 2:  # end, inverse_end
        per_length = 1.0 / (rho * math.pi * R2)  # dh/dm
        h = m * per_length
        it = m * (R2 / 4.0 + h * h / 12.0)
        dit = R2 / 4.0 + h * h / 4.0
        if burn_code == 2:
            return TankState(m, 0.5 * h, 0.5 * m * R2, it, 0.5 * per_length, 0.5 * R2, dit)
        return TankState(m, L - 0.5 * h, 0.5 * m * R2, it, -0.5 * per_length, 0.5 * R2, dit)
    if burn_code == 3:  # centripetal
        r2 = m / (rho * math.pi * L)
        return TankState(
            m,
            0.5 * L,
            0.5 * m * r2,
            m * (r2 / 4.0 + L * L / 12.0),
            0.0,
            r2,
            0.5 * r2 + L * L / 12.0,
        )
    if burn_code == 4:  # centrifugal
        r2 = max(R2 - m / (rho * math.pi * L), 0.0)  # bore radius squared
        s = R2 + r2
        return TankState(
            m, 0.5 * L, 0.5 * m * s, m * (s / 4.0 + L * L / 12.0), 0.0, r2, 0.5 * r2 + L * L / 12.0
        )
    raise ValueError("unknown burn type code")
