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

from .jit import kernel

Rhs = Callable[[float, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@kernel
def _ad(v0, v1, v2, w0, w1, w2, a0, a1, a2, b0, b1, b2):
    """[xi, m] on se(3) for xi = (v, w) and m = (a, b) (linear first, Pinocchio's order):
    (w x a + v x b, w x b)."""
    return (
        (w1 * a2 - w2 * a1) + (v1 * b2 - v2 * b1),
        (w2 * a0 - w0 * a2) + (v2 * b0 - v0 * b2),
        (w0 * a1 - w1 * a0) + (v0 * b1 - v1 * b0),
        w1 * b2 - w2 * b1,
        w2 * b0 - w0 * b2,
        w0 * b1 - w1 * b0,
    )


@kernel
def _dexpinv_into(xi, w, out) -> None:
    """out = dexp^-1_xi(w) = w + [xi, w]/2 + [xi, [xi, w]]/12 on the free-flyer block."""
    for i in range(w.shape[0]):
        out[i] = w[i]
    x0, x1, x2, x3, x4, x5 = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    c = _ad(x0, x1, x2, x3, x4, x5, w[0], w[1], w[2], w[3], w[4], w[5])
    d = _ad(x0, x1, x2, x3, x4, x5, c[0], c[1], c[2], c[3], c[4], c[5])
    for i in range(6):
        out[i] += 0.5 * c[i] + d[i] / 12.0


def dexpinv(xi: np.ndarray, w: np.ndarray) -> np.ndarray:
    """dexp^-1_xi(w) to third order, acting on the free-flyer block (first 6 entries)."""
    out = np.empty_like(w)
    _dexpinv_into(xi, w, out)
    return out


@kernel
def _stage(c, k, v, a, x, xd, xi, v_s, x_s) -> None:
    """Inputs of the next RK stage: xi = c k, v_s = v + c a, x_s = x + c xd."""
    for i in range(v.shape[0]):
        xi[i] = c * k[i]
        v_s[i] = v[i] + c * a[i]
    for i in range(x.shape[0]):
        x_s[i] = x[i] + c * xd[i]


@kernel
def _next_stage(c, xi, v_s, k, v, a, x, xd, x_s) -> None:
    """k = dexp^-1_xi(v_s) of the stage just evaluated, then the next stage's inputs in place:
    xi = c k, v_s = v + c a, x_s = x + c xd."""
    _dexpinv_into(xi, v_s, k)
    _stage(c, k, v, a, x, xd, xi, v_s, x_s)


@kernel
def _finish(h6, xi, v_s, k2, k3, k4, v, a1, a2, a3, a4, x, x1, x2, x3, x4, step, v_new,
            x_new) -> None:  # fmt: skip
    """k4 = dexp^-1_xi(v_s); the configuration increment h6 (k1 + 2 k2 + 2 k3 + k4) (k1 = v)
    and the new v and x by the RK4 weights."""
    _dexpinv_into(xi, v_s, k4)
    for i in range(v.shape[0]):
        step[i] = 0.0 + h6 * (v[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        v_new[i] = v[i] + h6 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
    for i in range(x.shape[0]):
        x_new[i] = x[i] + h6 * (x1[i] + 2.0 * x2[i] + 2.0 * x3[i] + x4[i])


class RkScratch:
    """Scratch arrays of :func:`rkmk4_step` for one state size: the stage inputs (xi, v_s,
    x_s), the slopes k2..k4 and the configuration increment. Owned by one run (its plant), never
    shared: two runs in two threads each step on their own."""

    __slots__ = ("nv", "nx", "arrays")

    def __init__(self, nv: int, nx: int):
        self.nv, self.nx = nv, nx
        self.arrays = tuple(np.empty(n) for n in (nv, nv, nx, nv, nv, nv, nv))


def rkmk4_step(
    model: pin.Model,
    f: Rhs,
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    x: np.ndarray,
    h: float,
    scratch: RkScratch | None = None,
):
    """One RKMK4 step of size h: returns (q, v, x) at t + h. The Lie-group algebra (dexp^-1,
    stage inputs, weighted sums) runs in compiled kernels; Pinocchio integrates on the
    manifold. ``scratch`` holds the stage arrays (the caller's, sized for v and x; None: new
    ones for this step); a stage's q, v, x are not kept by f's callers."""
    nv, nx = v.shape[0], x.shape[0]
    if scratch is None or scratch.nv != nv or scratch.nx != nx:
        scratch = RkScratch(nv, nx)
    xi, v_s, x_s, k2, k3, k4, step = scratch.arrays
    a1, x1 = f(t, q, v, x)
    _stage(0.5 * h, v, v, a1, x, x1, xi, v_s, x_s)
    a2, x2 = f(t + 0.5 * h, pin.integrate(model, q, xi), v_s, x_s)
    _next_stage(0.5 * h, xi, v_s, k2, v, a2, x, x2, x_s)
    a3, x3 = f(t + 0.5 * h, pin.integrate(model, q, xi), v_s, x_s)
    _next_stage(h, xi, v_s, k3, v, a3, x, x3, x_s)
    a4, x4 = f(t + h, pin.integrate(model, q, xi), v_s, x_s)
    v_new, x_new = np.empty(nv), np.empty(nx)
    _finish(h / 6.0, xi, v_s, k2, k3, k4, v, a1, a2, a3, a4, x, x1, x2, x3, x4, step, v_new,
            x_new)  # fmt: skip
    return pin.integrate(model, q, step), v_new, x_new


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
