"""Wind: a tabulated profile in N, discrete 1-cosine gusts and Dryden turbulence (paper section
2.2, extended).

All wind velocities are the air's velocity relative to the rotating planet, in the local
north-east-down frame N (m/s), as functions of geometric altitude (m) and time (s). The air moves
with the planet, so the air-relative velocity of a point is v_I - omega_EI x r_I - R_IN w_N
(:func:`air_relative_velocity_I`).

Turbulence is a frozen Dryden field along altitude (Taylor's hypothesis for a vehicle climbing
through it): the vertical component has the longitudinal spectrum
Phi_u = sigma^2 (2 L/pi) / (1 + (L W)^2) and the two horizontal components the transverse
spectrum Phi_v = sigma^2 (L/pi) (1 + 3 (L W)^2) / (1 + (L W)^2)^2 (MIL-F-8785C, section 3.7.2; W
spatial frequency in rad/m). Their autocorrelations are sigma^2 exp(-x/L) and
sigma^2 (1 - x/(2L)) exp(-x/L). The field is synthesised once per run from a seed by an inverse
FFT, so a run is reproducible and each evaluation is one table lookup.
"""

from __future__ import annotations

import csv
import math
from bisect import bisect_right
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MISSING, SpecError
from ..fileio import read_text
from ..jit import kernel

MAX_PROFILE_ROWS = 100_000  # rows of a wind profile CSV


@dataclass(frozen=True)
class WindProfile:
    """Wind in N against geometric altitude, linearly interpolated, held constant beyond the
    table's ends. ``scale`` multiplies it; ``direction_rotation`` (rad) turns its horizontal part
    about the down axis (positive from north towards east)."""

    altitudes: tuple[float, ...]
    north: tuple[float, ...]
    east: tuple[float, ...]
    down: tuple[float, ...]
    scale: float = 1.0
    direction_rotation: float = 0.0
    _cs: tuple[float, float] = field(init=False, repr=False)

    def __post_init__(self):
        n = len(self.altitudes)
        if n < 1 or not (len(self.north) == len(self.east) == len(self.down) == n):
            raise ValueError("wind profile columns must have the same, non-zero length")
        if any(b <= a for a, b in zip(self.altitudes, self.altitudes[1:])):
            raise ValueError("wind profile altitudes must increase strictly")
        object.__setattr__(
            self, "_cs", (math.cos(self.direction_rotation), math.sin(self.direction_rotation))
        )

    def __call__(self, alt: float) -> tuple[float, float, float]:
        """(north, east, down) wind at geometric altitude ``alt`` (m), m/s."""
        hs = self.altitudes
        if alt <= hs[0]:
            k, w = 0, 0.0
        elif alt >= hs[-1]:
            k, w = len(hs) - 1, 0.0
        else:
            k = bisect_right(hs, alt) - 1
            w = (alt - hs[k]) / (hs[k + 1] - hs[k])
        j = min(k + 1, len(hs) - 1)
        n = self.north[k] + w * (self.north[j] - self.north[k])
        e = self.east[k] + w * (self.east[j] - self.east[k])
        d = self.down[k] + w * (self.down[j] - self.down[k])
        c, s = self._cs
        sc = self.scale
        return sc * (c * n - s * e), sc * (s * n + c * e), sc * d

    @classmethod
    def from_csv(
        cls, path: str | Path, scale: float = 1.0, direction_rotation: float = 0.0
    ) -> WindProfile:
        """Read columns altitude_m, north_m_s, east_m_s, down_m_s ('#' lines are comments)."""
        path = Path(path)
        need = ("altitude_m", "north_m_s", "east_m_s", "down_m_s")
        text = read_text(path, "wind profile")
        lines = [line for line in text.splitlines() if not line.startswith("#")]
        if len(lines) > MAX_PROFILE_ROWS + 1:
            raise SpecError(
                str(path), "<file>", MISSING, f"more than {MAX_PROFILE_ROWS} rows in a wind profile"
            )
        try:
            rows = list(csv.DictReader(lines))
        except csv.Error as exc:
            raise SpecError(str(path), "<file>", MISSING, f"not a valid CSV file: {exc}") from None
        if not rows or any(k not in rows[0] for k in need):
            raise SpecError(
                str(path),
                "<header>",
                list(rows[0]) if rows else MISSING,
                f"a wind CSV needs the columns {', '.join(need)}",
            )
        cols = {k: [] for k in need}
        for i, row in enumerate(rows):
            for k in need:
                try:
                    value = float(row[k])
                except (TypeError, ValueError):
                    raise SpecError(str(path), f"row {i + 1}.{k}", row[k], "not a number") from None
                if not math.isfinite(value):
                    raise SpecError(str(path), f"row {i + 1}.{k}", row[k], "not finite")
                cols[k].append(value)
        try:
            return cls(
                tuple(cols["altitude_m"]),
                tuple(cols["north_m_s"]),
                tuple(cols["east_m_s"]),
                tuple(cols["down_m_s"]),
                scale,
                direction_rotation,
            )
        except ValueError as exc:
            raise SpecError(str(path), "altitude_m", cols["altitude_m"][:5], str(exc)) from None


