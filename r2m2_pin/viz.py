"""Meshcat animation of a flight and its standalone HTML export (paper Fig. 22's Mechanics
Explorer, done in a browser).

The scene is drawn in the launch-site frame (x east, y north, z up, origin at the pad), with the
vehicle's own URDF visuals (Pinocchio's MeshcatVisualizer), a thrust plume per engine scaled with
its thrust, RCS jets while they fire, the CoM marker, the air-relative velocity vector, the
trajectory trail, the ground (the surface below the site, with the pad under a vehicle that lifted
off from it), and a time bar (a labelled timeline with a moving marker). The whole world is
shifted so that the CoM stays at the camera target: the camera follows the vehicle. Long flights
are subsampled to at most ``max_frames`` frames played at ``fps``.

Without ``serve`` nothing opens a socket: a small in-memory window keeps the scene tree exactly
as meshcat's server does and renders the same self-contained HTML (JavaScript inlined).
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

DEG = math.pi / 180.0


class SceneRecorder:
    """A meshcat 'window' without sockets: records commands into meshcat's SceneTree."""

    def __init__(self):
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command):
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        kind = data["type"]
        path = [p for p in data["path"].split("/") if p]
        packed = umsgpack.packb(data)
        if kind == "set_transform":
            find_node(self.tree, path).transform = packed
        elif kind == "set_object":
            node = find_node(self.tree, path)
            node.object, node.properties = packed, []
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = packed
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.children.pop(path[-1], None) if hasattr(parent, "children") else None
            else:
                self.tree = SceneTree()

    def get_scene(self) -> str:
        from meshcat.servers.tree import walk
        from meshcat.servers.zmqserver import VIEWER_ROOT, create_command

        commands = []
        for node in walk(self.tree):
            if node.object is not None:
                commands.append(create_command(node.object))
            commands += [create_command(p) for p in node.properties]
            if node.transform is not None:
                commands.append(create_command(node.transform))
            if node.animation is not None:
                commands.append(create_command(node.animation))
        script = Path(VIEWER_ROOT, "main.min.js").read_text()
        return (
            "<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8><title>r2m2-pin flight</title>"
            '</head>\n<body>\n<div id="meshcat-pane"></div>\n<script>\n'
            + script
            + "\n</script>\n<script>\nvar viewer = new MeshCat.Viewer("
            'document.getElementById("meshcat-pane"));\n'
            + "".join(commands)
            + "\n</script>\n<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh;"
            " overflow: hidden;}</style>\n</body>\n</html>\n"
        )


def _display_track(result, planet):
    """Base position (ENU at the pad, m) and R_LB per sample, and the rotation R_LI(t)."""
    from .environment.frames import R_EN, R_IE, geodetic_to_pcpf

    site = result.summary.get("site", {})
    lat, lon = site.get("latitude", 0.0), site.get("longitude", 0.0)
    r_site_E = geodetic_to_pcpf(planet, lat, lon, site.get("altitude", 0.0))
    R_NE = R_EN(lat, lon).T
    ned_to_enu = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    R_LE = ned_to_enu @ R_NE
    t = result["t"]
    pos, rot, R_LI = [], [], []
    for k, tk in enumerate(t):
        R_EI = R_IE(planet, float(tk)).T
        R = R_LE @ R_EI
        R_LI.append(R)
        pos.append(R_LE @ (R_EI @ result["r_base_I"][k] - r_site_E))
        q = result["quat_IB"][k]
        rot.append(R @ pin.Quaternion(np.array(q)).normalized().toRotationMatrix())
    return np.array(pos), np.array(rot), np.array(R_LI)


READOUTS = 40  # readout panels over an animation (each a texture; one shows at a time)


def readout_text(result, k: int) -> str:
    """The on-screen readout of sample k: time, phase, altitude and planet-relative speed."""
    t = float(result["t"][k])
    phases = result.summary.get("phases") or []
    name = ""
    for ph in phases:
        if float(ph["start"]) <= t + 1e-9:
            name = ph["name"].replace("_", " ")
    alt = float(result["altitude"][k]) if "altitude" in result.channels else float("nan")
    v = result["v_rel_N"][k] if "v_rel_N" in result.channels else None
    speed = float(np.linalg.norm(v)) if v is not None else float("nan")
    head = f"t = {t:.1f} s" + (f"   {name}" if name else "")
    return f"{head}\naltitude {alt / 1000.0:.2f} km   speed {speed:.0f} m/s"


