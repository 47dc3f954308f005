"""The scene as one self-contained HTML file, or live on a meshcat server.

The HTML file holds meshcat's viewer inline and needs no server and no network.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import umsgpack

from .._checks import number
from .._record import OMIT_NONE, Record
from ..model import Arm
from ..sim import SimulationResult
from .scene import scene_commands
from .wingbox import WingBox


def _viewer_js() -> str:
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


@dataclass(frozen=True, kw_only=True)
class _Playback(Record):
    """The animation's fields of a playback report (absent for a static scene).

    Attributes:
        frames: animation frames.
        duration_s: simulated time shown [s].
        fps: frames per second of simulated time.
        legs_out_of_stroke_s: hexapod playback only: frame times [s] with a leg beyond its
            stroke.
        stroke_m: hexapod playback only: the legs' stroke [m].
    """

    frames: int | None = field(default=None, metadata=OMIT_NONE)
    duration_s: float | None = field(default=None, metadata=OMIT_NONE)
    fps: float | None = field(default=None, metadata=OMIT_NONE)
    legs_out_of_stroke_s: list[float] | None = field(default=None, metadata=OMIT_NONE)
    stroke_m: float | None = field(default=None, metadata=OMIT_NONE)


@dataclass(frozen=True, kw_only=True)
class HtmlExport(_Playback):
    """What :func:`export_html` wrote (the animation's fields only with a result).

    Attributes:
        html: the file written.
        bytes: its size [bytes].
        commands: the number of meshcat commands in it.
        clearance_worst_m: with ``clearance``: the smallest clearance [m] (of the run's
            :class:`~pin_snake.task.ClearanceTrace`, or at the static configuration);
            ``clearance_t_worst_s`` its time [s], ``clearance_pair`` its two bodies.
        collision_s: with ``clearance``: the frame times [s] drawn with a body in red.
        fasteners: the number of fasteners drawn.
    """

    html: str
    bytes: int
    commands: int
    clearance_worst_m: float | None = field(default=None, metadata=OMIT_NONE)
    clearance_t_worst_s: float | None = field(default=None, metadata=OMIT_NONE)
    clearance_pair: list[str] | None = field(default=None, metadata=OMIT_NONE)
    collision_s: list[float] | None = field(default=None, metadata=OMIT_NONE)
    fasteners: int | None = field(default=None, metadata=OMIT_NONE)


@dataclass(frozen=True, kw_only=True)
class LiveView(_Playback):
    """What :func:`live` showed (the animation's fields only with a result).

    Attributes:
        url: the meshcat server's address to open in a browser.
    """

    url: str


def export_html(
    path,
    arm: Arm,
    result: SimulationResult | None = None,
    q=None,
    *,
    wingbox: WingBox | None = None,
    fps: float = 25.0,
    title: str = "",
    clearance=False,
    fasteners=None,
    bay=None,
    reached=None,
    margin: float = 0.0,
    tol: float = 0.002,
) -> HtmlExport:
    """Write one self-contained HTML file that shows (and plays) the scene offline.

    Args:
        path: the file to write (its folder is made if missing).
        arm: the arm drawn.
        result: a simulation to play, or None for a static scene.
        q: the configuration of a static scene (default: the result's first).
        wingbox: the task environment (default :class:`WingBox`, or the drawing of ``bay``).
        fps: playback frames per second of simulated time.
        title: the page's title (default ``pin_snake: <arm>``).
        clearance: True: compute the run's :class:`~pin_snake.task.ClearanceTrace`
            (:meth:`~pin_snake.task.Clearance.along` with ``margin``), or give one; the
            bodies in collision are drawn red in the frames where they are (amber nearer than
            ``margin``) and the page shows the minimum clearance over time (the worst, a
            readout following the animation, a plot).  A static scene: the configuration's.
        fasteners: :class:`~pin_snake.task.Fastener` s to draw (world frame), or True: the
            bay's rows at 25 mm placed at the arm's plane.
        bay: the :class:`~pin_snake.task.BaySpec` of the clearance (default
            :func:`~pin_snake.task.default_bay`), placed at the arm's plane.
        reached: {fastener id: reached (bool, or anything with ``.reached``)}: the fasteners
            drawn green / red (grey those it does not name) instead of by joint type.
        margin: the clearance drawn amber below [m] (>= 0; default 0: red only; the
            folded arm's nested channels are some 4 mm apart), also the trace's ``margin``.
        tol: the computed trace's resolution below ``margin`` [m] (> 0).  Coarser than
            :meth:`~pin_snake.task.Clearance.along`'s 0.1 mm: its cost grows as 1 / tol
            over a long collision (a 0.4 s pass 30 mm into a spar: 0.1 mm takes minutes,
            2 mm about 8 s, and both find the worst to 0.01 mm).

    Returns:
        An :class:`HtmlExport`.

    Raises:
        RangeError: a ``clearance`` that is none of those, a trace without a result, a
            negative ``margin``.
    """
    from .clearance import playback_extras

    margin = number("margin", margin, "m", lo=0.0)
    tol = number("tol", tol, "m", lo=0.0, lo_open=True)
    if wingbox is None and bay is not None:
        wingbox = WingBox.from_spec(bay)
    extra = playback_extras(arm, result, q, fps, clearance, fasteners, bay, reached, margin, tol)
    cmds, report = scene_commands(
        arm, result, q, wingbox=wingbox, fps=fps, draw=extra.draw, on_frame=extra.on_frame
    )
    report.update(extra.report())
    overlay, script = extra.page(fps)
    blobs = [base64.b64encode(umsgpack.packb(c)).decode("ascii") for c in cmds]
    title = title or f"pin_snake: {arm.name}"
    html = (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>"
        + title.replace("<", "&lt;")
        + "</title><style>body{margin:0}#meshcat-pane{width:100vw;height:100vh;"
        "overflow:hidden}</style></head><body>"
        + overlay
        + "<div id='meshcat-pane'></div>\n<script>"
        + _viewer_js()
        + "</script>\n<script>\nvar viewer = new MeshCat.Viewer("
        "document.getElementById('meshcat-pane'));\nvar commands = "
        + json.dumps(blobs)
        + ";\nfunction decode(s){var b=atob(s),u=new Uint8Array(b.length);"
        "for(var i=0;i<b.length;i++){u[i]=b.charCodeAt(i);}return u;}\n"
        "for(var i=0;i<commands.length;i++){viewer.handle_command_bytearray("
        "decode(commands[i]));}\nwindow.pinSnakeReady = true;\n</script>"
        + script
        + "</body></html>\n"
    )
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    return HtmlExport(**report, html=str(out), bytes=out.stat().st_size, commands=len(cmds))


def live(
    arm: Arm,
    result: SimulationResult | None = None,
    q=None,
    *,
    wingbox: WingBox | None = None,
    fps: float = 25.0,
) -> tuple[meshcat.Visualizer, LiveView]:
    """Show the scene (and animation) on a local meshcat server.

    Args:
        arm: the arm drawn.
        result: a simulation to play, or None for a static scene.
        q: the configuration drawn first [rad] (default: the result's first, or folded).
        wingbox: the task environment (default :class:`WingBox`).
        fps: playback frames per second of simulated time.

    Returns:
        (the meshcat visualizer, a :class:`LiveView` with the server's ``url``; ``report["url"]``
        still works).
    """
    vis = meshcat.Visualizer()
    cmds, report = scene_commands(arm, result, q, wingbox=wingbox, fps=fps)
    for c in cmds:
        vis.window.zmq_socket.send_multipart(
            [c["type"].encode("utf-8"), c["path"].encode("utf-8"), umsgpack.packb(c)]
        )
        vis.window.zmq_socket.recv()
    return vis, LiveView(**report, url=vis.url())
