"""Independent replays that certify a plan (DESIGN.md section 6: ``success`` means certified).

A planner solves its boundary value problem on its own fixed-step grid; a plan is reported
successful only after this replay, on the model it was planned for, with an integrator that
controls its own error (scipy's ``solve_ivp``, DOP853, rtol 1e-10, atol 1e-12), lands within
the plan's stated tolerance (default 0.01 deg and 0.01 deg/s) and stays inside the joints'
ranges.  On an exact subsystem the free joint's end stops act as on the arm: a link resting on
its stop and pressed into it stays there until its acceleration turns (located by brentq on the
held acceleration), and a link that reaches a stop is stopped there (its speed is reported as a
strike).

The replay uses the planning plant's acceleration (the model), never its integrator.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import RangeError

__all__ = ["LANDING_TOL", "Replay", "check_tolerance", "replay_single", "replay_double"]

#: Speed [rad/s] above which a link reaching its end stop is a strike, not a landing.
STRIKE_SPEED = 0.01
#: Default landing tolerance of a plan: (angle [rad], velocity [rad/s]) = 0.01 deg, 0.01 deg/s.
LANDING_TOL = (math.radians(0.01), math.radians(0.01))
RTOL, ATOL = 1e-10, 1e-12


def check_tolerance(tol) -> tuple[float, float]:
    """``(angle [rad], velocity [rad/s])``, both finite and > 0, or raise RangeError."""
    try:
        a, v = (float(x) for x in tol)
    except (TypeError, ValueError) as exc:
        raise RangeError(f"landing_tol = {tol!r} must be (angle [rad], velocity [rad/s])") from exc
    for name, x in (("angle", a), ("velocity", v)):
        if not (x > 0 and math.isfinite(x)):
            raise RangeError(f"landing_tol {name} = {x!r} must be finite and > 0")
    return a, v


@dataclass
class Replay:
    """An independent replay: the free joints' motion and how the plan lands.

    Attributes:
        t: times [s]; q, dq: free-joint angles and rates there, shape (N, n_free).
        error: q(tf) - target [rad]; velocity: dq(tf) [rad/s].
        strike: largest speed [rad/s] at which a link reached an end stop (0 if none).
        low, high: the lowest and highest angle of each free joint along the replay [rad].
        nfev: right-hand-side evaluations; seconds: wall time.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    error: np.ndarray
    velocity: np.ndarray
    strike: float
    low: np.ndarray
    high: np.ndarray
    nfev: int
    seconds: float


def _scalar_tilt(traj, direction):
    """t -> (phi, dphi, ddphi) along the plant's tilt direction (floats)."""
    if direction is None:

        def f(t):
            p, dp, ddp = traj.evaluate(t)
            return float(p[0]), float(dp[0]), float(ddp[0])

        return f
    u = np.asarray(direction, float)

    def g(t):
        p, dp, ddp = traj.evaluate(t)
        return float(p @ u), float(dp @ u), float(ddp @ u)

    return g


