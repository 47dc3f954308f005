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
    """A tilt plan: the tilt trajectory, its parameters, the predicted motion, the solver's report.

    The plan forwards ``phi``, ``dphi``, ``ddphi``, ``evaluate`` and ``duration`` to its
    ``trajectory``, so it can be played as one.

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
        """Duration of the tilt trajectory [s]."""
        return self.trajectory.duration

    def phi(self, t):
        """Tilt at time ``t`` [s]: phi [rad], shape (n_tilt,) (the trajectory's)."""
        return self.trajectory.phi(t)

    def dphi(self, t):
        """Tilt rate at time ``t`` [s]: dphi [rad/s], shape (n_tilt,) (the trajectory's)."""
        return self.trajectory.dphi(t)

    def ddphi(self, t):
        """Tilt acceleration at ``t`` [s]: ddphi [rad/s^2], shape (n_tilt,) (the trajectory's)."""
        return self.trajectory.ddphi(t)

    def evaluate(self, t):
        """Tilt, rate and acceleration at time ``t`` [s] (the trajectory's ``evaluate``).

        Args:
            t: time [s] from the start of the plan.

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (n_tilt,).
        """
        return self.trajectory.evaluate(t)

    @property
    def max_tilt(self) -> float:
        """Largest tilt magnitude max |phi| over the trajectory [rad]."""
        return self.trajectory.max_abs()

    def summary(self) -> dict:
        """The plan's report as a JSON-ready dict.

        Returns:
            The report fields and the parameters; angles in degrees in ``_deg`` fields
            (``max_tilt_deg``, ``phi_a_deg``, ...), times in milliseconds in ``_ms`` fields.

        A summary stays a plain dict on purpose: it is the CLI's output format (a flat,
        unit-suffixed view for JSON and text), not a second result type; the typed result is
        the plan itself, whose attributes are in SI units.
        """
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
    """The status and message of a tilt that breaks a bound, or None if it keeps them.

    Args:
        traj: the tilt trajectory (``max_abs``, ``phi``, ``duration``).
        max_tilt: bound on max |phi| [rad], or None.
        joint_limit: the tilt joint's limit [rad], or None.

    Returns:
        (2, message) naming the tighter broken bound, by how much and when (sampled at 2001
        times), or None when max |phi| is within both bounds.
    """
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
    """Attach the independent replay's certificate to ``plan``.

    Args:
        plan: the plan; modified in place (``tolerance``, ``replay_time``, ``landing_error``,
            and ``solve_time``, which then excludes the replay).
        replay: the replay (``error`` [rad], ``velocity`` [rad/s]), or None if none ran.
        tolerance: the landing tolerance (angle [rad], velocity [rad/s]).
        replay_time: wall time of the replays [s].
        strict: raise if the plan did not succeed.

    Returns:
        ``plan``.

    Raises:
        PlanningError: ``strict`` and the plan did not succeed.
    """
    plan.tolerance = tolerance
    plan.replay_time = replay_time
    plan.solve_time -= replay_time
    if replay is not None:
        plan.landing_error = np.r_[replay.error, replay.velocity]
    if strict and not plan.success:
        raise PlanningError(plan.message)
    return plan


def finish_plan(*, strict: bool, t_start: float, **fields) -> Plan:
    """Build a :class:`Plan`, its ``success`` from ``status == 0``.

    Args:
        strict: raise if the plan did not succeed.
        t_start: ``time.perf_counter()`` at the solve's start [s]; ``solve_time`` runs from it.
        **fields: the other fields of :class:`Plan`, ``status`` among them.

    Returns:
        The plan.

    Raises:
        PlanningError: ``strict`` and ``status != 0``.
    """
    plan = Plan(success=fields["status"] == 0, solve_time=time.perf_counter() - t_start, **fields)
    if strict and not plan.success:
        raise PlanningError(plan.message)
    return plan


class Outcome(NamedTuple):
    """What a solve found, before it becomes a :class:`Plan` (the fields are the plan's).

    Attributes:
        status, message: as :class:`Plan`'s.
        residual: boundary residuals (theta(tf) - theta_f [rad], theta_dot(tf) [rad/s]).
        iterations: shooting integrations used.
        t, theta, dtheta: the predicted motion: t [s], theta [rad], theta_dot [rad/s].
    """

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
        trajectory: the plan's tilt trajectory.
        params: the plan's parameters (radians, seconds).
        outcome: what the solve found.
        model: the planning plant's description.
        certificate: (replay or None, landing tolerance (rad, rad/s), replay time [s]).
        strict: raise :class:`PlanningError` if the plan did not succeed.

    Returns:
        The plan.

    Raises:
        PlanningError: ``strict`` and the plan did not succeed.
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
    """Check the segment fractions (eta1, eta2) of the sigmoid tilt (4.9).

    Args:
        eta: two numbers (eta1, eta2), fractions of the duration tf.

    Returns:
        (eta1, eta2) as floats.

    Raises:
        RangeError: ``eta`` is not two numbers, or 0 < eta1 < eta2 < 1 fails.
    """
    try:
        e1, e2 = (float(x) for x in eta)
    except (TypeError, ValueError):
        raise RangeError(f"eta = {eta!r} must be two numbers (eta1, eta2)") from None
    if not (0.0 < e1 < e2 < 1.0):
        raise RangeError(f"eta = ({e1!r}, {e2!r}) must satisfy 0 < eta1 < eta2 < 1")
    return e1, e2
