"""Arms and their braked subsystems, on Pinocchio.

``load(name_or_path)`` gives an :class:`Arm`: the Pinocchio model, data and geometry models of a
nested-channel arm, with its joints sorted into roles (tilt, azimuth, passive).  A brake is a
locked joint: ``arm.subsystem(free=[...], locked={...})`` builds the reduced model
(``pinocchio.buildReducedModel``) in which the tilt joint(s) and the chosen passive joints move
and every other joint is locked at a given angle (0, folded, unless told).

A :class:`Subsystem` gives the exact terms of (3.1) in the thesis's sign convention,
``H qdd + F + G = tau`` (F Coriolis and centrifugal, G gravity, both on the left, as
Pinocchio's ``nonLinearEffects`` and ``computeGeneralizedGravity``), the forward dynamics, the
free-link acceleration under an imposed tilt (3.6), (3.14), and the parameters of the
approximate models, extracted from the model (never typed in).
"""

from .arm import DEFAULT_MODEL, EMBEDDED_MODELS, Arm, embedded_models, load, model_path
from .pendulum import PendulumArm, pendulum_arm
from .subsystem import Subsystem, double_pendulum_from_pinocchio, tilt_from_gravity

__all__ = [
    "EMBEDDED_MODELS",
    "DEFAULT_MODEL",
    "Arm",
    "Subsystem",
    "PendulumArm",
    "pendulum_arm",
    "load",
    "embedded_models",
    "model_path",
    "double_pendulum_from_pinocchio",
    "tilt_from_gravity",
]
