"""meshcat 3D playback of the arm inside a wing-box, exported as one self-contained HTML file.

* :class:`WingBox`: the parametric wing-box of 2.1 (Fig. 2-1): lower skin with the elliptical
  access porthole (0.46 m x 0.25 m), upper skin, front and rear spars, two ribs; the skins are
  semi-transparent.  It is laid out in the models' world frame (the thesis's figure frame):
  the folded arm lies along +x from the mast, the links swing out towards +y.  Chordwise is
  world x (front spar behind the mast, rear spar ahead of the folded arm; the porthole's major
  axis runs along the folded arm), spanwise is world y (the inboard rib on +y, where the links
  swing out to, the outboard rib on -y).
* :class:`Hexapod`: a Stewart platform under hexapod4's table (six legs, base and table anchor
  circles) with its inverse kinematics: leg lengths from the table's tilt, and the frames where
  a leg leaves its stroke.  The geometry is ours (the thesis gives none): base circle radius
  0.30 m at 0.45 m below the tilt pivot, table anchors on a 0.20 m circle at the pivot, anchor
  pairs 20 deg apart, stroke +-50 mm about the level-table length (a 15 deg tilt of the
  table needs 46.1 mm about x, 47.1 mm about y, at most 48.3 mm about any axis).  Its anchors
  are fixed in the table's frame, whose tilt axes (``tilt_x`` about x, ``tilt_y`` about y) do
  not depend on where the arm points, so it is drawn the same whatever the arm's layout.
* :func:`build_scene`, :func:`animate`: the arm from its Pinocchio visual model
  (``pinocchio.visualize.MeshcatVisualizer``), brakes drawn locked (red) or released (green),
  the tilt axis and the in-plane gravity direction as arrows, the moving body's centre of mass,
  the end-effector's trace; animated from a :class:`~pin_snake.sim.SimulationResult`.
* :func:`export_html`: records meshcat's commands (no server) and writes them with meshcat's
  viewer script inline, in order, so the file plays with no server and no network.
* :func:`live`: the same scene on a running meshcat server (``pin-snake play --open``).
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation

from .errors import RangeError
from .model import Arm
from .sim import SimulationResult

__all__ = [
    "WingBox",
    "Hexapod",
    "RecordingWindow",
    "build_scene",
    "animate",
    "scene_commands",
    "export_html",
    "live",
]

RED, GREEN, GREY = 0xD62728, 0x2CA02C, 0x9AA5B1


@dataclass(frozen=True)
class WingBox:
    """A wing-box bay around the arm (2.1), in the world frame of the arm models.  Lengths in
    metres.

    The models' frame is the thesis's figure frame: folded, the arm lies along +x (the tilt
    axis) from the mast, and its links swing out towards +y.  The bay is laid out around it.
    The porthole is centred on the tilt pivot (x = y = 0) with its major axis along x, the
    folded arm's direction (the folded links, about 0.4 m long from the mast, overhang its far
    end by some 0.16 m; centred on them it would contain them, see
    :func:`pin_snake.generator.porthole_margin`).  Chordwise is world x: the front spar at
    ``x = front_spar_x`` (behind the mast), the rear spar ``spar_spacing`` further along +x.
    Spanwise is world y: the inboard rib at ``y = +rib_spacing / 2`` (the side the links swing
    out to; the demo's fasteners are on its flange), the outboard rib at
    ``y = -rib_spacing / 2``.

    Attributes:
        rib_spacing: distance between the two ribs (0.9-1.2 m), spanwise (y).
        spar_spacing: distance between front and rear spar (0.9-3 m), chordwise (x).
        height: skin to skin (0.2-0.9 m).
        porthole: (length along x, width along y) of the elliptical access hole, 0.46 x 0.25.
        front_spar_x: chordwise position of the front spar (the porthole is at x = 0).  This
            was ``front_spar_y`` when the arm was laid out along y.
        skin_below_arm: how far the lower skin lies below the arm's plane.
    """

    rib_spacing: float = 1.2
    spar_spacing: float = 1.5
    height: float = 0.5
    porthole: tuple[float, float] = (0.46, 0.25)
    front_spar_x: float = -0.35
    skin_below_arm: float = 0.13

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("rib_spacing", 0.9, 1.2),
            ("spar_spacing", 0.9, 3.0),
            ("height", 0.2, 0.9),
        ):
            v = getattr(self, name)
            if not (lo <= v <= hi):
                raise RangeError(f"WingBox.{name} = {v!r} m is outside [{lo}, {hi}] m (2.1)")
        a, b = self.porthole
        if not (0 < b <= a < self.spar_spacing and b < self.rib_spacing):
            raise RangeError(f"WingBox.porthole = {self.porthole!r} m does not fit the bay")
        if not (-self.spar_spacing < self.front_spar_x < -a / 2):
            raise RangeError(
                f"WingBox.front_spar_x = {self.front_spar_x!r} m must leave room for the porthole"
            )

    @property
    def chord(self) -> tuple[float, float]:
        """World x of the front and the rear spar."""
        return self.front_spar_x, self.front_spar_x + self.spar_spacing

    @property
    def span(self) -> tuple[float, float]:
        """World y of the outboard and the inboard rib."""
        return -self.rib_spacing / 2, self.rib_spacing / 2

    def in_porthole(self, points) -> np.ndarray:
        """Whether each point's (x, y) lies inside the porthole's ellipse (N x 2 or N x 3)."""
        p = np.atleast_2d(np.asarray(points, float))
        a, b = self.porthole[0] / 2, self.porthole[1] / 2
        return (p[:, 0] / a) ** 2 + (p[:, 1] / b) ** 2 < 1.0

    def in_bay(self, points) -> np.ndarray:
        """Whether each point's (x, y) lies between the spars and between the ribs."""
        p = np.atleast_2d(np.asarray(points, float))
        (x0, x1), (y0, y1) = self.chord, self.span
        return (x0 < p[:, 0]) & (p[:, 0] < x1) & (y0 < p[:, 1]) & (p[:, 1] < y1)


@dataclass(frozen=True)
class Hexapod:
    """A Stewart platform under hexapod4's table (geometry ours, see the module docstring)."""

    base_radius: float = 0.30
    table_radius: float = 0.20
    base_z: float = -0.45
    pair_angle_deg: float = 20.0
    stroke: float = 0.05

    def anchors(self) -> tuple[np.ndarray, np.ndarray]:
        """Base anchors (world) and table anchors (table frame), 6 x 3 each."""
        half = math.radians(self.pair_angle_deg) / 2
        b, p = [], []
        for k in range(3):
            c = math.radians(120 * k)
            for s in (-1, 1):
                a = c + s * half
                b.append(
                    [self.base_radius * math.cos(a), self.base_radius * math.sin(a), self.base_z]
                )
                a2 = c + math.radians(60) + s * half
                p.append([self.table_radius * math.cos(a2), self.table_radius * math.sin(a2), 0.0])
        b, p = np.array(b), np.array(p)
        # leg i joins base anchor i to the nearest table anchor (the usual zigzag)
        order = [5, 0, 1, 2, 3, 4]
        return b, p[order]

    def leg_lengths(self, rotation: np.ndarray) -> np.ndarray:
        """Leg lengths [m] for a table rotation about the tilt pivot (inverse kinematics)."""
        b, p = self.anchors()
        return np.linalg.norm((rotation @ p.T).T - b, axis=1)

    def nominal(self) -> np.ndarray:
        return self.leg_lengths(np.eye(3))


class RecordingWindow:
    """Stands in for meshcat's viewer window: keeps the lowered commands instead of sending
    them to a server."""

    def __init__(self):
        self.commands: list[dict] = []

    def send(self, command) -> None:
        self.commands.append(command.lower())


def _mat(color: int, opacity: float = 1.0) -> mg.MeshLambertMaterial:
    return mg.MeshLambertMaterial(
        color=color, opacity=opacity, transparent=opacity < 1.0, reflectivity=0.3
    )


def _skin_with_hole(box: WingBox, z: float, n: int = 64) -> mg.TriangularMeshGeometry:
    """The lower skin: the bay's rectangle with the elliptical porthole (major axis along x),
    triangulated ray by ray from the porthole's centre; counter-clockwise seen from above, so
    every face's normal is +z."""
    a, b = box.porthole[0] / 2, box.porthole[1] / 2  # semi-axes along x and y
    (x0, x1), (y0, y1) = box.chord, box.span
    verts, faces = [], []
    for k in range(n):
        t = 2 * math.pi * k / n
        d = np.array([math.cos(t), math.sin(t)])  # (x, y) direction, counter-clockwise
        inner = d / math.hypot(d[0] / a, d[1] / b)  # where the ray leaves the porthole
        # ... and where it meets the rectangle
        s = min(
            (x1 if d[0] > 0 else x0) / d[0] if abs(d[0]) > 1e-12 else math.inf,
            (y1 if d[1] > 0 else y0) / d[1] if abs(d[1]) > 1e-12 else math.inf,
        )
        outer = d * s
        verts += [[inner[0], inner[1], z], [outer[0], outer[1], z]]
    for k in range(n):
        i0, o0, i1, o1 = 2 * k, 2 * k + 1, (2 * k + 2) % (2 * n), (2 * k + 3) % (2 * n)
        faces += [[i0, o0, o1], [i0, o1, i1]]
    corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    base = len(verts)
    verts += [[c[0], c[1], z] for c in corners]
    # a rectangle's corner strictly between two consecutive rays fills the wedge they leave
    for k in range(n):
        o0, o1 = 2 * k + 1, (2 * k + 3) % (2 * n)
        p0, p1 = np.array(verts[o0][:2]), np.array(verts[o1][:2])
        for ci, c in enumerate(corners):
            c = np.array(c)
            if p0[0] * c[1] - p0[1] * c[0] > 1e-12 and c[0] * p1[1] - c[1] * p1[0] > 1e-12:
                faces.append([o0, base + ci, o1])
    return mg.TriangularMeshGeometry(np.array(verts), np.array(faces))


def _arm_plane_z(arm: Arm) -> float:
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, pin.neutral(arm.model))
    return float(d.oMi[arm.joint_id(arm.passive_joints[0])].translation[2])


