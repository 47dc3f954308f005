"""The old address of :mod:`pin_snake.reports` (the module holds reports, not dynamics).

Kept so that ``from pin_snake.dynamics import sigmoid_bounds`` still works; new code imports
:mod:`pin_snake.reports`.
"""

from .reports import *  # noqa: F403
from .reports import __all__  # noqa: F401
