"""Intermittent feedback for concurrent deployment (5.2.1, Fig. 5-6, 5-7).

It extends to several measurement instants, down to a receding horizon (7.2 leaves this
open).

A precomputed concurrent plan drives both tilts.  At each measurement time t_c the measured
(theta2, theta3, theta2', theta3') is compared with the plan's prediction; if they differ by
more than a threshold, the concurrent boundary value problem is solved again from the measured
state over a further duration Delta t_f, with the new tilt starting from the running tilt's
(phi, phi', phi'') through the quintic patch (5.17)-(5.23), so the tilt stays C2.

Delta t_f comes from a bound on the tilt acceleration (5.2.1): the shortest duration, among
the remaining time times 1.25^k, whose plan converges with max |phi''| within the bound
(default: three times the peak of the precomputed plan), unless ``delta_tf`` fixes it.  With
``horizon="receding"`` only the first replan chooses Delta t_f; later ones keep its end time
(the horizon shrinks to it), which with frequent check times is a shrinking-horizon
receding control.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._record import OMIT_NONE, Record
from ..errors import RangeError
from ..planning import Plan, plan_concurrent
from ..plants import plant_of

__all__ = ["CheckEvent", "IntermittentController", "IntermittentReport", "ReplanOutcome"]


@dataclass(frozen=True, kw_only=True)
class ReplanOutcome(Record):
    """What :meth:`IntermittentController.replan` did; the plan's fields only when it replanned.

    Attributes:
        replanned: whether a new concurrent plan was patched on.
        reason: why not (absent when it replanned).
        delta_tf: the new plan's duration Delta t_f [s] (absent when it did not replan).
        params: the new plan's tilt parameters phi_xa, phi_xb, phi_ya, phi_yb [rad].
        max_ddphi: the new plan's max |(phi_x'', phi_y'')| [rad/s^2].
        max_tilt: the new plan's max |phi| [rad].
        solve_s: wall time of the boundary value problems solved [s].
        tried: (Delta t_f [s], converged, max |phi''| [rad/s^2], inf if not converged) of
            each duration tried, in order.
    """

    replanned: bool
    reason: str | None = field(default=None, metadata=OMIT_NONE)
    delta_tf: float | None = field(default=None, metadata=OMIT_NONE)
    params: dict | None = field(default=None, metadata=OMIT_NONE)
    max_ddphi: float | None = field(default=None, metadata=OMIT_NONE)
    max_tilt: float | None = field(default=None, metadata=OMIT_NONE)
    solve_s: float | None = field(default=None, metadata=OMIT_NONE)
    tried: list | None = field(default=None, metadata=OMIT_NONE)


@dataclass(frozen=True, kw_only=True)
class CheckEvent(ReplanOutcome):
    """One measurement check of :class:`IntermittentController` at a time t_c (Fig. 5-6).

    It holds the measured and predicted free-link state and what the check did (the fields of
    :class:`ReplanOutcome`; a check within the threshold, or after the plan's end, has only
    ``replanned`` (False) and ``reason``).

    Attributes:
        t: the check's time [s].
        measured, measured_rate: the measured (theta2, theta3) [rad] and rates [rad/s].
        predicted, predicted_rate: the running plan's prediction of them.
        discrepancy, rate_discrepancy: measured - predicted [rad], [rad/s].
    """

    t: float
    measured: list
    measured_rate: list
    predicted: list
    predicted_rate: list
    discrepancy: list
    rate_discrepancy: list

    def keys(self) -> list[str]:
        """The measured fields first, then the outcome's (the old dict's order)."""
        head = ["t", "measured", "measured_rate", "predicted", "predicted_rate"]
        head += ["discrepancy", "rate_discrepancy"]
        return head + [k for k in super().keys() if k not in head]


@dataclass(frozen=True)
class IntermittentReport(Record):
    """The checks and replans of an :class:`IntermittentController` run.

    Attributes:
        checks: the number of checks made.
        replans: how many of them replanned.
        end_time: when the final plan ends [s].
        events: the checks, in time order.
    """

    checks: int
    replans: int
    end_time: float
    events: list[CheckEvent]


class IntermittentController:
    """The intermittent scheme of 5.2 as a simulator controller ``f(t, meas)``.

    Args:
        model: the "Dynamic Model" of Fig. 5-6 used to replan: a ``ModulatedDoublePendulum``
            (3.22), as in the thesis, or the exact hexapod ``Subsystem`` with two free joints,
            or a two-link plant of either (:func:`pin_snake.plants.plant_of`).
        plan: the precomputed concurrent plan (from :func:`~pin_snake.plan_concurrent`).
        check_times: measurement instants t_c [s] (default: 0.596 tf, the thesis's 4.77 s of
            8 s).
        threshold: angle discrepancy that triggers a replan [rad] (default 0.5 deg).
        rate_threshold: velocity discrepancy that triggers a replan [rad/s] (default 2 deg/s).
        delta_tf: fixed extra duration of each replan [s]; default: from ``max_ddphi``.
        max_ddphi: bound on |(phi_x'', phi_y'')| for choosing Delta t_f [rad/s^2]; default three
            times the precomputed plan's peak.
        horizon: ``"extend"`` (every replan chooses Delta t_f) or ``"receding"`` (the first
            does, later ones keep the end time).
        friction: viscous friction of the replanning model [N m s]: b_v, a pair (b2, b3),
            {joint name: b} or ``"actual"`` (the simulator's defaults, on a ``Subsystem``), as
            :func:`~pin_snake.plan_concurrent` takes it (default: the precomputed plan's).
        min_horizon: no replan with less than this left, or shorter than this [s].
        joints: the measured free joints (default: the subsystem's, or joint2, joint3).

    Calling it with (t, measurement) runs the checks due by t and returns the current plan's
    (phi, phi', phi'') at t, each of shape (2,) [rad, rad/s, rad/s^2].  ``events`` lists the
    checks (:class:`CheckEvent`), ``segments`` the (start time [s], plan) pairs in force.

    Raises:
        RangeError: ``plan`` not a successful concurrent :class:`~pin_snake.planning.Plan`, an
            unknown ``horizon``, a negative threshold, friction or check time, a non-positive
            ``delta_tf``, ``max_ddphi`` or ``min_horizon``, or a model with other than two
            free joints.
    """

    def __init__(
        self,
        model,
        plan: Plan,
        *,
        check_times=None,
        threshold: float = math.radians(0.5),
        rate_threshold: float = math.radians(2.0),
        delta_tf: float | None = None,
        max_ddphi: float | None = None,
        horizon: str = "extend",
        min_horizon: float = 1.0,
        joints=None,
        friction=None,
    ):
        if not isinstance(plan, Plan) or not plan.success:
            raise RangeError("the precomputed plan must be a successful concurrent Plan")
        if horizon not in ("extend", "receding"):
            raise RangeError(f"horizon = {horizon!r}: 'extend' or 'receding'")
        for name, v in (("threshold", threshold), ("rate_threshold", rate_threshold)):
            if not (v >= 0 and math.isfinite(v)):
                raise RangeError(f"{name} = {v!r} must be >= 0")
        if delta_tf is not None and not (delta_tf > 0 and math.isfinite(delta_tf)):
            raise RangeError(f"delta_tf = {delta_tf!r} s must be > 0")
        if max_ddphi is not None and not (max_ddphi > 0 and math.isfinite(max_ddphi)):
            raise RangeError(f"max_ddphi = {max_ddphi!r} rad/s^2 must be > 0")
        if not (min_horizon > 0 and math.isfinite(min_horizon)):
            raise RangeError(f"min_horizon = {min_horizon!r} s must be > 0")
        self.plan0 = plan
        tf = float(plan.params["tf"])
        self.qf = np.array([plan.params["theta2_f"], plan.params["theta3_f"]])
        self.eta = (plan.params.get("eta1", 1 / 3), plan.params.get("eta2", 2 / 3))
        times = [0.596 * tf] if check_times is None else [float(x) for x in check_times]
        if any(not (x >= 0 and math.isfinite(x)) for x in times):
            raise RangeError(f"check_times = {check_times!r} must be >= 0 s")
        self.check_times = sorted(times)
        self.threshold = float(threshold)
        self.rate_threshold = float(rate_threshold)
        self.delta_tf = delta_tf
        self.max_ddphi = (
            float(max_ddphi) if max_ddphi is not None else 3.0 * plan.trajectory.max_abs_ddphi()
        )
        friction = plan.params.get("friction", 0.0) if friction is None else friction
        self.model = model
        self.plant = plant_of(model, friction, n_free=2, user="intermittent replanning")
        self.friction = self.plant.friction  # b_v, or (b2, b3) in the plant's joint order
        self.horizon = horizon
        self.min_horizon = float(min_horizon)
        self.joints = tuple(joints) if joints is not None else tuple(self.plant.joints)
        self.reset()

    def reset(self) -> None:
        """Back to the precomputed plan, no checks done (to reuse the controller)."""
        self.segments: list[tuple[float, Plan]] = [(0.0, self.plan0)]
        self.events: list[CheckEvent] = []
        self._next = 0

    # --- plans in time -----------------------------------------------------------------
    @property
    def end_time(self) -> float:
        """When the current plan ends [s]."""
        t0, p = self.segments[-1]
        return t0 + float(p.params["tf"])

    def _active(self, t: float) -> tuple[float, Plan]:
        for seg in reversed(self.segments):
            if t >= seg[0]:
                return seg
        return self.segments[0]

    def predicted(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The free links' motion the plan in force at ``t`` [s] predicts.

        Returns:
            (theta [rad], theta' [rad/s]), each of shape (2,), interpolated on the plan's
            grid (held at its end after it).
        """
        t0, p = self._active(t)
        tl = min(max(t - t0, 0.0), float(p.t[-1]))
        q = np.array([np.interp(tl, p.t, p.theta[:, i]) for i in range(2)])
        dq = np.array([np.interp(tl, p.t, p.dtheta[:, i]) for i in range(2)])
        return q, dq

    def tilt(self, t: float):
        """The tilt of the plan in force at ``t`` [s].

        Returns:
            (phi [rad], phi' [rad/s], phi'' [rad/s^2]), each of shape (2,) (phi_x, phi_y);
            zero after the plan's end.
        """
        t0, p = self._active(t)
        tl = t - t0
        if tl >= float(p.params["tf"]):
            z = np.zeros(2)
            return z, z.copy(), z.copy()
        return p.trajectory.evaluate(max(tl, 0.0))

    # --- the scheme --------------------------------------------------------------------
    def _durations(self, t: float) -> list[float]:
        if self.horizon == "receding" and len(self.segments) > 1:
            left = self.end_time - t
            return [left] if left >= self.min_horizon else []
        if self.delta_tf is not None:
            return [float(self.delta_tf)]
        base = max(self.end_time - t, self.min_horizon)
        return [base * 1.25**k for k in range(10)]

    def replan(self, t: float, q: np.ndarray, dq: np.ndarray) -> ReplanOutcome:
        """Solve the concurrent problem (4.2) again from a measured state.

        The new tilt starts from the running tilt's (phi, phi', phi'') at ``t`` through the
        quintic patch (5.17)-(5.23); Delta t_f is the shortest of the candidate durations
        (module docstring) whose plan converges with max |phi''| <= ``max_ddphi``.  A
        converged plan becomes the plan in force from ``t``.

        Args:
            t: the check's time [s].
            q: the measured (theta2, theta3) [rad], shape (2,) (clipped to [0, pi]).
            dq: their measured rates [rad/s], shape (2,).

        Returns:
            A :class:`ReplanOutcome`.
        """
        phi, dphi, ddphi = self.tilt(t)
        start = ((phi[0], dphi[0], ddphi[0]), (phi[1], dphi[1], ddphi[1]))
        q = np.clip(q, 0.0, math.pi)
        tried = []
        last_message = ""
        t_solve = time.perf_counter()
        for dtf in self._durations(t):
            p = plan_concurrent(
                self.plant,
                q,
                self.qf,
                dtf,
                dq0=dq,
                start=start,
                eta=self.eta,
                friction=self.friction,
            )
            peak = p.trajectory.max_abs_ddphi() if p.success else math.inf
            tried.append((dtf, p.success, peak))
            last_message = p.message
            fixed = self.delta_tf is not None or (
                self.horizon == "receding" and len(self.segments) > 1
            )
            if p.success and (fixed or peak <= self.max_ddphi):
                self.segments.append((t, p))
                return ReplanOutcome(
                    replanned=True,
                    delta_tf=dtf,
                    params={k: p.params[k] for k in ("phi_xa", "phi_xb", "phi_ya", "phi_yb")},
                    max_ddphi=peak,
                    max_tilt=p.trajectory.max_abs(),
                    solve_s=time.perf_counter() - t_solve,
                    tried=tried,
                )
        return ReplanOutcome(
            replanned=False,
            reason=(
                f"no duration gave a converged plan within the tilt acceleration bound "
                f"(last: {last_message})"
                if tried
                else f"less than min_horizon = {self.min_horizon} s left"
            ),
            solve_s=time.perf_counter() - t_solve,
            tried=tried,
        )

    def __call__(self, t: float, meas):
        """Run the checks due by ``t`` [s] on the measurement, then the tilt at ``t``.

        Args:
            t: time [s].
            meas: the simulator's measurement (``angle(joint)``, ``velocity(joint)``).

        Returns:
            (phi [rad], phi' [rad/s], phi'' [rad/s^2]) of the plan in force, each shape (2,).
        """
        while self._next < len(self.check_times) and t >= self.check_times[self._next] - 1e-12:
            self._next += 1
            q = np.array([meas.angle(j) for j in self.joints])
            dq = np.array([meas.velocity(j) for j in self.joints])
            qp, dqp = self.predicted(t)
            ev = dict(
                t=t,
                measured=q.tolist(),
                measured_rate=dq.tolist(),
                predicted=qp.tolist(),
                predicted_rate=dqp.tolist(),
                discrepancy=(q - qp).tolist(),
                rate_discrepancy=(dq - dqp).tolist(),
            )
            big = bool(
                np.max(np.abs(q - qp)) > self.threshold
                or np.max(np.abs(dq - dqp)) > self.rate_threshold
            )
            if big and t < self.end_time:
                outcome = self.replan(t, q, dq)
            else:
                why = "within the threshold" if not big else "after the plan's end"
                outcome = ReplanOutcome(replanned=False, reason=why)
            self.events.append(CheckEvent(**ev, **vars(outcome)))
        return self.tilt(t)

    def report(self) -> IntermittentReport:
        """The checks made, the replans, and the final plan's end.

        Returns:
            An :class:`IntermittentReport` (``report()["replans"]`` still works).
        """
        return IntermittentReport(
            checks=len(self.events),
            replans=sum(1 for e in self.events if e.replanned),
            end_time=self.end_time,
            events=list(self.events),
        )
