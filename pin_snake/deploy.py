"""Deployment procedures run on the actual system (above planning and the simulator).

:func:`deploy_axis` executes the arbitrary-axis move of 4.1.4 (:func:`pin_snake.planning.
plan_axis`) on the simulator: tilt with the brake on, release, lock at zero velocity, tilt back;
then corrects what is left with further, smaller moves planned from the measured angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .model import Arm
from .planning.axis import AxisPlan, plan_axis
from .simulate import BrakeEvent, Effects, Measurement, SimulationResult, Simulator
from .trajectory import _smooth

__all__ = ["AxisDeployment", "deploy_axis"]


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


@dataclass
class AxisDeployment:
    """The result of :func:`deploy_axis`: one entry per move, the last simulation."""

    plans: list[AxisPlan]
    results: list[SimulationResult] = field(repr=False)
    reached: list[float]
    errors: list[float]
    success: bool
    message: str

    @property
    def final_error(self) -> float:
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
) -> AxisDeployment:
    """Move ``joint`` to ``thetaf`` by (4.1.4) on the actual system, with correction moves.

    Each move plans from the *measured* angle (the encoder), tilts with the brake on, releases,
    locks at zero velocity, tilts back.  Friction makes a move fall short, so further moves start
    from the measured angle and aim at the target again (they approach it from one side and
    never overshoot on the nominal arm); a move that barely moves the link (stiction and the
    hose hold it) doubles the tilt for the next, up to ``phi_max``.  It stops when the measured
    error is below ``tol`` or after ``max_moves`` moves.  With quantized encoders the measured
    error cannot resolve less than half a count.
    """
    q = dict(q0 or {})
    plans, results, reached, errors = [], [], [], []
    sim = Simulator(arm, effects, dt=dt)
    res_enc = (2 * math.pi / sim.effects.encoder_counts) if sim.effects.encoder_counts else 0.0
    phi_k = float(phi0)

    def measured(x):
        return round(x / res_enc) * res_enc if res_enc else x

    for _k in range(max_moves):
        th_meas = min(max(measured(q.get(joint, 0.0)), 0.0), math.pi)
        aim = thetaf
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
        q = {n: float(res.joint(n)[-1]) for n in arm.joint_names if n not in arm.tilt_joints}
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
    ok = abs(errors[-1]) < tol
    msg = (
        f"reached {math.degrees(reached[-1]):.4f} deg in {len(plans)} move(s), error "
        f"{math.degrees(errors[-1]):+.4f} deg ({'within' if ok else 'outside'} "
        f"{math.degrees(tol):g} deg)"
    )
    return AxisDeployment(plans, results, reached, errors, ok, msg)
