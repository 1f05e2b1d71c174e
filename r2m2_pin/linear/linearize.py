"""Frozen-time linear models of the plant: x_dot = A x + B u + E w, y = C x + D u + F w.

About a state of the nominal flight at time t (configuration q, velocity v, extra states x,
held inputs), with the mass properties frozen (tank masses are not states):

- states: the configuration perturbation on the manifold, q = q0 (+) dq (Pinocchio's
  ``integrate``: base translation and rotation vector in body axes, then joint angles), the
  velocity perturbation dv (base velocity and body rates in body axes, then joint rates: the
  gimbal and fin servos), and the engine-dynamics and RCS-valve states;
- inputs: gimbal angle commands (pitch, yaw per gimballed engine), fin commands, throttle per
  engine, RCS valve commands (0..1); disturbance inputs: wind (north, east, down, m/s);
- outputs: attitude error (rotation vector, body axes), body rates, alpha, beta, dynamic
  pressure, sensed specific force at the CoM (body axes).

Derivatives. The multibody part is analytic: Pinocchio's RNEA derivatives (with the joints'
external forces held in their local frames, as the plant applies them) at the solved
accelerations, differentiated through the plant's base solve a_b = -M_bb^-1 tau_b (implicit
function theorem), with the joint Jacobians carrying the change of each joint's external force
and -M[:, :3] R^T the change of the gravity vector. The loads (force kernel: aerodynamics,
thrust, fins, RCS, servo law, engine dynamics, gravity) are differentiated by central
differences of :meth:`~r2m2_pin.dynamics.Plant.applied` with steps of 1e-6 (relative where
the variable is larger than 1): truncation ~1e-12 and round-off ~1e-10 of the loads. The
kinematic rows are exact: d(dq)/dt = dv + 1/2 [dq, v0] on the free-flyer block (dexp^-1 to
first order, as :func:`~r2m2_pin.integrator.dexpinv`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from ..dynamics import BASE_JOINT, HeldInputs, Plant
from ..environment.planet import G0
from ..forces import AERO_STATE, COM_B

STEP = 1e-6


@dataclass(frozen=True)
class LinearModel:
    """A frozen-time linear model with named signals (python-control style).

    ``A`` (n, n), ``B`` (n, m) control inputs, ``E`` (n, 3) wind, ``C`` (p, n), ``D`` (p, m),
    ``F`` (p, 3); ``time`` s of the nominal flight; ``condition`` the flight condition there
    (Mach, q_dyn Pa, altitude m, mass kg, airspeed m/s, alpha and beta rad)."""

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    C: np.ndarray
    D: np.ndarray
    F: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    outputs: tuple[str, ...]
    time: float
    condition: dict = field(default_factory=dict)

    def statespace(self, disturbances: bool = True):
        """python-control ``StateSpace`` with the named signals (wind inputs last)."""
        import control

        B = np.hstack([self.B, self.E]) if disturbances else self.B
        D = np.hstack([self.D, self.F]) if disturbances else self.D
        inputs = self.inputs + (self.disturbances if disturbances else ())
        return control.ss(
            self.A,
            B,
            self.C,
            D,
            states=list(self.states),
            inputs=list(inputs),
            outputs=list(self.outputs),
            name=f"t{self.time:.3f}".replace(".", "_"),
        )

    def index(self, kind: str, name: str) -> int:
        return getattr(self, kind).index(name)


def signal_names(plant: Plant) -> tuple[tuple, tuple, tuple, tuple]:
    """(states, inputs, disturbances, outputs) of the linear models of ``plant``."""
    model, lay = plant.model, plant.layout
    joints = [model.names[j] for j in range(2, model.njoints) for _ in range(model.nvs[j])]
    states = [f"r_{a}" for a in "xyz"] + [f"theta_{a}" for a in "xyz"]
    states += [f"{j}_angle" for j in joints]
    states += ["u", "v", "w", "p", "q", "r"] + [f"{j}_rate" for j in joints]
    sl = plant.state_layout
    states += [f"engine_state_{k}" for k in range(sl.n_engine_states)]
    states += [f"{t.name}_valve" for t in lay.thrusters][: sl.n_valves]
    gimballed = [lay.engines[k].name for k in plant.gimballed_index]
    inputs = [f"{e}_{axis}_cmd" for e in gimballed for axis in ("pitch", "yaw")]
    inputs += [f"{f.name}_cmd" for f in lay.fins]
    inputs += [f"{e.name}_throttle" for e in lay.engines]
    inputs += [f"{t.name}_cmd" for t in lay.thrusters]
    outputs = ["theta_x", "theta_y", "theta_z", "p", "q", "r", "alpha", "beta", "q_dyn"]
    outputs += ["f_x", "f_y", "f_z"]
    return tuple(states), tuple(inputs), ("wind_N", "wind_E", "wind_D"), tuple(outputs)


class _Loads:
    """The loads side of the plant at a state: a vector of everything the multibody solve and
    the outputs take from :meth:`Plant.applied` (joint external forces, gravity, joint
    accelerations, extra-state rates, air data, sensed force), for central differences."""

    def __init__(self, plant: Plant, t, q, v, x, held_in: HeldInputs):
        self.plant, self.t, self.q0, self.v0, self.x0 = plant, t, q, v, x
        self.held0 = held_in
        self.nv = plant.nv
        self.dyn = slice(plant.state_layout.n_tanks, plant.state_layout.size)
        self.loaded = list(range(1, plant.model.njoints))  # the base and every joint
        self.thrust_max = np.asarray(plant.prop.thrust_max, float)
        self.rcs_wrench_unit = plant.rcs_wrench

    def __call__(self, dq, dv, dxd, du, wind_N):
        plant = self.plant
        q = pin.integrate(plant.model, self.q0, dq)
        v = self.v0 + dv
        x = self.x0.copy()
        x[self.dyn] += dxd
        held = self._inputs(du)
        xdot, _, mass = plant.applied(self.t, q, v, x, held, wind_N)
        fext = plant.fext
        forces = np.concatenate([fext[j].vector for j in self.loaded])
        data, sc = plant.data, plant._sc
        base = data.oMi[BASE_JOINT].rotation
        f_b = np.zeros(3)
        for j in self.loaded:
            f_b += base.T @ (data.oMi[j].rotation @ fext[j].linear)
        return np.concatenate(
            (
                forces,
                plant.model.gravity.linear.copy(),
                plant.a_full[6:].copy(),
                xdot[self.dyn],
                [sc[AERO_STATE + 3], sc[AERO_STATE + 4], sc[AERO_STATE + 2]],  # alpha beta q
                f_b / mass,
            )
        )

    def _inputs(self, du) -> HeldInputs:
        h = self.held0
        if du is None:
            return h
        ng, nf = len(self.plant.gimbal_q), self.plant.nf
        ne, nr = self.plant.ne, self.plant.nr
        targets = h.targets + du[: ng + nf]
        thrust = h.thrust_cmd + du[ng + nf : ng + nf + ne] * self.thrust_max * h.engine_on
        rcs = h.rcs_open + du[ng + nf + ne : ng + nf + ne + nr]
        return replace(
            h,
            targets=targets,
            thrust_cmd=thrust,
            thrust_list=thrust.tolist(),
            rcs_open=rcs,
            rcs_wrench=rcs @ self.rcs_wrench_unit,
        )


def linearize_state(
    plant: Plant, t: float, q, v, x, held_in: HeldInputs, wind_N=None
) -> LinearModel:
    """The linear model of ``plant`` about state (t, q, v, x) under ``held_in`` (module notes).
    ``wind_N`` the wind at the CoM (m/s, NED; default the scenario's)."""
    model, data = plant.model, plant.data
    nv = plant.nv
    nxd = plant.state_layout.size - plant.state_layout.n_tanks
    ng, nf, ne, nr = len(plant.gimbal_q), plant.nf, plant.ne, plant.nr
    nu = ng + nf + ne + nr
    loads = _Loads(plant, t, q, v, x, held_in)
    if wind_N is None:  # the wind the flight sees there, as a base for the perturbation
        plant.applied(t, q, v, x, held_in)
        wind_N = plant._wind.copy() if plant.options.wind is not None else np.zeros(3)
    wind_N = np.asarray(wind_N, float)

    zero_q, zero_v, zero_x, zero_u = np.zeros(nv), np.zeros(nv), np.zeros(nxd), np.zeros(nu)
    n_cols = 2 * nv + nxd + nu + 3
    scale = np.concatenate(
        (
            np.ones(nv),
            np.maximum(1.0, np.abs(v)),
            np.maximum(1.0, np.abs(x[loads.dyn])),
            np.ones(nu),
            np.maximum(1.0, np.abs(wind_N)),
        )
    )

    def evaluate(k, sign):
        dq, dv, dxd, du, dw = (
            zero_q.copy(),
            zero_v.copy(),
            zero_x.copy(),
            zero_u.copy(),
            wind_N.copy(),
        )
        h = sign * STEP * scale[k]
        if k < nv:
            dq[k] = h
        elif k < 2 * nv:
            dv[k - nv] = h
        elif k < 2 * nv + nxd:
            dxd[k - 2 * nv] = h
        elif k < 2 * nv + nxd + nu:
            du[k - 2 * nv - nxd] = h
        else:
            dw[k - 2 * nv - nxd - nu] += h
        return loads(dq, dv, dxd, du, dw)

    columns = [
        (evaluate(k, 1.0) - evaluate(k, -1.0)) / (2.0 * STEP * scale[k]) for k in range(n_cols)
    ]
    dH = np.column_stack(columns)
    nominal = loads(zero_q, zero_v, zero_x, zero_u, wind_N)  # leaves the nominal set up

    # ------------------------------------------------ multibody part (analytic)
    nl = len(loads.loaded)
    i = 0
    d_fext = dH[i : i + 6 * nl]
    i += 6 * nl
    d_g = dH[i : i + 3]
    i += 3
    d_aj = dH[i : i + nv - 6]
    i += nv - 6
    d_xdot = dH[i : i + nxd]
    i += nxd
    d_air = dH[i : i + 3]
    i += 3
    d_f = dH[i : i + 3]

    ql = plant.q_local
    a = plant.a_full.copy()  # joint part set by applied(); solve the base as the plant does
    fext = plant.fext
    tau = pin.rnea(model, data, ql, v, a, fext)
    pin.crba(model, data, ql)
    a[:6] = -(data.Ycrb[BASE_JOINT].inverse() @ tau[:6])
    dtau_dq, dtau_dv, M = pin.computeRNEADerivatives(model, data, ql, v, a, fext)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(model, data, ql)
    R = data.oMi[BASE_JOINT].rotation
    d_tau = np.zeros((nv, n_cols))
    d_tau[:, :nv] += dtau_dq
    d_tau[:, nv : 2 * nv] += dtau_dv
    d_tau += M[:, 6:] @ d_aj
    for n, j in enumerate(loads.loaded):
        J = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.LOCAL)
        d_tau -= J.T @ d_fext[6 * n : 6 * n + 6]
    d_tau -= M[:, :3] @ R.T @ d_g
    d_ab = -np.linalg.solve(M[:6, :6], d_tau[:6])
    d_a = np.vstack((d_ab, d_aj))

    # ------------------------------------------------ assembly
    n = 2 * nv + nxd
    A = np.zeros((n, n))
    A[:nv, nv : 2 * nv] = np.eye(nv)
    A[:6, :6] = -0.5 * pin.Motion(v[:6]).action  # d/dt dq = dexp^-1_dq(v): + 1/2 [dq, v0]
    A[nv : 2 * nv] = d_a[:, :n]
    A[2 * nv :] = d_xdot[:, :n]
    B = np.vstack((np.zeros((nv, nu)), d_a[:, n : n + nu], d_xdot[:, n : n + nu]))
    E = np.vstack((np.zeros((nv, 3)), d_a[:, n + nu :], d_xdot[:, n + nu :]))
    C = np.zeros((12, n))
    C[0:3, 3:6] = np.eye(3)
    C[3:6, nv + 3 : nv + 6] = np.eye(3)
    C[6:9] = d_air[:, :n]
    C[9:12] = d_f[:, :n]
    D = np.vstack((np.zeros((6, nu)), d_air[:, n : n + nu], d_f[:, n : n + nu]))
    F = np.vstack((np.zeros((6, 3)), d_air[:, n + nu :], d_f[:, n + nu :]))
    states, inputs, disturbances, outputs = signal_names(plant)
    sc = plant._sc
    condition = {
        "mach": float(sc[AERO_STATE + 1]),
        "q_dyn": float(sc[AERO_STATE + 2]),
        "airspeed": float(sc[AERO_STATE]),
        "alpha": float(nominal[-6]),
        "beta": float(nominal[-5]),
        "mass": float(pin.computeTotalMass(model)),
        "load_factor": float(np.linalg.norm(nominal[-3:]) / G0),
        "com_x": float(sc[COM_B]),
    }
    return LinearModel(A, B, E, C, D, F, states, inputs, disturbances, outputs, t, condition)


