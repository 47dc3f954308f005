"""The simulator's old address: everything moved to :mod:`pin_snake.sim`.

:mod:`pin_snake.sim` is a package: ``config``, ``result``, ``sensors``, ``servo``,
``contacts``, ``events``, ``engine``, ``pendulum``, ``api``, ``sequence``.
``from pin_snake.simulate import Effects`` keeps working; new code imports from
``pin_snake.sim``.
"""

from __future__ import annotations

from .sim import *  # noqa: F403  (the same names, one list: sim.__all__)
from .sim import __all__  # noqa: F401
