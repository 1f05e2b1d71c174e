"""Output recording: one row of a preallocated table per sample.

The channels every run has (state, navigation, environment, aerodynamics, propulsion,
actuators, loads) are written into the row by one compiled call from the buffers the
right-hand side and Pinocchio have just filled, so a sample's cost does not grow with the
number of channels. What only some runs have (mission phase, controller telemetry, legs,
slosh and bending) follows in the same row, one slice per item. A separation changes the
channels' widths: the recorder then starts a new table, and :meth:`Recorder.channels` joins
the tables (padding with NaN where a channel's width changed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .environment.planet import G0
from .forces import (
    AERO_SET,
    AERO_STATE,
    ATMOSPHERE,
    ATTITUDE,
    COM_B,
    GRAVITY,
    LOADS,
    M_IDOT,
    M_JET,
)
from .jit import kernel
from .navigation import N_VALUES, navigation_values
from .variable_mass import nozzle_axis

#: the rows' first, compiled-filled channels, in their order (shape None: one per engine, fin...)
CORE = (
    "t", "latitude", "longitude", "altitude", "r_I", "v_I", "v_rel_N", "r_base_I", "quat_IB",
    "euler_NB", "omega_B", "mass", "com_B", "inertia_C_B", "density", "pressure", "mach",
    "q_dyn", "alpha", "beta", "alpha_tot", "thrust", "throttle", "tvc", "tvc_cmd", "fins",
    "fins_cmd", "rcs", "rcs_cmd", "rcs_thrust", "hinge_torque", "propellant", "F_aero_B",
    "M_aero_B", "v_air_B", "aero_clamped", "fin_force", "fin_hinge_moment", "fin_alpha",
    "F_thrust_B", "M_jet_B", "M_Idot_B", "h_G_I", "f_sensed_B", "load_factor",
)  # fmt: skip
FLEX = ("slosh_angle", "slosh_force", "bending_angle", "bending_modes", "tip_deflection")
N_PIN = 32  # Plant.output_values before the joint torques


def core_shapes(plant) -> dict[str, tuple[int, ...]]:
    """Shape of one sample of each CORE channel of ``plant``, in CORE order."""
    ne, nf, nr, nt, nh = plant.ne, plant.nf, plant.nr, plant.nt, len(plant.joint_v)
    sizes = {
        "r_I": 3, "v_I": 3, "v_rel_N": 3, "r_base_I": 3, "quat_IB": 4, "euler_NB": 3,
        "omega_B": 3, "com_B": 3, "thrust": ne, "throttle": ne, "tvc": 2 * ne, "tvc_cmd": 2 * ne,
        "fins": nf, "fins_cmd": nf, "rcs": nr, "rcs_cmd": nr, "rcs_thrust": nr,
        "hinge_torque": nh, "propellant": nt, "F_aero_B": 3, "M_aero_B": 3, "v_air_B": 3,
        "fin_force": nf, "fin_hinge_moment": nf, "fin_alpha": nf, "F_thrust_B": 3, "M_jet_B": 3,
        "M_Idot_B": 3, "h_G_I": 3, "f_sensed_B": 3,
    }  # fmt: skip
    shapes = {name: (sizes[name],) if name in sizes else () for name in CORE}
    shapes["inertia_C_B"] = (3, 3)
    return shapes


@kernel
def fill_core(row, t, q, v, x, sc, eng, fins_out, pv, nav, exhaust, cmd, engine_on, rcs, ints):
    """Write the CORE channels of one sample into ``row`` (returns the width written).

    ``sc``, ``eng``, ``fins_out`` the force kernel's outputs at the sample state; ``pv`` the
    Plant.output_values there; ``nav`` the navigation values (r2m2_pin.navigation); ``exhaust``
    the engines' exhaust table; ``cmd`` the commands (throttle, gimbal, fins, RCS, concatenated);
    ``engine_on`` 1/0 per engine; ``rcs`` each thruster's applied fraction of full thrust then
    its full thrust (N); ``ints`` (ne, nf, nr, nt, ng, nh, gimballed engines (ng), their gimbal
    q indices (2 ng), fin q indices (nf), actuated v indices (nh))."""
    ne, nf, nr, nt, ng, nh = ints[0], ints[1], ints[2], ints[3], ints[4], ints[5]
    o_gi, o_gq = 6, 6 + ng
    o_fq = o_gq + 2 * ng
    o_hv = o_fq + nf
    k = 0
    row[0] = t
    row[1], row[2], row[3] = nav[6], nav[7], nav[8]
    k = 4
    for i in range(6):  # r_I, v_I
        row[k + i] = nav[i]
    k += 6
    for i in range(3):
        row[k + i] = nav[9 + i]  # v_rel_N
        row[k + 3 + i] = q[i]  # r_base_I
    k += 6
    for i in range(4):
        row[k + i] = q[3 + i]
    k += 4
    for i in range(3):
        row[k + i] = nav[12 + i]  # euler_NB
        row[k + 3 + i] = v[3 + i]  # omega_B
    k += 6
    row[k] = pv[28]
    k += 1
    for i in range(3):
        row[k + i] = sc[COM_B + i]
    k += 3
    for i in range(3):  # inertia_C_B = R_IB^T I_W R_IB, R_IB from the force kernel
        for j in range(3):
            acc = 0.0
            for m in range(3):
                for n in range(3):
                    acc += sc[ATTITUDE + 3 * m + i] * pv[16 + 3 * m + n] * sc[ATTITUDE + 3 * n + j]
            row[k + 3 * i + j] = acc
    k += 9
    row[k], row[k + 1] = sc[ATMOSPHERE + 2], sc[ATMOSPHERE + 1]
    k += 2
    aero = sc[AERO_SET] != 0.0
    for i in range(5):  # mach, q_dyn, alpha, beta, alpha_tot
        row[k + i] = sc[AERO_STATE + 1 + i] if aero else 0.0
    k += 5
    for e in range(ne):
        row[k + e] = eng[0, e]
        row[k + ne + e] = cmd[e] * engine_on[e]
    k += 2 * ne
    for i in range(4 * ne):  # tvc, tvc_cmd: pitch and yaw per engine, zero if fixed
        row[k + i] = 0.0
    for s in range(ng):
        e = ints[o_gi + s]
        for j in range(2):
            row[k + 2 * e + j] = q[ints[o_gq + 2 * s + j]]
            row[k + 2 * ne + 2 * e + j] = cmd[ne + 2 * s + j]
    k += 4 * ne
    for f in range(nf):
        row[k + f] = q[ints[o_fq + f]]
        row[k + nf + f] = cmd[ne + 2 * ng + f]
    k += 2 * nf
    for r in range(nr):
        row[k + r] = rcs[r]
        row[k + nr + r] = cmd[ne + 2 * ng + nf + r]
        row[k + 2 * nr + r] = rcs[r] * rcs[nr + r]
    k += 3 * nr
    for j in range(nh):
        row[k + j] = pv[N_PIN + ints[o_hv + j]]
    k += nh
    for i in range(nt):
        row[k + i] = x[i]
    k += nt
    for i in range(6):  # F_aero_B, M_aero_B
        row[k + i] = sc[LOADS + i] if aero else 0.0
    k += 6
    for i in range(3):
        row[k + i] = sc[AERO_STATE + 6 + i] if aero else 0.0
    k += 3
    row[k] = 1.0 if aero and sc[LOADS + 9] != 0.0 else 0.0
    k += 1
    for j in range(3):
        for f in range(nf):
            row[k + f] = fins_out[j, f]
        k += nf
    fx, fy, fz = 0.0, 0.0, 0.0
    for e in range(ne):
        nx, ny, nz = nozzle_axis(exhaust[e], q)
        fx += eng[0, e] * nx
        fy += eng[0, e] * ny
        fz += eng[0, e] * nz
    row[k], row[k + 1], row[k + 2] = fx, fy, fz
    k += 3
    for c in (M_JET, M_IDOT):  # each couple followed by its "applied" flag
        for i in range(3):
            row[k + i] = sc[c + i] if sc[c + 3] != 0.0 else 0.0
        k += 3
    for i in range(3):
        row[k + i] = pv[29 + i]
    k += 3
    norm2 = 0.0
    for i in range(3):  # f_sensed_B = R_IB^T (a_com - g)
        acc = 0.0
        for m in range(3):
            acc += sc[ATTITUDE + 3 * m + i] * (pv[25 + m] - sc[GRAVITY + m])
        row[k + i] = acc
        norm2 += acc * acc
    k += 3
    row[k] = math.sqrt(norm2) / G0
    return k + 1


@dataclass
class _Table:
    """The rows of one plant's samples: ``slices`` name -> (start, stop, shape)."""

    plant_id: int
    extras: tuple
    slices: dict
    rows: np.ndarray
    n: int = 0


