"""Error-state extended Kalman filter of a strapdown INS: 15 states (compiled kernels).

Error state dx = (dr, dv, dtheta, db_g, db_a), truth minus estimate: PCI position (m) and
velocity (m/s), attitude as R_true = Exp(dtheta) R_hat (rad, PCI axes), gyro (rad/s) and
accelerometer (m/s^2) biases. Its dynamics, with f the specific force in PCI and G the gravity
gradient (point mass):

    d(dr)/dt = dv,  d(dv)/dt = G dr - [f x] dtheta - R db_a - R n_a,
    d(dtheta)/dt = -R db_g - R n_g,  d(db)/dt = -db / tau + w.

The covariance is propagated once per flight-computer frame T (the mechanisation runs at every
IMU sample) with Phi = I + F T + (F T)^2 / 2 and the integrated process noise
Q = Qc T + (F Qc + Qc F^T) T^2/2 + F Qc F^T T^3/3. Updates use the Joseph form and are gated on
the normalised innovation squared.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel

N = 15


@kernel
def predict(P, R, f_I, r, T: float, gm: float, tau_g: float, tau_a: float, q) -> None:
    """P (15, 15) over T s, in place: ``R`` the attitude, ``f_I`` the mean specific force (PCI,
    m/s^2), ``r`` the position (m) for the gravity gradient; ``q`` (4,) the white-noise
    densities: gyro (rad^2/s), accelerometer (m^2/s^3), gyro and accelerometer bias drives."""
    F = np.zeros((N, N))
    x, y, z = r[0], r[1], r[2]
    rr = math.sqrt(x * x + y * y + z * z)
    k = gm / rr**3
    u = (x / rr, y / rr, z / rr)
    for i in range(3):
        F[i, 3 + i] = 1.0
        for j in range(3):
            F[3 + i, j] = k * (3.0 * u[i] * u[j] - (1.0 if i == j else 0.0))
            F[3 + i, 12 + j] = -R[i, j]
            F[6 + i, 9 + j] = -R[i, j]
        F[9 + i, 9 + i] = -1.0 / tau_g if tau_g > 0.0 else 0.0
        F[12 + i, 12 + i] = -1.0 / tau_a if tau_a > 0.0 else 0.0
    F[3, 7], F[3, 8] = f_I[2], -f_I[1]  # -[f x]
    F[4, 6], F[4, 8] = -f_I[2], f_I[0]
    F[5, 6], F[5, 7] = f_I[1], -f_I[0]
    Qc = np.zeros((N, N))
    for i in range(3):
        Qc[3 + i, 3 + i] = q[1]
        Qc[6 + i, 6 + i] = q[0]
        Qc[9 + i, 9 + i] = q[2]
        Qc[12 + i, 12 + i] = q[3]
    Phi = np.zeros((N, N))  # I + F T + (F T)^2 / 2, the products over F's non-zeros
    FQ = np.zeros((N, N))  # F Qc (Qc diagonal)
    qd = np.empty(N)
    for k in range(N):
        qd[k] = Qc[k, k]
    for i in range(N):
        Phi[i, i] = 1.0
        for k in range(N):
            f = F[i, k]
            if f != 0.0:
                Phi[i, k] += f * T
                FQ[i, k] = f * qd[k]
                c = 0.5 * f * T * T
                for j in range(N):
                    Phi[i, j] += c * F[k, j]
    # Q = Qc T + (F Qc + Qc F^T) T^2 / 2 + F Qc F^T T^3 / 3
    Q = np.zeros((N, N))
    T2, T3 = 0.5 * T * T, T**3 / 3.0
    for i in range(N):
        Q[i, i] += qd[i] * T
        for j in range(N):
            Q[i, j] += (FQ[i, j] + FQ[j, i]) * T2
            acc = 0.0
            for k in range(N):
                acc += FQ[i, k] * F[j, k]
            Q[i, j] += acc * T3
    X = np.zeros((N, N))  # Phi P
    for i in range(N):
        for k in range(N):
            a = Phi[i, k]
            if a != 0.0:
                for j in range(N):
                    X[i, j] += a * P[k, j]
    for i in range(N):  # P = X Phi^T + Q, symmetrised
        for j in range(i, N):
            acc = 0.0
            for k in range(N):
                acc += X[i, k] * Phi[j, k]
            acc2 = 0.0
            for k in range(N):
                acc2 += X[j, k] * Phi[i, k]
            v = 0.5 * (acc + acc2) + 0.5 * (Q[i, j] + Q[j, i])
            P[i, j] = v
            P[j, i] = v


@kernel
def update(P, H, y, Rm, gate: float, dx) -> float:
    """One measurement update in place: ``H`` (m, 15), innovation ``y`` (m,), noise ``Rm``
    (m, m). Returns the normalised innovation squared; above ``gate`` the measurement is
    rejected (P unchanged, dx zero), else ``dx`` (15,) gets the correction. Joseph form,
    P+ = (I - KH) P (I - KH)^T + K Rm K^T, evaluated as products with the (m, 15) factors
    (P symmetric: P H^T = (H P)^T)."""
    m = H.shape[0]
    HP = np.zeros((m, N))
    for i in range(m):
        for k in range(N):
            h = H[i, k]
            if h != 0.0:
                for j in range(N):
                    HP[i, j] += h * P[k, j]
    S = np.empty((m, m))
    for i in range(m):
        for j in range(m):
            acc = Rm[i, j]
            for k in range(N):
                acc += HP[i, k] * H[j, k]
            S[i, j] = acc
    Sinv = np.linalg.inv(S)
    nis = 0.0
    for i in range(m):
        for j in range(m):
            nis += y[i] * Sinv[i, j] * y[j]
    for i in range(N):
        dx[i] = 0.0
    if not nis <= gate:
        return nis
    K = np.zeros((N, m))  # (H P)^T S^-1
    for i in range(N):
        for j in range(m):
            acc = 0.0
            for k in range(m):
                acc += HP[k, i] * Sinv[k, j]
            K[i, j] = acc
    for i in range(N):
        acc = 0.0
        for j in range(m):
            acc += K[i, j] * y[j]
        dx[i] = acc
    X = P.copy()  # (I - K H) P = P - K (H P)
    for i in range(N):
        for k in range(m):
            kk = K[i, k]
            for j in range(N):
                X[i, j] -= kk * HP[k, j]
    XH = np.zeros((N, m))  # X H^T
    for i in range(N):
        for j in range(m):
            acc = 0.0
            for k in range(N):
                acc += X[i, k] * H[j, k]
            XH[i, j] = acc
    KR = np.zeros((N, m))  # K Rm
    for i in range(N):
        for j in range(m):
            acc = 0.0
            for k in range(m):
                acc += K[i, k] * Rm[k, j]
            KR[i, j] = acc
    for i in range(N):  # X (I - K H)^T + K Rm K^T = X - (X H^T) K^T + (K Rm) K^T
        for j in range(N):
            acc = X[i, j]
            for k in range(m):
                acc += (KR[i, k] - XH[i, k]) * K[j, k]
            X[i, j] = acc
    for i in range(N):
        for j in range(i, N):
            v = 0.5 * (X[i, j] + X[j, i])
            P[i, j] = v
            P[j, i] = v
    return nis
