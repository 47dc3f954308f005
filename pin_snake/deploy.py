"""Deployment procedures run on the actual system (above planning and the simulator).

:func:`deploy_axis` executes the arbitrary-axis move of 4.1.4 (:func:`pin_snake.planning.
plan_axis`) on the simulator: tilt with the brake on, release, lock at zero velocity, tilt back;
then corrects what is left with further moves planned from the measured angle, and finally
with the tilt law (5.1) (``fine="feedback"``), which constant-tilt moves cannot replace for the
last fraction of a degree: there stiction and the hose torque exceed what a small swing's
gravity torque can overcome.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._checks import angle
from .control import LyapunovController
from .errors import RangeError
from .model import Arm
from .planning.axis import AxisPlan, plan_axis
from .sim import BrakeEvent, Effects, Measurement, SimulationResult, Simulator
from .trajectory import _smooth

__all__ = ["AxisDeployment", "deploy_axis", "law_move"]


class _AxisDriver:
    """Ramp the table to phi_xy, hold while the link swings, ramp back once it is locked."""

    def __init__(self, joint: str, phi_xy: np.ndarray, ramp: float):
        self.joint = joint
        self.target = np.asarray(phi_xy, float)
        self.ramp = ramp
        self.t_back = None

    def __call__(self, t: float, meas: Measurement):
        r = self.ramp
        if self.t_back is None and t > r and self.joint not in meas.released:
            self.t_back = t
        if self.t_back is None:
            p, dp, ddp = _smooth(t / r)
            return self.target * p, self.target * dp / r, self.target * ddp / r**2
        p, dp, ddp = _smooth(1.0 - (t - self.t_back) / r)
        return self.target * p, -self.target * dp / r, self.target * ddp / r**2


class _FeedbackThenReturn:
    """The tilt law until ``t_end``, then a quintic return of the tilt to 0 over ``ramp``."""

    def __init__(self, law: LyapunovController, t_end: float, ramp: float):
        self.law, self.t_end, self.ramp = law, t_end, ramp
        self.last = None

    def __call__(self, t: float, meas: Measurement):
        if t < self.t_end or self.last is None:
            out = self.law(t, meas)
            self.last = out[0] if isinstance(out, tuple) else out
            return out
        p, dp, ddp = _smooth(1.0 - (t - self.t_end) / self.ramp)
        x = self.last
        return x * p, -x * dp / self.ramp, x * ddp / self.ramp**2


def law_move(
    sim: Simulator,
    q: dict[str, float],
    joint: str,
    thetaf: float,
    *,
    gains: tuple[float, float, float],
    axis_at: float,
    t_lock: float,
    max_tilt: float,
    tf1: float | None = None,
    ramp: float = 0.5,
    log_release: bool = True,
    record_every: int = 1,
) -> SimulationResult:
    """One link moved by the tilt law (5.1), or (5.16) with ``tf1``, on the simulator.

    The tilt axis puts the link's pendulum angle at 90 deg when the joint is at ``axis_at``
    (where the law's gain sin^2 theta is largest); the brake is released at 0 (a logged event
    with ``log_release``, else released from the start), engaged at ``t_lock``, and the tilt
    returns to level over ``ramp``.

    Args:
        sim: the simulator (its arm a hexapod).
        q: every non-tilt joint's angle {joint: [rad]} at the start.
        joint: the passive joint moved.
        thetaf: its target reading [rad].
        gains: (k, k1, k2bar [s]) of the law (5.1).
        axis_at: the joint reading [rad] at which the pendulum angle is 90 deg.
        t_lock: the time the brake engages [s].
        max_tilt: bound on the law's tilt magnitude [rad].
        tf1: duration of the quintic reference (5.15) of (5.16) [s], or None for (5.1).
        ramp: duration of the tilt's return to level [s].
        log_release: release the brake by a logged event at 0 (else released from the start).
        record_every: record one control period in this many.

    Returns:
        The simulation result, over t_lock + ramp + 0.2 s.
    """
    arm = sim.arm
    locked = {n: v for n, v in q.items() if n != joint}
    sub = arm.subsystem(free=[joint], locked=locked)
    pend = sub.pendulum()
    gamma = pend.axis_sign * (axis_at + pend.alpha - math.pi / 2)
    k, k1, k2 = gains
    law = LyapunovController(
        sub,
        thetaf,
        k=k,
        k1=k1,
        k2bar=k2,
        tf1=tf1,
        theta0=q[joint],
        max_tilt=max_tilt,
        gamma=gamma,
    )
    drv = _FeedbackThenReturn(law, t_lock, ramp)
    horizon = t_lock + ramp + 0.2
    events = [BrakeEvent(joint, "engage", at=t_lock)]
    if log_release:
        events.insert(0, BrakeEvent(joint, "release", at=0.0))
    return sim.run(
        arm.configuration(q),
        [(0.0, horizon, drv)],
        horizon,
        released=() if log_release else (joint,),
        brake_events=events,
        record_every=record_every,
    )


@dataclass
class AxisDeployment:
    """The result of :func:`deploy_axis`: one entry per move, the last simulation.

    Attributes:
        plans: each move's :class:`~pin_snake.planning.AxisPlan` (None for the feedback stage).
        results: each move's simulation.
        reached: the joint's angle after each move [rad].
        errors: reached minus target after each move [rad].
        success: the last error is within the tolerance.
        message: a one-line summary (angles in degrees).
        stages: each move's kind, ``"axis"`` or ``"feedback"``.
    """

    plans: list[AxisPlan]
    results: list[SimulationResult] = field(repr=False)
    reached: list[float]
    errors: list[float]
    success: bool
    message: str
    stages: list[str] = field(default_factory=list)

    @property
    def final_error(self) -> float:
        """The last move's error, reached minus target [rad]."""
        return self.errors[-1]


