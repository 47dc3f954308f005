"""Which azimuth of a fixed tilt axis serves deployment best?  fixed3, link 2, (3.18), gamma = -a.

The arm turned by a locked azimuth a sees the fixed tilt axis at gamma = -a (3.18): link 2's
pendulum (3.9) is theta_ddot = A sin(theta_2 + alpha + a) sin(phi), so its singular angle
(3.29), where gravity cannot move the link, is at 180 deg - alpha - a (93.22 deg - a with joint 3
at 30 deg, 97.04 deg - a at 0).  Azimuths a and a + 180 deg are the same axis with the tilt's
sign flipped, so -90..90 deg covers every axis.  In the exact model the gravity and inertial
terms flip exactly; the centrifugal one (phi_dot^2) does not, since fixed3's azimuth axis passes
0.04 m beside the tilt axis, but at deployment rates it moves a plan's tilt by < 0.001 deg: both
ends, -90 and 90, are computed and compared (``symmetry_minus90_vs_90``).  The thesis's fixed
axis has the folded arm along it: azimuth 0 in our models.

For the moves a deployment of link 2 needs (joint 3 locked at 30 deg, and at 0): out of the fold
(0 -> 30, 60, 90, 120), back into it (60 -> 0, 90 -> 0) and between working angles, at each
azimuth, on the EXACT subsystem (Pinocchio), the sigmoid plan (4.9) with eta = 0.33/0.67:

* ``max_tilt_deg``: max |phi| of the plan with tf = 4 s (no bound applied);
* ``tmin_s``: the shortest tf whose plan keeps max |phi| within the bound (default 2 deg; the
  thesis's tilts must stay about 1-2 deg): the first point of a sqrt(2) grid 0.5..16 s that
  works, then 5 bisections (in log tf) below it, so tmin is resolved to about 1 %; a window of
  feasibility narrower than a grid step can be missed (crossing moves have such upper ends).

A plan counts only if the planner succeeded (status 0: converged, inside the joint range, no
strike on an end stop), its tilt stays inside the tilt joint's range (+-15 deg; the planner
does not check it and converges, e.g., to 807 deg for 90 -> 150 at a = -50 from one seed) AND
two independent replays on the exact arm land within 0.05 deg of the target: scipy's DOP853 on
``sub.free_acceleration`` with the joint limits as end stops written here (a link on its stop
stays while it is pressed into it, a link reaching it is stopped; a strike faster than
0.01 rad/s fails; every candidate of the tf search), and ``ps.simulate`` (the actual-system
simulator, ``Effects.ideal()``, ``servo="ideal"``, dt = 10 ms, repeated at 2 ms if it lands more
than 0.01 deg off; the tf = 4 s plan and the final plan of the tf search).  A move without such
a plan is infeasible: None (JSON null) / NaN, never 0, with a reason (``no_convergence``,
``planner_rejected``, ``tilt_limit``, ``replay_miss``, ``replay_strike``; ``tilt_bound`` in the
search).

Seeds.  The planner starts from its linear guess.  Into the fold that guess finds a plan that
slams the link onto the stop (the residuals vanish once it is stopped there) and the planner
rejects it; the deployment's way back is the time reverse of the way out (no friction, eta
symmetric), so a move whose plan fails is replanned once from the reversed move's solution
(phi_a, phi_b) -> (phi_b, phi_a) (``seed`` = "reversed").

The fold.  On the exact model the tilt's acceleration first pushes link 2 backwards: its
inertial coefficient is -(h/g) times its gravity coefficient at every azimuth and angle
(h = 0.30 m, the arm plane above the tilt pivot, ``inertial_over_gravity_h_m``), and a smooth
tilt from rest starts with phi_ddot ~ t while phi ~ t^3; out of the fold the link sits on its
stop until phi = (h/g) phi_ddot, 0.32 s into a 4 s plan (``hold_s``), before gravity lifts it.

Summaries per azimuth: worst and mean max tilt at 4 s over the moves that have a plan, the
number that have none, the total tmin of the moves that have one, the number with no tf within
the bound; the best azimuth (fewest moves with no tf within the bound, then shortest total time,
then smallest worst tilt at 4 s) and the rank of azimuth 0.  Physics sanity per azimuth: joint
2's singular angles (``sub.singular_angles()``) against 180 deg - alpha - a, which moves cross
them, the pendulum's gravity term against the exact one, the pendulum turned by gamma = -a.

Writes azimuth-fixed-axis.png (max tilt at 4 s vs azimuth, per move and the worst; shortest
time vs azimuth, per move and the total; singular angle vs azimuth with the moves; azimuth 0 and
the best marked) and azimuth-fixed-axis.json; prints a table; returns the results
(JSON-serialisable, None for NaN).

    python scripts/azimuth_fixed_axis.py [--quick] [--out DIR] [--max-tilt DEG] [--jobs N]
        [--azimuths A,B,...] [--moves 0-60,30-60,...] [--joint3 30,0]

Measured on the 2-core machine (wall time; another job was using up to a core meanwhile):
    --quick  joint 3 at 30 deg, 7 azimuths (-90..90 step 30), 7 moves:  19-32 s (2 processes),
             30 s with --jobs 1
    full     joint 3 at 30 and 0 deg, 37 azimuths (step 5), 11 moves:  238-369 s (2 processes,
             450-470 s of CPU)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import pin_snake as ps
from pin_snake.planning import plan_sigmoid

#: The move set of a deployment of link 2 [deg]: out of the fold, back into it, between.
MOVES = {
    "out": ((0, 30), (0, 60), (0, 90), (0, 120)),
    "back": ((60, 0), (90, 0)),
    "between": ((30, 60), (60, 90), (60, 120), (90, 150), (120, 60)),
}
QUICK_MOVES = {
    "out": ((0, 60), (0, 120)),
    "back": ((60, 0),),
    "between": ((30, 60), (60, 90), (60, 120), (90, 150)),
}
TF = 4.0  #: the fixed duration of the tilt comparison [s]
TF_GRID = tuple(0.5 * math.sqrt(2) ** k for k in range(11))  #: 0.5 .. 16 s
BISECTIONS = 5
ETA = (0.33, 0.67)
LAND_TOL_DEG = 0.05  #: a replay must land this close to the target
STRIKE_SPEED = 0.01  #: [rad/s] a replayed link reaching a stop faster than this strikes it
SIM_DT = 1e-2  #: simulator step with the ideal servo (within 1e-3 deg of 1 ms at 1 deg tilts)
SIM_DT_FINE = 2e-3  #: the step a replay is repeated with if it lands > 0.01 deg off


def move_name(m) -> str:
    return f"{m[0]:g}->{m[1]:g}"


def _json(x):
    """NaN -> None, numpy scalars -> Python, floats rounded to 6 decimals; recursive."""
    if isinstance(x, dict):
        return {k: _json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return round(x, 6) if math.isfinite(x) else None
    return x


def _nan(x) -> float:
    return math.nan if x is None else float(x)


# --- replays -------------------------------------------------------------------------------
def replay_ivp(sub, plan, theta0: float) -> dict:
    """The plan on the exact (3.6) (``sub.free_acceleration``) by DOP853 (rtol 1e-10), segment
    by segment (the sigmoid is C2 at its knots), the free joint's limits as end stops: a link at
    rest on a stop stays while its acceleration presses it in (the release located by brentq), a
    link reaching a stop is stopped (plastic).  Returns the final angle [rad] and speed, the
    largest strike speed [rad/s], and the time the link first leaves a stop it started on [s]."""
    tr = plan.trajectory
    tf = tr.duration
    knots = [0.0, *tr.breakpoints, tf] if hasattr(tr, "breakpoints") else [0.0, tf]
    lo, hi = sub.arm.limits(sub.free_joints[0])
    q, dq = np.zeros(2), np.zeros(2)

    def acc(t, th, dth):
        phi, dphi, ddphi = tr.evaluate(t)
        q[0], q[1] = float(phi[0]), th
        dq[0], dq[1] = float(dphi[0]), dth
        return float(sub.free_acceleration(q, dq, ddphi)[0])

    def f(t, y):
        return (y[1], acc(t, y[0], y[1]))

    def at_lo(t, y):
        return y[0] - lo

    def at_hi(t, y):
        return y[0] - hi

    at_lo.terminal, at_lo.direction = True, -1
    at_hi.terminal, at_hi.direction = True, 1

    t, th, dth = 0.0, float(theta0), 0.0
    strike, hold, events = 0.0, 0.0, 0
    while t < tf - 1e-12 and events < 100:
        side = -1.0 if th <= lo else (1.0 if th >= hi else 0.0)
        if side and dth == 0.0:  # at rest on a stop: held while pressed into it

            def push(s, th=th, side=side):
                return side * acc(s, th, 0.0)

            grid = np.linspace(t, tf, max(3, int((tf - t) / 2e-3) + 1))
            vals = [push(s) for s in grid[1:]]
            k = next((i for i, v in enumerate(vals) if v < 0.0), None)
            if k is None:
                t = tf
                break
            a = grid[k] if k else t
            t_rel = brentq(push, a, grid[k + 1], xtol=1e-12) if push(a) >= 0.0 else a
            if t == 0.0 and hold == 0.0:
                hold = t_rel
            t = t_rel
            events += 1
        end = next(x for x in knots if x > t + 1e-12)
        sol = solve_ivp(
            f,
            (t, end),
            [th, dth],
            method="DOP853",
            rtol=1e-10,
            atol=1e-12,
            events=(at_lo, at_hi),
        )
        if sol.status < 0 or not np.all(np.isfinite(sol.y)):
            return {"theta": math.nan, "dtheta": math.nan, "strike": math.nan, "hold": hold}
        if sol.status == 1:  # reached a stop: stopped there
            k = 0 if sol.t_events[0].size else 1
            t = float(sol.t_events[k][0])
            strike = max(strike, abs(float(sol.y_events[k][0][1])))
            th, dth = (lo, 0.0) if k == 0 else (hi, 0.0)
            events += 1
        else:
            t, th, dth = end, float(sol.y[0, -1]), float(sol.y[1, -1])
    return {"theta": th, "dtheta": dth, "strike": strike, "hold": hold}


def replay_sim(sub, plan, theta0: float, thetaf: float) -> float:
    """|landing error| [rad] of the free joint on the actual-system simulator (ideal effects and
    servo; the joint limits are end stops): dt = 10 ms, and 2 ms if that lands more than
    0.01 deg off (the 10 ms step's own error reaches 0.03 deg on 10 deg tilts)."""
    err = math.nan
    for dt in (SIM_DT, SIM_DT_FINE):
        res = ps.simulate(
            sub,
            plan,
            plan.duration,
            theta0=theta0,
            effects=ps.Effects.ideal(),
            servo="ideal",
            dt=dt,
        )
        err = abs(float(res.theta[-1, res.passive_joints.index(sub.free_joints[0])]) - thetaf)
        if err < math.radians(0.2 * LAND_TOL_DEG):
            break
    return err


# --- one plan, judged ----------------------------------------------------------------------
class Planner:
    """The sigmoid planner on one subsystem, with a cache of its plans (moves and their
    reverses meet at the same tf) and the reversed-seed fallback."""

    def __init__(self, sub):
        self.sub = sub
        self._cache = {}
        #: the tilt joint's range [rad]: a plan beyond it cannot be driven (urdf: +-15 deg)
        self.tilt_limit = min(abs(x) for x in sub.arm.limits(sub.arm.tilt_joints[0]))

    def plan(self, th0, thf, tf, x0=None):
        key = (th0, thf, round(tf, 12), None if x0 is None else tuple(x0))
        if key not in self._cache:
            self._cache[key] = plan_sigmoid(self.sub, th0, thf, tf, ETA, x0=x0)
        return self._cache[key]

    def judge_plan(self, plan, th0, thf, bound, sim: bool) -> dict:
        """Does ``plan`` count?  reason "ok" if it does."""
        out = {
            "plan": plan,
            "status": plan.status,
            "ivp_err": math.nan,
            "sim_err": math.nan,
            "strike": math.nan,
            "hold": math.nan,
        }
        tol = math.radians(LAND_TOL_DEG)
        if plan.status == 1:
            out["reason"] = "no_convergence"
        elif not plan.success:
            out["reason"] = "planner_rejected"
        elif plan.max_tilt > self.tilt_limit:
            out["reason"] = "tilt_limit"
        elif bound is not None and plan.max_tilt > bound:
            out["reason"] = "tilt_bound"
        else:
            rep = replay_ivp(self.sub, plan, th0)
            out["ivp_err"] = abs(rep["theta"] - thf)
            out["strike"], out["hold"] = rep["strike"], rep["hold"]
            if not out["ivp_err"] < tol:  # NaN fails too
                out["reason"] = "replay_miss"
            elif not rep["strike"] <= STRIKE_SPEED:
                out["reason"] = "replay_strike"
            else:
                out["reason"] = "ok"
                if sim:
                    out["sim_err"] = replay_sim(self.sub, plan, th0, thf)
                    if not out["sim_err"] < tol:
                        out["reason"] = "replay_miss"
        out["ok"] = out["reason"] == "ok"
        return out

    def judge(self, th0, thf, tf, bound=None, sim=False, prefer="linear_guess") -> dict:
        """Plan th0 -> thf [rad] in tf [s] and judge it, from the planner's linear guess and,
        if that fails, from the reversed move's solution (``prefer`` says which first)."""
        tried = []
        for seed in (
            ("linear_guess", "reversed")
            if prefer == "linear_guess"
            else ("reversed", "linear_guess")
        ):
            if seed == "linear_guess":
                plan = self.plan(th0, thf, tf)
            else:
                rev = self.plan(thf, th0, tf)
                if not rev.success:
                    continue
                plan = self.plan(th0, thf, tf, (rev.params["phi_b"], rev.params["phi_a"]))
            j = self.judge_plan(plan, th0, thf, bound, sim)
            j["seed"] = seed
            if j["ok"] or j["reason"] == "tilt_bound":  # a valid plan, over the bound
                return j
            tried.append(j)
        # report the most informative failure: a converged plan before a non-converged one
        return min(tried, key=lambda j: (j["status"] == 1, j["status"] == 2))

    def shortest_tf(
        self, th0, thf, bound, grid=TF_GRID, steps: int = BISECTIONS, prefer="linear_guess"
    ):
        """(tmin [s], judged plan): the first grid point from the short end whose plan counts
        with max |phi| <= bound, then ``steps`` bisections in log tf below it; (NaN, None) if
        none does.  The final plan is confirmed on the simulator."""
        lo, hit = None, None
        for tf in grid:
            j = self.judge(th0, thf, tf, bound, prefer=prefer)
            if j["ok"]:
                hit = (tf, j)
                break
            lo = tf
        if hit is None:
            return math.nan, None
        hi, best = hit
        if lo is not None:
            for _ in range(steps):
                mid = math.sqrt(lo * hi)
                j = self.judge(th0, thf, mid, bound, prefer=prefer)
                if j["ok"]:
                    hi, best = mid, j
                else:
                    lo = mid
        best["sim_err"] = replay_sim(self.sub, best["plan"], th0, thf)
        if not best["sim_err"] < math.radians(LAND_TOL_DEG):
            best["ok"], best["reason"] = False, "replay_miss"
            return math.nan, best
        return hi, best


def study_move(planner: Planner, move, bound: float, *, tf: float = TF, search=True) -> dict:
    """One (azimuth, move) cell: the tf = 4 s plan and the shortest tf within ``bound`` [rad]
    (degrees and seconds out, NaN where the move has no plan that counts)."""
    d = math.degrees
    th0, thf = math.radians(move[0]), math.radians(move[1])
    sing = planner.sub.singular_angles()
    a, b = min(th0, thf), max(th0, thf)
    j = planner.judge(th0, thf, tf, None, sim=True)
    p = j["plan"]
    conv = p.status != 1
    cell = {
        "move": move_name(move),
        "theta0_deg": float(move[0]),
        "thetaf_deg": float(move[1]),
        "crosses_singular": bool(np.any((sing > a) & (sing < b))),
        "distance_to_singular_deg": d(float(np.min(np.abs(sing - np.clip(sing, a, b)))))
        if len(sing)
        else math.nan,
        "status": int(p.status),
        "reason": j["reason"],
        "seed": j["seed"],
        "message": p.message,
        "max_tilt_deg": d(p.max_tilt) if j["ok"] else math.nan,
        "converged_tilt_deg": d(p.max_tilt) if conv else math.nan,
        "phi_a_deg": d(p.params["phi_a"]) if conv else math.nan,
        "phi_b_deg": d(p.params["phi_b"]) if conv else math.nan,
        "ivp_err_deg": d(j["ivp_err"]),
        "sim_err_deg": d(j["sim_err"]),
        "hold_s": j["hold"],
        "solve_ms": 1e3 * p.solve_time,
    }
    if search:
        t_min, best = planner.shortest_tf(th0, thf, bound, prefer=j["seed"])
        cell["tmin_s"] = t_min
        cell["tmin_tilt_deg"] = d(best["plan"].max_tilt) if best and best["ok"] else math.nan
        cell["tmin_seed"] = best["seed"] if best and best["ok"] else None
        cell["tmin_sim_err_deg"] = d(best["sim_err"]) if best else math.nan
    return cell


def physics(sub, azimuth: float) -> dict:
    """The azimuth's physics: singular angles against 180 deg - alpha - a, (3.9) and the
    azimuth-0 pendulum turned by gamma = -a (3.18) against the exact gravity term (tilt 1 deg,
    at rest), and h [m] in "inertial coefficient = -(h/g) gravity coefficient" of (3.6)."""
    pend = sub.pendulum()
    phi = math.radians(1.0)
    turned = ps.ModulatedPendulum(A=pend.A, alpha=pend.alpha)  # gamma 0: azimuth 0's pendulum
    ex, ap, tu, hs = [], [], [], []
    for th in np.radians([0.0, 30.0, 60.0, 90.0, 120.0, 150.0]):
        e = float(sub.free_acceleration(np.array([phi, th]), np.zeros(2), [0.0])[0])
        ex.append(e)
        ap.append(float(pend.acceleration(th, 0.0, phi)))
        tu.append(float(turned.acceleration(th, 0.0, phi, gamma=-azimuth)))
        inert = float(sub.free_acceleration(np.array([0.0, th]), np.zeros(2), [1.0])[0])
        if abs(e) > 0.1 * pend.A * math.sin(phi):
            hs.append(-9.81 * inert * math.sin(phi) / e)
    ex, ap, tu = np.array(ex), np.array(ap), np.array(tu)
    scale = float(np.max(np.abs(ex)))
    return {
        "singular_deg": np.degrees(sub.singular_angles()).tolist(),
        "singular_from_alpha_deg": math.degrees((math.pi - pend.alpha - azimuth) % math.pi),
        "pendulum_A": float(pend.A),
        "pendulum_alpha_deg": math.degrees(pend.alpha),
        "pendulum_gamma_deg": math.degrees(pend.gamma),
        "gravity_term_rel_error": float(np.max(np.abs(ap - ex)) / scale),
        "turned_pendulum_rel_error": float(np.max(np.abs(tu - ex)) / scale),
        "inertial_over_gravity_h_m": float(np.median(hs)) if hs else math.nan,
        "h_spread_m": float(np.ptp(hs)) if hs else math.nan,
    }


def study_azimuth(arm, joint3_deg: float, azimuth_deg: float, moves, bound: float, search=True):
    """Every move at one azimuth, joint 3 locked at ``joint3_deg``: physics and cells."""
    sub = arm.subsystem(
        free=["joint2"],
        locked={"joint3": math.radians(joint3_deg), "azimuth": math.radians(azimuth_deg)},
    )
    planner = Planner(sub)
    out = {"azimuth_deg": float(azimuth_deg), "joint3_deg": float(joint3_deg)}
    out.update(physics(sub, math.radians(azimuth_deg)))
    out["moves"] = [
        {"kind": kind, **study_move(planner, m, bound, search=search)}
        for kind, ms in moves.items()
        for m in ms
    ]
    return out


def summarise(rows: list[dict]) -> list[dict]:
    """Per azimuth: worst / mean max tilt at 4 s over the moves with a plan, moves without
    one, total tmin over the moves with one, moves without a tf within the bound, and the rank
    (fewest of those, then shortest total, then smallest worst tilt)."""
    out = []
    for row in rows:
        tilt = np.array([_nan(c["max_tilt_deg"]) for c in row["moves"]])
        tmin = np.array([_nan(c.get("tmin_s")) for c in row["moves"]])
        ok_t, ok_m = np.isfinite(tilt), np.isfinite(tmin)
        out.append(
            {
                "azimuth_deg": row["azimuth_deg"],
                "worst_tilt_deg": float(tilt[ok_t].max()) if ok_t.any() else math.nan,
                "mean_tilt_deg": float(tilt[ok_t].mean()) if ok_t.any() else math.nan,
                "n_infeasible_4s": int((~ok_t).sum()),
                "total_time_s": float(tmin[ok_m].sum()) if ok_m.any() else math.nan,
                "n_infeasible_time": int((~ok_m).sum()),
                "infeasible_moves": [
                    c["move"] for c, k in zip(row["moves"], ok_m, strict=True) if not k
                ],
                "singular_deg": row["singular_deg"],
            }
        )

    def key(s):
        big = 1e9
        t = s["total_time_s"] if math.isfinite(s["total_time_s"]) else big
        w = s["worst_tilt_deg"] if math.isfinite(s["worst_tilt_deg"]) else big
        return (s["n_infeasible_time"], round(t, 6), round(w, 6), abs(s["azimuth_deg"]))

    for rank, i in enumerate(sorted(range(len(out)), key=lambda i: key(out[i])), 1):
        out[i]["rank"] = rank
    return out


_ARM = None


def _task(j3, a, moves, bound, search):
    global _ARM
    if _ARM is None:
        _ARM = ps.load("fixed3")
    return study_azimuth(_ARM, j3, a, moves, bound, search)


def run_study(joint3_list, azimuths, moves, bound: float, *, jobs: int = 1, search=True):
    """Every (joint 3, azimuth) row, and the number of processes used; ``jobs`` > 1 forks
    that many worker processes."""
    tasks = [(j3, a) for j3 in joint3_list for a in azimuths]
    mod = sys.modules.get(__name__)
    if mod is None or getattr(mod, "_task", None) is not _task:
        jobs = 1  # loaded without a module entry (a test's importlib): workers cannot find _task
    if jobs > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as ex:
            futs = [ex.submit(_task, j3, a, moves, bound, search) for j3, a in tasks]
            return [f.result() for f in futs], jobs
    return [_task(j3, a, moves, bound, search) for j3, a in tasks], 1


def _parse_moves(text: str) -> dict:
    out = {"out": [], "back": [], "between": []}
    for tok in text.split(","):
        a, b = (float(x) for x in tok.split("-"))
        out["out" if a == 0 else "back" if b == 0 else "between"].append((a, b))
    return {k: tuple(v) for k, v in out.items() if v}


def _plot(path: Path, configs: dict, bound_deg: float) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    fig, axes = plt.subplots(len(configs), 4, figsize=(22, 4.8 * len(configs)), squeeze=False)
    for (j3, cfg), ax in zip(configs.items(), axes, strict=True):
        rows, summ, best = cfg["rows"], cfg["summary"], cfg["best"]
        az = np.array([r["azimuth_deg"] for r in rows])
        cells0 = rows[0]["moves"]
        cmap = plt.get_cmap("tab10")
        marks = "osv^D<>ph*X"
        for k, c in enumerate(cells0):
            style = {"out": "-", "back": "--", "between": "-."}[c["kind"]]
            kw = {
                "color": cmap(k % 10),
                "marker": marks[k % len(marks)],
                "ms": 3.5,
                "lw": 1.1,
                "ls": style,
                "label": c["move"],
            }
            ax[0].plot(az, [_nan(r["moves"][k]["max_tilt_deg"]) for r in rows], **kw)
            ax[1].plot(az, [_nan(r["moves"][k].get("tmin_s")) for r in rows], **kw)
        worst = [s["worst_tilt_deg"] for s in summ]
        ax[0].plot(az, worst, "k-", lw=2.6, alpha=0.6, label="worst")
        ax[0].axhline(bound_deg, color="grey", lw=0.8, ls=":")
        ax[0].set_ylabel(f"max |phi| at tf = {TF:g} s [deg]  (gap = no plan)")
        ax[0].set_title(
            f"joint 3 at {j3:g} deg: max tilt per move (back moves retrace the way out)", fontsize=9
        )
        ax[1].set_ylabel(f"shortest tf with max |phi| <= {bound_deg:g} deg [s]  (gap = none)")
        ax[1].set_title(f"joint 3 at {j3:g} deg: time per move", fontsize=9)
        for a, ticks in ((ax[0], (0.5, 1, 2, 5, 10, 20, 50)), (ax[1], (1, 2, 3, 5, 8, 12, 16))):
            a.set_yscale("log")
            a.set_yticks(ticks)
            a.yaxis.set_major_formatter(ScalarFormatter())
            a.yaxis.set_minor_formatter(NullFormatter())
        ax[0].legend(fontsize=6, ncol=2, loc="best")
        # summary: worst tilt, total time, infeasible count
        ax[2].plot(az, worst, "k-o", ms=3, lw=1.5, label="worst max tilt at 4 s [deg]")
        ax[2].plot(az, [s["mean_tilt_deg"] for s in summ], "k--", lw=1, label="mean [deg]")
        ax[2].set_ylabel("max |phi| at 4 s [deg] (moves with a plan)")
        a2 = ax[2].twinx()
        tot = np.array([s["total_time_s"] for s in summ], float)
        full = np.array([s["n_infeasible_time"] == 0 for s in summ])
        a2.plot(az, tot, "g:", lw=1.0)
        a2.plot(az, np.where(full, tot, np.nan), "g-s", ms=3.5, lw=1.8)
        a2.set_ylabel("total shortest time [s] (dotted: of the feasible moves only)", color="g")
        for s in summ:
            if s["n_infeasible_time"] and math.isfinite(s["total_time_s"]):
                a2.annotate(
                    str(s["n_infeasible_time"]),
                    (s["azimuth_deg"], s["total_time_s"]),
                    xytext=(0, 4),
                    textcoords="offset points",
                    fontsize=7,
                    color="r",
                    ha="center",
                )
        ax[2].legend(fontsize=7, loc="upper left")
        ax[2].set_title(
            f"summary (red: moves with no tf within {bound_deg:g} deg; "
            f"best = fewest, then shortest total)",
            fontsize=9,
        )
        # physics: the singular angle and the moves
        for a_, sg in zip(az, (r["singular_deg"] for r in rows), strict=True):
            ax[3].plot([a_] * len(sg), sg, "r.", ms=7)
        left = az.min() - 8
        for k, c in enumerate(cells0):
            x = left - 4.0 * k
            ax[3].annotate(
                "",
                (x, c["thetaf_deg"]),
                (x, c["theta0_deg"]),
                arrowprops={"arrowstyle": "->", "color": cmap(k % 10), "lw": 1.5},
            )
            bad = [
                r["azimuth_deg"]
                for r in rows
                if not math.isfinite(_nan(r["moves"][k].get("tmin_s")))
            ]
            y = 0.5 * (c["theta0_deg"] + c["thetaf_deg"]) + 3 * (k % 3 - 1)
            ax[3].plot(bad, [y] * len(bad), ls="", marker="x", color=cmap(k % 10), ms=5)
        ax[3].set_xlim(left - 4.0 * len(cells0), az.max() + 5)
        ax[3].set_ylim(-5, 185)
        ax[3].set_ylabel("joint 2 [deg]")
        ax[3].set_title(
            "singular angle of joint 2 (red), moves (arrows);\n"
            "x: the move has no tf within the bound",
            fontsize=9,
        )
        for a in ax:
            a.set_xlabel(
                "azimuth a [deg]  (a + 180 deg: the same axis, the tilt's sign flipped)", fontsize=8
            )
            a.axvline(0.0, color="b", ls="--", lw=1.2)
            a.axvline(best["azimuth_deg"], color="r", lw=1.2, alpha=0.7)
            a.text(
                0.0,
                1.0,
                " a = 0 (thesis)",
                color="b",
                fontsize=7,
                va="top",
                transform=a.get_xaxis_transform(),
            )
            a.text(
                best["azimuth_deg"],
                0.93,
                " best",
                color="r",
                fontsize=7,
                va="top",
                transform=a.get_xaxis_transform(),
            )
            a.grid(alpha=0.3)
    fig.suptitle(
        "fixed3, link 2: which azimuth a of the fixed tilt axis ((3.18), gamma = -a)? "
        f"sigmoid plans (eta = {ETA[0]}/{ETA[1]}) on the exact model, replayed",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=95)
    plt.close(fig)


def _print_table(j3, summ, best, zero, best_by) -> None:
    def f(x, w=6, p=2):
        return f"{x:{w}.{p}f}" if x is not None and math.isfinite(x) else f"{'-':>{w}}"

    print(f"\njoint 3 at {j3:g} deg: max tilt at {TF:g} s [deg], shortest times [s]")
    print("   az   sing  worst   mean  no-plan@4s  total  no-tf  rank  infeasible")
    for s in summ:
        sing = ",".join(f"{x:.1f}" for x in s["singular_deg"])
        print(
            f"{s['azimuth_deg']:5.0f} {sing:>6} {f(s['worst_tilt_deg'])} {f(s['mean_tilt_deg'])}"
            f" {s['n_infeasible_4s']:11d} {f(s['total_time_s'])} {s['n_infeasible_time']:6d}"
            f" {s['rank']:5d}  {' '.join(s['infeasible_moves'])}"
        )
    z = f"rank {zero['rank']} of {len(summ)}" if zero else "not computed"
    print(f"best: azimuth {best['azimuth_deg']:g} deg; azimuth 0 (the thesis): {z}")
    print(
        "every move feasible within the bound at azimuths "
        f"{best_by['azimuths_with_every_move_feasible']}; shortest total among them: "
        f"{best_by['min_total_time_all_moves_feasible']}; smallest worst tilt at {TF:g} s among "
        f"those planning every move: {best_by['min_worst_tilt_all_moves_planned_at_4s']}"
    )


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="coarse grid (joint 3 at 30 only)")
    parser.add_argument("--out", type=Path, default=Path("out/analysis"), help="output folder")
    parser.add_argument("--max-tilt", type=float, default=2.0, help="tilt bound [deg]")
    parser.add_argument(
        "--jobs", type=int, default=None, help="worker processes (default 2, or 1 on one core)"
    )
    parser.add_argument("--azimuths", help="comma-separated azimuths [deg] (replaces the grid)")
    parser.add_argument("--moves", help="comma-separated moves [deg], e.g. 0-60,30-60")
    parser.add_argument("--joint3", help="comma-separated joint-3 lock angles [deg]")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    t_start = time.perf_counter()
    if args.azimuths:
        azimuths = [float(x) for x in args.azimuths.split(",")]
    else:
        azimuths = [float(a) for a in range(-90, 91, 30 if args.quick else 5)]
    moves = _parse_moves(args.moves) if args.moves else (QUICK_MOVES if args.quick else MOVES)
    if args.joint3:
        joint3 = [float(x) for x in args.joint3.split(",")]
    else:
        joint3 = [30.0] if args.quick else [30.0, 0.0]
    jobs = args.jobs if args.jobs is not None else min(2, os.cpu_count() or 1)
    bound = math.radians(args.max_tilt)
    rows, jobs = run_study(joint3, azimuths, moves, bound, jobs=jobs)

    configs, result = {}, {}
    for j3 in joint3:
        rs = [r for r in rows if r["joint3_deg"] == j3]
        summ = summarise(rs)
        best = min(summ, key=lambda s: s["rank"])
        zero = next((s for s in summ if s["azimuth_deg"] == 0.0), None)
        configs[j3] = {"rows": rs, "summary": summ, "best": best}
        sym = None
        if -90.0 in azimuths and 90.0 in azimuths:  # one axis, the tilt's sign flipped
            m, p = (next(r for r in rs if r["azimuth_deg"] == x)["moves"] for x in (-90.0, 90.0))
            pairs = [
                (a["converged_tilt_deg"], c["converged_tilt_deg"])
                for a, c in zip(m, p, strict=True)
            ]
            diffs = [abs(x - y) for x, y in pairs if math.isfinite(x) and math.isfinite(y)]
            sym = {
                "max_tilt_difference_deg": max(diffs) if diffs else math.nan,
                "moves_compared": len(diffs),
                "same_reasons": [a["reason"] for a in m] == [c["reason"] for c in p],
                "phi_a_flips": all(
                    abs(a["phi_a_deg"] + c["phi_a_deg"]) < 1e-3
                    for a, c in zip(m, p, strict=True)
                    if a["reason"] == "ok" and c["reason"] == "ok"
                ),
            }
        sing_err = max(
            min(abs(s - r["singular_from_alpha_deg"]) for s in r["singular_deg"])
            if r["singular_deg"]
            else math.inf
            for r in rs
        )
        complete = [x for x in summ if x["n_infeasible_time"] == 0]
        complete4 = [x for x in summ if x["n_infeasible_4s"] == 0]
        best_by = {
            "rank": best["azimuth_deg"],
            "min_total_time_all_moves_feasible": min(complete, key=lambda x: x["total_time_s"])[
                "azimuth_deg"
            ]
            if complete
            else None,
            "min_worst_tilt_all_moves_planned_at_4s": min(
                complete4, key=lambda x: x["worst_tilt_deg"]
            )["azimuth_deg"]
            if complete4
            else None,
            "azimuths_with_every_move_feasible": [x["azimuth_deg"] for x in complete],
        }
        result[f"joint3_{j3:g}deg"] = {
            "best": best,
            "best_by": best_by,
            "azimuth0": zero,
            "summary": summ,
            "symmetry_minus90_vs_90": sym,
            "singular_vs_alpha_max_error_deg": sing_err,
            "physics": [{k: v for k, v in r.items() if k != "moves"} for r in rs],
            "cells": [{"azimuth_deg": r["azimuth_deg"], "moves": r["moves"]} for r in rs],
        }
        _print_table(j3, summ, best, zero, best_by)

    args.out.mkdir(parents=True, exist_ok=True)
    png = args.out / "azimuth-fixed-axis.png"
    _plot(png, configs, args.max_tilt)
    result.update(
        {
            "azimuths_deg": azimuths,
            "moves": {k: [move_name(m) for m in v] for k, v in moves.items()},
            "joint3_deg": joint3,
            "tf_s": TF,
            "eta": list(ETA),
            "max_tilt_bound_deg": args.max_tilt,
            "land_tol_deg": LAND_TOL_DEG,
            "strike_speed_rad_s": STRIKE_SPEED,
            "tf_grid_s": list(TF_GRID),
            "jobs": jobs,
            "png": str(png),
            "wall_time_s": time.perf_counter() - t_start,
        }
    )
    result = _json(result)
    js = args.out / "azimuth-fixed-axis.json"
    js.write_text(json.dumps(result, indent=1, allow_nan=False))
    result["json"] = str(js)
    print(f"wrote {png} and {js} in {result['wall_time_s']:.1f} s")
    return result


if __name__ == "__main__":
    main()
