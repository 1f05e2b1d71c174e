"""The constant tables of the force kernel, declared once: a field per table leaf, typed with
its dimensions (r2m2_pin.packing), from which the packed layout, its packing and its compiled
unpacking follow."""

from __future__ import annotations

from typing import NamedTuple

from .aero.database import AeroTables
from .packing import F1, F2


class ForceTables(NamedTuple):
    """Constant data of one plant for r2m2_pin.forces.applied_forces; each field's type is its
    declaration for the packed layout (r2m2_pin.packing: F1, F2, F3 float arrays of 1 to 3
    dimensions, I1 integers, or a nested table).

    ``env`` (len(ENV_FIELDS),) options and planet constants; ``aero`` the packed body database
    (a placeholder when there is none); ``drag`` (2, n) Mach and C_D of the exact drag model
    (:func:`~r2m2_pin.aero.loads.drag_force`); ``fins`` the :func:`fin_table`; ``exhaust`` the
    variable-mass exhaust table; ``fixed_wrench``
    (n_engines, 6) base wrench per newton of a fixed engine (zero rows for gimballed ones);
    ``g0_isp`` (n_engines,) m/s; ``exit_area`` (n_engines,) m^2; ``feed`` (n_tanks, n_engines);
    ``tanks`` the model's tank table; ``joints`` the servo table; ``A B C D`` engine dynamics;
    ``rcs_wrench`` (n_thrusters, 6) base wrench of each open thruster; ``wind_profile``,
    ``wind_gusts``, ``wind_turbulence``, ``wind_params`` the scenario's wind
    (:func:`r2m2_pin.environment.wind.pack`).
    """

    env: F1
    aero: AeroTables
    drag: F2
    fins: F2
    exhaust: F2
    fixed_wrench: F2
    g0_isp: F1
    exit_area: F1
    feed: F2
    tanks: F2
    joints: F2
    A: F2
    B: F2
    C: F2
    D: F2
    rcs_wrench: F2
    wind_profile: F2
    wind_gusts: F2
    wind_turbulence: F2
    wind_params: F1