def deploy_axis(
    arm: Arm,
    joint: str,
    thetaf: float,
    q0: dict[str, float] | None = None,
    *,
    phi0: float = math.radians(1.0),
    phi_max: float = math.radians(3.0),
    effects: Effects | None = None,
    tol: float = math.radians(0.1),
    max_moves: int = 4,
    ramp: float = 0.5,
    exact: bool = True,
    dt: float = 1e-3,
    fine: str = "feedback",
    fine_gains: tuple[float, float, float] = (6.0, 2.0, 0.2),
    fine_time: float = 8.0,
) -> AxisDeployment:
    """Move ``joint`` to ``thetaf`` by (4.1.4) on the actual system, with correction moves.

    Each move plans from the *measured* angle (the encoder), tilts with the brake on, releases,
    locks at zero velocity, tilts back.  Friction makes a move fall short, so further moves start
    from the measured angle and aim beyond the target by the share of its swing the previous
    move achieved (viscous friction makes that share nearly constant; the lock at zero
    velocity keeps the link from passing the aim); a move that barely moves the link (stiction
    and the hose hold it) doubles the tilt for the next, up to ``phi_max``.  It stops when the
    measured error is below ``tol`` or after ``max_moves`` moves.  With quantized encoders the
    measured error cannot resolve less than half a count.

    ``fine="feedback"``: if the moves end outside ``tol``, a last stage runs the tilt law (5.1)
    with ``fine_gains`` (k, k1, k2bar [s]) for ``fine_time`` seconds about the axis that puts
    the pendulum angle at 90 deg (where the law's gain sin^2 theta is largest), tilt bounded by
    ``phi_max``, then locks the brake and tilts back.  Its dead band (stiction plus hose over
    the law's gravity torque) is about 0.07 deg on hexapod4 with the default gains, whose
    coupling gain kappa = 0.04 s stays below the command filter's limit (module
    :mod:`pin_snake.control.lyapunov`); the encoder's count is the limit.
    ``fine="none"``: moves only.

    Args:
        arm: a hexapod arm (two tilt joints).
        joint: the passive joint to move.
        thetaf: its target reading [rad], in [0, pi].
        q0: the initial angles {joint: [rad]} of the non-tilt joints (default all 0).
        phi0: the first move's tilt magnitude [rad].
        phi_max: the largest tilt magnitude [rad] of the moves and of the feedback stage.
        effects: the simulator's unmodelled effects (default ``Effects()``).
        tol: the target tolerance on the measured error [rad].
        max_moves: the most moves of 4.1.4 before the feedback stage.
        ramp: duration of each tilt ramp [s].
        exact: invert the exact table rotation for the tilts (else (4.17)-(4.18)).
        dt: the simulator's step [s].
        fine: ``"feedback"`` or ``"none"``, as above.
        fine_gains: (k, k1, k2bar [s]) of the feedback stage's law (5.1).
        fine_time: duration of the feedback stage [s].

    Returns:
        An :class:`AxisDeployment`; ``success`` when the final error is within ``tol``.

    Raises:
        RangeError: an unknown ``fine``, or thetaf outside [0, pi] (and the planner's and the
            simulator's checks of the other arguments).
    """
    if fine not in ("feedback", "none"):
        raise RangeError(f"fine = {fine!r}: 'feedback' or 'none'")
    angle("thetaf", thetaf)
    sim = Simulator(arm, effects, dt=dt)
    q, plans, results, reached, errors = _axis_moves(
        sim, arm, joint, thetaf, dict(q0 or {}), phi0, phi_max, tol, max_moves, ramp, exact
    )
    stages = ["axis"] * len(plans)
    if fine == "feedback" and abs(errors[-1]) >= tol:
        res = law_move(
            sim,
            q,
            joint,
            thetaf,
            gains=fine_gains,
            axis_at=thetaf,
            t_lock=fine_time,
            max_tilt=phi_max,
            ramp=ramp,
        )
        q = _passive_angles(arm, res)
        plans.append(None)
        results.append(res)
        reached.append(q[joint])
        errors.append(q[joint] - thetaf)
        stages.append("feedback")
    ok = abs(errors[-1]) < tol
    msg = _message(reached[-1], errors[-1], stages, ok, tol)
    return AxisDeployment(plans, results, reached, errors, ok, msg, stages)


