"""The old address of :mod:`pin_snake.plants` (the planning plants), re-exported.

``planning_plant`` is :func:`pin_snake.plants.plant_of`.
"""

from ..plants import ExactPlant, PendulumPlant, Plant
from ..plants import plant_of as planning_plant

__all__ = ["ExactPlant", "PendulumPlant", "Plant", "planning_plant"]