CALM = WindProfile((0.0,), (0.0,), (0.0,), (0.0,))


@dataclass(frozen=True)
class Gust:
    """Discrete 1-cosine gust: w = A/2 (1 - cos(2 pi x / length)) for 0 <= x <= length, along
    the unit vector ``direction_N``. ``trigger`` "altitude": x = alt - start (m, length in m);
    "time": x = t - start (s, length in s)."""

    amplitude: float
    length: float
    start: float
    direction_N: tuple[float, float, float] = (0.0, 1.0, 0.0)
    trigger: str = "altitude"

    def __post_init__(self):
        if self.length <= 0.0:
            raise ValueError(f"gust length must be > 0, not {self.length}")
        if self.trigger not in ("altitude", "time"):
            raise ValueError(f"gust trigger must be 'altitude' or 'time', not {self.trigger!r}")
        n = math.sqrt(sum(c * c for c in self.direction_N))
        if n == 0.0:
            raise ValueError("gust direction must be a non-zero vector")
        object.__setattr__(self, "direction_N", tuple(c / n for c in self.direction_N))

    def magnitude(self, alt: float, t: float) -> float:
        x = (alt if self.trigger == "altitude" else t) - self.start
        if x <= 0.0 or x >= self.length:
            return 0.0
        return 0.5 * self.amplitude * (1.0 - math.cos(2.0 * math.pi * x / self.length))


def dryden_psd(omega: np.ndarray, sigma: float, length: float, transverse: bool) -> np.ndarray:
    """One-sided Dryden spatial PSD, (m/s)^2 per rad/m; integrates to sigma^2 over [0, inf)."""
    lw2 = (length * omega) ** 2
    if transverse:
        return sigma**2 * length / math.pi * (1.0 + 3.0 * lw2) / (1.0 + lw2) ** 2
    return sigma**2 * 2.0 * length / math.pi / (1.0 + lw2)


def synthesize(
    n: int, spacing: float, sigma: float, length: float, transverse: bool, rng: np.random.Generator
) -> np.ndarray:
    """A zero-mean Gaussian series of n samples at ``spacing`` (m) with the Dryden spectrum."""
    omega = 2.0 * math.pi * np.fft.rfftfreq(n, spacing)
    d_omega = 2.0 * math.pi / (n * spacing)
    amp = np.sqrt(dryden_psd(omega, sigma, length, transverse) * d_omega)
    # x_j = sum_k Re(c_k exp(i W_k s_j)), c_k = (a_k + i b_k) amp_k: variance sum Phi_k dW.
    c = (rng.standard_normal(omega.size) + 1j * rng.standard_normal(omega.size)) * amp
    c[0] = 0.0
    spectrum = 0.5 * n * c  # numpy's irfft is (1/n)(X_0 + 2 Re sum X_k e^{...} + X_nyq (-1)^j)
    if n % 2 == 0:
        spectrum[-1] = n * c[-1].real
    return np.fft.irfft(spectrum, n)


@dataclass(frozen=True)
class DrydenTurbulence:
    """Frozen Dryden turbulence along altitude (see module docstring).

    ``sigma_horizontal``/``sigma_vertical`` m/s, ``length_horizontal``/``length_vertical`` m
    (MIL-HDBK-1797 above 2000 ft: L = 533 m for the longitudinal, 266 m for the transverse
    components), from 0 to ``altitude_max`` (m) and tapered to zero over its last ``taper`` m.
    """

    sigma_horizontal: float
    sigma_vertical: float
    length_horizontal: float = 266.7
    length_vertical: float = 533.4
    altitude_max: float = 30000.0
    taper: float = 2000.0
    spacing: float = 5.0
    seed: int = 0
    _table: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in ("sigma_horizontal", "sigma_vertical"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0")
        for name in ("length_horizontal", "length_vertical", "altitude_max", "spacing"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0")
        n = int(math.ceil(self.altitude_max / self.spacing)) + 1
        rng = np.random.default_rng(self.seed)
        north = synthesize(
            n, self.spacing, self.sigma_horizontal, self.length_horizontal, True, rng
        )
        east = synthesize(n, self.spacing, self.sigma_horizontal, self.length_horizontal, True, rng)
        down = synthesize(n, self.spacing, self.sigma_vertical, self.length_vertical, False, rng)
        alt = np.arange(n) * self.spacing
        start = self.altitude_max - self.taper
        env = np.where(
            alt <= start,
            1.0,
            0.5 * (1.0 + np.cos(np.pi * np.clip((alt - start) / max(self.taper, 1e-9), 0.0, 1.0))),
        )
        table = np.column_stack([north, east, down]) * env[:, None]
        object.__setattr__(self, "_table", np.vstack([table, np.zeros((1, 3))]).tolist())

    def __call__(self, alt: float) -> tuple[float, float, float]:
        if not 0.0 < alt < self.altitude_max:  # NaN included: never an index
            return 0.0, 0.0, 0.0
        x = alt / self.spacing
        k = int(x)
        w = x - k
        a, b = self._table[k], self._table[k + 1]
        return (a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]))


