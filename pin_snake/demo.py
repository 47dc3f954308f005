"""The main job (``pin-snake demo``): deploy hexapod4 in the wing-box end to end, then fold it.

The run is on the actual system (the simulator with its unmodelled effects):

1. Folded at the porthole (every passive joint at 0).
2. Sequential deployment, closed loop: each link in turn by the time-varying tilt law (5.16)
   about the axis that puts its pendulum angle at 90 deg at the target (where the law's gain
   sin^2 theta is largest, and away from the fold's singular angle); brake released at the
   start, engaged when the move ends, tilt returned to level.  The working configuration puts
   the end-effector at a fastener on the inboard rib's flange.
3. Concurrent deployment of links 2 and 3 to a second fastener with intermittent replanning
   (5.2): a plan on the double pendulum (3.22) with b_v = 0.2, checked every second from
   4.77 s, replanned (end time kept) when the measurement departs from the prediction.
4. Contraction back to the fold, link by link (4, 3, 2), by the same law; a link left short of
   the fold is seated on its stop by a small constant tilt.

Every phase runs on :class:`~pin_snake.sim.Simulator` with its unmodelled effects
(friction, stiction, hose, plant error, quantized encoders); the phases chain: each starts from
the previous one's final state.  The result of the whole run is one
:class:`~pin_snake.sim.SimulationResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .control import IntermittentController
from .deploy import law_move
from .errors import RangeError
from .kinematics import tip_position
from .model import Arm, load
from .planning import plan_concurrent
from .sim import BrakeEvent, Effects, SimulationResult, Simulator
from .trajectory import RampHoldTilt

__all__ = [
    "DemoPhase",
    "DemoResult",
    "run_demo",
    "plot_joints",
    "plot_tilt",
    "save_demo",
    "WORKING",
    "SECOND",
]

D = math.radians
#: the working configuration (sequential phase) and the concurrent phase's target [deg]
WORKING = {"joint2": 60.0, "joint3": 100.0, "joint4": 60.0}
SECOND = {"joint2": 85.0, "joint3": 70.0}
#: gains (k, k1, k2bar [s]) of the correction stage
FINE_GAINS = (8.0, 2.0, 0.35)


@dataclass
class DemoPhase:
    """One phase of the demo: a move of some passive joints to their targets.

    Attributes:
        name: the phase's name.
        joints: the joints moved.
        target_deg: their targets [deg].
        reached_deg: the angles they reached [deg].
        max_tilt_deg: the largest tilt of the phase [deg].
        duration_s: its simulated duration [s].
        brake_events: the simulator's brake events in the phase.
        wall_s: its wall-clock time [s].
    """

    name: str
    joints: list[str]
    target_deg: list[float]
    reached_deg: list[float]
    max_tilt_deg: float
    duration_s: float
    brake_events: int
    wall_s: float

    @property
    def error_deg(self) -> list[float]:
        """Reached minus target for each joint [deg]."""
        return [r - t for r, t in zip(self.reached_deg, self.target_deg, strict=True)]

    def row(self) -> dict:
        """The phase as a row of the demo's table (degrees, seconds)."""
        return {
            "phase": self.name,
            "links": self.joints,
            "target_deg": self.target_deg,
            "reached_deg": self.reached_deg,
            "error_deg": self.error_deg,
            "max_tilt_deg": self.max_tilt_deg,
            "duration_s": self.duration_s,
            "brake_events": self.brake_events,
        }


@dataclass
class DemoResult:
    """The demo's outcome: its phases and the whole run as one result.

    Attributes:
        phases: the phases in order.
        result: the whole run as one simulation result.
        fasteners: the end-effector's world position [m] at the two fasteners
            (``working_tip_m``, ``second_tip_m``, shape (3,) each) and a ``note``.
        wall_s: the wall-clock time [s].
    """

    phases: list[DemoPhase]
    result: SimulationResult
    fasteners: dict
    wall_s: float

    @property
    def max_fold_error_deg(self) -> float:
        """The largest |final angle| [deg] of the passive joints (folded again: target 0)."""
        r = self.result
        return max(abs(math.degrees(float(r.joint(j)[-1]))) for j in r.passive_joints)

    def summary(self, wall_s: float | None = None) -> dict:
        """The demo's headline numbers, as a JSON-ready dict.

        The CLI's output format, as :meth:`SimulationResult.summary`: phases, simulated and
        wall time [s], the largest tilt [deg] and every passive joint's final angle [deg].

        Args:
            wall_s: the wall-clock time to report [s]; None: :attr:`wall_s`.

        Returns:
            ``phases``, ``simulated_s`` and ``wall_s`` [s], ``max_tilt_deg`` and every passive
            joint's final angle ``final_fold_error_deg`` [deg] (folded again: target 0).
        """
        r = self.result
        return {
            "phases": len(self.phases),
            "simulated_s": float(r.t[-1]),
            "wall_s": self.wall_s if wall_s is None else wall_s,
            "max_tilt_deg": max(p.max_tilt_deg for p in self.phases),
            "final_fold_error_deg": [math.degrees(float(r.joint(j)[-1])) for j in r.passive_joints],
        }


