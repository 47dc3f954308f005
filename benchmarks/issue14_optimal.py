"""Row 2 of issue 14: optimal control of Fig. 4-1, ``ps.plan_optimal`` against crocoddyl FDDP.

The move is Fig. 4-1's (``pin_snake.studies.planners_ch4``): fixed3, link 2 from 20 to 50 deg
in 4 s, joint 3 at 30 deg, J0 = int phi''^2 (cost ``"ddphi"``), the default tolerance.

crocoddyl runs in its own environment (``issue14_croc_worker.py`` as a subprocess, JSON on
stdin and stdout): crocoddyl 3.2.1 beside pin 4.1.0 silently drops gravity, so each candidate
Python is first checked, crocoddyl's forward dynamics against this process's
``pinocchio.aba`` on pin_snake's own reduced model, and the first that agrees (to 1e-9
rad/s^2) is used.  Candidates: ``--croc-python`` (repeatable), then
``benchmarks/.venv-croc``, ``/tmp/croc``, and this Python.  To make one::

    python -m venv benchmarks/.venv-croc
    benchmarks/.venv-croc/bin/pip install crocoddyl pin==4.0.0

**Equal landing accuracy.**  Both plans' tilts are replayed the same way, here: the free link's
ODE (3.6) on the exact model (``ExactPlant.accel``, Pinocchio) under the planned tilt, by
``solve_ivp`` (DOP853, rtol 1e-11), from rest at 20 deg; the landing error is theta2(4 s) -
50 deg.  crocoddyl's tilt is rebuilt from its nodes: a quintic Hermite per interval through
(phi, phi', phi'') at both ends, phi'' from its held torque there (``aba``).  crocoddyl is timed
on several node counts N; the row takes the fewest nodes whose landing error is no larger
than pin_snake's (every N's time, landing and J0 are in the JSON).  J0 is reported too:
crocoddyl's torque is held over each interval, so its J0 approaches the optimum only as N
grows (about as 1/N^2), and at equal landing it is higher than pin_snake's.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
from issue14_common import TF, THETA0, THETAF, Row, fig41_subsystem, skipped, timed
from issue14_common import fmt_time as fmt
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.plants import ExactPlant

HERE = Path(__file__).resolve().parent
WORK = "optimal control, Fig. 4-1 (J0)"
PEER = "crocoddyl FDDP"


def candidates(extra=()) -> list[str]:
    """Pythons that may have crocoddyl, in the order they are tried."""
    out = [*extra]
    for p in (HERE / ".venv-croc" / "bin" / "python", Path("/tmp/croc/bin/python")):
        if p.exists():
            out.append(str(p))
    out.append(sys.executable)
    return list(dict.fromkeys(out))


def spec(sub) -> dict:
    """The worker's input: the model to rebuild, the check's states and accelerations, the move."""
    arm = sub.arm
    rng = np.random.default_rng(14)
    m, d = sub.model, sub.model.createData()
    xs, us, ref = [], [], []
    for k in range(20):
        q = np.array([rng.uniform(-0.2, 0.2), rng.uniform(0.0, math.pi)])
        v = rng.uniform(-1.0, 1.0, 2)
        u = np.zeros(2) if k < 5 else np.array([rng.uniform(-5, 5), 0.0])  # u = 0: gravity
        xs.append(np.r_[q, v].tolist())
        us.append(u.tolist())
        ref.append(pin.aba(m, d, q, v, u).tolist())
    lock = [n for n in arm.joint_names if n not in arm.tilt_joints and n not in sub.free_joints]
    return {
        "urdf": arm.urdf,
        "lock": lock,
        "q_ref": arm.configuration(sub.locked).tolist(),
        "x": xs,
        "u": us,
        "aba": ref,
        "check_tol": 1e-9,
        "theta0": THETA0,
        "thetaf": THETAF,
        "tf": TF,
        "terminal_weight": 1e6,
    }


class Worker:
    """The crocoddyl worker in its own Python, as a subprocess (JSON lines both ways).

    Args:
        python: the Python to run it with.
        payload: the spec (:func:`spec`); its answer, the versions and the check, is ``head``
            (or ``{"python", "error"}`` when the worker could not start or answer).
    """

    def __init__(self, python: str, payload: dict):
        self.python = python
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # its own packages
        try:
            self.proc = subprocess.Popen(
                [python, str(HERE / "issue14_croc_worker.py")],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=env,
            )
        except OSError as exc:
            self.proc = None
            self.head = {"python": python, "error": f"{type(exc).__name__}: {exc}"}
            return
        self.head = self.ask(payload)

    def ask(self, request: dict) -> dict:
        """Send one request, read one answer (``{"python", "error"}`` if the worker died)."""
        try:
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except (BrokenPipeError, OSError):
            line = ""
        if line:
            return json.loads(line)
        self.proc.wait(timeout=60)
        tail = (self.proc.stderr.read().strip().splitlines() or ["no output"])[-1]
        return {"python": self.python, "error": tail}

    def close(self) -> None:
        """End the worker (an empty line) and wait for it."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.communicate("\n", timeout=60)