def replay_single(plant, traj, theta0: float, tf: float, target: float, dtheta0: float = 0.0):
    """Replay a one-free-link plan on ``plant`` (``accel(th, dth, phi, dphi, ddphi)``), with the
    plant's end stops (``plant.stops``, if any)."""
    t_wall = time.perf_counter()
    tilt = _scalar_tilt(traj, getattr(plant, "u", None) if plant.n_tilt == 2 else None)
    acc = plant.accel
    lo, hi = getattr(plant, "stops", (-math.inf, math.inf))
    ts, qs, dqs = [0.0], [float(theta0)], [float(dtheta0)]
    strike = 0.0
    nfev = 0

    def rhs(t, y):
        return (y[1], acc(y[0], y[1], *tilt(t)))

    def hit_lo(t, y):
        return y[0] - lo

    def hit_hi(t, y):
        return y[0] - hi

    hit_lo.terminal = hit_hi.terminal = True
    hit_lo.direction, hit_hi.direction = -1.0, 1.0
    t, th, dth = 0.0, float(theta0), float(dtheta0)
    events = [e for e, s in ((hit_lo, lo), (hit_hi, hi)) if math.isfinite(s)]
    for _ in range(1000):  # modes: free, held on a stop; each switch is an event
        if t >= tf - 1e-12:
            break
        side = -1.0 if th <= lo else (1.0 if th >= hi else 0.0)
        if side and dth * side >= 0.0:

            def pressed(s, side=side, th=th):
                return acc(th, 0.0, *tilt(s)) * side

            if pressed(t) >= 0.0:  # held: find where the link is pulled off the stop
                # scanned every 10 ms (at most tf / 400), the turn then located by brentq
                step = min(1e-2, tf / 400.0)
                grid = np.linspace(t, tf, max(3, int(math.ceil((tf - t) / step)) + 1))
                vals = np.array([pressed(s) for s in grid])
                nfev += grid.size
                neg = np.flatnonzero(vals < 0.0)
                if neg.size == 0:
                    ts.append(tf)
                    qs.append(th)
                    dqs.append(0.0)
                    t, dth = tf, 0.0
                    break
                k = int(neg[0])
                t_rel = brentq(pressed, grid[k - 1], grid[k], xtol=1e-13) if k else t
                ts.append(t_rel)
                qs.append(th)
                dqs.append(0.0)
                t, dth = t_rel, 0.0
                # leave the stop: the event would fire at once on the stop itself
                sol = solve_ivp(
                    rhs, (t, min(tf, t + 1e-6)), [th, 0.0], method="DOP853", rtol=RTOL, atol=ATOL
                )
                nfev += sol.nfev
                t, th, dth = float(sol.t[-1]), float(sol.y[0, -1]), float(sol.y[1, -1])
                ts.append(t)
                qs.append(th)
                dqs.append(dth)
                continue
        sol = solve_ivp(
            rhs,
            (t, tf),
            [th, dth],
            method="DOP853",
            rtol=RTOL,
            atol=ATOL,
            events=events or None,
        )
        nfev += sol.nfev
        ts.extend(sol.t[1:].tolist())
        qs.extend(sol.y[0, 1:].tolist())
        dqs.extend(sol.y[1, 1:].tolist())
        t, th, dth = float(sol.t[-1]), float(sol.y[0, -1]), float(sol.y[1, -1])
        if sol.status == 1:  # reached a stop: stopped there
            strike = max(strike, abs(dth))
            th = lo if abs(th - lo) < abs(th - hi) else hi
            dth = 0.0
            ts.append(t)
            qs.append(th)
            dqs.append(0.0)
        elif sol.status != 0:
            raise RangeError(f"the replay's integrator failed: {sol.message}")
    if t < tf - 1e-9:
        raise RangeError(
            f"the replay switched between stop and free motion 1000 times and stopped at "
            f"t = {t:.6g} s of {tf:g} s (a link chattering on its stop)"
        )
    q = np.array(qs)[:, None]
    dq = np.array(dqs)[:, None]
    return Replay(
        t=np.array(ts),
        q=q,
        dq=dq,
        error=np.array([qs[-1] - target]),
        velocity=np.array([dqs[-1]]),
        strike=strike,
        low=q.min(axis=0),
        high=q.max(axis=0),
        nfev=nfev,
        seconds=time.perf_counter() - t_wall,
    )


def replay_double(plant, traj, q0, dq0, tf: float, target):
    """Replay a two-free-link plan on ``plant`` (``accel(q2, q3, d2, d3, px, py, dpx, dpy,
    ddpx, ddpy)``); no stops (the concurrent planner does not model them: a path that leaves
    the joint range fails)."""
    t_wall = time.perf_counter()
    acc = plant.accel

    def rhs(t, y):
        p, dp, ddp = traj.evaluate(t)
        a2, a3 = acc(y[0], y[1], y[2], y[3], p[0], p[1], dp[0], dp[1], ddp[0], ddp[1])
        return (y[2], y[3], a2, a3)

    y0 = [float(q0[0]), float(q0[1]), float(dq0[0]), float(dq0[1])]
    sol = solve_ivp(rhs, (0.0, tf), y0, method="DOP853", rtol=RTOL, atol=ATOL)
    if sol.status != 0:
        raise RangeError(f"the replay's integrator failed: {sol.message}")
    q, dq = sol.y[:2].T, sol.y[2:].T
    return Replay(
        t=sol.t,
        q=q,
        dq=dq,
        error=q[-1] - np.asarray(target, float),
        velocity=dq[-1],
        strike=0.0,
        low=q.min(axis=0),
        high=q.max(axis=0),
        nfev=int(sol.nfev),
        seconds=time.perf_counter() - t_wall,
    )


def verdict(rep: Replay, tol, joint_range=(0.0, math.pi)) -> tuple[bool, str]:
    """Whether the replay lands within ``tol`` inside the joint range, and one line saying so."""
    a, v = tol
    if rep.strike > STRIKE_SPEED:
        return False, (
            f"replay (DOP853, rtol {RTOL:g}) strikes an end stop at "
            f"{math.degrees(rep.strike):.3g} deg/s (more than "
            f"{math.degrees(STRIKE_SPEED):.3g} deg/s)"
        )
    err = float(np.max(np.abs(rep.error)))
    vel = float(np.max(np.abs(rep.velocity)))
    lo, hi = joint_range
    below = float(np.min(rep.low)) < lo - 1e-9
    above = float(np.max(rep.high)) > hi + 1e-9
    text = (
        f"replay (DOP853, rtol {RTOL:g}) lands {math.degrees(err):.3g} deg and "
        f"{math.degrees(vel):.3g} deg/s off (tolerance {math.degrees(a):.3g} deg, "
        f"{math.degrees(v):.3g} deg/s)"
    )
    if below or above:
        ext = float(np.min(rep.low)) if below else float(np.max(rep.high))
        return False, text + f"; its path reaches {math.degrees(ext):.4g} deg, outside [0, 180]"
    return (err <= a and vel <= v), text
