"""The meshcat scene of the arm in the wing-box, and its animation from a simulation result.

The scene draws the arm from its visual model, the brakes, axes, centre of mass, the trace and
the hexapod's legs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation

from .._record import OMIT_NONE, Record
from ..errors import RangeError
from ..kinematics import Hexapod, configuration_at, tip_in_link
from ..model import Arm
from ..sim import SimulationResult
from .wingbox import GREEN, RED, WingBox, _mat, _wingbox


class RecordingWindow:
    """A stand-in for meshcat's viewer window that records commands instead of sending them.

    The commands are kept lowered (as dicts) in :attr:`commands`, for a page without a server.
    """

    def __init__(self):
        self.commands: list[dict] = []

    def send(self, command) -> None:
        """Record the meshcat ``command``, lowered to a dict."""
        self.commands.append(command.lower())


def _arm_plane_z(arm: Arm) -> float:
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, pin.neutral(arm.model))
    return float(d.oMi[arm.joint_id(arm.passive_joints[0])].translation[2])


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
        """Draw the full configuration q into ``target`` (the visualizer or an animation frame).

        ``released`` names the passive joints whose brakes are off.
        """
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
    """Draw the wing-box, the arm at configuration q (default folded) and its markers.

    Args:
        vis: the meshcat visualizer to draw in.
        arm: the arm.
        q: the arm's full configuration [rad], shape (arm.model.nq,); None: neutral (folded).
        wingbox: the wing-box (default ``WingBox()``).
        hexapod: the hexapod's legs (default ``Hexapod()``).

    Returns:
        The scene, for :func:`animate`.
    """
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


@dataclass(frozen=True)
class AnimationReport(Record):
    """What :func:`animate` drew.

    Attributes:
        frames: animation frames.
        duration_s: simulated time shown [s].
        fps: frames per second of simulated time.
        legs_out_of_stroke_s: hexapod only: the frame times [s] at which a leg was beyond its
            stroke (absent for a fixed base).
        stroke_m: hexapod only: the legs' stroke [m] (absent for a fixed base).
    """

    frames: int
    duration_s: float
    fps: float
    legs_out_of_stroke_s: list[float] | None = field(default=None, metadata=OMIT_NONE)
    stroke_m: float | None = field(default=None, metadata=OMIT_NONE)


def frame_samples(result: SimulationResult, fps: float) -> tuple[np.ndarray, list[int]]:
    """The animation's frame times [s] and the result's sample drawn at each.

    Frame k is at ``k / fps`` s (the last at the run's end) and shows the first recorded
    sample at or after it.
    """
    t_end = float(result.t[-1])
    n_frames = max(2, int(round(t_end * fps)) + 1)
    times = np.linspace(0.0, t_end, n_frames)
    last = len(result.t) - 1
    return times, [min(int(np.searchsorted(result.t, t)), last) for t in times]


def animate(
    vis,
    scene: _Scene,
    result: SimulationResult,
    fps: float = 25.0,
    repetitions: int = 1,
    on_frame=None,
) -> AnimationReport:
    """Animate ``result`` at ``fps`` frames per second of simulated time.

    Args:
        vis: the meshcat visualizer the scene is drawn in.
        scene: the scene of :func:`build_scene`.
        result: the simulation to play (every joint of the scene's arm).
        fps: frames per second of simulated time (> 0).
        repetitions: how often the animation plays.
        on_frame: called as ``on_frame(frame, k)`` with each animation frame ``k`` after the
            arm is posed in it (more tracks: the clearance's colours).

    Returns:
        An :class:`AnimationReport` (frames, duration, hexapod legs out of stroke).

    Raises:
        RangeError: ``fps`` is not > 0, or the result lacks some of the arm's joints.
    """
    if not (fps > 0 and math.isfinite(fps)):
        raise RangeError(f"fps = {fps!r} must be > 0")
    arm = scene.arm
    names = list(result.names)
    missing = [n for n in arm.joint_names if n not in names]
    if missing:
        raise RangeError(f"the result lacks joints {missing} of {arm.name}")
    times, samples = frame_samples(result, fps)
    t_end, n_frames = float(result.t[-1]), len(times)
    anim = Animation(default_framerate=fps)
    trace = []
    legs_out = []
    for k, (t, i) in enumerate(zip(times, samples, strict=True)):
        q = configuration_at(arm, result, i)
        released = [j for c, j in enumerate(result.passive_joints) if not result.brake[i, c]]
        with anim.at_frame(vis, k) as frame:
            trace.append(scene.pose(frame, q, released))
            if on_frame is not None:
                on_frame(frame, k)
        if scene.hexapod is not None:
            dl = scene.leg_lengths - scene.leg_nominal
            if np.max(np.abs(dl)) > scene.hexapod.stroke:
                legs_out.append(float(t))
    pts = np.array(trace).T
    vis["markers"]["trace"].set_object(
        mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=0x9467BD))
    )
    vis.set_animation(anim, play=True, repetitions=repetitions)
    if scene.hexapod is None:
        return AnimationReport(frames=n_frames, duration_s=t_end, fps=fps)
    return AnimationReport(
        frames=n_frames,
        duration_s=t_end,
        fps=fps,
        legs_out_of_stroke_s=legs_out,
        stroke_m=scene.hexapod.stroke,
    )


def scene_commands(
    arm: Arm,
    result: SimulationResult | None = None,
    q=None,
    *,
    wingbox: WingBox | None = None,
    fps: float = 25.0,
    draw=None,
    on_frame=None,
) -> tuple[list, dict]:
    """The meshcat commands of the scene (and animation), recorded without a server.

    Args:
        arm: the arm.
        result: a simulation result to animate, or None for a static scene.
        q: the full configuration drawn first [rad] (default the result's first, or folded).
        wingbox: the wing-box (default ``WingBox()``).
        fps: animation frames per second of simulated time.
        draw: called as ``draw(vis)`` after the scene is built (more objects: fasteners).
        on_frame: passed to :func:`animate`.

    Returns:
        (the commands, the animation's report as a dict, empty for a static scene).
    """
    rec = RecordingWindow()
    vis = meshcat.Visualizer(window=rec)
    if result is not None and q is None:
        q = configuration_at(arm, result, 0)
    scene = build_scene(vis, arm, q, wingbox=wingbox)
    if draw is not None:
        draw(vis)
    report = {}
    if result is not None:
        report = animate(vis, scene, result, fps, on_frame=on_frame).as_dict()
    cmds = [c for c in rec.commands if "/collisions/" not in c.get("path", "")]
    for c in cmds:  # a colour holds from its frame to the next (three.js InterpolateDiscrete)
        for a in c.get("animations", []) if c["type"] == "set_animation" else []:
            for track in a["clip"]["tracks"]:
                if track["type"] == "color":
                    track["interpolation"] = 2300
    # objects and transforms first, the animation last: meshcat binds an animation's tracks
    # to the objects that exist when it arrives
    cmds.sort(key=lambda c: c["type"] == "set_animation")
    return cmds, report
