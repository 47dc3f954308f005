"""Feedback control of Ch. 5.

The Lyapunov tilt law (5.1), its time-varying reference (5.15)-(5.16), and intermittent
replanning for concurrent deployment (5.2).  Controllers are callables
``f(t, measurement) -> phi_d`` (or ``(phi_d, dphi_d, ddphi_d)``) that
:func:`pin_snake.simulate` runs at the control rate; they use only the measured state.
"""

from .intermittent import CheckEvent, IntermittentController, IntermittentReport, ReplanOutcome
from .lyapunov import CommandHistory, LyapunovController, TiltBoundReport, sigmoid_reference

__all__ = [
    "CheckEvent",
    "CommandHistory",
    "IntermittentController",
    "IntermittentReport",
    "LyapunovController",
    "ReplanOutcome",
    "TiltBoundReport",
    "sigmoid_reference",
]