def _concat(parts: list[tuple[float, SimulationResult]]) -> SimulationResult:
    first = parts[0][1]
    ts, qs, dqs, taus, bs, ss, events, phases = [], [], [], [], [], [], [], []
    for k, (t0, r) in enumerate(parts):
        sl = slice(0 if k == 0 else 1, None)  # drop each run's first sample (the previous end)
        ts.append(r.t[sl] + t0)
        qs.append(r.q[sl])
        dqs.append(r.dq[sl])
        taus.append(r.tau[sl])
        bs.append(r.brake[sl])
        ss.append(r.stuck[sl])
        events += [{**e, "t": e["t"] + t0} for e in r.events]
        phases += [{**p, "t_start": p["t_start"] + t0, "t_end": p["t_end"] + t0} for p in r.phases]
    return SimulationResult(
        t=np.concatenate(ts),
        q=np.concatenate(qs),
        dq=np.concatenate(dqs),
        tau=np.concatenate(taus),
        brake=np.concatenate(bs),
        stuck=np.concatenate(ss),
        names=first.names,
        tilt_joints=first.tilt_joints,
        passive_joints=first.passive_joints,
        events=events,
        meta={**first.meta, "t_final": float(sum(r.t[-1] for _, r in parts))},
        phases=phases,
    )


def demo_arm(model: str = "hexapod4") -> Arm:
    """Load the arm ``model`` and check that the demo can run on it.

    Args:
        model: an embedded model name or a URDF path (:func:`pin_snake.load`).

    Returns:
        The arm.

    Raises:
        RangeError: the arm is not a hexapod (two tilt joints) with three passive joints.
        ModelError: the model cannot be loaded.
    """
    arm = load(model)
    if len(arm.tilt_joints) != 2 or len(arm.passive_joints) < 3:
        raise RangeError(
            f"the demo needs a hexapod arm with three passive joints; {arm.name} has tilts "
            f"{list(arm.tilt_joints)} and passive {list(arm.passive_joints)}"
        )
    return arm


