"""Plants: the one interface through which every planner and controller sees a model.

:class:`Plant` is the protocol; :class:`PendulumPlant` (3.9), :class:`ExactPlant` (3.6),
:class:`DoublePendulumPlant` (3.22) and :class:`ExactTwoLinkPlant` (3.14) implement it, and
:func:`plant_of` makes the right one of any model (DESIGN.md section 4).
"""

from .base import Plant, check_friction, joint_friction
from .double import DoublePendulumPlant, ExactTwoLinkPlant
from .factory import plant_of
from .single import ExactPlant, PendulumPlant
from .stops import PRESS_EPS, held_dynamics, release_pulled, stop_impulse, stop_push

__all__ = [
    "Plant",
    "plant_of",
    "check_friction",
    "joint_friction",
    "PendulumPlant",
    "ExactPlant",
    "DoublePendulumPlant",
    "ExactTwoLinkPlant",
    "PRESS_EPS",
    "held_dynamics",
    "release_pulled",
    "stop_impulse",
    "stop_push",
]