def _wingbox(vis, box: WingBox, z_arm: float) -> None:
    """The bay in world coordinates: spars across x (chordwise), ribs across y (spanwise)."""
    z0 = z_arm - box.skin_below_arm
    z1 = z0 + box.height
    zm = (z0 + z1) / 2
    (x0, x1), (y0, y1) = box.chord, box.span
    xc, yc = (x0 + x1) / 2, (y0 + y1) / 2
    chord, span = box.spar_spacing, box.rib_spacing
    w = vis["wingbox"]
    w["lower_skin"].set_object(_skin_with_hole(box, z0), _mat(GREY, 0.35))
    w["upper_skin"].set_object(mg.Box([chord, span, 0.004]), _mat(GREY, 0.15))
    w["upper_skin"].set_transform(mtf.translation_matrix([xc, yc, z1]))
    for name, x in (("front_spar", x0), ("rear_spar", x1)):
        w[name].set_object(mg.Box([0.006, span, box.height]), _mat(0x6C7A89, 0.35))
        w[name].set_transform(mtf.translation_matrix([x, yc, zm]))
    for name, y in (("rib_inboard", y1), ("rib_outboard", y0)):
        w[name].set_object(mg.Box([chord, 0.006, box.height]), _mat(0x8E9AAF, 0.3))
        w[name].set_transform(mtf.translation_matrix([xc, y, zm]))


