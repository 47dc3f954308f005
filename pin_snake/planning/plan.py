"""The result of a planner: a tilt trajectory with its solver report (DESIGN.md section 6)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import PinSnakeError

__all__ = ["Plan", "PlanningError", "finish_plan"]


class PlanningError(PinSnakeError, RuntimeError):
    """A planner failed (did not converge, or its solution breaks a requested bound)."""


@dataclass
class Plan:
    """A tilt plan: ``trajectory`` (``phi``, ``dphi``, ``ddphi``, ``evaluate``, ``duration``),
    its parameters, the free link's predicted motion, and the solver's report.

    Attributes:
        trajectory: the tilt trajectory.
        params: planner parameters (radians, seconds), e.g. ``phi_a``, ``phi_b``, ``eta1``.
        success: the boundary value problem converged and every bound holds.
        status: 0 converged; 1 did not converge; 2 a bound is broken.
        message: what happened.
        residual: boundary residuals (theta(tf) - theta_f [rad], theta_dot(tf) [rad/s]).
        solve_time: wall-clock time of the solve [s].
        iterations: shooting integrations used.
        t, theta, dtheta: the predicted motion of the free link on the planning model.
        model: a description of the planning model.
        extra: planner-specific series (e.g. the optimal torque), keyed by name.
    """

    trajectory: object
    params: dict
    success: bool
    status: int
    message: str
    residual: np.ndarray
    solve_time: float
    iterations: int
    t: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    dtheta: np.ndarray = field(repr=False)
    model: str = ""
    extra: dict = field(default_factory=dict, repr=False)

    @property
    def duration(self) -> float:
        return self.trajectory.duration

    def phi(self, t):
        return self.trajectory.phi(t)

    def dphi(self, t):
        return self.trajectory.dphi(t)

    def ddphi(self, t):
        return self.trajectory.ddphi(t)

    def evaluate(self, t):
        return self.trajectory.evaluate(t)

    @property
    def max_tilt(self) -> float:
        """max |phi| [rad]."""
        return self.trajectory.max_abs()

    def summary(self) -> dict:
        """Degrees in ``_deg`` fields, milliseconds in ``_ms``."""
        out = {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "max_tilt_deg": math.degrees(self.max_tilt),
            "solve_ms": 1e3 * self.solve_time,
            "iterations": self.iterations,
            "residual": [float(x) for x in self.residual],
            "model": self.model,
        }
        for k, v in self.params.items():
            if k.startswith(("phi", "theta", "gamma")) and isinstance(v, float):
                out[f"{k}_deg"] = math.degrees(v)
            else:
                out[k] = v
        return out


def finish_plan(*, strict: bool, t_start: float, **fields) -> Plan:
    """Build a :class:`Plan` (``success`` from ``status == 0``, ``solve_time`` from
    ``t_start``) and, with ``strict``, raise :class:`PlanningError` if it failed."""
    plan = Plan(success=fields["status"] == 0, solve_time=time.perf_counter() - t_start, **fields)
    if strict and not plan.success:
        raise PlanningError(plan.message)
    return plan