class _DemoRun:
    """The demo's state between phases, with one method per kind of move.

    It holds the arm, the simulator, the current joint angles ``q`` [rad], the phases so far and
    the clock [s].
    """

    def __init__(self, arm: Arm, fx: Effects, quick: bool, say: Callable[[str], None]):
        self.arm, self.fx, self.say = arm, fx, say
        self.sim = Simulator(arm, fx, dt=1e-3)
        self.q = {n: 0.0 for n in arm.joint_names if n not in arm.tilt_joints}
        self.parts: list[tuple[float, SimulationResult]] = []
        self.phases: list[DemoPhase] = []
        self.clock = 0.0
        self.tf1 = 5.0 if quick else 7.0
        self.settle = 2.5 if quick else 4.0
        self.fine_time = 3.0 if quick else 5.0
        self.tol = 0.1  # deg: a link outside it after its move gets a correction
        self.ramp = 0.5

    def record(self, name, joints, targets, res, wall) -> None:
        """Append the phase, move the clock on and print one line."""
        arm = self.arm
        self.q = {n: float(res.joint(n)[-1]) for n in arm.joint_names if n not in arm.tilt_joints}
        self.phases.append(
            DemoPhase(
                name=name,
                joints=list(joints),
                target_deg=[float(x) for x in targets],
                reached_deg=[math.degrees(self.q[j]) for j in joints],
                max_tilt_deg=math.degrees(res.max_tilt),
                duration_s=float(res.t[-1]),
                brake_events=sum(1 for e in res.events if e["kind"].startswith("brake")),
                wall_s=wall,
            )
        )
        self.parts.append((self.clock, res))
        self.clock += float(res.t[-1])
        p = self.phases[-1]
        self.say(
            f"  {name:<24} {', '.join(joints):<14} error "
            + ", ".join(f"{e:+.2f}" for e in p.error_deg)
            + f" deg, max tilt {p.max_tilt_deg:.2f} deg, {p.duration_s:.1f} s ({wall:.1f} s)"
        )

    def single(self, name, joint, target_deg, fine=False) -> None:
        """Move one link by the tilt law (5.16).

        The move puts the pendulum angle at 90 deg at the move's midpoint (start and target
        then stay inside (0, 180) deg, so the law never has to cross its singular angle); the
        correction puts it at 90 deg at the target, where the law's gain is largest.
        """
        w0 = time.perf_counter()
        thf = D(target_deg)
        res = law_move(
            self.sim,
            self.q,
            joint,
            thf,
            gains=FINE_GAINS if fine else (6.0, 2.0, 0.2),
            axis_at=thf if fine else 0.5 * (thf + self.q[joint]),
            t_lock=self.fine_time if fine else self.tf1 + self.settle,
            max_tilt=D(3.0),
            tf1=None if fine else self.tf1,
            ramp=self.ramp,
            log_release=False,
            record_every=10,
        )
        self.record(name, [joint], [target_deg], res, time.perf_counter() - w0)

    def concurrent(self, name, targets) -> None:
        """Links 2 and 3 together: the plan on (3.22), replanned intermittently (5.2)."""
        w0 = time.perf_counter()
        arm, q = self.arm, self.q
        joints = list(targets)
        locked = {n: v for n, v in q.items() if n not in joints}
        sub = arm.subsystem(free=joints, locked=locked)
        dp = sub.double_pendulum()
        q0 = np.array([q[j] for j in joints])
        qf = np.radians([targets[j] for j in joints])
        tf = 8.0
        # the planner takes one b_v for both links: the smaller of the simulator's two (a
        # plan that underestimates a link's friction undershoots, which the corrections
        # recover; one that overestimates it swings the lighter link far past its target)
        sim = self.sim
        b_v = float(min(sim.viscous[sim.passive.index(j)] for j in joints))
        pre = plan_concurrent(dp, q0, qf, tf, friction=b_v)
        if pre.status == 1:
            raise RangeError(f"the concurrent plan failed: {pre.message}")
        ctrl = IntermittentController(
            dp,
            pre,
            check_times=np.arange(4.77, 4.77 + 6.0, 1.0),
            delta_tf=6.0,
            horizon="receding",
            min_horizon=3.0,
            joints=joints,
        )
        t_lock = 4.77 + 6.0 + 0.05
        res = self.sim.run(
            arm.configuration(q),
            [(0.0, t_lock + 0.3, ctrl)],
            t_lock + 0.3,
            released=tuple(joints),
            brake_events=[BrakeEvent(j, "engage", at=t_lock) for j in joints],
            record_every=10,
        )
        self.record(name, joints, [targets[j] for j in joints], res, time.perf_counter() - w0)
        self.phases[-1].replans = ctrl.report()["replans"]

    def seat(self, joint) -> None:
        """Fold a link onto its stop by a small constant tilt, brake at the end.

        The tilt is about the axis whose gravity pulls it towards 0 (theta_p = theta_i - 90
        deg).  The stop, not the law, is then the reference: near the fold the law's gain is
        small and the hose pulls.
        """
        w0 = time.perf_counter()
        arm, q, ramp = self.arm, self.q, self.ramp
        locked = {n: v for n, v in q.items() if n != joint}
        sub = arm.subsystem(free=[joint], locked=locked)
        pend = sub.pendulum()
        gamma = pend.axis_sign * (pend.alpha + math.pi / 2)
        drv = RampHoldTilt(D(0.5), ramp, 2.5, gamma=gamma, n_tilt=2)
        res = self.sim.run(
            arm.configuration(q),
            [(0.0, drv.duration + 0.2, drv)],
            drv.duration + 0.2,
            released=(joint,),
            brake_events=[BrakeEvent(joint, "engage", at=ramp + 2.5)],
            record_every=10,
        )
        self.record(f"seat {joint} on its stop", [joint], [0.0], res, time.perf_counter() - w0)

    def move(self, name, joint, target_deg) -> None:
        """A link's move, then a correction (or seating on the fold) if it ends off target."""
        self.single(f"{name} {joint}", joint, target_deg)
        if abs(self.phases[-1].error_deg[0]) > self.tol:
            if target_deg == 0.0:
                self.seat(joint)
            else:
                self.single(f"correct {joint}", joint, target_deg, fine=True)

    def tip(self) -> np.ndarray:
        """The end-effector's position [m] in the world frame now."""
        return tip_position(self.arm, self.arm.configuration(self.q))


