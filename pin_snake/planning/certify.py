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
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import RangeError

__all__ = [
    "LANDING_TOL",
    "Replay",
    "check_tolerance",
    "held_dynamics",
    "release_pulled",
    "replay_double",
    "replay_single",
    "stop_impulse",
    "stop_push",
]

#: Speed [rad/s] above which a link reaching its end stop is a strike, not a landing.
STRIKE_SPEED = 0.01
#: Stop force [N m] below which a held link is let go (a stop never pulls; a zero force, as at
#: zero tilt, keeps the link resting there instead of releasing and re-catching it at once).
PRESS_EPS = 1e-9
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
        contacts: the end-stop contacts in time order, each a dict with ``t`` [s], ``joint``
            (index among the free joints), ``stop`` [rad], ``kind`` ("reach": arrived, at
            ``speed`` [rad/s]; "hold": rests pressed on it; "release": pulled off it).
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
    contacts: list = field(default_factory=list)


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


def held_dynamics(plant, held, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
    """Accelerations (a2, a3) of two free links with the links in ``held`` (indices 0, 1)
    resting on their stops, and the stop force lambda_k on each held link.

    With joint k held (a_k = 0) and the other, o, free: a_o = r_o / M_oo and
    lambda_k = M_ko a_o - r_k, from M ddq = r + lambda e_k (``plant.mass_bias``)."""
    if not held:
        return plant.accel(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy), {}
    (m22, m23, m33), (r2, r3) = plant.mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy)
    if len(held) == 2:
        return (0.0, 0.0), {0: -r2, 1: -r3}
    if 0 in held:  # joint 2 held, joint 3 free
        a3 = r3 / m33
        return (0.0, a3), {0: m23 * a3 - r2}
    a2 = r2 / m22
    return (a2, 0.0), {1: m23 * a2 - r3}


def stop_push(plant, held, k: int, y, tl) -> float:
    """The stop force on held link k, signed > 0 while the stop must push it into place (the
    link pressed into it); ``y`` = (q2, q3, d2, d3), ``tl`` the tilt row (px, py, dpx, ...)."""
    return -held[k] * held_dynamics(plant, held, *y, *tl)[1][k]


def release_pulled(plant, held, y, tl) -> dict:
    """``held`` with every link let go whose stop would have to pull (its force below
    -PRESS_EPS in the mode), the most pulled first, until the rest push."""
    held = dict(held)
    while held:
        force = {k: stop_push(plant, held, k, y, tl) for k in held}
        k = min(force, key=force.get)
        if force[k] >= -PRESS_EPS:
            break
        del held[k]
    return held


def stop_impulse(plant, k, q2, q3, d2, d3, tl) -> tuple[float, float]:
    """Rates (d2, d3) after a plastic impulse on link k stops it (the other link free):
    iota = -d_k / (M^-1)_kk, d_o += (M^-1)_ok iota."""
    (m22, m23, m33), _ = plant.mass_bias(q2, q3, d2, d3, *tl)
    # M^-1 = [[m33, -m23], [-m23, m22]] / det: (M^-1)_ok / (M^-1)_kk = -m23 / m_oo
    d = [d2, d3]
    m_oo = m33 if k == 0 else m22
    d[1 - k] += d[k] * m23 / m_oo
    d[k] = 0.0
    return d[0], d[1]


