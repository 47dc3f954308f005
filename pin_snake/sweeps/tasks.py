"""The sweeps' task specs and their pure per-task functions (run on the Dask workers).

* Robustness (beyond the thesis): each strategy's move under a perturbed plant
  (``Effects.mass_error = com_error`` = the level, a fresh seed per run; friction, hose,
  encoders, tilt noise and brake delay at their defaults ``Effects()``, not randomised).
  fixed3, link 2, joint 3 locked at 30 deg, 20 -> 50 deg for the open-loop sigmoid (4.9) and
  the optimal control (4.1.1) (both planned on the nominal model with b_v = 0.2 N m s, locked
  by the brake at rest after 3.5 s, 7 s simulated), the tilt law (5.1) (k = 12, k1 = 1.2,
  k2 = 0.2 s) and its sigmoid reference (5.16) (k = 5, k1 = 1, k2 = 0.2 s, tf1 = 6 s), each
  12 s simulated.  The intermittent scheme (5.2) needs two free links and a two-axis tilt, so
  it runs where the thesis runs it: hexapod4, links 2 and 3, (90, 60) -> (10, 120) deg in 8 s,
  one check at 4.77 s (the study ``intermittent_5_2``'s ``single_update_bound``), read when
  its last plan ends; its plans know the plant's per-joint viscous friction (hexapod4's
  damping-matched defaults 0.657, 0.266 N m s, :func:`~pin_snake.model.friction.default_viscous`).
* Convergence map (7.2): one plan per (planner, theta0, thetaf) cell, as
  ``pin_snake.studies.convergence_map``, whose planners are :data:`CONVERGENCE_PLANNERS`.
* Region of attraction by simulation: the tilt law (5.1) on the simulated fixed3 from a grid
  of start angles at rest to 50 deg.

A run's ``final_error_deg`` is the largest |theta - thetaf| of its free joints at the end;
``settled`` means the free joints moved less than 0.01 deg over the last 1 s (at the end of
the intermittent's last plan: rates under 0.5 deg/s); ``fault`` that the loop went to its safe
state.  Success within ``tol`` is ``settled and not fault and final_error_deg < tol``.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass, replace

import numpy as np

from ..control import IntermittentController, LyapunovController
from ..errors import RangeError
from ..model import load
from ..model.friction import default_viscous
from ..planning import plan_optimal, plan_sigmoid, plan_sinusoid
from ..sim import Effects, simulate

__all__ = [
    "STRATEGIES",
    "CONVERGENCE_PLANNERS",
    "RobustnessTask",
    "ConvergenceTask",
    "RoaTask",
    "run_robustness",
    "run_convergence",
    "run_roa",
    "convergence_plan",
    "succeeded",
]

D = math.radians
#: the robustness study's strategies: name -> what it is
STRATEGIES = {
    "sigmoid": "open-loop sigmoid (4.9), 20 -> 50 deg in 4 s",
    "optimal": "optimal control (4.1.1, J0), 20 -> 50 deg in 4 s",
    "lyapunov": "tilt law (5.1), k = 12, k1 = 1.2, k2 = 0.2 s",
    "lyapunov_tf1": "tilt law with sigmoid reference (5.16), k = 5, k1 = 1, tf1 = 6 s",
    "intermittent": "intermittent replanning (5.2), hexapod4 links 2, 3, check at 4.77 s",
}
#: the convergence map's planners: name -> (model "pendulum" or "exact", kind)
CONVERGENCE_PLANNERS = {
    "pendulum": ("pendulum", "sigmoid"),
    "exact": ("exact", "sigmoid"),
    "sinusoid_pendulum": ("pendulum", "sinusoid"),
    "sinusoid_exact": ("exact", "sinusoid"),
    "optimal_exact": ("exact", "optimal"),
}
#: viscous b_v of the fixed3 plans [N m s] (6.1.1), fixed3's link 2 default; the
#: intermittent's plans take hexapod4's per-joint defaults instead
PLAN_BV = 0.2
SETTLE_WINDOW_S = 1.0
SETTLE_TRAVEL_DEG = 0.01
_local = threading.local()  # per thread: Pinocchio's work buffers are not shared


@dataclass(frozen=True)
class RobustnessTask:
    """One run of the robustness study: ``strategy``, plant ``error`` (fraction), ``seed``."""

    task_id: str
    strategy: str
    error: float
    seed: int


@dataclass(frozen=True)
class ConvergenceTask:
    """One cell of the convergence map [deg]; ``max_tilt_deg`` is the tilt bound."""

    task_id: str
    planner: str
    theta0_deg: float
    thetaf_deg: float
    max_tilt_deg: float = 5.0


@dataclass(frozen=True)
class RoaTask:
    """One start angle of the region of attraction of (5.1) [deg], with its plant ``seed``."""

    task_id: str
    theta0_deg: float
    thetaf_deg: float
    seed: int


def _cache() -> dict:
    if not hasattr(_local, "cache"):
        _local.cache = {}
    return _local.cache


def _fixed3():
    c = _cache()
    if "sub30" not in c:
        c["sub30"] = load("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})
    return c["sub30"]


def _plan(strategy: str):
    """The nominal plan of an open-loop strategy (made once per thread; deterministic)."""
    c = _cache()
    if strategy not in c:
        sub = _fixed3()
        if strategy == "sigmoid":
            c[strategy] = plan_sigmoid(sub, D(20), D(50), 4.0, eta=(0.33, 0.67), friction=0.2)
        else:
            c[strategy] = plan_optimal(sub, D(20), D(50), 4.0, friction=0.2)
    return c[strategy]


def _hexapod():
    c = _cache()
    if "two" not in c:
        from ..planning import plan_concurrent

        two = load("hexapod4").subsystem(free=["joint2", "joint3"])
        dp = two.double_pendulum()
        q0, qf = np.radians([90, 60]), np.radians([10, 120])
        pp = plan_concurrent(dp, q0, qf, 8.0, friction=default_viscous(two))
        c["two"] = (two, dp, pp)
    return c["two"]


def _settled(res, joints) -> bool:
    sel = res.t >= res.t[-1] - SETTLE_WINDOW_S
    travel = [np.ptp(np.degrees(res.joint(j)[sel])) for j in joints]
    return bool(max(travel) < SETTLE_TRAVEL_DEG)


def _row(res, joints, targets) -> dict:
    err = [abs(float(res.joint(j)[-1]) - q) for j, q in zip(joints, targets, strict=True)]
    return {
        "final_error_deg": math.degrees(max(err)),
        "settled": _settled(res, joints),
        "fault": any(e["kind"] == "fault" for e in res.events),
        "max_tilt_deg": math.degrees(res.max_tilt),
    }


def _intermittent(fx) -> dict:
    two, dp, pp = _hexapod()
    qf = np.radians([10, 120])
    c = IntermittentController(dp, pp, check_times=[4.77])
    res = simulate(two, c, 13.0, theta0=np.radians([90, 60]), effects=fx)
    k = min(int(np.searchsorted(res.t, c.end_time - 1e-9)), len(res.t) - 1)
    cols = [res.names.index(j) for j in ("joint2", "joint3")]
    err = np.abs(res.q[k, cols] - qf)
    rate = np.abs(res.dq[k, cols])
    return {
        "final_error_deg": math.degrees(float(err.max())),
        "settled": bool(math.degrees(float(rate.max())) < 0.5),
        "fault": any(e["kind"] == "fault" for e in res.events),
        "max_tilt_deg": math.degrees(res.max_tilt),
    }


def run_robustness(task: RobustnessTask) -> dict:
    """One robustness run: the strategy's move on a perturbed plant.

    The plant's masses and centres of mass are off by up to ``task.error`` (seeded).  Returns
    the row (module docstring).
    """
    if task.strategy not in STRATEGIES:
        raise RangeError(f"strategy {task.strategy!r}: one of {', '.join(STRATEGIES)}")
    if not 0.0 <= task.error < 1.0:
        raise RangeError(f"plant error {task.error!r} must be in [0, 1)")
    fx = replace(Effects(), mass_error=task.error, com_error=task.error, seed=task.seed)
    head = {"strategy": task.strategy, "error": task.error, "seed": task.seed}
    if task.strategy == "intermittent":
        return {**head, **_intermittent(fx)}
    sub = _fixed3()
    kw: dict = {"theta0": D(20), "effects": fx, "target": D(50)}
    if task.strategy in ("sigmoid", "optimal"):
        res = simulate(sub, _plan(task.strategy), 7.0, lock_at_rest=True, lock_after=3.5, **kw)
    elif task.strategy == "lyapunov":
        res = simulate(sub, LyapunovController(sub, D(50), k=12, k1=1.2, k2=0.2), 12.0, **kw)
    else:
        law = LyapunovController(sub, D(50), k=5, k1=1.0, k2=0.2, tf1=6.0)
        res = simulate(sub, law, 12.0, **kw)
    return {**head, **_row(res, ["joint2"], [D(50)])}


def convergence_plan(planner: str, model, theta0: float, thetaf: float, max_tilt: float):
    """The plan of one convergence-map cell (angles [rad]; tf = 4 s, sinusoid tf1 = 2 s)."""
    kind = CONVERGENCE_PLANNERS[planner][1]
    if kind == "sigmoid":
        return plan_sigmoid(model, theta0, thetaf, 4.0, max_tilt=max_tilt)
    if kind == "sinusoid":
        return plan_sinusoid(model, theta0, thetaf, 2.0, 4.0, max_tilt=max_tilt)
    return plan_optimal(model, theta0, thetaf, 4.0, max_tilt=max_tilt)


def run_convergence(task: ConvergenceTask) -> dict:
    """One convergence-map cell: ``success`` (certified), ``status``, max tilt [deg].

    The max tilt is NaN unless the plan converged (status 0 or 2).
    """
    if task.planner not in CONVERGENCE_PLANNERS:
        raise RangeError(f"planner {task.planner!r}: one of {', '.join(CONVERGENCE_PLANNERS)}")
    sub = _fixed3()
    model = sub.pendulum() if CONVERGENCE_PLANNERS[task.planner][0] == "pendulum" else sub
    p = convergence_plan(
        task.planner, model, D(task.theta0_deg), D(task.thetaf_deg), D(task.max_tilt_deg)
    )
    return {
        "planner": task.planner,
        "theta0_deg": task.theta0_deg,
        "thetaf_deg": task.thetaf_deg,
        "success": bool(p.success),
        "status": int(p.status),
        "max_tilt_deg": math.degrees(p.max_tilt) if p.status in (0, 2) else math.nan,
    }


def run_roa(task: RoaTask) -> dict:
    """One start angle of the simulated region of attraction of (5.1).

    12 s on the simulated fixed3, ``Effects()`` with the task's seed.
    """
    sub = _fixed3()
    law = LyapunovController(sub, D(task.thetaf_deg), k=12, k1=1.2, k2=0.2)
    fx = replace(Effects(), seed=task.seed)
    res = simulate(sub, law, 12.0, theta0=D(task.theta0_deg), effects=fx, target=D(task.thetaf_deg))
    row = {"theta0_deg": task.theta0_deg, "thetaf_deg": task.thetaf_deg, "seed": task.seed}
    return {**row, **_row(res, ["joint2"], [D(task.thetaf_deg)])}


def succeeded(row: dict, tol_deg: float) -> bool:
    """A run's success within ``tol_deg``: settled, no fault, final error under ``tol_deg``."""
    return bool(row["settled"] and not row["fault"] and row["final_error_deg"] < tol_deg)