class Sample:
    """One recorded row, by channel name (what the abort limits read)."""

    __slots__ = ("_row", "_slices")

    def __init__(self, row, slices):
        self._row, self._slices = row, slices

    def __contains__(self, name) -> bool:
        return name in self._slices

    def __getitem__(self, name):
        a, b, shape = self._slices[name]
        return self._row[a] if shape == () else self._row[a:b].reshape(shape)


class Recorder:
    """Samples of a run (see the module docstring); ``capacity`` rows are reserved at first."""

    def __init__(self, capacity: int = 1024):
        self.capacity = max(int(capacity), 8)
        self.tables: list[_Table] = []
        self.times: list[float] = []

    def _static(self, plant):
        """Per-plant inputs of :func:`fill_core` (built once per plant)."""
        memo = getattr(plant, "_recording", None)
        if memo is None:
            gi = np.asarray(plant.gimballed_index, np.int64)
            ints = np.concatenate([
                [plant.ne, plant.nf, plant.nr, plant.nt, gi.size, len(plant.joint_v)], gi,
                np.asarray(plant.gimbal_q, np.int64), np.asarray(plant.fin_q, np.int64),
                np.asarray(plant.joint_v, np.int64),
            ]).astype(np.int64)  # fmt: skip
            rcs = np.zeros(2 * plant.nr)
            rcs[plant.nr :] = plant.rcs_thrust_max
            ncmd = plant.ne + len(plant.gimbal_q) + plant.nf + plant.nr
            memo = dict(
                ints=ints, rcs=rcs, pv=np.zeros(N_PIN + plant.nv), nav=np.zeros(N_VALUES),
                cmd=np.zeros(ncmd), on=np.zeros(plant.ne), shapes=core_shapes(plant),
            )  # fmt: skip
            plant._recording = memo
        return memo

    def _extras(self, run, telemetry: dict) -> list:
        """(name, values) of the channels only some runs have, for this sample."""
        plant, out = run.plant, []
        if run.phase >= 0:
            out.append(("phase", float(run.phase)))
        if plant.passive is not None:
            out.extend(plant._flex_detail(plant.q_local).items())
        if plant.legs is not None:  # each foot: normal and friction force (N), stroke (m)
            feet = plant.legs.last
            out.append(("leg_force", np.array([(f.normal, f.friction) for f in feet])))
            out.append(("leg_stroke", np.array([f.stroke for f in feet])))
            out.append(("leg_sliding", np.array([float(f.sliding) for f in feet])))
            out.append(("leg_angle", run.q[plant.legs.q_idx]))
        for key, value in telemetry.items():
            out.append((key, value))
        return out

    def _table(self, plant, memo, extras) -> _Table:
        """The table this sample goes into: the last one, or a new one if the plant or the
        extra channels changed."""
        keys = tuple((k, np.shape(v)) for k, v in extras)
        if self.tables:
            table = self.tables[-1]
            if table.plant_id == id(plant) and table.extras == keys:
                return table
        slices, k = {}, 0
        for name, shape in [*memo["shapes"].items(), *keys]:
            size = int(np.prod(shape)) if shape else 1
            slices[name] = (k, k + size, shape)
            k += size
        table = _Table(id(plant), keys, slices, np.full((self.capacity, k), np.nan))
        self.tables.append(table)
        return table

    def record(self, run, t: float, cmd, held_in, telemetry: dict) -> Sample:
        """Record one output sample at the run's state, with the flight software's
        ``telemetry`` channels; returns it."""
        plant = run.plant
        memo = self._static(plant)
        q, v, x = run.q, run.v, run.x
        a, _ = plant.rhs(t, q, v, x, held_in, run.held)
        pv = plant.output_values(v, a, memo["pv"])
        R_IB = pv[7:16].reshape(3, 3)
        if plant.imu_joint is not None:  # flexible: the gyro segment's attitude, as navigated
            R_IB = plant.data.oMi[plant.imu_joint].rotation
        nav = memo["nav"]
        com, h_lin, inertia = pv[0:3], pv[3:6], pv[16:25].reshape(3, 3)
        navigation_values(plant.tables.env, t, q, com, h_lin, float(pv[6]), R_IB, inertia, nav)
        c, ne, ng, nf = memo["cmd"], plant.ne, len(plant.gimbal_q), plant.nf
        c[:ne], c[ne : ne + ng], c[ne + ng : ne + ng + nf] = cmd.throttle, cmd.gimbal, cmd.fins
        c[ne + ng + nf :] = cmd.rcs
        memo["on"][:] = run.failures.engine_on
        rcs = memo["rcs"]
        if plant.state_layout.n_valves:
            rcs[: plant.nr] = x[plant.state_layout.valves] * held_in.rcs_ok
        else:
            rcs[: plant.nr] = held_in.rcs_open
        extras = self._extras(run, telemetry)
        table = self._table(plant, memo, extras)
        if table.n == table.rows.shape[0]:  # full: twice the room
            table.rows = np.concatenate([table.rows, np.full_like(table.rows, np.nan)])
        row = table.rows[table.n]
        fill_core(
            row, t, q, v, x, plant._sc, plant._engines_out, plant._fins_out, pv, nav,
            plant.tables.exhaust, c, memo["on"], rcs, memo["ints"],
        )  # fmt: skip
        for name, value in extras:
            a0, b0, _ = table.slices[name]
            row[a0:b0] = np.ravel(value)
        if not (self.times and abs(self.times[-1] - t) < 1e-12):
            self.times.append(t)
            table.n += 1
        return Sample(row, table.slices)

    def channels(self) -> dict[str, np.ndarray]:
        """Every channel present in all samples: (samples, *shape) float arrays; a channel whose
        width changed between tables is flattened and padded with NaN."""
        tables = [tb for tb in self.tables if tb.n]
        if not tables:
            return {}
        out = {}
        for name in tables[0].slices:
            if not all(name in tb.slices for tb in tables):
                continue
            parts = []
            for tb in tables:
                a, b, shape = tb.slices[name]
                parts.append(tb.rows[: tb.n, a:b].reshape((tb.n, *shape)))
            if all(p.shape[1:] == parts[0].shape[1:] for p in parts):
                out[name] = np.concatenate(parts) if len(parts) > 1 else parts[0].copy()
            else:
                width = max(int(np.prod(p.shape[1:])) for p in parts)
                arr = np.full((sum(p.shape[0] for p in parts), width), np.nan)
                i = 0
                for p in parts:
                    flat = p.reshape(p.shape[0], -1)
                    arr[i : i + p.shape[0], : flat.shape[1]] = flat
                    i += p.shape[0]
                out[name] = arr
        return out