def replay_double(plant, traj, q0, dq0, tf: float, target):
    """Replay a two-free-link plan on ``plant`` (``mass_bias(q2, q3, d2, d3, px, py, dpx, dpy,
    ddpx, ddpy) -> ((m22, m23, m33), (r2, r3))`` with M ddq = r, and ``accel`` from it).

    With ``plant.stops`` (the exact arm's end stops, one ``(low, high)`` per free joint) the
    links meet their stops as on the arm: a link that reaches a stop is stopped there by a
    plastic impulse (which also changes the other link's rate through M; its speed is a
    strike), and a link on its stop stays there while the stop must push to keep it (the
    constraint force lambda_k = M_ko a_o - r_k keeps its sign), the other link moving on the
    constrained dynamics.  Without stops (the double pendulum (3.22)) a path that leaves
    [0, 180] deg fails in :func:`verdict`."""
    t_wall = time.perf_counter()
    stops = getattr(plant, "stops", None)
    lims = [(-math.inf, math.inf)] * 2 if stops is None else [tuple(map(float, s)) for s in stops]

    def tilt(t):
        p, dp, ddp = traj.evaluate(t)
        return (p[0], p[1], dp[0], dp[1], ddp[0], ddp[1])

    def parts(t, y, held):
        return held_dynamics(plant, held, *y, *tilt(t))

    def pressed(t, y, held, k):
        return stop_push(plant, held, k, y, tilt(t))

    def consistent(t, y, held):
        return release_pulled(plant, held, y, tilt(t))

    y = [float(q0[0]), float(q0[1]), float(dq0[0]), float(dq0[1])]
    t = 0.0
    held: dict[int, float] = {}  # joint index -> side (-1 low stop, +1 high stop)
    contacts: list[dict] = []  # t, joint (0 or 1), stop [rad], kind (reach/hold/release), speed
    strike, nfev = 0.0, 0
    for k in (0, 1):  # a link that starts on its stop, at rest or moving into it
        for side, stop in ((-1.0, lims[k][0]), (1.0, lims[k][1])):
            if abs(y[k] - stop) < 1e-12 and y[2 + k] * side >= 0.0:
                speed = abs(y[2 + k])
                if speed > 0.0:  # arriving: the same plastic impulse as later on
                    strike = max(strike, speed)
                    if 1 - k not in held:
                        y[2], y[3] = stop_impulse(plant, k, y[0], y[1], y[2], y[3], tilt(t))
                    contacts.append(
                        {"t": 0.0, "joint": k, "stop": stop, "kind": "reach", "speed": speed}
                    )
                y[k], y[2 + k] = stop, 0.0
                held = {**held, k: side}
    held = consistent(t, y, held)
    ts, ys = [0.0], [list(y)]
    for k in held:
        contacts.append({"t": 0.0, "joint": k, "stop": y[k], "kind": "hold", "speed": 0.0})

    def rhs_of(mode):
        def rhs(tt, yy):
            a, _ = parts(tt, yy, mode)
            return (0.0 if 0 in mode else yy[2], 0.0 if 1 in mode else yy[3], a[0], a[1])

        return rhs

    for _ in range(1000):  # modes: which links rest on their stops; each switch is an event
        if t >= tf - 1e-12:
            break
        mode = dict(held)
        rhs = rhs_of(mode)
        events, what = [], []
        for k in (0, 1):
            if k in mode:

                def ev(tt, yy, k=k, mode=mode):  # released once the stop would pull
                    return pressed(tt, yy, mode, k) + PRESS_EPS

                ev.terminal, ev.direction = True, -1.0
                events.append(ev)
                what.append(("release", k, 0.0))
                continue
            for side, stop in ((-1.0, lims[k][0]), (1.0, lims[k][1])):
                if math.isfinite(stop):

                    def ev(tt, yy, k=k, stop=stop):
                        return yy[k] - stop

                    ev.terminal, ev.direction = True, side
                    events.append(ev)
                    what.append(("reach", k, side))
        sol = solve_ivp(
            rhs, (t, tf), y, method="DOP853", rtol=RTOL, atol=ATOL, events=events or None
        )
        nfev += sol.nfev
        if sol.status not in (0, 1):
            raise RangeError(f"the replay's integrator failed: {sol.message}")
        ts.extend(sol.t[1:].tolist())
        ys.extend(sol.y[:, 1:].T.tolist())
        t, y = float(sol.t[-1]), [float(x) for x in sol.y[:, -1]]
        if sol.status == 0:
            break
        i = next(i for i, te in enumerate(sol.t_events) if te.size)
        kind, k, side = what[i]
        if kind == "release":  # pulled off the stop: free, after a nudge past the event
            del held[k]
            contacts.append({"t": t, "joint": k, "stop": y[k], "kind": "release", "speed": 0.0})
            rest = consistent(t, y, held)  # the other link's force changes with this one
            for j in sorted(set(held) - set(rest)):
                contacts.append({"t": t, "joint": j, "stop": y[j], "kind": "release", "speed": 0.0})
            held = rest
            nudge = solve_ivp(
                rhs_of(dict(held)),
                (t, min(tf, t + 1e-6)),
                y,
                method="DOP853",
                rtol=RTOL,
                atol=ATOL,
            )
            nfev += nudge.nfev
            t, y = float(nudge.t[-1]), [float(x) for x in nudge.y[:, -1]]
            lo, hi = lims[k]
            y[k] = min(max(y[k], lo), hi)
            ts.append(t)
            ys.append(list(y))
            continue
        # reached a stop: a plastic impulse on joint k stops it (and moves the other link)
        stop = lims[k][0] if side < 0 else lims[k][1]
        speed = abs(y[2 + k])
        strike = max(strike, speed)
        if 1 - k not in held:
            y[2], y[3] = stop_impulse(plant, k, y[0], y[1], y[2], y[3], tilt(t))
        y[k], y[2 + k] = stop, 0.0
        contacts.append({"t": t, "joint": k, "stop": stop, "kind": "reach", "speed": speed})
        before = dict(held)
        held = consistent(t, y, {**held, k: side})  # the other link may be let go now
        for j in sorted(set(before) - set(held)):
            contacts.append({"t": t, "joint": j, "stop": y[j], "kind": "release", "speed": 0.0})
        if k in held:
            contacts.append({"t": t, "joint": k, "stop": stop, "kind": "hold", "speed": 0.0})
        ys[-1] = list(y)  # the event's point, on the stop (not the integrator's hair past it)
    if t < tf - 1e-9:
        raise RangeError(
            f"the replay switched between stop and free motion 1000 times and stopped at "
            f"t = {t:.6g} s of {tf:g} s (a link chattering on its stop)"
        )
    arr = np.array(ys)
    q, dq = arr[:, :2], arr[:, 2:]
    return Replay(
        t=np.array(ts),
        q=q,
        dq=dq,
        error=q[-1] - np.asarray(target, float),
        velocity=dq[-1],
        strike=strike,
        low=q.min(axis=0),
        high=q.max(axis=0),
        nfev=int(nfev),
        seconds=time.perf_counter() - t_wall,
        contacts=contacts,
    )


