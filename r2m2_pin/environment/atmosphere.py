"""U.S. Standard Atmosphere 1976 (COESA; NOAA/NASA/USAF, NASA-TM-X-74335), paper section 2.2.

Below 86 km geometric altitude the seven layers of the standard are evaluated in closed form from
geopotential height H = r0 Z / (r0 + Z) (r0 = 6 356 766 m): linear molecular-scale temperature
T_M in each layer and the hydrostatic pressure law of the standard's eqs. 33a/33b. Density is
rho = p M0 / (R* T_M) (eq. 42), the speed of sound sqrt(gamma R* T_M / M0) (eq. 50) and the kinetic
temperature T = T_M M/M0, with the standard's molecular-weight ratio M/M0 (Table 8) between 80
and 86 km. Dynamic viscosity follows Sutherland's law (eq. 51).

From 86 to 1000 km the standard's upper atmosphere (:mod:`.upper_atmosphere`): its kinetic
temperature in closed form and its species number densities (N2, O, O2, Ar, He, H) integrated
once at import and interpolated log-linearly every 100 m in the kernel; pressure is n k T,
density sum(n_i M_i)/N_A, the speed of sound sqrt(gamma R* T / M) with the local mean molecular
weight. The upper tables are scaled by the ratio of the two models at 86 km (3e-4) so that
pressure and density are continuous there. Above 1000 km the last interval's exponential
decay continues.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..jit import kernel
from .upper_atmosphere import BOLTZMANN, N_AVOGADRO, T7, kinetic_temperature
from .upper_atmosphere import lookup_tables as _upper_tables

G0 = 9.80665  # m/s^2
R_STAR = 8.31432  # J/(mol K), the standard's gas constant
M0 = 0.0289644  # kg/mol, sea-level mean molecular weight
R0 = 6356766.0  # m, effective Earth radius for geopotential height
GAMMA = 1.4
SUTHERLAND_BETA = 1.458e-6  # kg/(s m K^0.5)
SUTHERLAND_S = 110.4  # K
GMR = G0 * M0 / R_STAR  # K/m, hydrostatic constant (34.1632 K/km)

# Layer bases: geopotential height (m), molecular temperature (K), lapse rate (K/m).
_H = (0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0)
_LAPSE = (-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002)
_T_BASE = [288.15]
_P_BASE = [101325.0]
for _i in range(7):
    _dh = _H[_i + 1] - _H[_i]
    _t1 = _T_BASE[_i] + _LAPSE[_i] * _dh
    if _LAPSE[_i] == 0.0:
        _P_BASE.append(_P_BASE[_i] * math.exp(-GMR * _dh / _T_BASE[_i]))
    else:
        _P_BASE.append(_P_BASE[_i] * (_T_BASE[_i] / _t1) ** (GMR / _LAPSE[_i]))
    _T_BASE.append(_t1)
_T, _P = tuple(_T_BASE), tuple(_P_BASE)  # tuples: constants inside the compiled kernels
H_TOP = _H[-1]  # 84 852 m geopotential = 86 km geometric
Z_TOP = R0 * H_TOP / (R0 - H_TOP)

# Table 8 of the standard: M/M0 against geometric altitude, 80-86 km.
_Z_RATIO = tuple(80000.0 + 500.0 * k for k in range(13))
_M_RATIO = (
    1.0,
    0.999996,
    0.999989,
    0.999971,
    0.999941,
    0.999909,
    0.999870,
    0.999829,
    0.999786,
    0.999741,
    0.999694,
    0.999641,
    0.999579,
)


class AtmosphereState(NamedTuple):
    """Kinetic temperature K, pressure Pa, density kg/m^3, speed of sound m/s, viscosity Pa s."""

    temperature: float
    pressure: float
    density: float
    speed_of_sound: float
    viscosity: float


def geopotential_height(z: float) -> float:
    """Geometric altitude z (m) -> geopotential height H (m') with the standard's r0."""
    return R0 * z / (R0 + z)


@kernel
def _molecular_weight_ratio(z: float) -> float:
    if not z > 80000.0:  # also NaN: it propagates through the caller, never becomes an index
        return 1.0
    if z >= Z_TOP:
        return _M_RATIO[-1]
    k = min(int((z - 80000.0) / 500.0), 11)
    w = (z - _Z_RATIO[k]) / 500.0
    return _M_RATIO[k] + w * (_M_RATIO[k + 1] - _M_RATIO[k])


# The upper atmosphere: ln n and ln rho every 100 m from 86 km, scaled for continuity at 86 km.
UPPER_STEP = 100.0  # m
_LN_N, _LN_RHO = _upper_tables(UPPER_STEP / 1000.0)
_P_86 = _P_BASE[-1]  # the layered model at its top (geopotential 84 852 m = 86 km geometric)
_LN_N += math.log(_P_86 / (BOLTZMANN * T7)) - _LN_N[0]
_LN_RHO += math.log(_P_86 * M0 / (R_STAR * _T_BASE[-1])) - _LN_RHO[0]
_N_UPPER = _LN_N.size


@kernel
def _upper(z: float) -> AtmosphereState:
    t = kinetic_temperature(z / 1000.0)[0]
    x = min((z - Z_TOP) / UPPER_STEP, 1.0e9)  # finite: never an undefined index
    k = min(max(int(x), 0), _N_UPPER - 2)
    w = x - k  # beyond 1000 km: the last interval's decay continues ...
    ln_n = _LN_N[k] + w * (_LN_N[k + 1] - _LN_N[k])
    ln_rho = _LN_RHO[k] + w * (_LN_RHO[k + 1] - _LN_RHO[k])
    wm = min(w, 1.0)  # ... with the composition (mean molecular weight) of 1000 km
    ln_m = (_LN_RHO[k] - _LN_N[k]) + wm * (
        (_LN_RHO[k + 1] - _LN_N[k + 1]) - (_LN_RHO[k] - _LN_N[k])
    )
    molar = math.exp(ln_m) * N_AVOGADRO / 1000.0  # kg/mol
    return AtmosphereState(
        t,
        math.exp(ln_n) * BOLTZMANN * t,
        math.exp(ln_rho),
        math.sqrt(GAMMA * R_STAR * t / molar),
        SUTHERLAND_BETA * t * math.sqrt(t) / (t + SUTHERLAND_S),
    )


@kernel
def coesa1976(z: float) -> AtmosphereState:
    """Atmosphere at geometric altitude z (m). Valid from -5 km to 1000 km (module notes)."""
    if z >= Z_TOP:
        return _upper(z)
    h = R0 * z / (R0 + z)
    i = 0
    while i < 6 and h >= _H[i + 1]:  # layer index (seven layers below H_TOP)
        i += 1
    lapse, tb, pb = _LAPSE[i], _T[i], _P[i]
    dh = h - _H[i]
    if lapse == 0.0:
        tm = tb
        p = pb * math.exp(-GMR * dh / tb)
    else:
        tm = tb + lapse * dh
        p = pb * (tb / tm) ** (GMR / lapse)
    t = tm * _molecular_weight_ratio(z)
    return AtmosphereState(
        t,
        p,
        p * M0 / (R_STAR * tm),
        math.sqrt(GAMMA * R_STAR * tm / M0),
        SUTHERLAND_BETA * t * math.sqrt(t) / (t + SUTHERLAND_S),
    )


VACUUM = AtmosphereState(0.0, 0.0, 0.0, math.inf, 0.0)


@kernel
def vacuum(z: float) -> AtmosphereState:
    """No atmosphere: zero pressure and density, infinite speed of sound (Mach 0)."""
    return AtmosphereState(0.0, 0.0, 0.0, math.inf, 0.0)


ATMOSPHERES = {"coesa1976": coesa1976, "vacuum": vacuum}
