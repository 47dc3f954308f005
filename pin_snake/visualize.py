"""The playback's old address: see :mod:`pin_snake.viz` and :mod:`pin_snake.kinematics`.

The scene, the HTML export and the snapshots are in :mod:`pin_snake.viz`, the arm's kinematics
in :mod:`pin_snake.kinematics`.  ``from pin_snake.visualize import export_html`` keeps working.
"""

from __future__ import annotations

from .viz import *  # noqa: F403  (the same names, one list: viz.__all__, with kinematics')
from .viz import __all__  # noqa: F401