def flight_points(prepared, times, extra=None) -> list[tuple]:
    """Fly the nominal run of ``prepared``; for each of ``times`` (s, ascending order out) the
    first controller sample at or after it, off the pad: (t, plant, q, v, x, held_in) plus
    ``extra(t, plant, q, v, x, held_in)`` when given (what must be evaluated during the flight,
    e.g. the controller's state)."""
    wanted = sorted(float(t) for t in times)
    captured = []

    def observer(t, plant, q, v, x, held_in, held):
        if len(captured) < len(wanted) and t >= wanted[len(captured)] - 1e-9 and not held:
            point = (t, plant, q.copy(), v.copy(), x.copy(), held_in)
            point += (extra(*point),) if extra is not None else ()
            while len(captured) < len(wanted) and t >= wanted[len(captured)] - 1e-9:
                captured.append(point)  # every requested time this sample serves (repeats too)

    result = prepared.run(observer=observer)
    if len(captured) < len(wanted):
        raise ValueError(
            f"the nominal flight ended at t = {result.summary['t_final']:g} s ({result.status}): "
            f"no state at t = {wanted[len(captured)]:g} s"
        )
    return captured


def linearize(prepared, times, wind: bool = True) -> list[LinearModel]:
    """Fly the nominal run of ``prepared`` and linearize it at the first controller sample at
    or after each of ``times`` (s); the models come in the order of ``times``."""
    points = flight_points(prepared, times)
    wind_N = None if wind else np.zeros(3)
    models = {
        t_req: linearize_state(plant, t, q, v, x, held_in, wind_N)
        for t_req, (t, plant, q, v, x, held_in) in zip(sorted(float(t) for t in times), points)
    }
    return [models[float(t)] for t in times]


def save_models(models: list[LinearModel], folder) -> list:
    """``linear_models.npz`` and ``.mat`` in ``folder``: A, B, E, C, D, F stacked over the
    frozen times (k, ...), the signal names, the times (s) and the flight conditions."""
    from pathlib import Path

    from scipy.io import savemat

    from ..fileio import write_atomic

    folder = Path(folder)
    first = models[0]
    data = {
        name: np.stack([getattr(m, name) for m in models])
        for name in ("A", "B", "E", "C", "D", "F")
    }
    data["time"] = np.array([m.time for m in models])
    for kind in ("states", "inputs", "disturbances", "outputs"):
        data[kind] = np.array(getattr(first, kind))
    for key in first.condition:
        data[f"condition_{key}"] = np.array([m.condition[key] for m in models])

    def npz(tmp):
        with tmp.open("wb") as handle:
            np.savez_compressed(handle, **data)

    def mat(tmp):
        with tmp.open("wb") as handle:
            savemat(handle, data, do_compression=True)

    return [
        write_atomic(folder / "linear_models.npz", npz),
        write_atomic(folder / "linear_models.mat", mat),
    ]
