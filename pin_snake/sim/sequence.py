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
    """The reverse of a deployment sequence (2.4): moves in reverse order, each trajectory run
    backwards in time (phi'(t) = phi(T - t)), each target the joint's angle before its move
    (``start``, default 0: folded).  Controllers cannot be reversed: give their moves
    explicitly."""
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

    Each move releases its joints' brakes at its start, drives the tilt for its duration,
    engages the brakes (at the end, or at zero velocity with the end as backstop), then waits
    ``settle`` seconds.  ``result.phases`` has one entry per move: joints, times, target,
    reached, error, max tilt, brake events.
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