def _readout_png(text: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4.0, 0.8), dpi=100)
    fig.patch.set_facecolor("white")
    fig.text(0.03, 0.5, text, fontsize=11, va="center", ha="left", family="monospace")
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def readout_schedule(n_frames: int, panels: int = READOUTS) -> list[tuple[int, int]]:
    """(first, last) animation frame of each readout panel: the frames split evenly."""
    n = max(1, min(panels, n_frames))
    edges = np.linspace(0, n_frames, n + 1).round().astype(int)
    return [(int(a), int(b) - 1) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def readout_keyframes(schedule: list[tuple[int, int]], n_frames: int) -> list[list]:
    """Per panel, its keyframes [(frame, shown)]: hidden from the start to the frame before its
    first, shown from its first to its last, hidden after; the animation interpolates between
    keyframes, so equal neighbours hold the state and a change takes one frame."""
    out = []
    for i, (first, last) in enumerate(schedule):
        keys = [] if i == 0 else [(0, False), (first - 1, False)]
        keys += [(first, True), (last, True)]
        if last + 1 < n_frames:
            keys += [(last + 1, False), (n_frames - 1, False)]
        out.append(sorted(set(keys)))
    return out


def _timeline_png(t_end: float, phases: list | None = None) -> bytes:
    """The time bar under the vehicle; a mission's phases as coloured, named spans on it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 0.6), dpi=100)
    if phases:
        starts = [float(p["start"]) for p in phases] + [t_end]
        colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for k, ph in enumerate(phases):
            ax.axvspan(starts[k], starts[k + 1], color=colours[k % len(colours)], alpha=0.6)
            ax.text(
                0.5 * (starts[k] + starts[k + 1]),
                0.5,
                ph["name"].replace("_", " "),
                fontsize=4,
                ha="center",
                va="center",
                rotation=90,
            )
    ax.set_xlim(0, t_end)
    ax.set_yticks([])
    ax.set_xlabel("time [s]", fontsize=8)
    ax.tick_params(labelsize=8)
    fig.subplots_adjust(left=0.03, right=0.97, bottom=0.6, top=0.95)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def animate(
    result,
    html: str | Path | None = None,
    serve: bool = False,
    fps: int = 30,
    max_frames: int = 450,
    open_browser: bool = False,
    exaggeration: float = 1.0,
):
    """Build and animate the scene of ``result`` (a :class:`~r2m2_pin.results.Result` with its
    ``vehicle_urdf``); returns the meshcat Visualizer. ``html`` writes the standalone file;
    bending angles are drawn ``exaggeration`` times their size (sloshing pendulums as flown)."""
    import meshcat
    import meshcat.animation
    import meshcat.geometry as g
    import meshcat.transformations as tf
    from pinocchio.visualize import MeshcatVisualizer

    from .environment.planet import PLANETS

    if result.vehicle_urdf is None:
        raise ValueError("the result has no vehicle.urdf (fly it with r2m2 simulate)")
    pl = result.summary.get("planet", {"body": "earth"})
    planet = PLANETS[pl.get("body", "earth")].with_options(
        shape=pl.get("shape", "ellipsoid"), rotating=pl.get("rotating", True)
    )
    model = pin.buildModelFromXML(result.vehicle_urdf, pin.JointModelFreeFlyer())
    visual = pin.buildGeomFromUrdfString(model, result.vehicle_urdf, pin.GeometryType.VISUAL)
    data = model.createData()
    window = None if serve else SceneRecorder()
    vis = meshcat.Visualizer(window=window) if window else meshcat.Visualizer()
    root = "r2m2"
    viz = MeshcatVisualizer(model, visual_model=visual)
    viz.initViewer(viewer=vis, open=open_browser)
    viz.loadViewerModel(rootNodeName=f"{root}/world/vehicle")

    t = result["t"]
    pos, rot, R_LI = _display_track(result, planet)
    size = max(
        [float(np.linalg.norm(go.placement.translation)) for go in visual.geometryObjects] + [1.0]
    )  # vehicle scale, m
    extent = max(200.0, float(np.abs(pos[:, :2]).max()) * 1.2)
    world = vis[f"{root}/world"]
    world["ground"].set_object(
        g.Box([2 * extent, 2 * extent, 0.2]), g.MeshLambertMaterial(color=0x5D7A4A)
    )
    # The ground is the planet's surface (altitude 0) below the site; the pad only under a
    # vehicle that lifted off from it (a drop test starts in the air, above no pad).
    site_alt = float(result.summary.get("site", {}).get("altitude", 0.0))
    world["ground"].set_transform(tf.translation_matrix([0, 0, -site_alt - 0.1]))
    if result.summary.get("t_liftoff") is not None:
        world["pad"].set_object(g.Box([30.0, 30.0, 1.0]), g.MeshLambertMaterial(color=0x999999))
        world["pad"].set_transform(tf.translation_matrix([0, 0, 0.5]))
    trail = pos + np.einsum("kij,kj->ki", rot, result["com_B"])
    world["trail"].set_object(
        g.Line(g.PointsGeometry(trail.T.astype(np.float32)), g.LineBasicMaterial(color=0xFFAA00))
    )
    world["com"].set_object(g.Sphere(0.025 * size), g.MeshLambertMaterial(color=0xFF00FF))
    world["vair"].set_object(g.Cylinder(1.0, 0.15), g.MeshLambertMaterial(color=0x00AAFF))

    parts = result.summary["parts"]
    engines = [model.getFrameId(name) for name in parts["engines"]]
    exits = parts["exit_offset"]
    joints = _joint_setter(model, parts)
    thrust_max = float(np.nanmax(result["thrust"])) if result["thrust"].size else 0.0
    exit_radii = parts.get("exit_radius", [0.45] * len(engines))
    for k in range(len(engines)):
        world[f"plume/{k}"].set_object(
            g.Cylinder(1.0, radiusTop=PLUME_RADIUS_NOZZLE, radiusBottom=PLUME_RADIUS_TAIL),
            g.MeshBasicMaterial(color=0xFFA040, opacity=0.7, transparent=True),
        )
    thruster_ids = [model.getFrameId(n) for n in parts["thrusters"]]
    for k in range(len(thruster_ids)):
        world[f"rcs/{k}"].set_object(
            g.Cylinder(1.0, radiusTop=0.02, radiusBottom=0.25), g.MeshBasicMaterial(color=0xFF2020)
        )
    hud = vis[f"{root}/hud"]
    png = _timeline_png(float(t[-1]), result.summary.get("phases"))
    bar = 1.0 * size  # time bar length, below the vehicle
    hud["timeline"].set_object(
        g.Box([bar, 0.001 * bar, 0.1 * bar]),
        g.MeshBasicMaterial(map=g.ImageTexture(image=g.PngImage(png))),
    )
    hud["timeline"].set_transform(tf.translation_matrix([0.0, 0.0, -1.2 * size]))
    hud["marker"].set_object(
        g.Box([0.012 * bar, 0.012 * bar, 0.05 * bar]), g.MeshBasicMaterial(color=0xFF0000)
    )
    frames = np.unique(np.linspace(0, len(t) - 1, min(max_frames, len(t))).astype(int))
    schedule = readout_schedule(len(frames))
    # above the time bar, turned to face the default camera (45 deg about the vertical)
    shown = tf.translation_matrix([0.0, 0.0, -1.2 * size + 0.22 * bar]) @ tf.rotation_matrix(
        math.pi / 4.0, [0.0, 0.0, 1.0]
    )
    # (meshcat animates position and orientation, not scale: a panel off duty waits far below
    # the ground, beyond the camera's far plane)
    hidden = tf.translation_matrix([0.0, 0.0, -1.0e6]) @ shown
    keys = readout_keyframes(schedule, len(frames))
    switches: dict[int, list] = {}  # frame -> [(panel, transform)]
    for i, (first, _) in enumerate(schedule):
        text = readout_text(result, int(frames[first]))
        hud[f"readout/{i}"].set_object(
            g.Box([1.0 * bar, 0.001 * bar, 0.2 * bar]),
            g.MeshBasicMaterial(map=g.ImageTexture(image=g.PngImage(_readout_png(text)))),
        )
        hud[f"readout/{i}"].set_transform(shown if i == 0 else hidden)
        for frame, on in keys[i]:
            switches.setdefault(frame, []).append((i, shown if on else hidden))
    # meshcat's camera is y-up: (x, z, -y) of the scene
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [1.4 * size + 2.0, 0.4 * size + 1.0, 1.4 * size + 2.0]
    )
    vis["/Cameras/default/rotated/<object>"].set_property("far", 2.0e5)
    vis["/Grid"].set_property("visible", False)  # the world moves; the ground plane is ours

    anim = meshcat.animation.Animation(default_framerate=fps)
    q = pin.neutral(model)
    rows = {key: result[channel].reshape(len(t), -1) for key, channel in JOINT_CHANNELS.items()
            if channel in result.channels and result[channel].size}  # fmt: skip
    if "bending" in rows:
        rows["bending"] = rows["bending"] * exaggeration

    def configure(k: int) -> None:
        """Pinocchio configuration of sample k in the display frame (fills q in place)."""
        q[:3] = pos[k]
        q[3:7] = pin.Quaternion(rot[k]).coeffs()
        q[7:] = joints({key: row[k] for key, row in rows.items()})

    dropped = []
    for k_sep, geoms in _dropped_parts(result, model, visual, t):
        configure(k_sep)
        pin.forwardKinematics(model, data, q)
        names = [viz.getViewerNodeName(go, pin.GeometryType.VISUAL) for go in geoms]
        dropped.append((k_sep, names, _dropped_track(model, data, visual, geoms, k_sep, t, trail)))

    for frame, k in enumerate(frames):
        configure(k)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        com = trail[k]
        with anim.at_frame(vis, frame) as fv:
            viz.viewer = fv
            viz.display(q)
            for k_sep, names, placements in dropped:  # a dropped stage flies on by itself
                if k >= k_sep:
                    for name, T in zip(names, placements(k)):
                        fv[name].set_transform(T)
            fv[f"{root}/world"].set_transform(tf.translation_matrix(-com))
            fv[f"{root}/world/com"].set_transform(tf.translation_matrix(com))
            v_air = rot[k] @ result["v_air_B"][k] if "v_air_B" in result.channels else np.zeros(3)
            fv[f"{root}/world/vair"].set_transform(
                _arrow(com, v_air, scale=0.001 * size, max_len=1.2 * size)
            )
            for e, fid in enumerate(engines):
                frac = result["thrust"][k, e] / thrust_max if thrust_max > 0 else 0.0
                M = data.oMf[fid]
                fv[f"{root}/world/plume/{e}"].set_transform(
                    _plume(M, frac, exits[e], exit_radii[e])
                )
            for j, fid in enumerate(thruster_ids):
                on = result["rcs"][k, j] > 0 if result["rcs"].size else False
                fv[f"{root}/world/rcs/{j}"].set_transform(_jet(data.oMf[fid], on))
            x = bar * (t[k] / max(t[-1], 1e-9) - 0.5)
            fv[f"{root}/hud/marker"].set_transform(
                tf.translation_matrix([x, -0.004 * bar, -1.2 * size])
            )
            for i, T in switches.get(frame, ()):  # the readout of these frames
                fv[f"{root}/hud/readout/{i}"].set_transform(T)
    viz.viewer = vis
    if serve:  # a browser that connects later starts from the first frame, not the raw scene
        k = frames[0]
        configure(k)
        viz.display(q)
        vis[f"{root}/world"].set_transform(tf.translation_matrix(-trail[k]))
    vis.set_animation(anim, play=True, repetitions=1000)
    if html is not None:
        from .fileio import write_text_atomic

        write_text_atomic(html, vis.static_html())
    return vis


def _dropped_parts(result, model, visual, t) -> list[tuple[int, list]]:
    """(first sample after, geometry objects) of each structure a ``separate`` event dropped:
    their visuals leave with the stage (:func:`_dropped_track`) instead of staying on it."""
    out = []
    for ev in result.events:
        if ev.get("event") != "separate":
            continue
        names = {n.strip() for n in str(ev.get("target", "")).split(",")}
        geoms = [go for go in visual.geometryObjects if model.frames[go.parentFrame].name in names]
        if geoms:
            out.append((min(int(np.searchsorted(t, float(ev["time"]))), len(t) - 1), geoms))
    return out


def _dropped_track(model, data, visual, geoms, k_sep: int, t, trail):
    """Display placements of a dropped stage's visuals, as a function of the sample k: where
    they were at separation (sample k_sep, the configuration already in ``data``), carried on
    by the CoM velocity then and gravity (9.81 m/s^2 down): a vacuum ballistic display, not a
    simulation of the dropped stage."""
    gdata = pin.GeometryData(visual)
    pin.updateGeometryPlacements(model, data, visual, gdata)
    at = [gdata.oMg[visual.getGeometryId(go.name)].homogeneous.copy() for go in geoms]
    j = max(k_sep - 1, 0)
    dt = float(t[k_sep] - t[j]) or 1.0
    v = (trail[k_sep] - trail[j]) / dt

    def placements(k: int) -> list[np.ndarray]:
        tau = float(t[k] - t[k_sep])
        shift = v * tau + np.array([0.0, 0.0, -0.5 * 9.81 * tau * tau])
        out = []
        for T0 in at:
            T = T0.copy()
            T[:3, 3] += shift
            out.append(T)
        return out

    return placements


#: the joints' sources: q[7:] slots filled from these channels (a missing one leaves zeros)
JOINT_CHANNELS = {
    "tvc": "tvc",
    "fins": "fins",
    "legs": "leg_angle",
    "slosh": "slosh_angle",
    "bending": "bending_angle",
}


def _joint_setter(model, parts: dict):
    """Function {source: row} -> joint angles q[7:] (sources of :data:`JOINT_CHANNELS`), from
    the recorded channels' order; a joint without its channel stays at 0."""
    slots = []  # (index in q[7:], source, column)
    gimballed = [n for n, gm in zip(parts["engines"], parts["gimballed"]) if gm]
    for k, name in enumerate(parts["engines"]):
        if name in gimballed:
            for axis, col in (("pitch", 0), ("yaw", 1)):
                j = model.getJointId(f"{name}_{axis}")
                slots.append((model.idx_qs[j] - 7, "tvc", 2 * k + col))
    for source, names in (
        ("fins", [f"{n}_hinge" for n in parts["fins"]]),
        ("legs", [f"{n}_deploy" for n in parts.get("legs", [])]),
        ("slosh", parts.get("slosh", [])),
        ("bending", parts.get("bending", [])),
    ):
        for k, name in enumerate(names):
            slots.append((model.idx_qs[model.getJointId(name)] - 7, source, k))

    def joints(rows: dict) -> np.ndarray:
        out = np.zeros(model.nq - 7)
        for iq, source, col in slots:
            row = rows.get(source)
            if row is not None and col < row.size:
                out[iq] = np.nan_to_num(row[col])
        return out

    return joints


def _arrow(origin, vector, scale: float, max_len: float):
    """Transform of a unit meshcat cylinder (axis y) into an arrow from origin along vector."""
    import meshcat.transformations as tf

    length = min(float(np.linalg.norm(vector)) * scale, max_len)
    if length < 1e-6:
        return tf.scale_matrix(1e-6)
    d = np.asarray(vector) / np.linalg.norm(vector)
    return _along(origin + 0.5 * length * d, d, length, 1.0)


def _along(centre, direction, length: float, radius_scale: float):
    """Cylinder (meshcat: axis y, height 1) centred at ``centre`` along ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    d = direction / np.linalg.norm(direction)
    axis = np.cross(y, d)
    s, c = np.linalg.norm(axis), float(y @ d)
    R = np.eye(3) if s < 1e-12 else pin.AngleAxis(math.atan2(s, c), axis / s).matrix()
    if s < 1e-12 and c < 0:
        R = np.diag([1.0, -1.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = R @ np.diag([radius_scale, length, radius_scale])
    T[:3, 3] = centre
    return T


# The plume cone (meshcat cylinder of height 1, axis y): its top (+y) sits on the nozzle exit
# with the exit's radius, its tail tapers downstream.
PLUME_RADIUS_NOZZLE, PLUME_RADIUS_TAIL = 1.0, 0.15


def _plume(M: pin.SE3, fraction: float, exit_x: float, exit_radius: float = 0.45):
    """Plume from the nozzle exit (``exit_x`` along x_E from the pivot, radius ``exit_radius``
    m) downstream along -x of the engine frame, length ~ thrust."""
    if fraction <= 1e-3:
        return np.diag([1e-6, 1e-6, 1e-6, 1.0])
    length = 20.0 * fraction
    direction = -M.rotation[:, 0]
    exit_point = M.translation + M.rotation @ np.array([exit_x, 0.0, 0.0])
    return _along(exit_point + 0.5 * length * direction, -direction, length, exit_radius)


def _jet(M: pin.SE3, on: bool):
    if not on:
        return np.diag([1e-6, 1e-6, 1e-6, 1.0])
    direction = M.rotation[:, 2]
    return _along(M.translation + 0.6 * direction, -direction, 1.2, 1.0)


def load_and_animate(
    folder: str | Path, html: str | Path | None = None, serve: bool = False, **kwargs
):
    from .results import Result

    return animate(Result.load(folder), html=html, serve=serve, **kwargs)