def _stop_text(rep: Replay, names) -> str:
    """'; joint2 rests on its stop at 0 deg for 0.31 s from t = 0 s' for each hold."""
    out, since = [], {}
    for c in rep.contacts:
        k = c["joint"]
        if c["kind"] == "hold":
            since[k] = c
        elif c["kind"] == "release" and k in since:
            h = since.pop(k)
            out.append((k, h["stop"], h["t"], c["t"]))
    out += [(k, h["stop"], h["t"], float(rep.t[-1])) for k, h in since.items()]
    return "".join(
        f"; {names[k]} rests on its stop at {math.degrees(stop):.4g} deg for "
        f"{t1 - t0:.3g} s from t = {t0:.3g} s"
        for k, stop, t0, t1 in out
    )


def verdict(rep: Replay, tol, joint_range=(0.0, math.pi), names=None) -> tuple[bool, str]:
    """Whether the replay lands within ``tol`` inside the joint range, and one line saying so
    (with the end-stop contacts: a strike names the joint, the stop, the time and the speed)."""
    a, v = tol
    names = names or [f"free joint {k + 1}" for k in range(rep.q.shape[1])]
    if rep.strike > STRIKE_SPEED:
        hits = [c for c in rep.contacts if c["kind"] == "reach" and c["speed"] > STRIKE_SPEED]
        where = ""
        if hits:
            c = hits[0]
            where = (
                f": {names[c['joint']]} reaches its stop at {math.degrees(c['stop']):.4g} deg "
                f"at t = {c['t']:.4g} s"
            )
        return False, (
            f"replay (DOP853, rtol {RTOL:g}) strikes an end stop at "
            f"{math.degrees(rep.strike):.3g} deg/s (more than "
            f"{math.degrees(STRIKE_SPEED):.3g} deg/s){where}"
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
    ) + _stop_text(rep, names)
    if below or above:
        ext = float(np.min(rep.low)) if below else float(np.max(rep.high))
        return False, text + f"; its path reaches {math.degrees(ext):.4g} deg, outside [0, 180]"
    return (err <= a and vel <= v), text
