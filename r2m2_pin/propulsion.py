"""Propulsion: engine thrust and its dynamics, mass flow and its split over tanks, RCS valves
(paper sections 2.5.2, 2.6.1, 2.6.2).

Thrust of engine e (paper 2.6.1): commanded F_cmd = xi delta F_max with the throttle delta in
[delta_min, 1] (0 = off) and the derating factor xi in [0, 1] (failures). Engine dynamics turn
F_cmd into the realised thrust: none, first order 1/(tau s + 1), or any proper transfer function,
all as one state-space model per engine (scipy.signal.tf2ss, unit DC gain checked). With the
optional ambient-pressure correction F_max is the vacuum thrust and the applied force is
F - p_a A_e, A_e = pi r_e^2, while the mass flow follows the vacuum thrust.

Mass flow (eq. 11): mdot_e = F_e / (g0 Isp_e) leaves the engine's tanks, split by the O/F ratio
gamma into mdot/(1 + gamma) of fuel and gamma mdot/(1 + gamma) of oxidizer (eq. 8), equally among
the tanks of one kind that feed it. RCS thrust (eq. 12) is on/off, optionally through a first-order
valve (time constant tau_v).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .jit import kernel
from .vehicle.layout import VehicleLayout


@dataclass(frozen=True)
class EngineDynamics:
    """Thrust response: ``kind`` "none", "first_order" (``time_constant`` s) or
    "transfer_function" (``numerator``, ``denominator`` in powers of s, highest first)."""

    kind: str = "none"
    time_constant: float = 0.1
    numerator: tuple[float, ...] = (1.0,)
    denominator: tuple[float, ...] = (1.0,)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of the response; zero states for "none"."""
        if self.kind == "none":
            return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
        if self.kind == "first_order":
            if self.time_constant <= 0.0:
                raise ValueError(f"engine time constant must be > 0, not {self.time_constant}")
            num, den = (1.0,), (self.time_constant, 1.0)
        elif self.kind == "transfer_function":
            num, den = self.numerator, self.denominator
        else:
            raise ValueError(f"unknown engine dynamics {self.kind!r}")
        if len(num) > len(den):
            raise ValueError(
                "engine transfer function must be proper (numerator order <= denominator order)"
            )
        from scipy import signal  # imported here: scipy.signal costs 0.3 s at start-up

        A, B, C, D = signal.tf2ss(num, den)
        if A.size and np.any(np.linalg.eigvals(A).real >= 0.0):
            raise ValueError(
                "engine transfer function must be stable (poles in the left half-plane)"
            )
        dc = float(num[-1] / den[-1]) if den[-1] != 0 else np.inf
        if not np.isclose(dc, 1.0, rtol=1e-9):
            raise ValueError(f"engine transfer function must have unit steady-state gain, has {dc}")
        return A, B, C, D


@dataclass(frozen=True)
class PropulsionModel:
    """Per-vehicle constant propulsion data (arrays over engines; ``feed`` is tanks x engines)."""

    thrust_max: np.ndarray
    isp: np.ndarray
    exit_area: np.ndarray
    feed: np.ndarray  # kg of tank t per kg of engine e's propellant
    min_throttle: float
    pressure_correction: bool
    A: np.ndarray  # block-diagonal engine dynamics, all engines
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    n_states: int


def build_propulsion(
    layout: VehicleLayout,
    dynamics: EngineDynamics = EngineDynamics(),
    min_throttle: float = 0.0,
    pressure_correction: bool = False,
) -> PropulsionModel:
    """Assemble the propulsion model of a vehicle layout."""
    if not 0.0 <= min_throttle <= 1.0:
        raise ValueError(f"min_throttle must be in [0, 1], not {min_throttle}")
    engines = layout.engines
    ne, nt = len(engines), len(layout.tanks)
    feed = np.zeros((nt, ne))
    for e, eng in enumerate(engines):
        kinds = {}
        for t in eng.feeds:
            kinds.setdefault(layout.tanks[t].contents, []).append(t)
        gamma = eng.of_ratio
        share = {
            "fuel": 1.0 / (1.0 + gamma) if gamma else 0.0,
            "oxidizer": gamma / (1.0 + gamma) if gamma else 0.0,
            "solid": 1.0,
        }
        for kind, tanks in kinds.items():
            for t in tanks:
                feed[t, e] = share[kind] / len(tanks)
    a, b, c, d = dynamics.state_space()
    k = a.shape[0]
    A = np.kron(np.eye(ne), a)
    B = np.kron(np.eye(ne), b)
    C = np.kron(np.eye(ne), c)
    D = np.kron(np.eye(ne), d)
    return PropulsionModel(
        thrust_max=np.array([e.thrust_max for e in engines], float),
        isp=np.array([e.isp for e in engines], float),
        exit_area=np.array([np.pi * e.exit_radius**2 for e in engines], float),
        feed=feed,
        min_throttle=float(min_throttle),
        pressure_correction=pressure_correction,
        A=A,
        B=B,
        C=C,
        D=D,
        n_states=k * ne,
    )


def applied_thrust(prop: PropulsionModel, thrust_vac: np.ndarray, pressure: float) -> np.ndarray:
    """Force on the vehicle per engine (N): :func:`ambient_thrust` when the pressure correction
    is on, else the vacuum thrust."""
    if not prop.pressure_correction:
        return thrust_vac
    return np.array(
        [ambient_thrust(float(f), pressure, float(a)) for f, a in zip(thrust_vac, prop.exit_area)]
    )


@kernel
def ambient_thrust(thrust_vac: float, pressure: float, exit_area: float) -> float:
    """F = F_vac - p_a A_e (N), never below zero; zero for an engine that is off."""
    if thrust_vac <= 0.0:
        return 0.0
    return max(thrust_vac - pressure * exit_area, 0.0)


@kernel
def engine_thrust(A, B, C, D, xe, thrust_cmd, engine_on, thrust_vac, xe_dot) -> None:
    """Engine dynamics in state space (all engines, block diagonal): vacuum thrust
    F = max(C xe + D u, 0) per engine that is on, into ``thrust_vac`` (N), and
    xe_dot = A xe + B u into ``xe_dot``; ``u`` = ``thrust_cmd`` (N). With no states (kind "none")
    the thrust is the command."""
    ns, ne = A.shape[0], thrust_cmd.shape[0]
    if ns == 0:
        for e in range(ne):
            thrust_vac[e] = thrust_cmd[e]
        return
    for e in range(ne):
        f = 0.0
        for i in range(ns):
            f += C[e, i] * xe[i]
        for j in range(ne):
            f += D[e, j] * thrust_cmd[j]
        thrust_vac[e] = max(f, 0.0) if engine_on[e] != 0.0 else 0.0
    for i in range(ns):
        d = 0.0
        for j in range(ns):
            d += A[i, j] * xe[j]
        for j in range(ne):
            d += B[i, j] * thrust_cmd[j]
        xe_dot[i] = d


def usable_propellant(masses, residuals, feed) -> float:
    """Propellant (kg) the engines can still burn at their mixture ratios: the tanks drain in
    proportion to their share of the total flow (``feed`` (tanks, engines), all engines at
    the same throttle), so the first tank to reach its residual ends it; ``masses`` and
    ``residuals`` (kg) per tank."""
    share = np.asarray(feed, float).sum(axis=1)
    total = share.sum()
    if total <= 0.0:
        return 0.0
    share = share / total
    usable = np.maximum(np.asarray(masses, float) - np.asarray(residuals, float), 0.0)
    fed = share > 0.0
    return float(np.min(usable[fed] / share[fed])) if fed.any() else 0.0
