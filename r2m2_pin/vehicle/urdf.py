"""Automatic model assembly (paper section 4.2) as URDF emission.

:func:`layout_to_urdf` is pure and deterministic: the same layout always gives the same text.
The tree:

* root link ``body`` = the assembly frame A (a free-flyer joint is added at load);
* one link per dry structure (stages, payload, boosters) and per tank, on fixed joints: Pinocchio
  merges them into the root body (tank inertias are those of the initial load and are replaced
  every step by the model, see :mod:`r2m2_pin.model`);
* per gimballed engine two revolute joints at the pivot, ``<engine>_pitch`` about y_A then
  ``<engine>_yaw`` about the rotated z, with the engine's mass on the second child link
  ``<engine>``; an engine with zero gimbal range is fixed;
* per fin one revolute joint ``<fin>_hinge`` about the fin frame's y-axis (outward);
* per landing leg one revolute joint ``<leg>_deploy`` about the leg frame's z-axis (tangential),
  the rod and its foot pad on the child link ``<leg>``, and the foot as a massless frame
  ``<leg>_foot`` at (length, 0, 0);
* RCS thrusters as fixed, massless frames ``<thruster>`` with z along the exhaust.

Visuals are primitives only (cylinders and boxes; engine bells and the nose as stacked
cylinders), so any URDF viewer, Meshcat included, draws the vehicle without mesh files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lxml import etree
from yourdfpy import URDF
from yourdfpy.urdf import (
    Box,
    Color,
    Cylinder,
    Geometry,
    Inertial,
    Joint,
    Limit,
    Link,
    Material,
    Robot,
    Sphere,
    Visual,
)

from .layout import VehicleLayout
from .tanks import tank_state

ROOT_LINK = "body"
_Z_TO_X = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # cylinder z -> A x

COLORS = {
    "stage": (0.85, 0.85, 0.88, 1.0),
    "payload": (0.95, 0.95, 0.95, 1.0),
    "booster": (0.80, 0.78, 0.72, 1.0),
    "fuel": (0.85, 0.45, 0.20, 0.6),
    "oxidizer": (0.35, 0.55, 0.95, 0.6),
    "solid": (0.55, 0.45, 0.40, 0.6),
    "engine": (0.25, 0.25, 0.28, 1.0),
    "fin": (0.20, 0.20, 0.20, 1.0),
    "rcs": (0.90, 0.20, 0.20, 1.0),
    "leg": (0.15, 0.15, 0.17, 1.0),
}


def _tf(R: np.ndarray | None = None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = np.asarray(p, float)
    return T


def _clean(T: np.ndarray) -> np.ndarray:
    """Round away float noise so the emitted text is stable across platforms."""
    out = np.round(T, 12)
    out[out == 0.0] = 0.0  # no "-0.0"
    return out


def _material(kind: str) -> Material:
    return Material(name=kind, color=Color(rgba=np.array(COLORS[kind])))


def _inertial(mass: float, com, inertia: np.ndarray) -> Inertial:
    return Inertial(
        origin=_clean(_tf(None, com)),
        mass=float(mass),
        inertia=np.round(np.asarray(inertia, float), 9),
    )


def _cylinder_x(
    name: str,
    radius: float,
    length: float,
    x_center: float,
    kind: str,
    R: np.ndarray | None = None,
    offset=(0.0, 0.0, 0.0),
) -> Visual:
    """Cylinder along the x-axis of the link frame (rotated by R, centre shifted by offset)."""
    R = np.eye(3) if R is None else R
    centre = np.asarray(offset, float) + R @ np.array([x_center, 0.0, 0.0])
    return Visual(
        name=name,
        origin=_clean(_tf(R @ _Z_TO_X, centre)),
        geometry=Geometry(cylinder=Cylinder(radius=float(radius), length=float(length))),
        material=_material(kind),
    )


def _stack(
    name: str,
    x_bottom: float,
    length: float,
    r_bottom: float,
    r_top: float,
    kind: str,
    pieces: int,
    R=None,
    offset=(0.0, 0.0, 0.0),
) -> list[Visual]:
    """A cone-like shape from stacked cylinders (URDF has no cone primitive)."""
    visuals = []
    h = length / pieces
    for k in range(pieces):
        frac = (k + 0.5) / pieces
        radius = r_bottom + (r_top - r_bottom) * frac
        visuals.append(
            _cylinder_x(f"{name}_{k}", radius, h, x_bottom + (k + 0.5) * h, kind, R, offset)
        )
    return visuals


def _fixed(name: str, child: str, origin: np.ndarray) -> Joint:
    return Joint(name=name, type="fixed", parent=ROOT_LINK, child=child, origin=_clean(origin))


def layout_to_robot(layout: VehicleLayout) -> Robot:
    """Build the yourdfpy Robot tree of a vehicle layout."""
    links = [Link(name=ROOT_LINK)]
    joints: list[Joint] = []

    for part in layout.structures:
        # Link frame = A translated to the part origin and rotated as the part (boosters).
        R, o = part.R_A_P, part.origin_A
        com_local = R.T @ (part.com_A - o)
        inertia_local = R.T @ part.inertia_C_A @ R
        v = part.visual
        visuals = [
            _cylinder_x(
                f"{part.name}_shell", v.radius, v.length, v.x_bottom + 0.5 * v.length, part.kind
            )
        ]
        if v.nose_length > 0.0:
            visuals += _stack(
                f"{part.name}_nose",
                v.x_bottom + v.length,
                v.nose_length,
                v.radius,
                0.15 * v.radius,
                part.kind,
                5,
            )
        links.append(
            Link(
                name=part.name,
                inertial=_inertial(part.mass, com_local, inertia_local),
                visuals=visuals,
            )
        )
        joints.append(_fixed(f"{part.name}_mount", part.name, _tf(R, o)))

    for tank in layout.tanks:
        g = tank.geometry
        st = tank_state(g, tank.initial_mass)
        links.append(
            Link(
                name=f"tank_{tank.name}",
                inertial=_inertial(
                    st.mass,
                    [st.com_x, 0, 0],
                    np.diag([st.i_axial, st.i_transverse, st.i_transverse]),
                ),
                visuals=[
                    _cylinder_x(
                        f"tank_{tank.name}_volume",
                        g.radius,
                        g.length,
                        0.5 * g.length,
                        tank.contents,
                    )
                ],
            )
        )
        joints.append(
            _fixed(f"tank_{tank.name}_mount", f"tank_{tank.name}", _tf(None, tank.origin_A))
        )

    for eng in layout.engines:
        # Bell from the exit plane upwards, widest at the exit.
        bell = _stack(
            f"{eng.name}_bell",
            eng.exit_offset,
            eng.visual_length,
            eng.visual_radius,
            0.35 * eng.visual_radius,
            "engine",
            4,
        )
        inertial = _inertial(eng.mass, [eng.com_offset, 0, 0], eng.inertia_C_E)
        if eng.gimballed:
            limit = Limit(
                effort=1.0e7,
                velocity=float(eng.gimbal_rate_max),
                lower=-float(eng.gimbal_max),
                upper=float(eng.gimbal_max),
            )
            links.append(Link(name=f"{eng.name}_gimbal"))
            joints.append(
                Joint(
                    name=f"{eng.name}_pitch",
                    type="revolute",
                    parent=ROOT_LINK,
                    child=f"{eng.name}_gimbal",
                    origin=_clean(_tf(eng.R_mount, eng.pivot_A)),
                    axis=np.array([0.0, 1.0, 0.0]),
                    limit=limit,
                )
            )
            joints.append(
                Joint(
                    name=f"{eng.name}_yaw",
                    type="revolute",
                    parent=f"{eng.name}_gimbal",
                    child=eng.name,
                    origin=_clean(_tf()),
                    axis=np.array([0.0, 0.0, 1.0]),
                    limit=limit,
                )
            )
        else:
            joints.append(_fixed(f"{eng.name}_mount", eng.name, _tf(eng.R_mount, eng.pivot_A)))
        links.append(Link(name=eng.name, inertial=inertial, visuals=bell))

    for fin in layout.fins:
        limit = Limit(
            effort=1.0e6,
            velocity=float(fin.rate_max),
            lower=-float(fin.max_deflection),
            upper=float(fin.max_deflection),
        )
        box = Visual(
            name=f"{fin.name}_plate",
            origin=_clean(_tf(None, [fin.com_F[0], 0.5 * fin.span, 0.0])),
            geometry=Geometry(box=Box(size=np.array([fin.chord, fin.span, fin.thickness]))),
            material=_material("fin"),
        )
        links.append(
            Link(
                name=fin.name,
                inertial=_inertial(fin.mass, fin.com_F, fin.inertia_C_F),
                visuals=[box],
            )
        )
        joints.append(
            Joint(
                name=f"{fin.name}_hinge",
                type="revolute",
                parent=ROOT_LINK,
                child=fin.name,
                origin=_clean(_tf(fin.R_A_F, fin.hinge_A)),
                axis=np.array([0.0, 1.0, 0.0]),
                limit=limit,
            )
        )

    for leg in layout.legs:
        lo, hi = sorted((leg.stowed_angle, leg.deployed_angle))
        rod = Visual(
            name=f"{leg.name}_rod",
            origin=_clean(_tf(_Z_TO_X, [0.5 * leg.length, 0.0, 0.0])),
            geometry=Geometry(cylinder=Cylinder(radius=0.12, length=leg.length)),
            material=_material("leg"),
        )
        pad = Visual(
            name=f"{leg.name}_foot",
            origin=_clean(_tf(None, [leg.length, 0.0, 0.0])),
            geometry=Geometry(sphere=Sphere(radius=leg.foot_radius)),
            material=_material("leg"),
        )
        links.append(
            Link(
                name=leg.name,
                inertial=_inertial(leg.mass, 0.5 * leg.foot_J, leg.inertia_C_J),
                visuals=[rod, pad],
            )
        )
        joints.append(
            Joint(
                name=f"{leg.name}_deploy",
                type="revolute",
                parent=ROOT_LINK,
                child=leg.name,
                origin=_clean(_tf(leg.R_A_L, leg.hinge_A)),
                axis=np.array([0.0, 0.0, 1.0]),
                limit=Limit(effort=1.0e7, velocity=10.0, lower=float(lo), upper=float(hi)),
            )
        )
        links.append(Link(name=f"{leg.name}_foot"))  # a massless frame at the foot
        joints.append(
            Joint(
                name=f"{leg.name}_foot_mount", type="fixed", parent=leg.name,
                child=f"{leg.name}_foot", origin=_clean(_tf(None, leg.foot_J)),
            )
        )  # fmt: skip

    for thr in layout.thrusters:
        nozzle = Visual(
            name=f"{thr.name}_nozzle",
            origin=_clean(_tf(None, [0.0, 0.0, 0.5 * thr.visual_length])),
            geometry=Geometry(
                cylinder=Cylinder(radius=thr.visual_radius, length=thr.visual_length)
            ),
            material=_material("rcs"),
        )
        links.append(Link(name=thr.name, visuals=[nozzle]))
        joints.append(_fixed(f"{thr.name}_mount", thr.name, _tf(thr.R_A_T, thr.position_A)))

    materials = [_material(k) for k in COLORS]
    return Robot(name=layout.name, links=links, joints=joints, materials=materials)


def layout_to_urdf(layout: VehicleLayout) -> str:
    """URDF text of the vehicle (deterministic)."""
    robot = layout_to_robot(layout)
    element = URDF(robot=robot, build_scene_graph=False, load_meshes=False).write_xml()
    body = etree.tostring(element, pretty_print=True, encoding=str)
    header = (
        f"<!-- {layout.name}: generated by r2m2-pin from {Path(layout.source).name}; "
        "do not edit, run 'r2m2 build' instead -->\n"
    )
    return '<?xml version="1.0"?>\n' + header + body
