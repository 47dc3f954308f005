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
    """

    html: str
    bytes: int
    commands: int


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
) -> HtmlExport:
    """Write one self-contained HTML file that shows (and plays) the scene offline.

    Args:
        path: the file to write (its folder is made if missing).
        arm: the arm drawn.
        result: a simulation to play, or None for a static scene.
        q: the configuration of a static scene (default: the result's first).
        wingbox: the task environment (default :class:`WingBox`).
        fps: playback frames per second of simulated time.
        title: the page's title (default ``pin_snake: <arm>``).

    Returns:
        An :class:`HtmlExport`.
    """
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