def run_demo(
    model: str = "hexapod4",
    *,
    quick: bool = False,
    effects: Effects | None = None,
    progress: Callable[[str], None] | None = None,
) -> DemoResult:
    """Run the deployment of the module docstring.

    Args:
        model: a hexapod arm with three passive joints (see :func:`demo_arm`).
        quick: do the first link, the concurrent move and one contraction with shorter
            moves (for the tests).
        effects: the unmodelled effects (default :class:`~pin_snake.sim.Effects`()).
        progress: a callable taking one line per phase, or None.

    Returns:
        A :class:`DemoResult`: the phases, the whole run as one result, the end-effector at
        the two fasteners [m] and the wall-clock time [s].
    """
    t_wall = time.perf_counter()
    arm = demo_arm(model)
    say = progress or (lambda s: None)
    fx = effects if effects is not None else Effects()
    run = _DemoRun(arm, fx, quick, say)
    say("deploying (closed loop on the simulated hexapod4, unmodelled effects on):")
    seq = ["joint2"] if quick else list(arm.passive_joints[:3])
    for j in seq:
        run.move("deploy", j, WORKING[j])
    tip_work = run.tip()
    second = SECOND
    run.concurrent("concurrent joint2+joint3", second)
    for j, tgt in second.items():  # the sequential closed loop compensates (6.2.2)
        if abs(math.degrees(run.q[j]) - tgt) > run.tol:
            run.single(f"correct {j}", j, tgt, fine=True)
    tip_second = run.tip()
    back = ["joint3", "joint2"] if quick else list(reversed(arm.passive_joints[:3]))
    for j in back:
        run.move("contract", j, 0.0)
    result = _concat(run.parts)
    result.meta["demo"] = [p.__dict__ for p in run.phases]
    fasteners = {
        "working_tip_m": tip_work.tolist(),
        "second_tip_m": tip_second.tolist(),
        "note": "end-effector positions in the world frame; the wing-box's inboard rib is at "
        "y = +0.6 m, the arm plane at z = 0.35 m",
    }
    return DemoResult(run.phases, result, fasteners, time.perf_counter() - t_wall)


def plot_joints(result: SimulationResult):
    """The passive joints' angles [deg] against time [s], as a matplotlib ``Figure``."""
    from matplotlib.figure import Figure  # no pyplot, no backend switch

    fig = Figure(figsize=(9, 4))
    ax = fig.subplots()
    for j in result.passive_joints:
        ax.plot(result.t, np.degrees(result.joint(j)), label=j)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.legend()
    ax.set_title("demo: passive joints")
    fig.tight_layout()
    return fig


def plot_tilt(result: SimulationResult):
    """The table's tilt joints [deg] against time [s], as a matplotlib ``Figure``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.5))
    ax = fig.subplots()
    for k, j in enumerate(result.tilt_joints):
        ax.plot(result.t, np.degrees(result.q[:, k]), label=j)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tilt [deg]")
    ax.legend()
    ax.set_title("demo: table tilt")
    fig.tight_layout()
    return fig


def save_demo(demo: DemoResult, out_dir, model: str = "hexapod4", fps: float = 10.0) -> dict:
    """Write the demo's result, its playback and its plots to ``out_dir`` (made if missing).

    The files are ``demo.npz``, ``playback.html``, ``joints.png`` and ``tilt.png``.

    Args:
        demo: what :func:`run_demo` returned.
        out_dir: the output folder.
        model: the arm it ran on (drawn in the playback).
        fps: playback frames per second of simulated time.

    Returns:
        The paths written: ``result``, ``playback``, ``joints_png``, ``tilt_png``.
    """
    from pathlib import Path

    from .viz import export_html

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    npz = demo.result.save(out_dir / "demo.npz")
    html = export_html(
        out_dir / "playback.html",
        load(model),
        demo.result,
        fps=fps,
        title="pin_snake demo: hexapod4 in the wing-box",
    )
    plot_joints(demo.result).savefig(out_dir / "joints.png", dpi=110)
    plot_tilt(demo.result).savefig(out_dir / "tilt.png", dpi=110)
    return {
        "result": str(npz),
        "playback": html.html,
        "joints_png": str(out_dir / "joints.png"),
        "tilt_png": str(out_dir / "tilt.png"),
    }
