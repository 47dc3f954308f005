"""The tour's arm moves on the actual system, their clearance, and the playback (issue 15).

Each reconfiguration runs link by link on :class:`~pin_snake.sim.Simulator` with its
unmodelled effects: first the links whose angle decreases, distal first (towards the fold),
then the azimuth's turn, then the links whose angle increases, proximal first (the
deployment order of 2.4).  A link moves by the tilt law (5.16) planned on the exact model
(:func:`pin_snake.deploy.law_move`, as :mod:`pin_snake.demo` deploys: the pendulum angle at 90
deg at the move's midpoint, tf1 then a settle, brake engaged, tilt back to level); a link left
more than 0.1 deg off gets a correction by (5.1) about the axis at its target, or, for the
fold, is seated on its stop by a small constant tilt.

Every arm move's swept motion is checked with :meth:`~pin_snake.task.Clearance.along`: the
arm-bay pairs against ``margin`` (a bay-only :class:`Clearance`), the self pairs against 0
(folded, the nested channels are 4 mm apart by design); a move below either is a failure.
The table's moves are checked by samples along the straight pose path (spacing 2 mm of the
tool's motion bound) with the Lipschitz bound (d_a + d_b - h) / 2 between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..deploy import law_move
from ..model import Arm
from ..sim import BrakeEvent, Effects, SimulationResult, Simulator
from ..trajectory import RampHoldTilt, _smooth

D = math.radians
#: gains (k, k1, k2bar [s]) of the move (5.16) and of the correction (5.1), as the demo's
MOVE_GAINS = (6.0, 2.0, 0.2)
FINE_GAINS = (8.0, 2.0, 0.35)
#: lever bound [m] of the tool about the tilt pivot, for the table moves' sampling
LEVER = 1.5


@dataclass(frozen=True)
class ArmMove:
    """One simulated arm move of the tour.

    Attributes:
        stage: ``"deploy"``, ``"reconfigure k"`` or ``"fold"``.
        kind: ``"move"`` (5.16), ``"correct"`` (5.1), ``"seat"`` or ``"azimuth"``.
        joint: the joint moved.
        target_rad, reached_rad: its target and final angle [rad].
        duration_s: the simulated duration [s].
        max_tilt_rad: the largest tilt in the move [rad].
        bay_clearance_m: the least arm-bay distance along the move [m]; ``bay_pair`` its bodies;
            ``bay_lower_bound_m`` the certified lower bound.
        self_clearance_m: the least self distance along it [m] (None without self pairs);
            ``self_pair`` its bodies.
        ok: both clearances met (bay >= margin, self >= 0).
    """

    stage: str
    kind: str
    joint: str
    target_rad: float
    reached_rad: float
    duration_s: float
    max_tilt_rad: float
    bay_clearance_m: float
    bay_pair: tuple[str, str]
    bay_lower_bound_m: float
    self_clearance_m: float | None
    self_pair: tuple[str, str] | None
    ok: bool

    def row(self) -> dict:
        """The move as plain values (angles in degrees)."""
        return {
            "stage": self.stage,
            "kind": self.kind,
            "joint": self.joint,
            "target_deg": math.degrees(self.target_rad),
            "reached_deg": math.degrees(self.reached_rad),
            "duration_s": self.duration_s,
            "max_tilt_deg": math.degrees(self.max_tilt_rad),
            "bay_clearance_m": self.bay_clearance_m,
            "bay_pair": list(self.bay_pair),
            "self_clearance_m": self.self_clearance_m,
            "self_pair": None if self.self_pair is None else list(self.self_pair),
            "ok": self.ok,
        }


class ArmRun:
    """The tour's state on the simulator: joint angles, the moves and the playback's pieces.

    Args:
        arm: the hexapod arm.
        bay_clearance: a :class:`~pin_snake.task.Clearance` without self pairs (margin check).
        self_clearance: one with self pairs (checked against 0), or None.
        margin: the arm-bay clearance asked [m].
        effects: the simulator's unmodelled effects.
        tf1: the move's reference duration [s].
        settle: the time after it before the brake engages [s].
        fine_time: the correction's duration [s].
        tol: a link further than this from its target gets a correction [rad] (None: 0.1
            deg).
        ramp: the tilt's return to level [s].
    """

    def __init__(self, arm, bay_clearance, self_clearance, margin, effects=None, *,
                 tf1=5.0, settle=2.5, fine_time=3.0, tol=None, ramp=0.5):  # fmt: skip
        self.arm, self.margin = arm, margin
        self.bay, self.self = bay_clearance, self_clearance
        self.sim = Simulator(arm, effects if effects is not None else Effects(), dt=1e-3)
        self.q = {n: 0.0 for n in arm.joint_names if n not in arm.tilt_joints}
        self.tf1, self.settle, self.fine_time, self.ramp = tf1, settle, fine_time, ramp
        self.tol = D(0.1) if tol is None else tol
        self.moves: list[ArmMove] = []
        self.parts: list[SimulationResult] = []

    @property
    def link_s(self) -> float:
        """The simulated duration of one link move (5.16) [s]."""
        return self.tf1 + self.settle + self.ramp + 0.2

    def reconfigure(self, stage: str, target: dict[str, float], az_time: float) -> None:
        """Move to the working configuration ``target`` (the module's order)."""
        arm = self.arm
        down = [j for j in reversed(arm.passive_joints) if target[j] < self.q[j] - self.tol]
        up = [j for j in arm.passive_joints if target[j] > self.q[j] + self.tol]
        for j in down:
            self.link(stage, j, target[j])
        if arm.azimuth and abs(target.get(arm.azimuth, 0.0) - self.q[arm.azimuth]) > 1e-9:
            self.turn(stage, target[arm.azimuth], az_time)
        for j in up:
            self.link(stage, j, target[j])

    def link(self, stage: str, joint: str, target: float) -> None:
        """One link by (5.16), then its correction or seating if it ends off target."""
        res = law_move(self.sim, self.q, joint, target, gains=MOVE_GAINS,
                       axis_at=0.5 * (target + self.q[joint]), t_lock=self.tf1 + self.settle,
                       max_tilt=D(3.0), tf1=self.tf1, ramp=self.ramp, log_release=False,
                       record_every=10)  # fmt: skip
        self.record(stage, "move", joint, target, res)
        if abs(self.q[joint] - target) <= self.tol:
            return
        if target == 0.0:
            self.record(stage, "seat", joint, target, self._seat(joint))
            return
        res = law_move(self.sim, self.q, joint, target, gains=FINE_GAINS, axis_at=target,
                       t_lock=self.fine_time, max_tilt=D(3.0), ramp=self.ramp,
                       log_release=False, record_every=10)  # fmt: skip
        self.record(stage, "correct", joint, target, res)

    def _seat(self, joint: str) -> SimulationResult:
        """Fold a link onto its stop by a 0.5 deg tilt towards 0 (as the demo's seat)."""
        sub = self.arm.subsystem(
            free=[joint], locked={n: v for n, v in self.q.items() if n != joint}
        )
        pend = sub.pendulum()
        gamma = pend.axis_sign * (pend.alpha + math.pi / 2)
        drv = RampHoldTilt(D(0.5), self.ramp, 2.5, gamma=gamma, n_tilt=2)
        return self.sim.run(self.arm.configuration(self.q), [(0.0, drv.duration + 0.2, drv)],
                            drv.duration + 0.2, released=(joint,),
                            brake_events=[BrakeEvent(joint, "engage", at=self.ramp + 2.5)],
                            record_every=10)  # fmt: skip

    def turn(self, stage: str, target: float, duration: float) -> None:
        """The azimuth drive's turn to ``target`` [rad] over ``duration`` [s] (a quintic)."""
        a = self.arm.azimuth
        q1 = {**self.q, a: target}
        res = segment(self.arm, self.q, q1, max(duration, 1e-2))
        self.record(stage, "azimuth", a, target, res)

    def record(self, stage, kind, joint, target, res: SimulationResult) -> None:
        """Check the move's clearance, keep it and its result, update the angles."""
        tb = self.bay.along(res, margin=self.margin)
        ts = self.self.along(res, margin=0.0, tol=5e-4) if self.self is not None else None
        names = list(res.names)
        self.q = {n: float(res.q[-1, names.index(n)]) for n in self.q}
        # the run's true minimum is below the margin only where the trace says so, to tol
        ok = tb.worst_m >= self.margin - tb.tol and (ts is None or ts.worst_m >= -ts.tol)
        self.moves.append(
            ArmMove(stage, kind, joint, float(target), self.q[joint], float(res.t[-1]),
                    float(res.max_tilt), float(tb.worst_m), tuple(tb.pair),
                    float(tb.lower_bound_m), None if ts is None else float(ts.worst_m),
                    None if ts is None else tuple(ts.pair), bool(ok))
        )  # fmt: skip
        self.parts.append(res)


def segment(arm: Arm, a: dict, b: dict, duration: float, dt: float = 0.05) -> SimulationResult:
    """A quintic move of every joint from ``a`` to ``b`` {joint: rad} (joints missing: 0).

    Used for the drive moves the simulator does not run (the azimuth's turn, the table's
    tilts between fasteners) and, with ``a == b``, the dwell; brakes held throughout.
    """
    names = tuple(arm.joint_names)
    n = max(2, int(math.ceil(duration / dt)) + 1)
    t = np.linspace(0.0, duration, n)
    qa = np.array([a.get(k, 0.0) for k in names])
    qb = np.array([b.get(k, 0.0) for k in names])
    s = np.array([_smooth(x / duration) for x in t])
    q = qa + np.outer(s[:, 0], qb - qa)
    dq = np.outer(s[:, 1] / duration, qb - qa)
    npas = len(arm.passive_joints)
    return SimulationResult(t=t, q=q, dq=dq, tau=np.zeros_like(q),
                            brake=np.ones((n, npas), bool), stuck=np.ones((n, npas), bool),
                            names=names, tilt_joints=tuple(arm.tilt_joints),
                            passive_joints=tuple(arm.passive_joints),
                            meta={"kind": "drive segment"})  # fmt: skip


def concat(parts: list[SimulationResult]) -> SimulationResult:
    """The pieces as one run, each shifted to start where the previous ended."""
    ts, qs, dqs, taus, bs, ss, events, t0 = [], [], [], [], [], [], [], 0.0
    for k, r in enumerate(parts):
        sl = slice(0 if k == 0 else 1, None)
        ts.append(np.asarray(r.t[sl]) + t0)
        for out, arr in ((qs, r.q), (dqs, r.dq), (taus, r.tau), (bs, r.brake), (ss, r.stuck)):
            out.append(np.asarray(arr)[sl])
        events += [{**e, "t": e["t"] + t0} for e in r.events]
        t0 += float(r.t[-1])
    f = parts[0]
    return SimulationResult(t=np.concatenate(ts), q=np.concatenate(qs), dq=np.concatenate(dqs),
                            tau=np.concatenate(taus), brake=np.concatenate(bs),
                            stuck=np.concatenate(ss), names=f.names, tilt_joints=f.tilt_joints,
                            passive_joints=f.passive_joints, events=events,
                            meta={"kind": "tour", "t_final": t0})  # fmt: skip


def table_path_clearance(clearance, arm: Arm, a, b, step: float = 0.002):
    """The least arm-bay distance along the table's straight move from pose a to pose b.

    Args:
        clearance: a :class:`~pin_snake.task.Clearance` (its bay pairs are used).
        arm: the arm.
        a: the start pose: (configuration {joint: rad}, table translation [m] (3,)).
        b: the end pose, as ``a``.
        step: the sampling step of the motion bound [m].

    Returns:
        (least sampled distance [m], its pair, lower bound [m]): between samples no point of
        the arm moves more than h = |delta t| + LEVER |delta phi| per unit of the path, so the
        distance there is >= (d_i + d_{i+1} - h) / 2.
    """
    ca, ta = a[0], np.asarray(a[1], float)
    cb, tb = b[0], np.asarray(b[1], float)
    dphi = math.sqrt(sum((cb.get(n, 0.0) - ca.get(n, 0.0)) ** 2 for n in arm.tilt_joints))
    total = float(np.linalg.norm(tb - ta)) + LEVER * dphi
    n = max(2, int(math.ceil(total / step)) + 1)
    nb = clearance.n_bay_pairs
    ds, pairs = [], []
    for s in np.linspace(0.0, 1.0, n):
        cfg = {k: (1 - s) * ca.get(k, 0.0) + s * cb.get(k, 0.0) for k in set(ca) | set(cb)}
        d = clearance.distances(arm.configuration(cfg), base=(1 - s) * ta + s * tb)[:nb]
        k = int(np.argmin(d))
        ds.append(float(d[k]))
        pairs.append(clearance._bodies(k))
    ds = np.array(ds)
    h = total / (n - 1)
    lb = float(min(ds.min(), ((ds[:-1] + ds[1:] - h) / 2).min()))
    k = int(np.argmin(ds))
    return float(ds[k]), pairs[k], lb
