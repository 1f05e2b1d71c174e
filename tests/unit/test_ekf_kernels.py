"""The filter's compiled covariance kernels against the textbook dense formulas (numpy)."""

from __future__ import annotations

import numpy as np
import pytest

from r2m2_pin.estimation.ekf import predict, update
from r2m2_pin.sensors.kinematics import so3_exp


def _skew(a):
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def test_predict_is_phi_p_phi_t_plus_q():
    """The structured propagation equals Phi P Phi^T + Q with Phi = I + FT + (FT)^2/2 and
    Q = Qc T + (F Qc + Qc F^T) T^2/2 + F Qc F^T T^3/3 built densely, to round-off (1e-14
    relative: the same sums in another order)."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(15, 15))
    P = A @ A.T * 1e-3 + np.eye(15)
    R = np.empty((3, 3))
    so3_exp(0.3, -0.2, 0.5, R)
    f, r = np.array([10.0, 0.1, 0.2]), np.array([6.4e6, 1e3, 2e3])
    q, T, gm, tg, ta = np.array([1e-10, 1e-8, 1e-14, 1e-12]), 0.04, 3.986e14, 3600.0, 1800.0
    u, k = r / np.linalg.norm(r), gm / np.linalg.norm(r) ** 3
    F = np.zeros((15, 15))
    F[0:3, 3:6] = np.eye(3)
    F[3:6, 0:3] = k * (3 * np.outer(u, u) - np.eye(3))
    F[3:6, 6:9] = -_skew(f)
    F[3:6, 12:15] = -R
    F[6:9, 9:12] = -R
    F[9:12, 9:12] = -np.eye(3) / tg
    F[12:15, 12:15] = -np.eye(3) / ta
    Qc = np.diag(np.r_[np.zeros(3), np.full(3, q[1]), np.full(3, q[0]), np.full(3, q[2]),
                       np.full(3, q[3])])  # fmt: skip
    Phi = np.eye(15) + F * T + 0.5 * (F * T) @ (F * T)
    Q = Qc * T + (F @ Qc + Qc @ F.T) * T * T / 2 + F @ Qc @ F.T * T**3 / 3
    ref = Phi @ P @ Phi.T + Q
    ref = 0.5 * (ref + ref.T)
    P1 = P.copy()
    predict(P1, R, f, r, T, gm, tg, ta, q)
    assert np.abs(P1 - ref).max() / np.abs(ref).max() < 1e-14


@pytest.mark.parametrize("m", [1, 6])
def test_update_is_the_joseph_form(m):
    """The update equals K = P H^T S^-1, dx = K y, P+ = (I-KH) P (I-KH)^T + K R K^T built
    densely (round-off, 1e-13), and a measurement past the gate leaves P unchanged."""
    rng = np.random.default_rng(m)
    A = rng.normal(size=(15, 15))
    P = A @ A.T + np.eye(15)
    H, y = rng.normal(size=(m, 15)), rng.normal(size=m)
    B = rng.normal(size=(m, m))
    Rm = B @ B.T + np.eye(m)
    dx = np.zeros(15)
    P1 = P.copy()
    nis = update(P1, H, y, Rm, 1e9, dx)
    S = H @ P @ H.T + Rm
    K = P @ H.T @ np.linalg.inv(S)
    IKH = np.eye(15) - K @ H
    ref = IKH @ P @ IKH.T + K @ Rm @ K.T
    assert nis == pytest.approx(float(y @ np.linalg.solve(S, y)), rel=1e-12)
    assert np.abs(P1 - ref).max() / np.abs(ref).max() < 1e-13
    np.testing.assert_allclose(dx, K @ y, rtol=1e-12, atol=1e-15)
    P2 = P.copy()
    assert update(P2, H, y, Rm, 0.5 * nis, dx) == pytest.approx(nis)
    assert np.array_equal(P2, P) and not dx.any()
