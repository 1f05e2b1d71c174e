"""Semi-empirical aerodynamic database of an axisymmetric launcher body, Ma 0-10, 0-180 deg.

The body is a cylinder of radius r from x_bottom to x_cyl_top with a conical nose of length
l_n on top (l_n = 0: flat top). Coefficients refer to A_ref = pi r^2 and L_ref = 2 r unless given.

Normal force (Jorgensen, NASA TR R-474, 1977, eq. 1, with base area = reference area):

    C_N(a) = sin(2a) cos(a/2) + eta C_dc(M sin a) (A_p / A_ref) sin^2 a

The first (slender-body, Munk) term acts at the leading end's centre of pressure, l_n - V_n/A_b
behind the tip (2 l_n / 3 for a cone; at the face for a flat end); the crossflow term acts at the
planform-area centroid. eta is Allen & Perkins' crossflow proportionality factor against fineness
ratio (NACA TR-1048, 1951, Fig. 11: 0.60 at l/d = 4 to 0.83 at l/d = 40) and goes to 1 for a
supersonic crossflow (Jorgensen); C_dc is the cylinder crossflow drag coefficient against crossflow
Mach number (Jorgensen Fig. 3, approximate reading: 1.2 subcritical, peak 1.75 near M_c = 1,
1.3 hypersonic). Beyond 90 deg the body flies tail first: the same law with a' = 180 deg - a and
the flat aft end leading.

Axial force at zero incidence, nose first = skin friction + nose wave drag + base drag:
turbulent flat-plate friction C_f = 0.455 / (log10 Re)^2.58 (Schlichting) with the compressibility
factor (1 + 0.144 M^2)^-0.65, on the wetted area, at Re = 1e8 (a mid-ascent value; friction is
10-20 % of the total); supersonic nose wave drag (1.59 + 1.83/M^2) atan(0.5 / (l_n/d))^1.69 and
jet-off base drag 0.12 + 0.13 M^2 (M < 1) or 0.25/M (M >= 1) (Fleeman, *Tactical Missile Design*,
2nd ed., 2006, ch. 2), with the wave drag rising smoothly from M 0.8 to 1. A flat leading face (tail
first, or a flat top) has the drag of a blunt cylinder, 0.8 q S times the stagnation-pressure
coefficient: isentropic below M 1, behind a normal shock above (Rayleigh pitot formula), which
tends to the modified-Newtonian 1.84 x 0.8 at high Mach (Hoerner, *Fluid-Dynamic Drag*, 1965,
ch. 3 and 16). Then c_x(a) = C_A0,fwd cos^2 a below 90 deg and -C_A0,aft cos^2 a above: the axial
force changes sign between 0 and 180 deg.

Moments about the reference point (default mid-body): c_m = (x_cp - x_ref)/L c_z and
c_n = -(x_cp - x_ref)/L c_y per term; c_l = 0 (axisymmetric body). Pitch/yaw damping from the
slender-body term's lever arm, c_mq = c_nr = -2 C_Na ((x_sb - x_ref)/L)^2 with C_Na = 2; roll
damping of a body alone is neglected (c_lp = 0). Fins are modelled separately (paper eq. 13-15).

Side force and yaw use beta as the angle from the leading direction: nose first for an ``ascent``
database, tail first for a ``descent`` database (the paper's table structure c_y(Ma, beta) cannot
hold both), while c_z and c_m cover the full -180..180 deg range of alpha.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .database import AeroDatabase, Table2D

GAMMA = 1.4
MACH_GRID = (
    0.0,
    0.3,
    0.5,
    0.7,
    0.8,
    0.85,
    0.9,
    0.95,
    1.0,
    1.05,
    1.1,
    1.2,
    1.4,
    1.6,
    2.0,
    2.5,
    3.0,
    4.0,
    5.0,
    6.0,
    8.0,
    10.0,
)
_FINE = [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0] + [7.5 + 2.5 * k for k in range(67)]
TOTAL_GRID_DEG = tuple(sorted(set(_FINE + [180.0 - a for a in _FINE])))  # 0..180
ALPHA_GRID_DEG = tuple(sorted(set([-a for a in TOTAL_GRID_DEG] + list(TOTAL_GRID_DEG))))
BETA_GRID_DEG = tuple(a for a in ALPHA_GRID_DEG if -90.0 <= a <= 90.0)

# Jorgensen (TR R-474) Fig. 3, approximate: crossflow drag of a circular cylinder.
_CDC_MACH = (0.0, 0.4, 0.6, 0.8, 1.0, 1.2, 1.6, 2.0, 3.0, 5.0, 10.0)
_CDC = (1.20, 1.20, 1.30, 1.55, 1.75, 1.75, 1.65, 1.55, 1.45, 1.35, 1.30)
# Allen & Perkins (NACA TR-1048) Fig. 11, approximate: eta against fineness ratio l/d.
_ETA_LD = (2.0, 4.0, 8.0, 12.0, 20.0, 40.0)
_ETA = (0.56, 0.60, 0.66, 0.70, 0.75, 0.83)
REYNOLDS = 1.0e8


@dataclass(frozen=True)
class BodyGeometry:
    """Axisymmetric body in the assembly frame: cylinder [x_bottom, x_cyl_top] of ``radius`` with
    a cone of ``nose_length`` above it (m)."""

    x_bottom: float
    x_cyl_top: float
    radius: float
    nose_length: float = 0.0

    @property
    def x_top(self) -> float:
        return self.x_cyl_top + self.nose_length

    @property
    def length(self) -> float:
        return self.x_top - self.x_bottom


def crossflow_drag(mach_c: float) -> float:
    return float(np.interp(mach_c, _CDC_MACH, _CDC))


def crossflow_factor(fineness: float, mach_c: float) -> float:
    eta = float(np.interp(fineness, _ETA_LD, _ETA))
    blend = min(max((mach_c - 0.8) / 0.4, 0.0), 1.0)  # supersonic crossflow: eta -> 1
    return eta + blend * (1.0 - eta)


def stagnation_cp(mach: float) -> float:
    """Pressure coefficient at a stagnation point (isentropic below M 1, Rayleigh pitot above)."""
    if mach < 1e-6:
        return 1.0
    g = GAMMA
    if mach < 1.0:
        p0 = (1.0 + 0.5 * (g - 1.0) * mach * mach) ** (g / (g - 1.0))
    else:
        m2 = mach * mach
        p0 = (
            ((g + 1.0) ** 2 * m2 / (4.0 * g * m2 - 2.0 * (g - 1.0))) ** (g / (g - 1.0))
            * (1.0 - g + 2.0 * g * m2)
            / (g + 1.0)
        )
    return (p0 - 1.0) * 2.0 / (g * mach * mach)


def skin_friction(mach: float, reynolds: float = REYNOLDS) -> float:
    return 0.455 / math.log10(reynolds) ** 2.58 * (1.0 + 0.144 * mach * mach) ** -0.65


def base_drag(mach: float) -> float:
    return 0.12 + 0.13 * mach * mach if mach < 1.0 else 0.25 / mach


def nose_wave_drag(mach: float, fineness_nose: float) -> float:
    if mach <= 0.8:
        return 0.0
    at1 = (1.59 + 1.83) * math.atan(0.5 / fineness_nose) ** 1.69
    if mach < 1.0:
        s = (mach - 0.8) / 0.2
        return at1 * s * s * (3.0 - 2.0 * s)
    return (1.59 + 1.83 / mach**2) * math.atan(0.5 / fineness_nose) ** 1.69


def axial_zero_incidence(g: BodyGeometry, mach: float, leading: str) -> float:
    """C_A at 0 deg (``leading`` "nose") or 180 deg (``leading`` "tail"), positive magnitude."""
    r, ln = g.radius, g.nose_length
    l_cyl = g.x_cyl_top - g.x_bottom
    wetted = 2.0 * math.pi * r * l_cyl + math.pi * r * math.hypot(r, ln)
    friction = skin_friction(mach) * wetted / (math.pi * r * r)
    blunt = 0.8 * stagnation_cp(mach)
    if leading == "nose":
        front = nose_wave_drag(mach, ln / (2 * r)) if ln > 0.0 else blunt
        return friction + front + base_drag(mach)
    rear = base_drag(mach) * (0.5 if ln > 0.0 else 1.0)  # a pointed trailing end: half
    return friction + blunt + rear


def normal_force_terms(g: BodyGeometry, mach: float, angle: float) -> tuple[float, float]:
    """(slender-body, crossflow) parts of C_N at incidence ``angle`` in [0, pi/2] (rad)."""
    r, ln = g.radius, g.nose_length
    l_cyl = g.x_cyl_top - g.x_bottom
    planform = 2.0 * r * l_cyl + r * ln
    mach_c = mach * math.sin(angle)
    eta = crossflow_factor(g.length / (2 * r), mach_c)
    slender = math.sin(2.0 * angle) * math.cos(0.5 * angle)
    cross = eta * crossflow_drag(mach_c) * planform / (math.pi * r * r) * math.sin(angle) ** 2
    return slender, cross


def centres_of_pressure(g: BodyGeometry) -> dict[str, float]:
    """x (A frame) of the slender-body term with the nose / the tail leading, and of the
    crossflow term (planform centroid)."""
    r, ln = g.radius, g.nose_length
    l_cyl = g.x_cyl_top - g.x_bottom
    a_cyl, a_nose = 2.0 * r * l_cyl, r * ln
    x_pc = (a_cyl * (g.x_bottom + 0.5 * l_cyl) + a_nose * (g.x_cyl_top + ln / 3.0)) / (
        a_cyl + a_nose
    )
    return {"nose": g.x_top - 2.0 * ln / 3.0, "tail": g.x_bottom, "crossflow": x_pc}


def generate_database(
    g: BodyGeometry,
    regime: str = "ascent",
    name: str = "generated",
    reference_area: float | None = None,
    reference_length: float | None = None,
    moment_reference_x: float | None = None,
) -> AeroDatabase:
    """Build the full database for ``regime`` "ascent" (nose first) or "descent" (tail first)."""
    if regime not in ("ascent", "descent"):
        raise ValueError(f"regime must be 'ascent' or 'descent', not {regime!r}")
    s_ref = reference_area or math.pi * g.radius**2
    l_ref = reference_length or 2.0 * g.radius
    area_scale = math.pi * g.radius**2 / s_ref
    x_ref = moment_reference_x if moment_reference_x is not None else 0.5 * (g.x_bottom + g.x_top)
    cps = centres_of_pressure(g)

    def n_and_m(mach: float, incidence: float, leading: str) -> tuple[float, float]:
        """C_N >= 0 and its moment lever sum (x_cp - x_ref) C_N / L for incidence in [0, pi/2]."""
        sb, cf = normal_force_terms(g, mach, incidence)
        lever = (sb * (cps[leading] - x_ref) + cf * (cps["crossflow"] - x_ref)) / l_ref
        return (sb + cf) * area_scale, lever * area_scale

    def signed(mach: float, angle: float, forward_leading: str) -> tuple[float, float]:
        """(c_N, lever) for a signed angle in [-pi, pi] measured from the forward direction."""
        mag = abs(angle)
        if mag <= math.pi / 2:
            n, lever = n_and_m(mach, mag, forward_leading)
        else:
            n, lever = n_and_m(mach, math.pi - mag, "tail" if forward_leading == "nose" else "nose")
        sign = 1.0 if angle >= 0 else -1.0
        return sign * n, sign * lever

    alpha = np.radians(ALPHA_GRID_DEG)
    beta = np.radians(BETA_GRID_DEG)
    tot = np.radians(TOTAL_GRID_DEG)
    rows = {k: [] for k in ("cx", "cy", "cz", "cl", "cm", "cn")}
    lead_beta = "nose" if regime == "ascent" else "tail"
    for mach in MACH_GRID:
        ca_f = axial_zero_incidence(g, mach, "nose") * area_scale
        ca_b = axial_zero_incidence(g, mach, "tail") * area_scale
        rows["cx"].append(
            tuple(
                ca_f * math.cos(a) ** 2 if a <= math.pi / 2 else -ca_b * math.cos(a) ** 2
                for a in tot
            )
        )
        rows["cl"].append(tuple(0.0 for _ in tot))
        cz, cm = zip(*(signed(mach, a, "nose") for a in alpha))
        rows["cz"].append(tuple(cz))
        rows["cm"].append(tuple(cm))  # c_m = (x_cp - x_ref)/L c_z
        cy, lever = zip(*(signed(mach, b, lead_beta) for b in beta))
        rows["cy"].append(tuple(cy))
        rows["cn"].append(tuple(-x for x in lever))  # c_n = -(x_cp - x_ref)/L c_y
    kinds = {
        "cx": ("alpha_tot", tot),
        "cl": ("alpha_tot", tot),
        "cz": ("alpha", alpha),
        "cm": ("alpha", alpha),
        "cy": ("beta", beta),
        "cn": ("beta", beta),
    }
    tables = {
        k: Table2D(kinds[k][0], tuple(float(x) for x in kinds[k][1]), tuple(rows[k])) for k in rows
    }
    x_sb = cps["nose" if regime == "ascent" else "tail"]
    damp = -2.0 * 2.0 * ((x_sb - x_ref) / l_ref) ** 2 * area_scale
    source = (
        f"r2m2-pin semi-empirical generator ({regime}): Jorgensen TR R-474 normal force, "
        "Fleeman/Hoerner axial force; see r2m2_pin.aero.generator"
    )
    return AeroDatabase(
        name,
        source,
        s_ref,
        l_ref,
        (x_ref, 0.0, 0.0),
        MACH_GRID,
        tables,
        # per Mach: slender-body pitch/yaw damping does not depend on Mach (the rows are flat)
        {k: (v,) * len(MACH_GRID) for k, v in (("clp", 0.0), ("cmq", damp), ("cnr", damp))},
    )


def body_geometry(layout, regime: str = "ascent", stage: str | None = None) -> BodyGeometry:
    """Body of revolution of a vehicle layout: all stages and payload (``stage`` None), or the
    one named stage alone (e.g. the first stage descending without its payload)."""
    parts = [p for p in layout.structures if p.kind in ("stage", "payload")]
    if stage is not None:
        parts = [p for p in parts if p.name == stage]
        if not parts:
            raise ValueError(f"no stage named {stage!r}")
    bottom = min(p.visual.x_bottom for p in parts)
    top_part = max(parts, key=lambda p: p.visual.x_bottom + p.visual.length)
    return BodyGeometry(
        bottom,
        top_part.visual.x_bottom + top_part.visual.length,
        max(p.visual.radius for p in parts),
        top_part.visual.nose_length,
    )
