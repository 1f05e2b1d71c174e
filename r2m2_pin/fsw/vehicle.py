"""What the flight software knows of the vehicle: the spec's nominal values, never the truth.

A campaign disperses the vehicle the plant flies (thrust, Isp, loads, dry mass, mounting); the
flight computer carries the values it was designed with. :class:`VehicleData` holds them, built
once at set-up from the undispersed layout, and is itself a message on the flight software's
bus: a separation or a phase that changes the aerodynamic regime publishes a new one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..forces import ENV_FIELDS
from ..propulsion import build_propulsion, usable_propellant
from ..vehicle.layout import VehicleLayout, without

MASS_POINTS = 41  # samples of the nominal mass properties along the burn


def mass_table(vm, loads, residuals, feed) -> np.ndarray:
    """(MASS_POINTS, 7): mass (kg), CoM (m, A) and diagonal inertia about the CoM (kg m^2) of
    ``vm`` as the tanks drain from ``loads`` in proportion to their share of the engines' flow
    (``feed`` (tanks, engines)), until the first reaches its residual (kg); the tanks are left
    at ``loads``."""
    loads, residuals = np.asarray(loads, float), np.asarray(residuals, float)
    share = np.asarray(feed, float).sum(axis=1) if len(loads) else np.zeros(0)
    total = share.sum()
    share = share / total if total > 0.0 else share
    usable = usable_propellant(loads, residuals, feed) if len(loads) else 0.0
    out = np.empty((MASS_POINTS, 7))
    for i, burnt in enumerate(np.linspace(0.0, usable, MASS_POINTS)):
        if len(loads):
            vm.set_tank_masses(np.maximum(loads - share * burnt, residuals))
        c = vm.centroidal(vm.neutral())
        out[i, 0], out[i, 1:4], out[i, 4:7] = c.mass, c.com_A, np.diag(c.inertia_G_A)
    if len(loads):
        vm.set_tank_masses(loads)
    return out


@dataclass(frozen=True, eq=False)
class VehicleData:
    """Nominal vehicle data (SI units, assembly frame A).

    ``layout`` the undispersed layout; ``planet`` the planet model; ``env`` the environment
    constants of the compiled kernels (r2m2_pin.forces.ENV_FIELDS, aerodynamic scales at 1) for
    predictions; ``aero`` the aerodynamic table of the current regime (None: none);
    ``thrust_max`` full vacuum thrust per engine (N); ``gimballed_index`` the gimballed engines;
    ``angle_max`` (rad) the deflection limits, two per gimballed engine then one per fin;
    ``residual`` unusable mass per tank (kg); ``feed`` (tanks, engines) kg of tank per kg of
    engine propellant; ``inertia_full``/``inertia_empty`` (kg m^2, diagonal about the CoM) and
    ``mass_full``/``mass_empty`` (kg) and ``com_full``/``com_empty`` (m, A) of the stack at full
    and residual loads; ``mass_table`` (MASS_POINTS, 7) the stack's mass (kg, decreasing), CoM
    (m, A) and diagonal inertia about it (kg m^2) as the nominal loads drain at the engines'
    mixture ratios (r2m2_pin.propulsion.usable_propellant), from full to the first residual.
    """

    layout: VehicleLayout
    planet: object
    env: np.ndarray
    aero: object | None
    thrust_max: np.ndarray
    gimballed_index: np.ndarray
    angle_max: np.ndarray
    residual: np.ndarray
    feed: np.ndarray
    inertia_full: np.ndarray
    inertia_empty: np.ndarray
    mass_full: float
    mass_empty: float
    com_full: np.ndarray
    com_empty: np.ndarray
    mass_table: np.ndarray | None = None

    @property
    def ne(self) -> int:
        return len(self.layout.engines)

    @property
    def ng(self) -> int:
        """Gimbal angles (two per gimballed engine)."""
        return 2 * len(self.gimballed_index)

    @property
    def nf(self) -> int:
        return len(self.layout.fins)

    @property
    def nr(self) -> int:
        return len(self.layout.thrusters)

    @staticmethod
    def build(layout: VehicleLayout, options, env: np.ndarray, model=None) -> VehicleData:
        """From the nominal ``layout`` and the run's PlantOptions (planet, table, throttle
        limits); ``env`` the kernels' environment constants; ``model`` a VehicleModel of
        ``layout`` to reuse (else one is built)."""
        from ..model import VehicleModel

        env = np.array(env, float)
        env[ENV_FIELDS.index("cx_scale")] = env[ENV_FIELDS.index("cn_scale")] = 1.0
        prop = build_propulsion(layout, options.engine_dynamics, options.min_throttle)
        engines = layout.engines
        gimballed = [e for e in engines if e.gimballed]
        vm = model if model is not None else VehicleModel(layout)
        loads = [t.initial_mass for t in layout.tanks]
        full = vm.centroidal(vm.neutral())
        vm.set_tank_masses([t.residual_mass for t in layout.tanks])
        empty = vm.centroidal(vm.neutral())
        table = mass_table(vm, loads, [t.residual_mass for t in layout.tanks], prop.feed)
        vm.set_tank_masses(loads)
        return VehicleData(
            layout=layout,
            planet=options.planet,
            env=env,
            aero=options.aero,
            thrust_max=np.array([e.thrust_max for e in engines], float),
            gimballed_index=np.array([k for k, e in enumerate(engines) if e.gimballed], int),
            angle_max=np.r_[
                np.repeat([e.gimbal_max for e in gimballed], 2),
                [f.max_deflection for f in layout.fins],
            ].astype(float),
            residual=np.array([t.residual_mass for t in layout.tanks], float),
            feed=prop.feed,
            inertia_full=np.diag(full.inertia_G_A).copy(),
            inertia_empty=np.diag(empty.inertia_G_A).copy(),
            mass_full=float(full.mass),
            mass_empty=float(empty.mass),
            com_full=np.array(full.com_A, float),
            com_empty=np.array(empty.com_A, float),
            mass_table=table,
        )

    @staticmethod
    def of(plant) -> VehicleData:
        """The data of a plant's own layout: the nominal vehicle of an undispersed flight (set-up
        and design work; flight software gets it as a message, never the plant)."""
        return VehicleData.build(plant.layout, plant.options, plant.tables.env, plant.vm)

    def without(self, dropped: set[str], options) -> VehicleData:
        """The data of what remains after dropping the structures ``dropped`` (a separation),
        on the current aerodynamic table."""
        rest = VehicleData.build(without(self.layout, dropped), options, self.env)
        return replace(rest, aero=self.aero)

    def with_aero(self, aero) -> VehicleData:
        """The same vehicle in another aerodynamic regime (a mission phase's table)."""
        return replace(self, aero=aero)