@dataclass(frozen=True)
class Wind:
    """Total wind in N: profile + gusts + turbulence."""

    profile: WindProfile = CALM
    gusts: tuple[Gust, ...] = ()
    turbulence: DrydenTurbulence | None = None

    def __call__(self, alt: float, t: float) -> tuple[float, float, float]:
        """(north, east, down) wind at altitude ``alt`` (m) and time ``t`` (s), m/s."""
        n, e, d = self.profile(alt)
        for gust in self.gusts:
            g = gust.magnitude(alt, t)
            if g != 0.0:
                dn, de, dd = gust.direction_N
                n, e, d = n + g * dn, e + g * de, d + g * dd
        if self.turbulence is not None:
            tn, te, td = self.turbulence(alt)
            n, e, d = n + tn, e + te, d + td
        return n, e, d


# ---------------------------------------------------------------------------- compiled
def pack(wind: Wind | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The tables of :func:`wind_at`: profile (n, 4) altitude, north, east, down; gusts (g, 7)
    amplitude, length, start, direction (3), 1 if triggered by altitude; turbulence (m, 3)
    north, east, down at the altitudes 0, spacing, ...; params (7): 1 if there is a wind,
    scale, cos and sin of the direction rotation, turbulence spacing and altitude_max, 1 if
    there is turbulence."""
    if wind is None:
        return np.zeros((1, 4)), np.zeros((0, 7)), np.zeros((2, 3)), np.zeros(7)
    p = wind.profile
    profile = np.column_stack([p.altitudes, p.north, p.east, p.down]).astype(float)
    gusts = np.array(
        [[g.amplitude, g.length, g.start, *g.direction_N, float(g.trigger == "altitude")]
         for g in wind.gusts], float,
    ).reshape(-1, 7)  # fmt: skip
    turb = wind.turbulence
    table = np.array(turb._table, float) if turb is not None else np.zeros((2, 3))
    params = np.array([
        1.0, p.scale, p._cs[0], p._cs[1], turb.spacing if turb else 1.0,
        turb.altitude_max if turb else 0.0, float(turb is not None),
    ])  # fmt: skip
    return profile, gusts, table, params


@kernel
def wind_at(profile, gusts, turbulence, params, alt: float, t: float):
    """(north, east, down) wind (m/s) at altitude ``alt`` (m) and time ``t`` (s) from the
    :func:`pack` tables: the same arithmetic as :meth:`Wind.__call__`."""
    if params[0] == 0.0:
        return 0.0, 0.0, 0.0
    n_rows = profile.shape[0]
    if alt <= profile[0, 0]:
        k, w = 0, 0.0
    elif alt >= profile[n_rows - 1, 0]:
        k, w = n_rows - 1, 0.0
    else:
        k = np.searchsorted(profile[:, 0], alt, side="right") - 1
        w = (alt - profile[k, 0]) / (profile[k + 1, 0] - profile[k, 0])
    j = min(k + 1, n_rows - 1)
    n = profile[k, 1] + w * (profile[j, 1] - profile[k, 1])
    e = profile[k, 2] + w * (profile[j, 2] - profile[k, 2])
    d = profile[k, 3] + w * (profile[j, 3] - profile[k, 3])
    c, s, scale = params[2], params[3], params[1]
    n, e, d = scale * (c * n - s * e), scale * (s * n + c * e), scale * d
    for i in range(gusts.shape[0]):
        g = gusts[i]
        x = (alt if g[6] != 0.0 else t) - g[2]
        if x <= 0.0 or x >= g[1]:
            continue
        m = 0.5 * g[0] * (1.0 - math.cos(2.0 * math.pi * x / g[1]))
        if m != 0.0:
            n, e, d = n + m * g[3], e + m * g[4], d + m * g[5]
    if params[6] != 0.0 and 0.0 < alt < params[5]:
        x = alt / params[4]
        k = int(x)
        w = x - k
        a, b = turbulence[k], turbulence[k + 1]
        n = n + (a[0] + w * (b[0] - a[0]))
        e = e + (a[1] + w * (b[1] - a[1]))
        d = d + (a[2] + w * (b[2] - a[2]))
    return n, e, d


def air_relative_velocity_I(r_I, v_I, omega_planet: float, wind_I) -> np.ndarray:
    """Velocity relative to the air, PCI axes (m/s): v_I - omega_EI x r_I - wind_I.

    ``r_I`` position (m) and ``v_I`` inertial velocity (m/s) of the point, ``omega_planet`` the
    planet's rotation rate about z (rad/s), ``wind_I`` the wind (relative to the planet) in PCI.
    """
    return np.array(
        [
            v_I[0] + omega_planet * r_I[1] - wind_I[0],
            v_I[1] - omega_planet * r_I[0] - wind_I[1],
            v_I[2] - wind_I[2],
        ]
    )
