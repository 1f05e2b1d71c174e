"""Pinocchio model of a vehicle with live mass properties and centroidal diagnostics.

How propellant burn reaches Pinocchio
-------------------------------------
Pinocchio keeps mass properties in ``model.inertias`` (one spatial inertia per joint). The URDF's
tank links sit on fixed joints, so the parser merges them, with the structure links, into the
free-flyer body (joint 1). :class:`VehicleModel` therefore stores the *dry* base inertia (all
structures and fixed engines, computed from the layout) and rebuilds joint 1's inertia as

    model.inertias[1] = I_dry + sum_k I_tank_k(m_k)

whenever the tank masses change (:meth:`VehicleModel.set_tank_masses`). Every Pinocchio algorithm
rebuilds its composite inertias from ``model.inertias`` on each call, so nothing else needs
refreshing.

A flexible vehicle (``[structure]``) or one with sloshing tanks updates more bodies the same way
(:class:`FlexBodies`): each beam segment gets its dry pieces plus the part of every propellant
column inside it, each pendulum its mass and length and its hinge its height for the current
fill level, and the pendulum masses at rest are taken out of the segment holding the tank, so the
totals equal the rigid tank model's (:mod:`r2m2_pin.vehicle.slosh`, :mod:`r2m2_pin.vehicle.beam`).

Because this mutates the ``pinocchio.Model``, each :class:`VehicleModel` owns its own ``Model`` and
``Data``, parsed from the URDF text when it is created: a run, a Monte Carlo worker or a thread
builds its own ``VehicleModel`` and never shares one. Nothing in this module keeps a model at
module level.

Frames: A is the assembly (body) frame, the free-flyer's joint frame. Pinocchio's world is an
inertial frame parallel to PCI with the base placed at its origin (precision, see the project's
Pinocchio notes section 7); the inertial position of the base is kept by the simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .errors import SpecError
from .jit import kernel
from .vehicle.beam import propellant_column, slab_piece, split_part
from .vehicle.layout import VehicleLayout
from .vehicle.slosh import XI, pendulum_analog
from .vehicle.tanks import tank_state_of
from .vehicle.urdf import ROOT_LINK, layout_to_urdf

BASE_JOINT = 1


@dataclass(frozen=True)
class Centroidal:
    """Whole-vehicle mass and centroidal quantities at one configuration.

    ``com_A`` CoM in the assembly frame (m); ``com_W`` CoM relative to the base origin in world
    (PCI-parallel) axes; ``vcom_W`` inertial CoM velocity in world axes (m/s), exact for moving
    joints; ``h_G`` centroidal momentum [linear, angular] about the CoM in world axes;
    ``inertia_G_W`` locked inertia about the CoM in world axes, ``inertia_G_A`` the same in A axes.
    """

    mass: float
    com_A: np.ndarray
    com_W: np.ndarray
    vcom_W: np.ndarray
    h_G: np.ndarray
    inertia_G_W: np.ndarray
    inertia_G_A: np.ndarray

    def com_I(self, r_base_I: np.ndarray) -> np.ndarray:
        """CoM position in PCI given the base (assembly-frame origin) position r_base_I (m)."""
        return np.asarray(r_base_I) + self.com_W


def dry_base_inertia(layout: VehicleLayout) -> pin.Inertia:
    """Spatial inertia of everything rigidly attached to the base except propellant, in A."""
    total = pin.Inertia.Zero()
    for part in layout.structures:
        total += pin.Inertia(part.mass, part.com_A, part.inertia_C_A)
    for eng in layout.engines:
        if not eng.gimballed:
            R = eng.R_mount
            total += pin.Inertia(
                eng.mass,
                eng.pivot_A + R @ np.array([eng.com_offset, 0.0, 0.0]),
                R @ eng.inertia_C_E @ R.T,
            )
    return total


class VehicleModel:
    """One run's Pinocchio model and data of a vehicle (see the module docstring).

    Attributes: ``layout``; ``model``/``data`` (pinocchio); ``engine_joints`` list of
    (pitch_id, yaw_id) or None per engine; ``engine_frames``, ``fin_frames``, ``thruster_frames``
    frame ids; ``gimbal_q``/``gimbal_v`` index arrays (pitch, yaw per gimballed engine) and
    ``fin_q``/``fin_v`` (one per fin) into q and v.
    """

    def __init__(self, layout: VehicleLayout, urdf: str | None = None):
        self.layout = layout
        self.urdf = urdf if urdf is not None else layout_to_urdf(layout)
        self.model = pin.buildModelFromXML(self.urdf, pin.JointModelFreeFlyer(), "root_joint")
        self.data = self.model.createData()
        m = self.model
        self.engine_joints: list[tuple[int, int] | None] = []
        gq, gv = [], []
        for eng in layout.engines:
            if eng.gimballed:
                jp, jy = m.getJointId(f"{eng.name}_pitch"), m.getJointId(f"{eng.name}_yaw")
                self.engine_joints.append((jp, jy))
                gq += [m.idx_qs[jp], m.idx_qs[jy]]
                gv += [m.idx_vs[jp], m.idx_vs[jy]]
            else:
                self.engine_joints.append(None)
        self.gimbal_q, self.gimbal_v = np.array(gq, int), np.array(gv, int)
        self.fin_joints = [m.getJointId(f"{fin.name}_hinge") for fin in layout.fins]
        self.fin_q = np.array([m.idx_qs[j] for j in self.fin_joints], int)
        self.fin_v = np.array([m.idx_vs[j] for j in self.fin_joints], int)
        self.engine_frames = [m.getFrameId(e.name) for e in layout.engines]
        self.fin_frames = [m.getFrameId(f.name) for f in layout.fins]
        self.thruster_frames = [m.getFrameId(t.name) for t in layout.thrusters]
        self.root_frame = m.getFrameId(ROOT_LINK)
        self.inertia_dry = dry_base_inertia(layout)
        self.params_dry = np.array(self.inertia_dry.toDynamicParameters(), float)
        self.params = np.empty(10)
        self.tank_table = tank_table(layout)
        self.tank_states = np.zeros((len(layout.tanks), 7))
        self.tank_masses = np.array([t.initial_mass for t in layout.tanks], float)
        slosh = any(t.slosh is not None for t in layout.tanks)
        self.flex = FlexBodies(layout, m) if layout.beam is not None or slosh else None
        self.set_tank_masses(self.tank_masses)

    # ------------------------------------------------------------------ mass properties
    def set_tank_masses(self, masses: ArrayLike) -> None:
        """Set the propellant mass of every tank (kg, layout order) and update the base inertia.

        Dynamic parameters (m, m c, I about the frame origin) are linear in the parts, so the
        tanks are summed in a compiled kernel (:func:`base_parameters`) and Pinocchio builds one
        inertia. The tanks' :class:`~r2m2_pin.vehicle.tanks.TankState` rows are kept in
        ``tank_states`` for the variable-mass terms.
        """
        if self.flex is not None:
            self.tank_masses[:] = masses
            self.flex.update(self.model, self.tank_table, self.tank_masses, self.tank_states)
            return
        self.model.inertias[BASE_JOINT] = pin.Inertia.FromDynamicParameters(
            self.tank_parameters(masses)
        )

    def tank_parameters(self, masses: ArrayLike) -> np.ndarray:
        """The base body's dynamic parameters (10,) for tank ``masses`` (kg), the tank states
        kept, Pinocchio's model left as it is (a vehicle without flexible bodies): what
        :meth:`set_tank_masses` gives Pinocchio, for a caller that sets it itself."""
        self.tank_masses[:] = masses
        base_parameters(
            self.params_dry, self.tank_table, self.tank_masses, self.params, self.tank_states
        )
        return self.params

    def neutral(self) -> np.ndarray:
        """Configuration with the base at the origin, attitude identity and all joints at zero."""
        return pin.neutral(self.model)

    def centroidal(self, q: np.ndarray, v: np.ndarray | None = None) -> Centroidal:
        """Mass, CoM, CoM velocity, centroidal momentum and inertia at (q, v).

        ``q`` free-flyer + joint configuration (base position as given; pass the base at the
        origin for PCI-scale runs), ``v`` body-frame free-flyer velocity + joint rates.
        """
        model, data = self.model, self.data
        if v is None:
            v = np.zeros(model.nv)
        pin.ccrba(model, data, q, v)  # fills com[0], hg, Ig, Ag and oMi (not data.mass)
        com_world = data.com[0].copy()
        mass = float(data.Ig.mass)
        vcom = data.hg.linear / mass
        R_WA = data.oMi[BASE_JOINT].rotation
        p_WA = data.oMi[BASE_JOINT].translation
        inertia_w = data.Ig.inertia.copy()
        return Centroidal(
            mass=mass,
            com_A=R_WA.T @ (com_world - p_WA),
            com_W=com_world - p_WA,
            vcom_W=np.array(vcom),
            h_G=data.hg.vector.copy(),
            inertia_G_W=inertia_w,
            inertia_G_A=R_WA.T @ inertia_w @ R_WA,
        )


def tank_table(layout: VehicleLayout) -> np.ndarray:
    """(n_tanks, 8) kernel table per tank: origin in A (m, 3), burn code, radius, length (m),
    propellant density (kg/m^3), capacity (kg)."""
    rows = []
    for t in layout.tanks:
        g = t.geometry
        rows.append((*t.origin_A, g.burn_code, g.radius, g.length, g.density, g.capacity))
    return np.array(rows, float).reshape(-1, 8)


@kernel
def base_parameters(params_dry, tanks, masses, params, states) -> None:
    """Dynamic parameters of the base body, dry + propellant, into ``params`` (10,): mass (kg),
    first moments (kg m), second moments about the base origin (kg m^2, Pinocchio's order xx xy
    yy xz yz zz); each tank's TankState into the rows of ``states`` (n_tanks, 7).

    ``params_dry`` (10,) dry parameters, ``tanks`` the :func:`tank_table`, ``masses`` (kg).
    A tank's propellant axis is the tank's x-axis, parallel to A's, at the origin row of
    ``tanks``; its inertia is diagonal in A (axial about x, transverse about y and z).
    """
    m0, mx, my, mz = params_dry[0], params_dry[1], params_dry[2], params_dry[3]
    ixx, ixy, iyy = params_dry[4], params_dry[5], params_dry[6]
    ixz, iyz, izz = params_dry[7], params_dry[8], params_dry[9]
    for k in range(tanks.shape[0]):
        row = tanks[k]
        st = tank_state_of(int(row[3]), row[4], row[5], row[6], row[7], masses[k])
        ox, oy, oz = row[0], row[1], row[2]
        m = st.mass
        cx = ox + st.com_x
        m0 += m
        mx += m * cx
        my += m * oy
        mz += m * oz
        ixx += st.i_axial + m * (oy * oy + oz * oz)  # second moments about the frame origin
        ixy -= m * cx * oy
        iyy += st.i_transverse + m * (cx * cx + oz * oz)
        ixz -= m * cx * oz
        iyz -= m * oy * oz
        izz += st.i_transverse + m * (cx * cx + oy * oy)
        for i in range(7):
            states[k, i] = st[i]
    params[0], params[1], params[2], params[3] = m0, mx, my, mz
    params[4], params[5], params[6] = ixx, ixy, iyy
    params[7], params[8], params[9] = ixz, iyz, izz


class FlexBodies:
    """The bodies whose mass properties follow the propellant on a flexible or sloshing vehicle:
    beam segments (one, the base, without a beam) and pendulums (see the module docstring).

    ``seg_joints`` joint of each segment (the base first); ``frames`` x of each segment frame in
    A (m); ``bounds`` (S, 2) the segments' x ranges; ``dry`` (S, 10) dry dynamic parameters in
    the segment frames; ``slosh`` (P, 5) per pendulum: tank, root xi, home segment, damping
    ratio, tank radius; ``bob`` (P, 4) after an update: mass (kg), length (m), hinge x in the
    home segment's frame (m), rest height of the mass in A (m).
    """

    def __init__(self, layout: VehicleLayout, model: pin.Model):
        beam = layout.beam
        n_seg = beam.segments if beam is not None else 1
        self.seg_joints = [BASE_JOINT] + [model.getJointId(f"bend{k}_z") for k in range(1, n_seg)]
        self.frames = beam.frames if beam is not None else np.zeros(1)
        self.bounds = beam.bounds if beam is not None else np.array([[-np.inf, np.inf]])
        dry = [pin.Inertia.Zero() for _ in range(n_seg)]

        def add(k: int, mass, com_A, inertia_A) -> None:
            f = np.array([self.frames[k], 0.0, 0.0])
            dry[k] += pin.Inertia(float(mass), np.asarray(com_A, float) - f, inertia_A)

        for part in layout.structures:
            v = part.visual
            if beam is None:
                add(0, part.mass, part.com_A, part.inertia_C_A)
                continue
            x0, x1 = v.x_bottom, v.x_bottom + v.length
            for k, mass, com, inertia in split_part(
                part.mass, part.com_A, part.inertia_C_A, x0, x1, beam
            ):
                add(k, mass, com, inertia)
        for eng in layout.engines:
            if not eng.gimballed:
                R = eng.R_mount
                k = beam.segment_of(eng.pivot_A[0]) if beam is not None else 0
                com = eng.pivot_A + R @ np.array([eng.com_offset, 0.0, 0.0])
                add(k, eng.mass, com, R @ eng.inertia_C_E @ R.T)
        empty = [k for k, d in enumerate(dry) if not d.mass > 0.0]
        if beam is not None and empty:
            lo = beam.x_bottom + empty[0] * beam.length
            hi = beam.x_bottom + (empty[-1] + 1) * beam.length
            raise SpecError(
                layout.source, "structure.segments", n_seg,
                f"{len(empty)} of the beam's segments (x = {lo:.3g} to {hi:.3g} m) hold no dry "
                "structure and would be massless: use fewer segments",
            )  # fmt: skip
        self.dry = np.array([d.toDynamicParameters() for d in dry], float).reshape(n_seg, 10)
        rows, self.hinges, self.hinge_joints, self.bob_joints = [], [], [], []
        for i, tank in enumerate(layout.tanks):
            if tank.slosh is None:
                continue
            g = tank.geometry
            full = tank_state_of(g.burn_code, g.radius, g.length, g.density, g.capacity,
                                 tank.initial_mass)  # fmt: skip
            home = beam.segment_of(tank.origin_A[0] + full.com_x) if beam is not None else 0
            for n in range(tank.slosh.modes):
                rows.append((i, XI[n], home, tank.slosh.damping_ratio, g.radius))
                name = f"{tank.name}_slosh{n + 1}"
                self.hinge_joints.append(model.getJointId(f"{name}_y"))
                self.hinges.append(model.jointPlacements[self.hinge_joints[-1]])
                self.bob_joints.append(model.getJointId(f"{name}_z"))
        self.slosh = np.array(rows, float).reshape(-1, 5)
        self.params = np.zeros((n_seg, 10))
        self.bob_params = np.zeros((len(rows), 10))
        self.bob = np.zeros((len(rows), 4))
        self._offsets = [
            np.array([0.0, *layout.tanks[int(r[0])].origin_A[1:]]) for r in rows
        ]  # hinge translation buffers (x set each update)

    def update(self, model: pin.Model, tanks, masses, states) -> None:
        """Set the segments' and pendulums' inertias and the hinges' heights for ``masses``."""
        flex_parameters(
            self.dry, self.frames, self.bounds, tanks, masses, self.slosh, self.params,
            self.bob_params, self.bob, states,
        )  # fmt: skip
        inertias = model.inertias
        for k, j in enumerate(self.seg_joints):
            inertias[j] = pin.Inertia.FromDynamicParameters(self.params[k])
        for p, j in enumerate(self.bob_joints):
            inertias[j] = pin.Inertia.FromDynamicParameters(self.bob_params[p])
            t = self._offsets[p]
            t[0] = self.bob[p, 2]
            self.hinges[p].translation = t