def _segment_transform(p0, p1, radius_scale: float = 1.0) -> np.ndarray:
    """Transform taking a unit-height cylinder along y (meshcat's) onto the segment p0-p1."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    v = p1 - p0
    length = float(np.linalg.norm(v))
    t = np.eye(4)
    if length < 1e-12:
        t[:3, :3] *= 1e-6
        t[:3, 3] = p0
        return t
    y = v / length
    ref = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(y, ref)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    t[:3, 0], t[:3, 1], t[:3, 2] = x * radius_scale, y * length, z * radius_scale
    t[:3, 3] = (p0 + p1) / 2
    return t


def tip_in_link(arm: Arm) -> tuple[int, np.ndarray]:
    """The end-effector: the far end of the last link's longest visual box, as (joint id,
    point in that joint's frame)."""
    j = arm.joint_id(arm.passive_joints[-1])
    best, far = -1.0, np.zeros(3)
    for go in arm.visual_model.geometryObjects:
        if go.parentJoint != j:
            continue
        half = getattr(go.geometry, "halfSide", None)
        if half is None:
            continue
        k = int(np.argmax(half))
        if half[k] > best:
            best = float(half[k])
            axis = go.placement.rotation[:, k]
            c = go.placement.translation
            ends = [c + axis * half[k], c - axis * half[k]]
            far = max(ends, key=lambda e: float(np.linalg.norm(e)))
    return j, far


