"""The playback's old address: see :mod:`pin_snake.viz` and :mod:`pin_snake.kinematics`.

The scene, the HTML export and the snapshots are in :mod:`pin_snake.viz`, the arm's kinematics
in :mod:`pin_snake.kinematics`.  ``from pin_snake.visualize import export_html`` keeps working.
"""

from __future__ import annotations

from .kinematics import Hexapod, configuration_at, tip_in_link, tip_position
from .viz import (
    RecordingWindow,
    WingBox,
    animate,
    build_scene,
    export_html,
    find_browser,
    live,
    scene_commands,
    screenshot,
    snapshot_matplotlib,
)

__all__ = [
    "WingBox",
    "Hexapod",
    "RecordingWindow",
    "build_scene",
    "animate",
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