def _axis_moves(sim, arm, joint, thetaf, q, phi0, phi_max, tol, max_moves, ramp, exact):
    """The moves of :func:`deploy_axis` (see there), each from the measured angle.

    Each aims beyond the target by the share of its swing the last move achieved; the tilt is
    doubled (up to ``phi_max``) after a move that barely moved the link.

    Returns:
        (q, plans, results, reached, errors): the joint angles [rad] after the last move and
        one entry per move (the plan, its simulation, the angle reached and its error [rad]).
    """
    plans, results, reached, errors = [], [], [], []
    res_enc = (2 * math.pi / sim.effects.encoder_counts) if sim.effects.encoder_counts else 0.0
    phi_k = float(phi0)

    def measured(x):
        return round(x / res_enc) * res_enc if res_enc else x

    fraction = 1.0  # share of the planned swing the last move achieved
    for _k in range(max_moves):
        th_meas = min(max(measured(q.get(joint, 0.0)), 0.0), math.pi)
        # friction makes a move achieve a roughly constant share of its swing: aim beyond the
        # target by the share the last move achieved, so the link stops near the target
        aim = min(max(th_meas + (thetaf - th_meas) / fraction, 0.0), math.pi)
        plan, res = _axis_move(sim, arm, q, joint, th_meas, aim, phi_k, ramp, exact)
        q = _passive_angles(arm, res)
        plans.append(plan)
        results.append(res)
        reached.append(q[joint])
        errors.append(q[joint] - thetaf)
        now = measured(q[joint])
        if abs(now - thetaf) < tol:
            break
        achieved = (now - th_meas) / (aim - th_meas) if abs(aim - th_meas) > 1e-9 else 1.0
        if achieved < 0.1:
            phi_k = min(2.0 * phi_k, phi_max)
        else:
            fraction = min(max(achieved, 0.2), 1.0)
    return q, plans, results, reached, errors


def _passive_angles(arm: Arm, res: SimulationResult) -> dict[str, float]:
    """Every non-tilt joint's final angle [rad] in ``res``."""
    return {n: float(res.joint(n)[-1]) for n in arm.joint_names if n not in arm.tilt_joints}


def _axis_move(sim, arm, q, joint, th_meas, aim, phi_k, ramp, exact):
    """One move of 4.1.4 from the measured ``th_meas`` towards ``aim`` [rad].

    The plan of :func:`plan_axis` at tilt ``phi_k`` [rad], tilted with the brake on, released
    after ``ramp`` [s], locked at zero velocity, tilted back.  Returns (plan, result).
    """
    locked = {n: v for n, v in q.items() if n != joint}
    sub = arm.subsystem(free=[joint], locked=locked)
    plan = plan_axis(sub, th_meas, aim, phi_k, exact=exact)
    drv = _AxisDriver(joint, plan.phi_xy, ramp)
    t_release = ramp
    horizon = t_release + 1.5 * plan.swing_time + ramp + 0.5
    if not math.isfinite(horizon):
        horizon = t_release + 30.0
    events = [
        BrakeEvent(joint, "release", at=t_release),
        BrakeEvent(joint, "engage", when="zero_velocity", after=t_release + 0.05),
        BrakeEvent(joint, "engage", at=horizon - ramp - 0.05),
    ]
    res = sim.run(
        arm.configuration(q), [(0.0, horizon, drv)], horizon, released=(), brake_events=events
    )
    return plan, res


def _message(reached: float, error: float, stages: list[str], ok: bool, tol: float) -> str:
    """The deployment's one-line summary (angles in degrees)."""
    return (
        f"reached {math.degrees(reached):.4f} deg in {stages.count('axis')} move(s)"
        + (" and a feedback stage" if "feedback" in stages else "")
        + ", error "
        f"{math.degrees(error):+.4f} deg ({'within' if ok else 'outside'} "
        f"{math.degrees(tol):g} deg)"
    )
