"""The plant: 6-DoF articulated, variable-mass flight dynamics on Pinocchio (paper 2.3-2.6).

State (see :class:`StateLayout`): Pinocchio configuration ``q`` (free flyer with the base =
assembly-frame origin in PCI, quaternion x y z w, then gimbal and fin angles), velocity ``v``
(base linear and angular velocity in body axes, inertial; joint rates) and ``x`` = tank masses,
engine-dynamics states, RCS valve states.

Method. Gimbal and fin joints are driven kinematically by their actuator models
(:mod:`r2m2_pin.actuators`). The base is the only free body, so with the joint accelerations a_j
prescribed the equations of motion M [a_b; a_j] + h = [f_b; tau_j] give
    a_b = -M_bb^-1 (M_bj a_j + h_b - f_b) = -Y^-1 tau_b,
where tau_b is the base part of RNEA(q, v, [0; a_j], fext) and Y = M_bb is the composite
inertia of the whole vehicle at the base (``data.Ycrb[1]`` after CRBA). This is exact, and the
actuator hinge torques come from a second RNEA with the full acceleration (outputs only).
Pinocchio sees the base at the origin (precision, see the Pinocchio notes section 7); uniform
gravity evaluated at the CoM and LOCAL external forces make the dynamics translation-invariant.

Forces: thrust along each engine frame's x-axis at its pivot (``fext`` of the yaw joint); fin
normal forces at their centres of pressure (``fext`` of the hinge joint); aerodynamic body load,
RCS, Coriolis force, inertia-rate and jet-damping couples and the optional gravity-gradient couple
on the base joint, with forces that the paper applies "at the CoM" placed at Pinocchio's exact
CoM (a force F at c contributes the moment c x F about the base origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .actuators import ActuatorBank, ServoParams
from .aero.database import AeroDatabase
from .aero.loads import ZERO_LOADS, aero_state, body_loads, fin_load
from .environment.atmosphere import VACUUM, coesa1976
from .environment.frames import pcpf_to_geodetic
from .environment.gravity import gravity_gradient_torque, gravity_xyz
from .environment.planet import EARTH, G0, Planet
from .environment.wind import Wind
from .model import BASE_JOINT, VehicleModel
from .propulsion import (
    EngineDynamics,
    applied_thrust,
    build_propulsion,
)
from .variable_mass import TankRates, inertia_rate
from .vehicle.layout import VehicleLayout
from .vehicle.tanks import tank_state


@dataclass(frozen=True)
class PlantOptions:
    """Physical options of a run (all switchable; defaults as in the paper plus our extras)."""

    planet: Planet = EARTH
    atmosphere: str = "coesa1976"  # or "vacuum"
    wind: Wind | None = None
    aero: AeroDatabase | None = None
    fins_aero: bool = True
    cx_scale: float = 1.0
    cn_scale: float = 1.0
    gravity_gradient: bool = False
    engine_dynamics: EngineDynamics = EngineDynamics()
    min_throttle: float = 0.0
    pressure_correction: bool = False
    rcs_valve_time_constant: float = 0.0
    gimbal_servo: ServoParams = ServoParams()
    fin_servo: ServoParams = ServoParams(30.0, 0.8)
    inertia_rate: bool = True
    jet_damping: bool = True
    coriolis: bool = True


@dataclass
class Commands:
    """Actuator commands held over a controller period: throttle per engine (0..1), gimbal
    angles (pitch, yaw per gimballed engine, rad, in ``Plant.gimbal_q`` order), fin deflections
    (rad), RCS on/off per thruster."""

    throttle: np.ndarray
    gimbal: np.ndarray
    fins: np.ndarray
    rcs: np.ndarray


@dataclass
class Failures:
    """Failure state: engine derating xi (1 = nominal, 0 = lost), engines shut down (depleted or
    cut off), RCS thrusters stuck closed. Joint jams live in the actuator bank."""

    derating: np.ndarray
    engine_on: np.ndarray
    rcs_stuck: np.ndarray


@dataclass(frozen=True)
class HeldInputs:
    """What stays constant between controller samples and events (see :meth:`Plant.hold`)."""

    thrust_cmd: np.ndarray
    thrust_list: list
    targets: list
    jammed: list
    rcs_open: np.ndarray
    rcs_wrench: tuple
    engine_on: np.ndarray
    rcs_any: bool
    rcs_ok: np.ndarray
    engine_on_list: list


@dataclass(frozen=True)
class StateLayout:
    """Slices of the extra state vector x: tank masses, engine states, valve states."""

    n_tanks: int
    n_engine_states: int
    n_valves: int

    @property
    def tanks(self) -> slice:
        return slice(0, self.n_tanks)

    @property
    def engine(self) -> slice:
        return slice(self.n_tanks, self.n_tanks + self.n_engine_states)

    @property
    def valves(self) -> slice:
        a = self.n_tanks + self.n_engine_states
        return slice(a, a + self.n_valves)

    @property
    def size(self) -> int:
        return self.n_tanks + self.n_engine_states + self.n_valves


@dataclass
class Detail:
    """Everything the right-hand side computed, for outputs (not produced in the hot path)."""

    values: dict = field(default_factory=dict)


class Plant:
    """Fixed data and scratch buffers of one run's dynamics (one per run; never shared)."""

    def __init__(
        self,
        layout: VehicleLayout,
        options: PlantOptions = PlantOptions(),
        vehicle: VehicleModel | None = None,
    ):
        self.layout = layout
        self.options = options
        self.vm = vehicle or VehicleModel(layout)
        model = self.vm.model
        self.model, self.data = model, self.vm.data
        self.nq, self.nv = model.nq, model.nv
        self.prop = build_propulsion(
            layout, options.engine_dynamics, options.min_throttle, options.pressure_correction
        )
        engines, fins = layout.engines, layout.fins
        ne, nf, nr, nt = len(engines), len(fins), len(layout.thrusters), len(layout.tanks)
        self.ne, self.nf, self.nr, self.nt = ne, nf, nr, nt
        valves = nr if options.rcs_valve_time_constant > 0.0 else 0
        self.state_layout = StateLayout(nt, self.prop.n_states, valves)

        gimballed = [e for e in engines if e.gimballed]
        self.gimballed_index = np.array([k for k, e in enumerate(engines) if e.gimballed], int)
        self.gimbal_q, self.gimbal_v = self.vm.gimbal_q, self.vm.gimbal_v
        self.fin_q, self.fin_v = self.vm.fin_q, self.vm.fin_v
        self.joint_q = np.r_[self.gimbal_q, self.fin_q].astype(int)
        self.joint_v = np.r_[self.gimbal_v, self.fin_v].astype(int)
        self.actuators = ActuatorBank.build(
            np.repeat([e.gimbal_max for e in gimballed], 2),
            np.repeat([e.gimbal_rate_max for e in gimballed], 2),
            [f.max_deflection for f in fins],
            [f.rate_max for f in fins],
            options.gimbal_servo,
            options.fin_servo,
        )

        # Engines: joints for thrust, geometry for variable-mass effects.
        self.engine_yaw_joint = [j[1] if j is not None else None for j in self.vm.engine_joints]
        self.unit_thrust = pin.Force(np.array([1.0, 0.0, 0.0]), np.zeros(3))
        fixed = [k for k, e in enumerate(engines) if not e.gimballed]
        self.fixed_engines = fixed
        self.fixed_wrench = np.array(
            [
                np.r_[
                    engines[k].R_mount[:, 0], np.cross(engines[k].pivot_A, engines[k].R_mount[:, 0])
                ]
                for k in fixed
            ]
        ).reshape(-1, 6)
        self.pivot = np.array([e.pivot_A for e in engines]).reshape(-1, 3)
        self.exit_offset = np.array([e.exit_offset for e in engines], float)
        self.exit_radius = np.array([e.exit_radius for e in engines], float)
        self.gimbal_pitch_q = np.zeros(ne, int)
        self.gimbal_yaw_q = np.zeros(ne, int)
        for k, joints in enumerate(self.vm.engine_joints):
            if joints is not None:
                self.gimbal_pitch_q[k] = model.idx_qs[joints[0]]
                self.gimbal_yaw_q[k] = model.idx_qs[joints[1]]
        self.has_gimbal = np.array([e.gimballed for e in engines], bool)

        # Fins: unit forces at the centre of pressure (fin hinge frame), geometry.
        self.fin_joints = self.vm.fin_joints
        self.fin_unit = [
            pin.Force(np.array([0.0, 0.0, 1.0]), np.array([f.cp_F[1], -f.cp_F[0], 0.0]))
            for f in fins
        ]
        self.fin_cp = [tuple(float(c) for c in f.cp_F) for f in fins]
        self.fin_R0 = [f.R_A_F for f in fins]

        # RCS: base-frame unit wrenches (force -z_T at the thruster position).
        w = []
        for t in layout.thrusters:
            force = -t.R_A_T[:, 2]
            w.append(np.r_[force, np.cross(t.position_A, force)] * t.thrust_max)
        self.rcs_wrench = np.array(w).reshape(-1, 6)

        # Hot-path tables as plain floats (see rhs).
        self.engine_geom = []
        for k, e in enumerate(engines):
            pitch_q = int(self.gimbal_pitch_q[k]) if e.gimballed else -1
            yaw_q = int(self.gimbal_yaw_q[k]) if e.gimballed else -1
            mount = None if np.allclose(e.R_mount, np.eye(3)) else tuple(e.R_mount.ravel().tolist())
            self.engine_geom.append(
                (
                    float(e.pivot_A[0]),
                    float(e.pivot_A[1]),
                    float(e.pivot_A[2]),
                    float(e.exit_offset),
                    0.25 * e.exit_radius**2,
                    pitch_q,
                    yaw_q,
                    mount,
                )
            )
        self.g0_isp = [G0 * e.isp for e in engines]
        self.feeders = [[(e, s) for e, s in enumerate(row.tolist()) if s] for row in self.prop.feed]
        self.zeros_e = [0.0] * ne
        self.fin_geom = [
            (
                float(f.cp_F[0]),
                float(f.cp_F[1]),
                float(f.cp_F[2]),
                f.cn_max * f.area,
                tuple(float(c) for c in f.R_A_F.ravel()),
            )
            for f in fins
        ]
        self.fin_qi = [int(i) for i in self.fin_q]
        self.fin_table = [
            (j, qi, cp, geom[4], f.area, f.cn_max, unit)
            for j, qi, cp, geom, f, unit in zip(
                self.fin_joints, self.fin_qi, self.fin_cp, self.fin_geom, fins, self.fin_unit
            )
        ]
        self.joint_index = list(zip(self.joint_q.tolist(), self.joint_v.tolist()))
        bank = self.actuators
        self.wn2 = bank.wn2.tolist()
        self.c_damp = bank.two_zeta_wn.tolist()
        self.c_stiff = (10.0 * bank.two_zeta_wn).tolist()
        self.rate_max = bank.rate_max.tolist()
        self.angle_max = bank.angle_max.tolist()
        self._thrust_max = self.prop.thrust_max.tolist()
        self._angle_max = self.actuators.angle_max.tolist()
        self.joint_table = [
            (iq, iv, w2 / c, c, rm)
            for (iq, iv), w2, c, rm in zip(self.joint_index, self.wn2, self.c_damp, self.rate_max)
        ]
        dyn = options.engine_dynamics
        self._first_order = 1.0 / dyn.time_constant if dyn.kind == "first_order" else None
        self.tank_rates = TankRates(layout)
        self._sl_tanks = self.state_layout.tanks
        self._x_size = self.state_layout.size
        self._thrust_set = [None] * ne
        self.residual = [t.residual_mass for t in layout.tanks]
        self.fext = pin.StdVec_Force()
        self.fext.extend([pin.Force.Zero() for _ in range(model.njoints)])
        self.zero_force = pin.Force.Zero()
        self.q_local = pin.neutral(model)
        self.a_full = np.zeros(self.nv)
        self.atmosphere = coesa1976 if options.atmosphere == "coesa1976" else (lambda z: VACUUM)
        planet = options.planet
        j2 = planet.j2 if planet.gravity_terms in ("j2", "j2j3") else 0.0
        j3 = planet.j3 if planet.gravity_terms == "j2j3" else 0.0
        self._gravity_args = (planet.gm, planet.radius_equatorial, j2, j3)

    # ------------------------------------------------------------------ helpers
    def initial_x(self) -> np.ndarray:
        """Extra state at the start: initial tank loads, engines at rest, valves closed."""
        x = np.zeros(self.state_layout.size)
        x[self.state_layout.tanks] = [t.initial_mass for t in self.layout.tanks]
        return x

    def hold(self, cmd: Commands, failures: Failures) -> HeldInputs:
        """Inputs constant over a controller period (zero-order hold), prepared once: commanded
        thrust per engine (F = xi delta F_max, delta clipped to [min_throttle, 1], 0 = off),
        clipped joint targets, RCS wrench of the open valves. Plain floats: it runs at the
        controller rate."""
        prop = self.prop
        low = prop.min_throttle
        on = failures.engine_on.tolist()
        thrust = [
            (min(max(d, low), 1.0) * xi * fmax if d > 0.0 and ok else 0.0)
            for d, xi, fmax, ok in zip(
                np.asarray(cmd.throttle, float).tolist(),
                failures.derating.tolist(),
                self._thrust_max,
                on,
            )
        ]
        limits = self._angle_max
        targets = [
            min(max(c, -m), m)
            for c, m in zip(
                list(np.asarray(cmd.gimbal, float).tolist())
                + list(np.asarray(cmd.fins, float).tolist()),
                limits,
            )
        ]
        rcs_open = np.asarray(cmd.rcs, bool) & ~failures.rcs_stuck
        any_rcs = bool(rcs_open.any())
        wrench = (
            tuple((rcs_open.astype(float) @ self.rcs_wrench).tolist()) if any_rcs else (0.0,) * 6
        )
        return HeldInputs(
            np.array(thrust),
            thrust,
            targets,
            self.actuators.jammed.tolist(),
            rcs_open.astype(float),
            wrench,
            failures.engine_on.astype(float),
            any_rcs,
            (~failures.rcs_stuck).astype(float),
            on,
        )

    # ------------------------------------------------------------------ right-hand side
    def rhs(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        x: np.ndarray,
        held_in: HeldInputs,
        held: bool = False,
        detail: Detail | None = None,
    ):
        """(a, xdot): joint-space acceleration (nv,) and extra-state derivative."""
        model, data, opts, sl = self.model, self.data, self.options, self.state_layout
        planet = opts.planet
        masses = x[self._sl_tanks].tolist()
        tank_states = [tank_state(g, m) for g, m in zip(self.tank_rates.geometries, masses)]
        self.vm.set_tank_states(tank_states)
        ql = self.q_local
        ql[3:] = q[3:]
        pin.forwardKinematics(model, data, ql, v)
        pin.centerOfMass(model, data, pin.KinematicLevel.VELOCITY, False)
        mass = float(data.mass[0])
        cwx, cwy, cwz = data.com[0].tolist()
        vcx, vcy, vcz = data.vcom[0].tolist()
        qs = q.tolist()
        vs = v.tolist()
        rx, ry, rz = qs[0] + cwx, qs[1] + cwy, qs[2] + cwz  # CoM in PCI
        qx, qy, qz, qw = qs[3], qs[4], qs[5], qs[6]
        r00 = 1 - 2 * (qy * qy + qz * qz)
        r01 = 2 * (qx * qy - qz * qw)
        r02 = 2 * (qx * qz + qy * qw)
        r10 = 2 * (qx * qy + qz * qw)
        r11 = 1 - 2 * (qx * qx + qz * qz)
        r12 = 2 * (qy * qz - qx * qw)
        r20 = 2 * (qx * qz - qy * qw)
        r21 = 2 * (qy * qz + qx * qw)
        r22 = 1 - 2 * (qx * qx + qy * qy)
        cbx = r00 * cwx + r10 * cwy + r20 * cwz  # CoM in body axes
        cby = r01 * cwx + r11 * cwy + r21 * cwz
        cbz = r02 * cwx + r12 * cwy + r22 * cwz

        # ---------------------------------------------------------- environment at the CoM
        w_e = planet.rate
        theta = planet.rotation_angle0 + w_e * t
        ct, st = math.cos(theta), math.sin(theta)
        lat, lon, alt = pcpf_to_geodetic(planet, (ct * rx + st * ry, -st * rx + ct * ry, rz))
        atm = self.atmosphere(alt)
        gx, gy, gz = gravity_xyz(*self._gravity_args, rx, ry, rz)
        model.gravity.linear = np.array((gx, gy, gz))
        ux, uy, uz = -w_e * ry, w_e * rx, 0.0  # the air moves with the planet ...
        if opts.wind is not None:  # ... plus the wind, N -> E -> I
            wn, we, wd = opts.wind(alt, t)
            if wn != 0.0 or we != 0.0 or wd != 0.0:
                sp, cp_, sl_, cl = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
                ex = -sp * cl * wn - sl_ * we - cp_ * cl * wd
                ey = -sp * sl_ * wn + cl * we - cp_ * sl_ * wd
                ux += ct * ex - st * ey
                uy += st * ex + ct * ey
                uz += cp_ * wn - sp * wd
        vax, vay, vaz = vcx - ux, vcy - uy, vcz - uz
        wbx, wby, wbz = vs[3], vs[4], vs[5]

        # ---------------------------------------------------------- base wrench (floats)
        fx = fy = fz = mx = my = mz = 0.0
        loads = ZERO_LOADS
        state = None
        rho = atm.density
        if opts.aero is not None and rho > 0.0:
            state = aero_state(
                r00 * vax + r10 * vay + r20 * vaz,
                r01 * vax + r11 * vay + r21 * vaz,
                r02 * vax + r12 * vay + r22 * vaz,
                rho,
                atm.speed_of_sound,
            )
            loads = body_loads(
                opts.aero,
                state,
                (cbx, cby, cbz),
                (wbx - r20 * w_e, wby - r21 * w_e, wbz - r22 * w_e),
                opts.cx_scale,
                opts.cn_scale,
            )
            fx, fy, fz = loads.F_B
            mx, my, mz = loads.M_O_B

        fext = self.fext
        fin_forces = []
        if self.nf:
            # Moving air in body axes; each fin's air-relative velocity is Pinocchio's joint
            # velocity (base motion + the fin's own rate) minus the air, in fin axes. The air
            # velocity is taken at the CoM (omega_E x (r_fin - r_com) < 1e-3 m/s is neglected).
            ubx = r00 * ux + r10 * uy + r20 * uz
            uby = r01 * ux + r11 * uy + r21 * uz
            ubz = r02 * ux + r12 * uy + r22 * uz
            rho_f = rho if opts.fins_aero else 0.0
            dv = data.v
            for j, qi, cp, R0, area, cn, unit in self.fin_table:
                if rho_f == 0.0:
                    fext[j] = self.zero_force
                    fin_forces.append(None)
                    continue
                lx, ly, lz, ax_, ay_, az_ = dv[j].vector.tolist()
                px, py, pz = cp
                d = qs[qi]
                cd, sd = math.cos(d), math.sin(d)
                a0 = R0[0] * ubx + R0[3] * uby + R0[6] * ubz
                a2 = R0[2] * ubx + R0[5] * uby + R0[8] * ubz
                velocity = (
                    lx + ay_ * pz - az_ * py - (cd * a0 - sd * a2),
                    ly + az_ * px - ax_ * pz - (R0[1] * ubx + R0[4] * uby + R0[7] * ubz),
                    lz + ax_ * py - ay_ * px - (sd * a0 + cd * a2),
                )
                load = fin_load(velocity, rho_f, area, cn, cp)
                fin_forces.append(load)
                fext[j] = unit * load.force_z

        # ---------------------------------------------------------- propulsion
        prop = self.prop
        es = sl.engine
        if self._first_order is not None:  # one state per engine: tau x_dot = u - x, F = x
            inv_tau = self._first_order
            xe = x[es].tolist()
            on = held_in.engine_on_list
            thrust_vac = [max(s, 0.0) if ok else 0.0 for s, ok in zip(xe, on)]
            xe_dot = [(u - s) * inv_tau for u, s in zip(held_in.thrust_list, xe)]
        elif prop.n_states:
            xe = x[es]
            thrust_vac_a = (
                np.maximum(prop.C @ xe + prop.D @ held_in.thrust_cmd, 0.0) * held_in.engine_on
            )
            xe_dot = prop.A @ xe + prop.B @ held_in.thrust_cmd
            thrust_vac = thrust_vac_a.tolist()
        else:
            thrust_vac = held_in.thrust_list
            xe_dot = None
        if prop.pressure_correction:
            thrust = applied_thrust(prop, np.asarray(thrust_vac), atm.pressure).tolist()
        else:
            thrust = thrust_vac
        any_thrust = False
        last = self._thrust_set
        for k, j in enumerate(self.engine_yaw_joint):
            f = thrust[k]
            if f != 0.0:
                any_thrust = True
            if j is not None:
                if last[k] != f:  # fext persists between calls: set it only when it changes
                    fext[j] = self.unit_thrust * f
                    last[k] = f
            elif f != 0.0:  # fixed engine merged into the base: thrust at the pivot
                w = self.fixed_wrench[self.fixed_engines.index(k)]
                fx += f * w[0]
                fy += f * w[1]
                fz += f * w[2]
                mx += f * w[3]
                my += f * w[4]
                mz += f * w[5]

        w = None
        if sl.n_valves:  # first-order valves: thrust follows the valve state
            s_open = x[sl.valves] * held_in.rcs_ok
            if s_open.any():
                w = (s_open @ self.rcs_wrench).tolist()
        elif held_in.rcs_any:
            w = held_in.rcs_wrench
        if w is not None:
            fx += w[0]
            fy += w[1]
            fz += w[2]
            mx += w[3]
            my += w[4]
            mz += w[5]

        # ---------------------------------------------------------- variable-mass effects
        mdot = [f / g for f, g in zip(thrust_vac, self.g0_isp)] if any_thrust else self.zeros_e
        m_jet = m_idot = f_cor = None
        tank_dot = [0.0] * self.nt
        if any_thrust:
            # No clipping at the residual here: the depletion event stops the engines at the
            # exact time (clipping inside a step would bias the event location).
            for tnk, feeders in enumerate(self.feeders):
                flow = 0.0
                for e, share in feeders:
                    flow += share * mdot[e]
                tank_dot[tnk] = -flow
            if opts.jet_damping or opts.coriolis:
                jxx = jyy = jzz = jxy = jxz = jyz = 0.0
                sx = sy = sz = 0.0
                for k, geom in enumerate(self.engine_geom):
                    md = mdot[k]
                    if md == 0.0:
                        continue
                    px_, py_, pz_, off, r2q, iq_p, iq_y, mount = geom
                    if iq_p >= 0:
                        p, yv = qs[iq_p], qs[iq_y]
                        cp_, sp_, cy_, sy_ = math.cos(p), math.sin(p), math.cos(yv), math.sin(yv)
                        nx, ny, nz = cp_ * cy_, sy_, -sp_ * cy_
                    else:
                        nx, ny, nz = 1.0, 0.0, 0.0
                    if mount is not None:  # mounting error: nozzle axis in A = R_mount n
                        m0, m1, m2, m3, m4, m5, m6, m7, m8 = mount
                        nx, ny, nz = (
                            m0 * nx + m1 * ny + m2 * nz,
                            m3 * nx + m4 * ny + m5 * nz,
                            m6 * nx + m7 * ny + m8 * nz,
                        )
                    ex_ = px_ + off * nx - cbx
                    ey_ = py_ + off * ny - cby
                    ez_ = pz_ + off * nz - cbz
                    sx += md * ex_
                    sy += md * ey_
                    sz += md * ez_
                    # J_e = (|r|^2 + R^2/4) E - r r^T + (R^2/4) n n^T
                    rr = ex_ * ex_ + ey_ * ey_ + ez_ * ez_ + r2q
                    jxx += md * (rr - ex_ * ex_ + r2q * nx * nx)
                    jyy += md * (rr - ey_ * ey_ + r2q * ny * ny)
                    jzz += md * (rr - ez_ * ez_ + r2q * nz * nz)
                    jxy += md * (-ex_ * ey_ + r2q * nx * ny)
                    jxz += md * (-ex_ * ez_ + r2q * nx * nz)
                    jyz += md * (-ey_ * ez_ + r2q * ny * nz)
                if opts.jet_damping:
                    m_jet = (
                        -(jxx * wbx + jxy * wby + jxz * wbz),
                        -(jxy * wbx + jyy * wby + jyz * wbz),
                        -(jxz * wbx + jyz * wby + jzz * wbz),
                    )
                    mx += m_jet[0]
                    my += m_jet[1]
                    mz += m_jet[2]
                if opts.coriolis:  # F_C2 = -2 omega x sum mdot r_e, at the CoM
                    c0 = -2.0 * (wby * sz - wbz * sy)
                    c1 = -2.0 * (wbz * sx - wbx * sz)
                    c2 = -2.0 * (wbx * sy - wby * sx)
                    f_cor = (c0, c1, c2)
                    fx += c0
                    fy += c1
                    fz += c2
                    mx += cby * c2 - cbz * c1
                    my += cbz * c0 - cbx * c2
                    mz += cbx * c1 - cby * c0
            if opts.inertia_rate:
                (i00, i01, i02), (_, i11, i12), (_, _, i22) = inertia_rate(
                    self.tank_rates,
                    masses,
                    tank_dot,
                    mass,
                    (mass * cbx, mass * cby, mass * cbz),
                    tank_states,
                )
                m_idot = (
                    -(i00 * wbx + i01 * wby + i02 * wbz),
                    -(i01 * wbx + i11 * wby + i12 * wbz),
                    -(i02 * wbx + i12 * wby + i22 * wbz),
                )
                mx += m_idot[0]
                my += m_idot[1]
                mz += m_idot[2]
        m_gg = None
        if opts.gravity_gradient:
            pin.crba(model, data, ql)
            inertia_b = data.Ycrb[BASE_JOINT].inertia
            R_IB = np.array(((r00, r01, r02), (r10, r11, r12), (r20, r21, r22)))
            m_gg = R_IB.T @ gravity_gradient_torque(
                planet.gm, (rx, ry, rz), R_IB @ inertia_b @ R_IB.T
            )
            mx += m_gg[0]
            my += m_gg[1]
            mz += m_gg[2]
        fext[BASE_JOINT] = pin.Force(np.array((fx, fy, fz, mx, my, mz)))

        # ---------------------------------------------------------- accelerations
        acc = []
        for (iq, iv, rate_gain, damp, rate_max), target, jam in zip(
            self.joint_table, held_in.targets, held_in.jammed
        ):
            if jam:
                acc.append(0.0)
                continue
            # PT-2 as a rate loop: the rate command saturates at the rate limit (not stiff)
            rate_cmd = rate_gain * (target - qs[iq])
            if rate_cmd > rate_max:
                rate_cmd = rate_max
            elif rate_cmd < -rate_max:
                rate_cmd = -rate_max
            acc.append(damp * (rate_cmd - vs[iv]))
        a = self.a_full
        a[:6] = 0.0
        a[self.joint_v] = acc
        if not held:
            tau = pin.rnea(model, data, ql, v, a, fext)
            pin.crba(model, data, ql)
            a[:6] = -(data.Ycrb[BASE_JOINT].inverse() @ tau[:6])
        a_out = a.copy()

        xdot = np.empty(self._x_size)
        xdot[self._sl_tanks] = tank_dot
        if xe_dot is not None:
            xdot[es] = xe_dot
        if sl.n_valves:
            xdot[sl.valves] = (held_in.rcs_open - x[sl.valves]) / opts.rcs_valve_time_constant

        if detail is not None:
            hinge = pin.rnea(model, data, ql, v, a_out, fext)[6:]
            pin.ccrba(model, data, ql, v)
            R_IB = np.array(((r00, r01, r02), (r10, r11, r12), (r20, r21, r22)))
            detail.values.update(
                mass=mass,
                com_B=np.array((cbx, cby, cbz)),
                com_I=np.array((rx, ry, rz)),
                vcom_I=np.array((vcx, vcy, vcz)),
                lat=lat,
                lon=lon,
                alt=alt,
                atmosphere=atm,
                aero=state,
                loads=loads,
                thrust=np.array(thrust),
                thrust_vac=np.array(thrust_vac),
                mdot=np.array(mdot),
                fin_force=np.array([f.force_z if f else 0.0 for f in fin_forces]),
                fin_hinge=np.array([f.hinge_moment if f else 0.0 for f in fin_forces]),
                fin_alpha=np.array([f.alpha if f else 0.0 for f in fin_forces]),
                hinge=hinge,
                m_jet=m_jet,
                m_idot=m_idot,
                f_coriolis=f_cor,
                m_gg=m_gg,
                gravity_I=np.array((gx, gy, gz)),
                R_IB=R_IB,
                base_wrench=np.array((fx, fy, fz, mx, my, mz)),
                a=a_out,
                tank_dot=np.array(tank_dot),
                inertia_C_B=R_IB.T @ data.Ig.inertia @ R_IB,
                h_G=data.hg.vector.copy(),
            )
        return a_out, xdot
