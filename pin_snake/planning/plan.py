"""The result of a planner: a tilt trajectory with its solver report (DESIGN.md section 6)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..errors import PinSnakeError, RangeError

__all__ = [
    "Outcome",
    "Plan",
    "PlanningError",
    "certified",
    "check_eta",
    "conclude",
    "finish_plan",
    "tilt_bound_message",
]


class PlanningError(PinSnakeError, RuntimeError):
    """A planner failed (did not converge, or its solution breaks a requested bound)."""


@dataclass
class Plan:
    """A tilt plan: ``trajectory`` (``phi``, ``dphi``, ``ddphi``, ``evaluate``, ``duration``),
    its parameters, the free link's predicted motion, and the solver's report.

    Attributes:
        trajectory: the tilt trajectory.
        params: planner parameters (radians, seconds), e.g. ``phi_a``, ``phi_b``, ``eta1``.
        success: certified: the boundary value problem converged, every bound holds, and an
            independent replay lands within ``tolerance``.
        status: 0 certified; 1 did not converge; 2 a bound is broken; 3 converged, but the
            independent replay misses (or leaves the joint range); 4 converged on the
            planner's grid and not replayed (the planners' internal seeds only).
        message: what happened.
        residual: boundary residuals (theta(tf) - theta_f [rad], theta_dot(tf) [rad/s]).
        solve_time: wall-clock time of the solve [s].
        iterations: shooting integrations used.
        t, theta, dtheta: the predicted motion of the free link on the planning model.
        model: a description of the planning model.
        extra: planner-specific series (e.g. the optimal torque), keyed by name.
        tolerance: the landing tolerance (angle [rad], velocity [rad/s]) of the replay.
        landing_error: the replay's q(tf) - target [rad] and dq(tf) [rad/s] (None: no replay).
        replay_time: wall time of the replays [s] (``solve_time`` excludes it).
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
    tolerance: tuple = (math.radians(0.01), math.radians(0.01))
    landing_error: np.ndarray | None = None
    replay_time: float = 0.0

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
        """The plan as a JSON-ready dict (what ``pin-snake plan --json`` prints): degrees in
        ``_deg`` fields, milliseconds in ``_ms``, the parameters ``phi*``, ``theta*`` and
        ``gamma*`` in degrees and the others as they are.

        A summary stays a plain dict on purpose: it is the CLI's output format (a flat,
        unit-suffixed view for JSON and text), not a second result type; the typed result is
        the plan itself, whose attributes are in SI units."""
        out = {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "max_tilt_deg": math.degrees(self.max_tilt),
            "solve_ms": 1e3 * self.solve_time,
            "iterations": self.iterations,
            "residual": [float(x) for x in self.residual],
            "model": self.model,
            "landing_tol_deg": [math.degrees(x) for x in self.tolerance],
            "landing_error_deg": None
            if self.landing_error is None
            else [math.degrees(float(x)) for x in self.landing_error],
            "replay_ms": 1e3 * self.replay_time,
        }
        for k, v in self.params.items():
            if k.startswith(("phi", "theta", "gamma")) and isinstance(v, float):
                out[f"{k}_deg"] = math.degrees(v)
            else:
                out[k] = v
        return out


def tilt_bound_message(traj, max_tilt=None, joint_limit=None):
    """(2, message) if the trajectory's tilt breaks ``max_tilt`` or the tilt joint's limit
    (both [rad]; None: none), naming the bound, by how much and when; else None."""
    bounds = sorted(
        (b, name)
        for b, name in ((max_tilt, "the bound"), (joint_limit, "the tilt joint's limit"))
        if b is not None
    )
    if not bounds or traj.max_abs() <= bounds[0][0]:
        return None
    t = np.linspace(0.0, traj.duration, 2001)
    mags = np.array([float(np.linalg.norm(np.atleast_1d(traj.phi(x)))) for x in t])
    k = int(np.argmax(mags))
    b, name = bounds[0]
    return 2, (
        f"max |phi| = {math.degrees(mags[k]):.4g} deg at t = {t[k]:.3g} s exceeds "
        f"{name} {math.degrees(b):.4g} deg by {math.degrees(mags[k] - b):.3g} deg"
    )


def certified(plan: Plan, replay, tolerance, replay_time: float, strict: bool) -> Plan:
    """Attach the independent replay's certificate to ``plan`` (its landing error, the
    tolerance, the replay's time, which ``solve_time`` then excludes) and, with ``strict``,
    raise :class:`PlanningError` if the plan did not succeed."""
    plan.tolerance = tolerance
    plan.replay_time = replay_time
    plan.solve_time -= replay_time
    if replay is not None:
        plan.landing_error = np.r_[replay.error, replay.velocity]
    if strict and not plan.success:
        raise PlanningError(plan.message)
    return plan


def finish_plan(*, strict: bool, t_start: float, **fields) -> Plan:
    """Build a :class:`Plan` (``success`` from ``status == 0``, ``solve_time`` from
    ``t_start``) and, with ``strict``, raise :class:`PlanningError` if it failed."""
    plan = Plan(success=fields["status"] == 0, solve_time=time.perf_counter() - t_start, **fields)
    if strict and not plan.success:
        raise PlanningError(plan.message)
    return plan


class Outcome(NamedTuple):
    """What a solve found, before it becomes a :class:`Plan` (see its fields): the status and
    message, the boundary residual, the iterations, and the predicted motion t [s], theta
    [rad], theta_dot [rad/s]."""

    status: int
    message: str
    residual: np.ndarray
    iterations: int
    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray


def conclude(
    t_start: float, trajectory, params: dict, outcome: Outcome, model: str, certificate, strict
) -> Plan:
    """The :class:`Plan` of a solve: :func:`finish_plan` then :func:`certified`.

    Args:
        t_start: ``time.perf_counter()`` at the solve's start [s].
        trajectory, params: the plan's tilt trajectory and parameters.
        outcome: what the solve found.
        model: the planning plant's description.
        certificate: (replay or None, landing tolerance (rad, rad/s), replay time [s]).
        strict: raise :class:`PlanningError` if the plan did not succeed.

    Returns:
        The plan.
    """
    replay, tolerance, replay_time = certificate
    plan = finish_plan(
        strict=False,
        t_start=t_start,
        trajectory=trajectory,
        params=params,
        model=model,
        **outcome._asdict(),
    )
    return certified(plan, replay, tolerance, replay_time, strict)


def check_eta(eta) -> tuple[float, float]:
    """(eta1, eta2) as floats with 0 < eta1 < eta2 < 1, or raise RangeError naming the value."""
    try:
        e1, e2 = (float(x) for x in eta)
    except (TypeError, ValueError):
        raise RangeError(f"eta = {eta!r} must be two numbers (eta1, eta2)") from None
    if not (0.0 < e1 < e2 < 1.0):
        raise RangeError(f"eta = ({e1!r}, {e2!r}) must satisfy 0 < eta1 < eta2 < 1")
    return e1, e2