def tip_position(arm: Arm, q) -> np.ndarray:
    """The end-effector's position [m] in the world at configuration q."""
    j, local = tip_in_link(arm)
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, np.asarray(q, float))
    return d.oMi[j].act(local)


def configuration_at(arm: Arm, result: SimulationResult, i: int) -> np.ndarray:
    """The arm's full configuration at sample i of a simulation result."""
    names = list(result.names)
    return arm.configuration({n: float(result.q[i, names.index(n)]) for n in arm.joint_names})


class _Scene:
    """The arm, its markers and (for the hexapod) the legs, drawn into one visualizer."""

    def __init__(self, vis, arm: Arm, box: WingBox | None, hexapod: Hexapod | None):
        from pinocchio.visualize import MeshcatVisualizer

        self.vis, self.arm = vis, arm
        self.model = arm.model
        self.data = arm.model.createData()
        self.viz = MeshcatVisualizer(arm.model, arm.collision_model, arm.visual_model)
        self.viz.initViewer(viewer=vis)
        self.viz.loadViewerModel(rootNodeName="arm")
        vis["arm"]["collisions"].set_property("visible", False)
        self.z_arm = _arm_plane_z(arm)
        if box is not None:
            _wingbox(vis, box, self.z_arm)
        m = vis["markers"]
        self.brakes = {}
        for j in arm.passive_joints:
            for state, col in (("locked", RED), ("released", GREEN)):
                m["brakes"][j][state].set_object(mg.Sphere(0.028), _mat(col))
            self.brakes[j] = arm.joint_id(j)
        m["tilt_axis"].set_object(mg.Cylinder(1.0, 0.006), _mat(0x111111))
        m["gravity"].set_object(mg.Cylinder(1.0, 0.009), _mat(0x1F77B4))
        m["com"].set_object(mg.Sphere(0.018), _mat(0xFFD700))
        m["tip"].set_object(mg.Sphere(0.012), _mat(0x9467BD))
        self.tip_joint, self.tip_local = tip_in_link(arm)
        self.hexapod = hexapod if len(arm.tilt_joints) == 2 else None
        if self.hexapod is not None:
            for i in range(6):
                m["legs"][str(i)].set_object(mg.Cylinder(1.0, 0.012), _mat(0x555555))
            self.leg_base, self.leg_table = self.hexapod.anchors()
            self.leg_nominal = self.hexapod.nominal()
        self.leg_lengths = None  # of the last pose (hexapod)

    def pose(self, target, q, released=()):
        """Draw configuration q (full) into ``target`` (the visualizer or an animation
        frame); ``released`` names the passive joints whose brakes are off."""
        self.viz.viewer = target
        self.viz.display(q)
        self.viz.viewer = self.vis
        d, model = self.data, self.model
        pin.centerOfMass(model, d, q, True)  # also the forward kinematics (oMi)
        m = target["markers"]
        for j, jid in self.brakes.items():
            # drawn just above the joint's brake, so the channels do not hide it
            p = mtf.translation_matrix(d.oMi[jid].translation + [0.0, 0.0, 0.075])
            off = j in released
            m["brakes"][j]["locked"].set_transform(p if not off else _hidden())
            m["brakes"][j]["released"].set_transform(p if off else _hidden())
        # the table's rotation (the tilt joints only) gives the tilt axis and in-plane gravity
        rot = d.oMi[self.arm.joint_id(self.arm.tilt_joints[-1])].rotation
        w = pin.log3(rot)
        ang = float(np.linalg.norm(w))
        if ang > 1e-7:
            ax = w / ang
            m["tilt_axis"].set_transform(_segment_transform(-0.4 * ax, 0.4 * ax))
            g_local = rot.T @ np.array([0.0, 0.0, -1.0])
            inplane = rot @ np.array([g_local[0], g_local[1], 0.0])
            n = float(np.linalg.norm(inplane))
            length = min(0.35, 0.1 * math.degrees(math.asin(min(1.0, n))))
            base = d.oMi[self.arm.joint_id(self.arm.passive_joints[0])].translation
            m["gravity"].set_transform(_segment_transform(base, base + inplane / n * length))
        else:
            m["tilt_axis"].set_transform(_hidden())
            m["gravity"].set_transform(_hidden())
        moving = [j for j in self.arm.passive_joints if j in released]
        if moving:
            com = d.com[self.arm.joint_id(moving[0])]
            m["com"].set_transform(mtf.translation_matrix(com))
        else:
            m["com"].set_transform(_hidden())
        tip = d.oMi[self.tip_joint].act(self.tip_local)
        m["tip"].set_transform(mtf.translation_matrix(tip))
        if self.hexapod is not None:
            b = self.leg_base
            top = (rot @ self.leg_table.T).T
            self.leg_lengths = np.linalg.norm(top - b, axis=1)
            for i in range(6):
                m["legs"][str(i)].set_transform(_segment_transform(b[i], top[i]))
        return tip