def landing(plant, pieces) -> tuple[float, float]:
    """(theta2(tf) - theta_f [rad], theta2'(tf) [rad/s]) of the exact free link under a tilt.

    Args:
        plant: the exact planning plant (``accel(theta, dtheta, phi, dphi, ddphi)``).
        pieces: (t_start, t_end, tilt) in order, ``tilt(t) -> (phi, phi', phi'')`` on its
            piece (phi'' may jump between pieces).
    """

    def rhs(t, y, tilt):
        return (y[1], plant.accel(y[0], y[1], *tilt(t)))

    y = np.array([THETA0, 0.0])
    for a, b, tilt in pieces:
        sol = solve_ivp(rhs, (a, b), y, "DOP853", args=(tilt,), rtol=1e-11, atol=1e-13)
        y = sol.y[:, -1]
    return float(y[0] - THETAF), float(y[1])


def cost_j0(pieces, per_piece: int) -> float:
    """J0 = int phi''^2 dt (4.1) over the pieces, by Simpson's rule on each."""
    total = 0.0
    for a, b, tilt in pieces:
        t = np.linspace(a, b, 2 * per_piece + 1)
        f = np.array([tilt(x)[2] for x in t]) ** 2
        simpson = f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum()
        total += (b - a) / (6 * per_piece) * simpson
    return float(total)


def hermite_tilt(run: dict, tf: float):
    """Crocoddyl's tilt as :func:`landing`'s pieces.

    A quintic Hermite per interval through (phi, phi', phi'') at both ends, phi'' there from
    the interval's held torque.
    """
    phi, dphi = np.array(run["phi"]), np.array(run["dphi"])
    left, right = np.array(run["ddphi_left"]), np.array(run["ddphi_right"])
    n = left.size
    h = tf / n
    # phi(t_k + s h) = sum_j c_kj s^j: c0..c2 from the left end, c3..c5 from the right
    c = np.zeros((n, 6))
    c[:, 0], c[:, 1], c[:, 2] = phi[:-1], dphi[:-1] * h, 0.5 * left * h * h
    ends = np.stack(
        [
            phi[1:] - c[:, 0] - c[:, 1] - c[:, 2],
            dphi[1:] * h - c[:, 1] - 2 * c[:, 2],
            right * h * h - 2 * c[:, 2],
        ]
    )
    c[:, 3:] = np.linalg.solve(np.array([[1, 1, 1], [3, 4, 5], [6, 12, 20]], float), ends).T

    def piece(k):
        c0, c1, c2, c3, c4, c5 = c[k].tolist()
        t0 = k * h

        def tilt(t):
            s = (t - t0) / h
            p = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
            dp = c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
            ddp = 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
            return p, dp / h, ddp / (h * h)

        return (t0, (k + 1) * h, tilt)

    return [piece(k) for k in range(n)]


def _plan_tilt(plan):
    """t -> (phi, phi', phi'') [rad, rad/s, rad/s^2] of a plan on the fixed axis."""

    def tilt(t):
        p, dp, ddp = plan.trajectory.evaluate(t)
        return float(p[0]), float(dp[0]), float(ddp[0])

    return tilt


def _ours(sub):
    """One plan_optimal on Fig. 4-1's move: (solve time [s], wall time [s], the plan)."""
    t, plan = timed(lambda: ps.plan_optimal(sub, THETA0, THETAF, TF, cost="ddphi"), 1)
    return plan.solve_time, t.best, plan


def _find_croc(payload, pythons) -> tuple[Worker | None, list[dict]]:
    """The first worker whose check passes (still running), and every attempt's head."""
    tried = []
    for py in pythons:
        w = Worker(py, payload)
        keys = ("python", "pinocchio", "crocoddyl", "check", "error")
        tried.append({k: w.head.get(k) for k in keys})
        if w.head.get("check", {}).get("ok"):
            return w, tried
        if w.proc is not None:
            w.proc.wait(timeout=60)
    return None, tried


