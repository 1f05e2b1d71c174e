"""U.S. Standard Atmosphere 1976 above 86 km: kinetic temperature and species number densities
to 1000 km (NASA-TM-X-74335, section 1.3, eqs. 25-39), tabulated once for fast lookup.

Temperature (closed form, Z geometric in km): isothermal 186.8673 K to 91 km; the ellipse
T = Tc + A sqrt(1 - ((Z - 91)/a)^2) to 110 km; +12 K/km to 120 km (240 -> 360 K); above,
T = T_inf - (T_inf - T10) exp(-lambda xi) with xi = (Z - 120)(r0 + 120)/(r0 + Z),
T_inf = 1000 K, lambda = 0.01875 /km.

Number densities from their values at 86 km (N2, O, O2, Ar, He) and at 500 km (H):

    (1/n) dn/dZ = -(1/T) dT/dZ - D/(D + K) [g M_i / (R* T) + alpha_i (1/T) dT/dZ]
                  - K/(D + K) g M / (R* T) - v_i / (D + K)

with molecular diffusion D_i = a_i (T/273.15)^b_i / n (n: N2 for O and O2; N2 + O + O2 for Ar
and He), eddy diffusion K (120 m^2/s to 95 km, decaying to zero at 115 km), M = M0 below
100 km and the mean of the heavier species above, and the standard's flux terms v_i/(D + K) for
O, O2, Ar and He. N2 is mixed (M = M0) to 100 km and in diffusive equilibrium above. Hydrogen
carries the constant upward flux phi = 7.2e11 /m^2/s between 150 and 500 km, solved exactly
with its integrating factor, and is in diffusive equilibrium above 500 km. The integrals are
evaluated by the trapezoidal rule on a 10 m grid (their error is below 1e-6 relative).
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel

R0_KM = 6356.766  # effective Earth radius of the standard, km
G0 = 9.80665
R_STAR = 8314.32  # J/(kmol K)
N_AVOGADRO = 6.022169e26  # 1/kmol
BOLTZMANN = R_STAR / N_AVOGADRO  # J/K
M0 = 28.9644  # kg/kmol
#            N2        O         O2        Ar       He       H
MOLAR = np.array([28.0134, 15.9994, 31.9988, 39.948, 4.0026, 1.00797])  # kg/kmol
N_86 = np.array([1.129794e20, 8.6e16, 3.030898e19, 1.351400e18, 7.5817e14])  # 1/m^3 at 86 km
N_H_500 = 8.0e10  # 1/m^3
PHI_H = 7.2e11  # 1/(m^2 s)
ALPHA = np.array([0.0, 0.0, 0.0, 0.0, -0.40, -0.25])  # thermal diffusion
A_DIFF = np.array([0.0, 6.986e20, 4.863e20, 4.487e20, 1.700e21, 3.305e21])  # 1/(m s)
B_DIFF = np.array([0.0, 0.750, 0.750, 0.870, 0.691, 0.500])
# flux terms v/(D+K) = Q (Z-U)^2 exp(-W (Z-U)^3) [+ q (u-Z)^2 exp(-w (u-Z)^3) below u], 1/km
Q_FLUX = np.array([0.0, -5.809644e-4, 1.366212e-4, 9.434079e-5, -2.457369e-4])
U_FLUX = np.array([0.0, 56.90311, 86.0, 86.0, 86.0])
W_FLUX = np.array([0.0, 2.706240e-5, 8.333333e-5, 8.333333e-5, 6.666667e-4])
Q2_O, U2_O, W2_O = -3.416248e-3, 97.0, 5.008765e-4
T7, T9, T10, T_INF = 186.8673, 240.0, 360.0, 1000.0
TC, A_ELL, a_ELL = 263.1905, -76.3232, -19.9429
LK9, LAMBDA = 12.0, 12.0 / (1000.0 - 360.0)  # K/km, 1/km
K7 = 120.0  # m^2/s


@kernel
def kinetic_temperature(zk: float) -> tuple[float, float]:
    """Kinetic temperature (K) and dT/dZ (K/km) at geometric altitude ``zk`` (km, >= 86)."""
    if zk <= 91.0:
        return T7, 0.0
    if zk <= 110.0:
        u = (zk - 91.0) / a_ELL
        root = math.sqrt(max(1.0 - u * u, 1e-300))
        return TC + A_ELL * root, -A_ELL * u / (a_ELL * root)
    if zk <= 120.0:
        return T9 + LK9 * (zk - 110.0), LK9
    ratio = (R0_KM + 120.0) / (R0_KM + zk)
    e = math.exp(-LAMBDA * (zk - 120.0) * ratio)
    return T_INF - (T_INF - T10) * e, LAMBDA * (T_INF - T10) * e * ratio * ratio


@kernel
def temperature(z_km):
    """:func:`kinetic_temperature` on an array of altitudes (km): (T K, dT/dZ K/km)."""
    t = np.empty(z_km.shape[0])
    dt = np.empty(z_km.shape[0])
    for k in range(z_km.shape[0]):
        t[k], dt[k] = kinetic_temperature(z_km[k])
    return t, dt


def _eddy(z):
    k = np.where(z < 95.0, K7, 0.0)
    mid = (z >= 95.0) & (z < 115.0)
    k[mid] = K7 * np.exp(1.0 - 400.0 / (400.0 - (z[mid] - 95.0) ** 2))
    return k


def _cumtrapz(f, z):
    out = np.zeros_like(f)
    out[1:] = np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(z))
    return out


def number_densities(step_km: float = 0.01):
    """(z km, T K, n (6, len z) per m^3 for N2 O O2 Ar He H) from 86 to 1000 km every
    ``step_km``."""
    z = np.linspace(86.0, 1000.0, int(round(914.0 / step_km)) + 1)
    t, dt = temperature(z)
    g = G0 * (R0_KM / (R0_KM + z)) ** 2
    gk = g / (R_STAR * t) * 1e3  # g / (R* T) per kg/kmol, 1/km
    k_eddy = _eddy(z)
    n = np.zeros((6, z.size))
    mixed = z <= 100.0
    m_n2 = np.where(mixed, M0, MOLAR[0])
    n[0] = N_86[0] * T7 / t * np.exp(-_cumtrapz(m_n2 * gk, z))

    def diffusing(i, n_for_d, m_mean):
        d = A_DIFF[i] * (t / 273.15) ** B_DIFF[i] / n_for_d  # m^2/s
        share = d / (d + k_eddy)
        f = share * (MOLAR[i] * gk + ALPHA[i] * dt / t) + (1.0 - share) * m_mean * gk
        flux = Q_FLUX[i] * (z - U_FLUX[i]) ** 2 * np.exp(-W_FLUX[i] * (z - U_FLUX[i]) ** 3)
        if i == 1:
            low = z < U2_O
            flux[low] += Q2_O * (U2_O - z[low]) ** 2 * np.exp(-W2_O * (U2_O - z[low]) ** 3)
        return N_86[i] * T7 / t * np.exp(-_cumtrapz(f + flux, z))

    m_n2_only = np.where(mixed, M0, MOLAR[0])
    n[1] = diffusing(1, n[0], m_n2_only)
    n[2] = diffusing(2, n[0], m_n2_only)
    heavy = n[0] + n[1] + n[2]
    m_heavy = np.where(mixed, M0, (n[:3] * MOLAR[:3, None]).sum(axis=0) / heavy)
    n[3] = diffusing(3, heavy, m_heavy)
    n[4] = diffusing(4, heavy, m_heavy)
    # hydrogen: constant flux phi from 150 to 500 km, diffusive equilibrium above (Z11 = 500)
    i500 = int(np.argmin(np.abs(z - 500.0)))
    tau = _cumtrapz(MOLAR[5] * gk, z)
    tau -= tau[i500]
    ratio = (t / t[i500]) ** (1.0 + ALPHA[5])  # (T / T11)^(1 + alpha)
    d_h = A_DIFF[5] * (t / 273.15) ** B_DIFF[5] / n[:5].sum(axis=0)
    integrand = np.where((z >= 150.0) & (z <= 500.0), PHI_H / d_h * ratio * np.exp(tau), 0.0)
    flux_int = _cumtrapz(integrand, z * 1e3)  # metres: phi / D per m
    flux_int -= flux_int[i500]
    n[5] = np.where(z >= 150.0, (N_H_500 - flux_int) * np.exp(-tau) / ratio, 0.0)
    return z, t, n


def lookup_tables(step_km: float = 0.1):
    """(ln n_total, ln rho) on a uniform grid from 86 km every ``step_km`` to 1000 km (1/m^3,
    kg/m^3) for log-linear interpolation, the interpolation the standard's own tables support
    between their points (exponential in altitude); integrated on a 10 m grid."""
    z, _, n = number_densities()
    every = int(round(step_km / (z[1] - z[0])))
    n = n[:, ::every]
    rho = (n * MOLAR[:, None]).sum(axis=0) / N_AVOGADRO
    return np.log(n.sum(axis=0)), np.log(rho)