def _hidden() -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] *= 1e-6
    t[2, 3] = -10.0
    return t


def build_scene(
    vis, arm: Arm, q=None, *, wingbox: WingBox | None = None, hexapod: Hexapod | None = None
) -> _Scene:
    """Draw the wing-box, the arm at configuration q (default folded) and its markers."""
    scene = _Scene(
        vis,
        arm,
        wingbox if wingbox is not None else WingBox(),
        hexapod if hexapod is not None else Hexapod(),
    )
    q = pin.neutral(arm.model) if q is None else np.asarray(q, float)
    scene.pose(vis, q)
    # the camera looks at a point 0.25 m along the folded arm, from behind the mast (-x) and
    # the outboard side (-y), above the bay: its frame is turned by -90 deg about z, so that
    # the position below, in meshcat's y-up frame "rotated" ((x, y, z) there is (x, -z, y) in
    # the camera's frame), is the offset (-1.0, -0.9, 0.75) m in the world
    vis["/Cameras/default"].set_transform(
        mtf.translation_matrix([0.25, 0.0, scene.z_arm])
        @ mtf.rotation_matrix(-math.pi / 2, [0, 0, 1])
    )
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.9, 0.75, 1.0])
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    return scene


def animate(
    vis, scene: _Scene, result: SimulationResult, fps: float = 25.0, repetitions: int = 1
) -> dict:
    """Animate ``result`` at ``fps`` frames per second of simulated time; returns a report
    (frames, duration, hexapod legs out of stroke)."""
    if not (fps > 0 and math.isfinite(fps)):
        raise RangeError(f"fps = {fps!r} must be > 0")
    arm = scene.arm
    names = list(result.names)
    missing = [n for n in arm.joint_names if n not in names]
    if missing:
        raise RangeError(f"the result lacks joints {missing} of {arm.name}")
    t_end = float(result.t[-1])
    n_frames = max(2, int(round(t_end * fps)) + 1)
    times = np.linspace(0.0, t_end, n_frames)
    anim = Animation(default_framerate=fps)
    trace = []
    legs_out = []
    for k, t in enumerate(times):
        i = min(int(np.searchsorted(result.t, t)), len(result.t) - 1)
        q = configuration_at(arm, result, i)
        released = [j for c, j in enumerate(result.passive_joints) if not result.brake[i, c]]
        with anim.at_frame(vis, k) as frame:
            trace.append(scene.pose(frame, q, released))
        if scene.hexapod is not None:
            dl = scene.leg_lengths - scene.leg_nominal
            if np.max(np.abs(dl)) > scene.hexapod.stroke:
                legs_out.append(float(t))
    pts = np.array(trace).T
    vis["markers"]["trace"].set_object(
        mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=0x9467BD))
    )
    vis.set_animation(anim, play=True, repetitions=repetitions)
    report = {"frames": n_frames, "duration_s": t_end, "fps": fps}
    if scene.hexapod is not None:
        report["legs_out_of_stroke_s"] = legs_out
        report["stroke_m"] = scene.hexapod.stroke
    return report


