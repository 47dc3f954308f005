"""Feed-forward planners of Ch. 4.

So far: the parameterized sigmoid and sinusoid of 4.1.2, the arbitrary tilt axis of 4.1.4 and
the concurrent plan of 4.2.
Every planner takes an approximate model (``ModulatedPendulum``, ``ModulatedDoublePendulum``)
or an exact ``Subsystem``, or a plant, through one interface (:mod:`pin_snake.plants`).
"""

from ..plants import ExactPlant, PendulumPlant
from ..plants import plant_of as planning_plant  # the old name of pin_snake.plants.plant_of
from .axis import AxisPlan, plan_axis
from .batch import BatchPlan, plan_sigmoid_batch, plan_sinusoid_batch
from .concurrent import XYSigmoidTilt, plan_concurrent
from .optimal import BVPTilt, plan_optimal
from .plan import Plan, PlanningError
from .sigmoid import plan_sigmoid, plan_sinusoid

__all__ = [
    "AxisPlan",
    "plan_axis",
    "XYSigmoidTilt",
    "plan_concurrent",
    "BVPTilt",
    "plan_optimal",
    "Plan",
    "PlanningError",
    "ExactPlant",
    "PendulumPlant",
    "planning_plant",
    "plan_sigmoid",
    "plan_sigmoid_batch",
    "plan_sinusoid_batch",
    "BatchPlan",
    "plan_sinusoid",
]
