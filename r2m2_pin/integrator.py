"""Fourth-order Runge-Kutta on the configuration manifold (Runge-Kutta-Munthe-Kaas).

The configuration q lives on SE(3) x R^n (free flyer + joints); Pinocchio's ``integrate`` is the
group exponential q (+) xi = q exp(xi) with body-frame twists. Combining RK4 stage velocities
naively with ``integrate`` is only second order in q. RKMK4 (Munthe-Kaas, BIT 38, 1998; Iserles
et al., Acta Numerica 2000, section 4) integrates the ODE for the tangent coordinate xi with
xi_dot = dexp^-1_xi(v), truncated to the order needed:
dexp^-1_xi(w) = w + 1/2 [xi, w] + 1/12 [xi, [xi, w]] (only the free-flyer block is non-abelian),
which restores fourth order (measured in tests/validation/test_integrator.py). The extra states x
and the velocity v are Euclidean and use the classical RK4 weights.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

Rhs = Callable[[float, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def dexpinv(xi: np.ndarray, w: np.ndarray) -> np.ndarray:
    """dexp^-1_xi(w) to third order, acting on the free-flyer block (first 6 entries)."""
    out = w.copy()
    ad = pin.Motion(xi[:6]).action
    aw = ad @ w[:6]
    out[:6] += 0.5 * aw + (ad @ aw) / 12.0
    return out


def rkmk4_step(
    model: pin.Model, f: Rhs, t: float, q: np.ndarray, v: np.ndarray, x: np.ndarray, h: float
):
    """One RKMK4 step of size h: returns (q, v, x) at t + h."""
    a1, x1 = f(t, q, v, x)
    k1 = v
    xi = 0.5 * h * k1
    v2 = v + 0.5 * h * a1
    a2, x2 = f(t + 0.5 * h, pin.integrate(model, q, xi), v2, x + 0.5 * h * x1)
    k2 = dexpinv(xi, v2)
    xi = 0.5 * h * k2
    v3 = v + 0.5 * h * a2
    a3, x3 = f(t + 0.5 * h, pin.integrate(model, q, xi), v3, x + 0.5 * h * x2)
    k3 = dexpinv(xi, v3)
    xi = h * k3
    v4 = v + h * a3
    a4, x4 = f(t + h, pin.integrate(model, q, xi), v4, x + h * x3)
    k4 = dexpinv(xi, v4)
    h6 = h / 6.0
    q_new = pin.integrate(model, q, h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    return (
        q_new,
        v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        x + h6 * (x1 + 2.0 * x2 + 2.0 * x3 + x4),
    )


def naive_rk4_step(model: pin.Model, f: Rhs, t: float, q, v, x, h: float):
    """RK4 with stage configurations by ``integrate`` and no dexp correction (2nd order in q);
    kept to show the difference in tests."""
    a1, x1 = f(t, q, v, x)
    v2 = v + 0.5 * h * a1
    a2, x2 = f(t + 0.5 * h, pin.integrate(model, q, 0.5 * h * v), v2, x + 0.5 * h * x1)
    v3 = v + 0.5 * h * a2
    a3, x3 = f(t + 0.5 * h, pin.integrate(model, q, 0.5 * h * v2), v3, x + 0.5 * h * x2)
    v4 = v + h * a3
    a4, x4 = f(t + h, pin.integrate(model, q, h * v3), v4, x + h * x3)
    h6 = h / 6.0
    return (
        pin.integrate(model, q, h6 * (v + 2 * v2 + 2 * v3 + v4)),
        v + h6 * (a1 + 2 * a2 + 2 * a3 + a4),
        x + h6 * (x1 + 2 * x2 + 2 * x3 + x4),
    )


def rk4_amplification(z: complex) -> float:
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 (Hairer & Wanner,
    Solving ODEs II, section IV.2): a linear mode with eigenvalue lambda is stable at step h
    when |R(h lambda)| <= 1."""
    return abs(1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0))))


def rk4_max_step(eigenvalue: complex) -> float:
    """Largest step (s) at which RK4 stays stable for a mode of eigenvalue ``eigenvalue``
    (1/s, Re < 0): the first crossing of |R(h lambda)| = 1 along the ray, located to 1e-6
    relative. inf for a mode that does not decay (RK4 has no stable step to offer it)."""
    lam = complex(eigenvalue)
    if lam.real >= 0.0 or lam == 0:
        return np.inf
    lo, hi = 0.0, 0.1 / abs(lam)
    while rk4_amplification(hi * lam) <= 1.0:  # |z| <= 2.83 on the stable region's boundary
        lo, hi = hi, hi + 0.1 / abs(lam)
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if rk4_amplification(mid * lam) <= 1.0 else (lo, mid)
    return lo