def scene_commands(
    arm: Arm,
    result: SimulationResult | None = None,
    q=None,
    *,
    wingbox: WingBox | None = None,
    fps: float = 25.0,
) -> tuple[list, dict]:
    """The meshcat commands of the scene (and animation), recorded without a server."""
    rec = RecordingWindow()
    vis = meshcat.Visualizer(window=rec)
    if result is not None and q is None:
        q = configuration_at(arm, result, 0)
    scene = build_scene(vis, arm, q, wingbox=wingbox)
    report = {}
    if result is not None:
        report = animate(vis, scene, result, fps)
    cmds = [c for c in rec.commands if "/collisions/" not in c.get("path", "")]
    # objects and transforms first, the animation last: meshcat binds an animation's tracks
    # to the objects that exist when it arrives
    cmds.sort(key=lambda c: c["type"] == "set_animation")
    return cmds, report


def _viewer_js() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


def export_html(
    path,
    arm: Arm,
    result: SimulationResult | None = None,
    q=None,
    *,
    wingbox: WingBox | None = None,
    fps: float = 25.0,
    title: str = "",
) -> dict:
    """Write one self-contained HTML file that shows (and plays) the scene offline."""
    cmds, report = scene_commands(arm, result, q, wingbox=wingbox, fps=fps)
    blobs = [base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in cmds]
    title = title or f"pin_snake: {arm.name}"
    html = (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>"
        + title.replace("<", "&lt;")
        + "</title><style>body{margin:0}#meshcat-pane{width:100vw;height:100vh;"
        "overflow:hidden}</style></head><body><div id='meshcat-pane'></div>\n<script>"
        + _viewer_js()
        + "</script>\n<script>\nvar viewer = new MeshCat.Viewer("
        "document.getElementById('meshcat-pane'));\nvar commands = "
        + json.dumps(blobs)
        + ";\nfunction decode(s){var b=atob(s),u=new Uint8Array(b.length);"
        "for(var i=0;i<b.length;i++){u[i]=b.charCodeAt(i);}return u;}\n"
        "for(var i=0;i<commands.length;i++){viewer.handle_command_bytearray("
        "decode(commands[i]));}\nwindow.pinSnakeReady = true;\n</script></body></html>\n"
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    report.update({"html": str(out), "bytes": out.stat().st_size, "commands": len(cmds)})
    return report


def live(
    arm: Arm,
    result: SimulationResult | None = None,
    q=None,
    *,
    wingbox: WingBox | None = None,
    fps: float = 25.0,
):
    """Show the scene on a local meshcat server; returns (visualizer, report)."""
    vis = meshcat.Visualizer()
    cmds, report = scene_commands(arm, result, q, wingbox=wingbox, fps=fps)
    for c in cmds:
        vis.window.zmq_socket.send_multipart(
            [c["type"].encode("utf-8"), c["path"].encode("utf-8"), umsgpack.packb(c)]
        )
        vis.window.zmq_socket.recv()
    report["url"] = vis.url()
    return vis, report


def find_browser() -> str | None:
    """A headless-capable Chromium on this machine (Debian ``chromium``), or None."""
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(
    html,
    png,
    at_s: float = 1.0,
    size=(960, 640),
    browser: str | None = None,
    timeout: float = 30.0,
    attempts: int = 3,
) -> Path:
    """Render ``html`` in headless Chromium with the network cut off and save a PNG taken
    ``at_s`` seconds (virtual time) after loading.

    Each attempt uses a fresh profile directory and no /dev/shm (a container's small /dev/shm
    and a shared profile are the usual causes of a headless Chromium that never returns).  An
    attempt that has written its PNG but not exited two seconds later is stopped and counts;
    one that has written nothing after ``timeout`` seconds is stopped and tried again, up to
    ``attempts`` times.  A shot normally takes 4-9 s here; about one in five hung before."""
    import os
    import shutil
    import signal
    import subprocess
    import tempfile
    import time

    if not (math.isfinite(at_s) and at_s >= 0):
        raise RangeError(f"at_s = {at_s!r} s must be finite and >= 0")
    exe = browser or find_browser()
    if exe is None:
        raise RangeError("no Chromium found (Debian: apt-get install chromium)")
    out = Path(png).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    errors = []
    for _ in range(max(1, int(attempts))):
        out.unlink(missing_ok=True)
        profile = tempfile.mkdtemp(prefix="pin-snake-chromium-")
        cmd = [
            exe,
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            f"--user-data-dir={profile}",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--hide-scrollbars",
            "--mute-audio",
            "--no-first-run",
            f"--window-size={int(size[0])},{int(size[1])}",
            "--host-resolver-rules=MAP * ~NOTFOUND",  # nothing may come from the network
            f"--virtual-time-budget={int(1000 * at_s)}",
            f"--screenshot={out}",
            Path(html).resolve().as_uri(),
        ]
        log = Path(profile) / "stderr.txt"
        # Chromium's own scratch folders (org.chromium.Chromium.*) go inside the profile,
        # which is removed below, not into the user's TMPDIR
        env = {**os.environ, "TMPDIR": profile}
        try:
            with open(log, "wb") as err:
                proc = subprocess.Popen(
                    cmd, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True, env=env
                )
        except OSError:
            shutil.rmtree(profile, ignore_errors=True)
            raise
        try:
            t0, written = time.monotonic(), None
            while proc.poll() is None and time.monotonic() - t0 < timeout:
                if written is None and out.exists() and out.stat().st_size > 0:
                    written = time.monotonic()
                if written is not None and time.monotonic() - written > 2.0:
                    break  # written, then hung on the way out
                time.sleep(0.2)
            if out.exists() and out.stat().st_size > 0 and proc.poll() in (None, 0):
                return out
            if proc.poll() is None:
                errors.append(f"no screenshot after {timeout:g} s")
            else:
                tail = log.read_bytes().decode(errors="replace")[-300:]
                errors.append(f"exit {proc.returncode}: {tail}")
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            shutil.rmtree(profile, ignore_errors=True)
    raise RangeError(f"Chromium failed {len(errors)} time(s): {'; '.join(errors)}")


def snapshot_matplotlib(png, arm: Arm, q=None, wingbox: WingBox | None = None) -> Path:
    """A PNG of configuration q without a browser: the links as segments between their joints
    and tips, the wing-box's outline (skins, the spars' and ribs' edges, the porthole), in 3D
    (matplotlib), to scale, seen from behind the mast and the outboard side like the meshcat
    camera."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    box = wingbox or WingBox()
    q = pin.neutral(arm.model) if q is None else np.asarray(q, float)
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, q)
    pts = [d.oMi[arm.joint_id(j)].translation for j in arm.passive_joints]
    pts = np.array([*pts, tip_position(arm, q)])
    # the mast: the tilt pivot, the foot of the joint-2 axis (the azimuth joint), joint 2
    foot = d.oMi[int(arm.model.parents[arm.joint_id(arm.passive_joints[0])])].translation
    mast = np.array([np.zeros(3), foot, pts[0]])
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    z0 = _arm_plane_z(arm) - box.skin_below_arm
    z1 = z0 + box.height
    (x0, x1), (y0, y1) = box.chord, box.span
    for z in (z0, z1):
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], [z] * 5, color="0.6", lw=0.8)
    for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        ax.plot([x, x], [y, y], [z0, z1], color="0.6", lw=0.8)
    ym, xm = (y0 + y1) / 2, (x0 + x1) / 2
    ax.text(x0, ym, z1, "front spar", color="0.4", fontsize=7)
    ax.text(xm, y1, z1, "inboard rib", color="0.4", fontsize=7)
    t = np.linspace(0, 2 * np.pi, 60)
    ax.plot(box.porthole[0] / 2 * np.cos(t), box.porthole[1] / 2 * np.sin(t), z0, color="k")
    ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=(0.95, 0.55, 0.1), lw=4)
    ax.plot(mast[:, 0], mast[:, 1], mast[:, 2], color="0.4", lw=3)
    zlo = min(0.0, z0)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_zlim(zlo, z1)
    ax.set_box_aspect((x1 - x0, y1 - y0, z1 - zlo))
    ax.view_init(elev=30, azim=-150)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{arm.name} in the wing-box")
    out = Path(png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