def _select(worker, plant, node_counts, ours_err) -> tuple[int, bool, dict]:
    """Solve once per node count, replay each: (the fewest nodes that land as accurately as
    ours, whether any did, every N's run)."""
    runs = {}
    for n in node_counts:
        run = worker.ask({"n": n, "nodes": True})
        pieces = hermite_tilt(run, TF)
        run["landing_rad"] = landing(plant, pieces)
        run["j0"] = cost_j0(pieces, 4)
        for key in ("phi", "dphi", "ddphi_left", "ddphi_right"):
            run.pop(key)
        runs[n] = run
    ok = [n for n in runs if runs[n]["converged"]]
    good = [n for n in ok if abs(runs[n]["landing_rad"][0]) <= abs(ours_err[0])]
    if good:  # the fewest nodes (its cost grows with N)
        return min(good), True, runs
    return min(ok, key=lambda n: abs(runs[n]["landing_rad"][0])), False, runs


def _tried_text(tried) -> str:
    """Which environment passed the check, and which were rejected or lacked crocoddyl."""
    parts = []
    for t in tried:
        if t.get("error"):
            parts.append(f"{t['python']}: {t['error']}")
            continue
        c = t["check"]
        verdict = "passed" if c["ok"] else "REJECTED"
        parts.append(
            f"pin {t['pinocchio']} + crocoddyl {t['crocoddyl']} {verdict} the check against "
            f"pinocchio.aba ({c['crocoddyl_vs_aba']:.1e} rad/s^2)"
        )
    return "; ".join(parts)


def measure(quick: bool, pythons=()) -> tuple[list[Row], dict]:
    """Row 2's measurements: (rows, details for the JSON)."""
    sub = fig41_subsystem()
    plant = ExactPlant(sub)
    rep = 2 if quick else 10
    node_counts = (50, 100) if quick else (25, 50, 75, 100, 110, 125, 150, 175, 200)
    _, _, plan = _ours(sub)  # warm-up, and the plan whose landing sets the accuracy
    ours_pieces = [(0.0, TF, _plan_tilt(plan))]
    ours_err = landing(plant, ours_pieces)
    worker, tried = _find_croc(spec(sub), candidates(pythons))
    details = {"tried": tried, "ours_landing_rad": ours_err, "ours_success": bool(plan.success)}
    details["ours_j0"] = cost_j0(ours_pieces, 1000)
    details["ours_certificate_landing_rad"] = np.asarray(plan.landing_error, float).tolist()
    if worker is None:
        why = (
            "skipped: no environment here has a crocoddyl whose dynamics match "
            f"pinocchio.aba ({_tried_text(tried)}); make one: python -m venv "
            "benchmarks/.venv-croc && benchmarks/.venv-croc/bin/pip install crocoddyl pin==4.0.0"
        )
        solves = [_ours(sub)[0] for _ in range(rep)]
        details["ours_solve_s"] = solves
        return [skipped(WORK, "plan_optimal solve", PEER, why, float(np.median(solves)))], details
    try:
        pick, good, runs = _select(worker, plant, node_counts, ours_err)
        solves, walls, peer, peer_solve = [], [], [], []
        for _ in range(rep):  # interleaved: ours, then crocoddyl's, in turn
            s, w, _ = _ours(sub)
            solves.append(s)
            walls.append(w)
            got = worker.ask({"n": pick})
            peer.append(got["wall_s"])
            peer_solve.append(got["solve_s"])
    finally:
        worker.close()
    run = runs[pick]
    details.update(ours_solve_s=solves, ours_wall_s=walls, croc=runs, picked_nodes=pick)
    details.update(croc_wall_s=peer, croc_solve_s=peer_solve, croc_env=tried[-1])
    deg = math.degrees
    note = (
        f"N = {pick} RK4 nodes, {run['iterations']} its (solve() alone "
        f"{fmt(np.median(peer_solve))}); landing {deg(ours_err[0]):.1e} / "
        f"{deg(run['landing_rad'][0]):.1e} deg{'' if good else ' (never as accurate)'}; J0 "
        f"{details['ours_j0']:.5f} / {run['j0']:.5f}; min {fmt(min(solves))} / "
        f"{fmt(min(peer))}; {_tried_text(tried)}"
    )
    row = Row(WORK, "plan_optimal solve", np.median(solves), PEER, np.median(peer), 1.0, note)
    return [row], details
