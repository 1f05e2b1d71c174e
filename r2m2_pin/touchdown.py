"""Touchdown on the landing site's ground plane (until legs are modelled): the instant the
lowest touchdown point reaches the plane, and the state there against the limits.

The ground plane is the tangent plane of the ellipsoid at the site (geodetic latitude,
longitude, altitude), turning with the planet. Touchdown points are given in the assembly frame
A, or default to the engine exits: each exit is a circle of ``exit_radius`` about the exit
centre (pivot + ``exit_offset`` along the engine axis, undeflected), whose lowest point lies
r sin(tilt) below the centre when the vehicle axis is tilted by ``tilt`` from the local
vertical (gimbal deflections of a few degrees move it by millimetres and are neglected).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from .environment.frames import R_EN, R_IE, geodetic_to_pcpf


@dataclass(frozen=True)
class Touchdown:
    """Site plane and limits: ``r_E`` (m, PCPF) and ``R_ET`` (site NED -> PCPF), touchdown
    ``points_A`` (n, 3) m with ``radii`` (n,) m, and the limits (SI, rad); the miss is taken
    from ``target_T`` on the site's plane (the site itself unless the target was diverted)."""

    r_E: np.ndarray
    R_ET: np.ndarray
    points_A: np.ndarray
    radii: np.ndarray
    limits: dict

    custom: bool = False
    radius: float = 0.0  # distance of the site from the planet's centre (m), derived
    target_T: tuple = (0.0, 0.0)  # m (north, east) from the site: the target (a divert's)

    def __post_init__(self):
        object.__setattr__(self, "radius", float(np.linalg.norm(self.r_E)))

    @staticmethod
    def build(planet, lat, lon, alt, layout, points, limits: dict) -> Touchdown:
        td = Touchdown(
            geodetic_to_pcpf(planet, lat, lon, alt), R_EN(lat, lon), np.zeros((0, 3)),
            np.zeros(0), limits, bool(points),
        )  # fmt: skip
        if points:
            return replace(td, points_A=np.asarray(points, float).reshape(-1, 3),
                           radii=np.zeros(len(points)))  # fmt: skip
        return td.with_layout(layout)

    def with_layout(self, layout) -> Touchdown:
        """The same site for the vehicle left after a separation (engine exits re-derived)."""
        if self.custom:
            return self
        pts = [e.pivot_A + e.exit_offset * e.R_mount[:, 0] for e in layout.engines]
        return replace(
            self,
            points_A=np.array(pts).reshape(-1, 3),
            radii=np.array([e.exit_radius for e in layout.engines], float),
        )


def site_frame(planet, t: float, td: Touchdown):
    """(R_IT, r_site_I) at time t: the site's NED axes and position in PCI."""
    R = R_IE(planet, t)
    return R @ td.R_ET, R @ td.r_E


def site_state(planet, td: Touchdown, t: float, r_I, v_I):
    """(r_T m, v_T m/s, R_IT): a point at ``r_I`` moving at ``v_I`` (PCI) relative to the site,
    its planet-relative velocity, in the site's NED axes T."""
    R_IT, r_site = site_frame(planet, t, td)
    w = planet.rate
    v_rel_I = np.array((v_I[0] + w * r_I[1], v_I[1] - w * r_I[0], v_I[2]))
    return R_IT.T @ (np.asarray(r_I) - r_site), R_IT.T @ v_rel_I, R_IT


def height(planet, td: Touchdown, t: float, q) -> float:
    """Height (m) of the lowest touchdown point above the site plane at (t, q); far from the
    site (1 km above its radius) the radial gap instead, positive like the height."""
    gap = math.sqrt(float(q[0] * q[0] + q[1] * q[1] + q[2] * q[2])) - td.radius
    if gap > 1000.0:
        return gap
    R_IT, r_site = site_frame(planet, t, td)
    up_I = -R_IT[:, 2]
    R_IB = pin.Quaternion(q[3:7]).toRotationMatrix()
    x_up = float(up_I @ R_IB[:, 0])
    sin_tilt = math.sqrt(max(0.0, 1.0 - x_up * x_up))
    base = float(up_I @ (q[:3] - r_site))
    h = base + (td.points_A @ (R_IB.T @ up_I)) - td.radii * sin_tilt
    return float(np.min(h)) if h.size else base


def record(
    planet, td: Touchdown, t: float, q, nav, propellant: float, usable: float | None = None
) -> tuple[dict, str, str]:
    """(touchdown record, status "landed"/"crashed", message) from the navigation state at
    touchdown (CoM velocities; planet-relative angular rate); ``propellant`` kg left in the
    tanks, ``usable`` kg of it the engines could still burn (the margin; default all)."""
    r_T, v_T, R_IT = site_state(planet, td, t, nav.r_I, nav.v_I)
    x_up = float(-R_IT[:, 2] @ nav.R_IB[:, 0])
    omega_rel = nav.omega_B - nav.omega_planet_B
    rec = {
        "time": t,
        "vertical_speed": float(v_T[2]),
        "horizontal_speed": float(math.hypot(v_T[0], v_T[1])),
        "tilt": float(math.acos(min(max(x_up, -1.0), 1.0))),
        "angular_rate": float(np.linalg.norm(omega_rel)),
        "miss_distance": float(math.hypot(r_T[0] - td.target_T[0], r_T[1] - td.target_T[1])),
        "position_T": [float(r_T[0]), float(r_T[1])],
        "propellant": float(propellant),
        "propellant_margin": float(propellant if usable is None else usable),
    }
    lim = td.limits
    checks = [
        ("vertical_speed", abs(rec["vertical_speed"]), lim["vertical_speed"], "m/s", 1.0),
        ("horizontal_speed", rec["horizontal_speed"], lim["horizontal_speed"], "m/s", 1.0),
        ("tilt", rec["tilt"], lim["tilt"], "deg", 180.0 / math.pi),
        ("angular_rate", rec["angular_rate"], lim["angular_rate"], "deg/s", 180.0 / math.pi),
        ("miss_distance", rec["miss_distance"], lim["miss_distance"], "m", 1.0),
    ]
    bad = [
        f"{name} {value * f:.3g} {unit} > {limit * f:.3g} {unit}"
        for name, value, limit, unit, f in checks
        if value > limit
    ]
    if bad:
        return rec, "crashed", f"touchdown at t = {t:.6g} s outside the limits: " + "; ".join(bad)
    return (
        rec,
        "landed",
        (
            f"landed at t = {t:.6g} s: {rec['vertical_speed']:.2f} m/s down, "
            f"{rec['horizontal_speed']:.2f} m/s across, tilt {math.degrees(rec['tilt']):.2f} deg, "
            f"{rec['miss_distance']:.2f} m from the target"
        ),
    )
