"""pin_snake: the gravity-assisted underactuated snake arm for aircraft wing assembly.

Layers (a module imports only from those above it in this list):

1. ``errors``, ``generator`` (URDF of nested-channel arms), ``approximate`` (the modulated
   pendulum (3.9) and double pendulum (3.22), pure numpy)
2. ``model``: ``load``, ``Arm``, ``Subsystem`` (brakes = locked joints, exact H, F, G from
   Pinocchio, parameters of the approximate models extracted from the model)
3. ``dynamics`` (modulating coefficients, approximation errors), ``appendix_a`` (the closed
   forms of Appendix A, independent of Pinocchio), ``calibration``
4. ``analysis`` (controllability), ``trajectory`` (tilt profiles; pure numpy, usable anywhere
   above ``errors``), ``simulate`` (the actual system)
5. ``cli``

Quick tour::

    import numpy as np, pin_snake as ps
    arm = ps.load("fixed3")
    sub = arm.subsystem(free=["joint2"], locked={"joint3": np.deg2rad(30)})
    H, F, G = sub.terms(np.zeros(2), np.zeros(2))
    pend = sub.pendulum()          # A = 32.8 s^-2, alpha = -3.22 deg
"""

from .approximate import G0, ModulatedDoublePendulum, ModulatedPendulum
from .errors import GeometryError, JointNameError, ModelError, PinSnakeError, RangeError
from .model import DEFAULT_MODEL, EMBEDDED_MODELS, Arm, Subsystem, embedded_models, load
from .simulate import Effects, SimulationResult, simulate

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
    "SimulationResult",
    "simulate",
    "__version__",
]
