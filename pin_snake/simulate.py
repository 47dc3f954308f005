"""The simulator's old address: everything moved to :mod:`pin_snake.sim`.

:mod:`pin_snake.sim` is a package: ``config``, ``result``, ``sensors``, ``servo``,
``contacts``, ``events``, ``engine``, ``pendulum``, ``api``, ``sequence``.
``from pin_snake.simulate import Effects`` keeps working; new code imports from
``pin_snake.sim``.
"""

from __future__ import annotations

from .sim import (
    DT_RANGE,
    MAX_TICKS,
    BrakeEvent,
    Effects,
    Measurement,
    Move,
    SimulationResult,
    Simulator,
    contraction,
    simulate,
    simulate_sequence,
)

__all__ = [
    "Effects",
    "BrakeEvent",
    "Measurement",
    "Move",
    "SimulationResult",
    "Simulator",
    "simulate",
    "simulate_sequence",
    "contraction",
    "DT_RANGE",
    "MAX_TICKS",
]
