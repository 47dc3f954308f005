"""Deployment sequences and their contraction."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..errors import JointNameError, RangeError
from ..model import Arm
from .config import BrakeEvent, Effects, Move
from .engine import Simulator, _driver_kind
from .result import SimulationResult, _add_phase


class _Reversed:
    """phi'(t) = phi(T - t): the retraction of a trajectory (4.1.2)."""

    def __init__(self, traj):
        self.traj = traj
        self.duration = float(traj.duration)

    def phi(self, t):
        return self.traj.phi(self.duration - t)

    def dphi(self, t):
        return -np.asarray(self.traj.dphi(self.duration - t))

    def ddphi(self, t):
        return self.traj.ddphi(self.duration - t)


def contraction(moves: Sequence[Move], start: dict[str, float] | None = None) -> list[Move]:
    """The reverse of a deployment sequence (2.4): the retraction of the arm.

    The moves come in reverse order, each trajectory run backwards in time
    (phi'(t) = phi(T - t), 4.1.2), each target the joint's angle before its move.
    Controllers cannot be reversed: give their moves explicitly.

    Args:
        moves: the deployment's moves, in the order they run.
        start: the joints' angles before the deployment {joint: angle [rad]} (default: 0,
            folded), the targets of the reversed moves.

    Returns:
        The contraction's moves, in the order they run (lock, settle and durations as in
        ``moves``).

    Raises:
        RangeError: a move is driven by a controller.
    """
    out = []
    start = start or {}
    for m in reversed(list(moves)):
        if _driver_kind(m.driver) != "trajectory":
            raise RangeError(
                f"the move of {m.joint} is driven by a controller, which has no time reverse; "
                "give the contraction's moves explicitly"
            )
        tgt = tuple(start.get(j, 0.0) for j in m.joints)
        out.append(
            replace(
                m, driver=_Reversed(m.driver), target=tgt[0] if isinstance(m.joint, str) else tgt
            )
        )
    return out


def simulate_sequence(
    arm: Arm,
    moves: Sequence[Move],
    q0: dict[str, float] | None = None,
    *,
    effects: Effects | None = None,
    dt: float = 1e-3,
    lam: float = 100.0,
    substeps: int = 1,
    servo: str = "digital",
    record_every: int = 1,
    names: Sequence[str] | None = None,
) -> SimulationResult:
    """Run moves one after another on one continuous simulation (2.4, 2.5).

    Every brake is engaged at the start.  Each move releases its joints' brakes at its start,
    drives the tilt for its duration, engages the brakes (at the end, or at zero velocity
    with the end as backstop), then waits ``settle`` seconds.  ``result.phases`` has one
    entry per move: joints, times, target, reached, error, max tilt, brake events.

    Args:
        arm: the loaded arm.
        moves: the moves (:class:`Move`), in the order they run.
        q0: the initial configuration {joint: angle [rad]} (joints not named: 0, folded).
        effects: unmodelled effects (default ``Effects()``).
        dt: control period [s] (in ``DT_RANGE``).
        lam: servo gain lambda of (D.1) [1/s].
        substeps: RK4 steps per control period.
        servo: ``"digital"``, ``"ideal"`` or ``"pseudo"`` (see :class:`Simulator`).
        record_every: record one control period in this many.
        names: the phases' names, one per move (default ``"move 1"``, ``"move 2"``, ...).

    Returns:
        The :class:`SimulationResult` of the whole sequence, one phase per move from its
        start to the end of its settle time.

    Raises:
        RangeError: no moves, ``names`` not one per move, or a run parameter out of its
            range (as in :class:`Simulator`).
        JointNameError: a move's joint that is not a passive joint of ``arm``.
    """
    if not moves:
        raise RangeError("a sequence needs at least one move")
    for m in moves:
        for j in m.joints:
            if j not in arm.passive_joints:
                raise JointNameError(
                    f"move of {j!r}: not a passive joint of {arm.name} {arm.passive_joints}"
                )
    segs, events, windows = [], [], []
    t = 0.0
    for m in moves:
        t_end = t + m.duration
        segs.append((t, t_end, m.driver))
        for j in m.joints:
            events.append(BrakeEvent(j, "release", at=t))
            if m.lock == "zero_velocity":
                events.append(
                    BrakeEvent(
                        j, "engage", when="zero_velocity", after=t + m.lock_after, until=t_end
                    )
                )
            events.append(BrakeEvent(j, "engage", at=t_end))
        windows.append((t, t_end + m.settle))
        t = t_end + m.settle
    sim = Simulator(arm, effects, dt=dt, lam=lam, substeps=substeps, servo=servo)
    res = sim.run(
        arm.configuration(q0 or {}),
        segs,
        t,
        released=(),
        brake_events=events,
        record_every=record_every,
    )
    labels = list(names) if names is not None else [f"move {i + 1}" for i in range(len(moves))]
    if len(labels) != len(moves):
        raise RangeError(f"{len(labels)} names for {len(moves)} moves")
    for m, (a, b), label in zip(moves, windows, labels, strict=True):
        _add_phase(res, label, m.joints, a, b, m.target)
    return res
