"""The scene as one self-contained HTML file (meshcat's viewer inline, no server, no network),
or live on a meshcat server."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import meshcat
import umsgpack

from ..model import Arm
from ..sim import SimulationResult
from .scene import scene_commands
from .wingbox import WingBox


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
