"""Meshcat 3D playback of the arm inside a wing-box, exported as one self-contained HTML file.

``wingbox``: the wing-box of 2.1; ``scene``: the arm, its markers and animation; ``export``:
the offline HTML and the live server; ``browser``: headless Chromium snapshots; ``sketch``: a
matplotlib fallback.  The arm's kinematics (end-effector, the hexapod's legs) are in
:mod:`pin_snake.kinematics`.
"""

from ..kinematics import Hexapod, configuration_at, tip_in_link, tip_position
from .browser import find_browser, screenshot
from .export import HtmlExport, LiveView, export_html, live
from .scene import AnimationReport, RecordingWindow, animate, build_scene, scene_commands
from .sketch import snapshot_matplotlib
from .wingbox import WingBox

__all__ = [
    "WingBox",
    "Hexapod",
    "RecordingWindow",
    "build_scene",
    "animate",
    "AnimationReport",
    "HtmlExport",
    "LiveView",
    "scene_commands",
    "export_html",
    "live",
    "find_browser",
    "screenshot",
    "snapshot_matplotlib",
    "configuration_at",
    "tip_in_link",
    "tip_position",
]
