"""Feed-forward planners of Ch. 4.

So far: the parameterized sigmoid and sinusoid of 4.1.2 and the arbitrary tilt axis of 4.1.4.
Every planner takes an approximate model (``ModulatedPendulum``) or an exact ``Subsystem``
through one interface (:mod:`pin_snake.planning.plants`).
"""

from .axis import AxisPlan, plan_axis
from .plan import Plan, PlanningError
from .plants import ExactPlant, PendulumPlant, planning_plant
from .sigmoid import plan_sigmoid, plan_sinusoid

__all__ = [
    "AxisPlan",
    "plan_axis",
    "Plan",
    "PlanningError",
    "ExactPlant",
    "PendulumPlant",
    "planning_plant",
    "plan_sigmoid",
    "plan_sinusoid",
]