@kernel
def _add_body(row, m, cx, cy, cz, i_xx, i_yy, i_zz) -> None:
    """Add a body of mass m (kg) at (cx, cy, cz) (m) with a diagonal inertia about its CoM
    (kg m^2) to the dynamic parameters ``row`` (10,) about the frame origin."""
    row[0] += m
    row[1] += m * cx
    row[2] += m * cy
    row[3] += m * cz
    row[4] += i_xx + m * (cy * cy + cz * cz)
    row[5] -= m * cx * cy
    row[6] += i_yy + m * (cx * cx + cz * cz)
    row[7] -= m * cx * cz
    row[8] -= m * cy * cz
    row[9] += i_zz + m * (cx * cx + cy * cy)


#: the smallest pendulum mass (kg): an empty tank's pendulum keeps the mass matrix regular
MIN_BOB_MASS = 1.0e-3


@kernel
def flex_parameters(dry, frames, bounds, tanks, masses, slosh, params, bob_params, bob, states):
    """Dynamic parameters of the segments (``params`` (S, 10)) and pendulums (``bob_params``
    (P, 10), in the hinge frame: the mass at (-L, 0, 0)) and the pendulum data ``bob`` (P, 4)
    for tank ``masses`` (kg); each tank's TankState into ``states``. Arguments as in
    :class:`FlexBodies` and :func:`tank_table`."""
    n_seg = dry.shape[0]
    for s in range(n_seg):
        for i in range(10):
            params[s, i] = dry[s, i]
    for k in range(tanks.shape[0]):
        row = tanks[k]
        code, R, L, rho = int(row[3]), row[4], row[5], row[6]
        st = tank_state_of(code, R, L, rho, row[7], masses[k])
        for i in range(7):
            states[k, i] = st[i]
        m = st.mass
        if m <= 0.0:
            continue
        depth = m / (rho * math.pi * R * R)
        lo, hi = propellant_column(code, L, depth)
        lo, hi = lo + row[0], hi + row[0]
        radial = st.i_transverse / m - (hi - lo) * (hi - lo) / 12.0
        for s in range(n_seg):
            mp, c, spread = slab_piece(m, lo, hi, bounds[s, 0], bounds[s, 1])
            if mp > 0.0:
                it = mp * radial + spread
                _add_body(params[s], mp, c - frames[s], row[1], row[2], st.i_axial * mp / m, it, it)
    for p in range(slosh.shape[0]):
        k, xi, home = int(slosh[p, 0]), slosh[p, 1], int(slosh[p, 2])
        row = tanks[k]
        R, rho = row[4], row[6]
        m = states[k, 0]
        fraction, length, height = pendulum_analog(xi, R, m / (rho * math.pi * R * R))
        m1 = max(fraction * m, MIN_BOB_MASS)
        x_mass = row[0] + height
        f = frames[home]
        bob[p, 0], bob[p, 1], bob[p, 2], bob[p, 3] = m1, length, x_mass + length - f, x_mass
        _add_body(params[home], -m1, x_mass - f, row[1], row[2], 0.0, 0.0, 0.0)
        b = bob_params[p]
        b[0], b[1], b[2], b[3] = m1, -m1 * length, 0.0, 0.0
        i_t = m1 * length * length
        b[4], b[5], b[6], b[7], b[8], b[9] = 0.0, 0.0, i_t, 0.0, 0.0, i_t


def com_and_velocity(vm: VehicleModel, q: np.ndarray, v: np.ndarray):
    """Hot-path CoM query: (com_W, vcom_W), world axes, relative to the base origin / inertial.

    One ``centerOfMass`` call (about 1 us); ``vcom`` is exact for moving joints.
    """
    com = pin.centerOfMass(vm.model, vm.data, q, v)
    return com, vm.data.vcom[0]
