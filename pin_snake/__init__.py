"""pin_snake: the gravity-assisted underactuated snake arm for aircraft wing assembly.

Layers (a module imports only from those above it in this list; tests/test_architecture.py
holds the rule):

0. ``errors``
1. ``generator`` (URDF of nested-channel arms), ``approximate`` (the modulated pendulum (3.9)
   and double pendulum (3.22), pure numpy), ``trajectory`` (tilt profiles), ``urdf`` (data)
2. ``model``: ``load``, ``Arm``, ``Subsystem`` (brakes = locked joints, exact H, F, G from
   Pinocchio, parameters of the approximate models extracted from the model)
3. ``reports`` (modulating coefficients, approximation errors), ``appendix_a`` (the closed
   forms of Appendix A, independent of Pinocchio), ``calibration``, ``analysis``
   (controllability, Lyapunov function, regions of attraction), ``planning`` (Ch. 4)
4. ``control`` (Ch. 5 feedback), ``simulate`` (the actual system); neither imports the other
5. ``deploy``, ``visualize`` (meshcat playback)
6. ``demo`` (the main job)
7. ``cli``

Quick tour::

    import numpy as np, pin_snake as ps
    arm = ps.load("fixed3")
    sub = arm.subsystem(free=["joint2"], locked={"joint3": np.deg2rad(30)})
    H, F, G = sub.terms(np.zeros(2), np.zeros(2))
    pend = sub.pendulum()          # A = 32.8 s^-2, alpha = 86.78 deg
"""

from .approximate import G0, ModulatedDoublePendulum, ModulatedPendulum
from .control import IntermittentController, LyapunovController, sigmoid_reference
from .errors import GeometryError, JointNameError, ModelError, PinSnakeError, RangeError
from .model import DEFAULT_MODEL, EMBEDDED_MODELS, Arm, Subsystem, embedded_models, load
from .planning import (
    AxisPlan,
    Plan,
    PlanningError,
    plan_axis,
    plan_concurrent,
    plan_optimal,
    plan_sigmoid,
    plan_sinusoid,
)

# the simulator's old address, a module named like the function below: imported first, so a
# later ``import pin_snake.simulate`` finds it loaded and does not rebind ``pin_snake.simulate``
from . import simulate as _simulate_module  # noqa: F401  (isort: skip)
from .sim import (  # noqa: E402
    BrakeEvent,
    Effects,
    Move,
    SimulationResult,
    simulate,
    simulate_sequence,
)

__version__ = "0.1.0"

__all__ = [
    "G0",
    "DEFAULT_MODEL",
    "EMBEDDED_MODELS",
    "Arm",
    "Subsystem",
    "ModulatedPendulum",
    "ModulatedDoublePendulum",
    "PinSnakeError",
    "ModelError",
    "JointNameError",
    "RangeError",
    "GeometryError",
    "embedded_models",
    "load",
    "Effects",
    "BrakeEvent",
    "Move",
    "SimulationResult",
    "simulate",
    "simulate_sequence",
    "Plan",
    "PlanningError",
    "plan_sigmoid",
    "plan_sinusoid",
    "plan_optimal",
    "plan_axis",
    "plan_concurrent",
    "AxisPlan",
    "LyapunovController",
    "IntermittentController",
    "sigmoid_reference",
    "__version__",
]
