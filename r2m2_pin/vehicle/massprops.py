"""Mass-properties table of a vehicle layout: per part and total, full and empty.

Computed independently of Pinocchio (plain sums of parts), so it also serves as the reference the
tests hold Pinocchio's centroidal quantities to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layout import VehicleLayout
from .tanks import tank_state


@dataclass(frozen=True)
class PartProps:
    """Mass (kg), CoM in A (m) and inertia about the part's CoM in A axes (kg m^2)."""

    name: str
    kind: str
    mass: float
    com_A: np.ndarray
    inertia_C_A: np.ndarray


def combine(parts: list[PartProps], name: str = "total", kind: str = "total") -> PartProps:
    """Sum of parts: total mass, CoM and inertia about the total CoM (parallel-axis theorem)."""
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * p.com_A for p in parts) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com_A - com
        inertia += p.inertia_C_A + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return PartProps(name, kind, mass, com, inertia)


def part_properties(
    layout: VehicleLayout, tank_masses=None, keep_empty: bool = False
) -> list[PartProps]:
    """Every massive part at zero deflection (legs at joint angle zero); tanks at
    ``tank_masses`` (default: initial loads).
    Parts without mass are left out, except tanks when ``keep_empty`` (an empty tank is still a
    row of the mass table)."""
    if tank_masses is None:
        tank_masses = [t.initial_mass for t in layout.tanks]
    parts = [PartProps(s.name, s.kind, s.mass, s.com_A, s.inertia_C_A) for s in layout.structures]
    for tank, m in zip(layout.tanks, tank_masses):
        st = tank_state(tank.geometry, m)
        parts.append(
            PartProps(
                tank.name,
                f"tank ({tank.contents})",
                st.mass,
                tank.origin_A + np.array([st.com_x, 0.0, 0.0]),
                np.diag([st.i_axial, st.i_transverse, st.i_transverse]),
            )
        )
    for eng in layout.engines:
        R = eng.R_mount
        parts.append(
            PartProps(
                eng.name,
                "engine",
                eng.mass,
                eng.pivot_A + R @ np.array([eng.com_offset, 0.0, 0.0]),
                R @ eng.inertia_C_E @ R.T,
            )
        )
    for fin in layout.fins:
        parts.append(
            PartProps(
                fin.name,
                "fin",
                fin.mass,
                fin.hinge_A + fin.R_A_F @ fin.com_F,
                fin.R_A_F @ fin.inertia_C_F @ fin.R_A_F.T,
            )
        )
    for leg in layout.legs:  # at joint angle zero (folded up along the body), like the fins
        parts.append(
            PartProps(
                leg.name,
                "leg",
                leg.mass,
                leg.hinge_A + leg.R_A_L @ (0.5 * leg.foot_J),
                leg.R_A_L @ leg.inertia_C_J @ leg.R_A_L.T,
            )
        )
    return [p for p in parts if p.mass > 0.0 or (keep_empty and p.kind.startswith("tank"))]


def mass_table(layout: VehicleLayout) -> str:
    """Text table: each part full and empty, then the totals."""
    full = part_properties(layout)
    empty = part_properties(layout, [t.residual_mass for t in layout.tanks], keep_empty=True)
    head = (
        f"{'part':<18}{'kind':<17}{'state':<6}{'mass kg':>12}{'CoM x m':>9}{'y':>7}{'z':>7}"
        f"{'Ixx':>12}{'Iyy':>12}{'Izz':>12}"
    )
    lines = [
        f"Mass properties of '{layout.name}' (assembly frame, inertia about each CoM)",
        head,
        "-" * len(head),
    ]

    def row(p: PartProps, state: str) -> str:
        c, inertia = p.com_A, p.inertia_C_A
        return (
            f"{p.name:<18}{p.kind:<17}{state:<6}{p.mass:>12.1f}{c[0]:>9.3f}{c[1]:>7.3f}"
            f"{c[2]:>7.3f}{inertia[0, 0]:>12.4g}{inertia[1, 1]:>12.4g}{inertia[2, 2]:>12.4g}"
        )

    names_empty = {p.name: p for p in empty}
    for p in full:
        lines.append(row(p, "full"))
        if p.kind.startswith("tank"):
            lines.append(row(names_empty[p.name], "empty"))
    lines.append("-" * len(head))
    lines.append(row(combine(full), "full"))
    lines.append(row(combine(empty), "empty"))
    return "\n".join(lines)
