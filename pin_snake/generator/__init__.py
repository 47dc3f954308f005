"""The old address of :mod:`pin_snake.models` (the generator of nested-channel arms).

Kept so that ``from pin_snake.generator import ArmSpec`` still works; new code imports
:mod:`pin_snake.models`.
"""

from ..models import *  # noqa: F403
from ..models import __all__  # noqa: F401
