"""Independent replays that certify a plan (DESIGN.md section 6: ``success`` means certified).

A planner solves its boundary value problem on its own fixed-step grid; a plan is reported
successful only after this replay, on the model it was planned for, with an integrator that
controls its own error (scipy's ``solve_ivp``, DOP853, rtol 1e-10, atol 1e-12), lands within
the plan's stated tolerance (default 0.01 deg and 0.01 deg/s) and stays inside the joints'
ranges.  On an exact subsystem the free joint's end stops act as on the arm: a link resting on
its stop and pressed into it stays there until its acceleration turns (located by brentq on the
held acceleration), and a link that reaches a stop is stopped there (its speed is reported as a
strike).

The replay uses the planning plant's acceleration (the model), never its integrator.  A one-link
plan on the pendulum or on a tabulated exact link under a fixed-axis sigmoid or sin^3 tilt is
replayed by the compiled Dormand-Prince 5(4) of :mod:`~pin_snake.planning.replay_kernel` on the
same tolerances, with the same stops (``method="auto"``; why it is still independent of the
planner: that module's docstring); ``method="scipy"`` keeps the DOP853 path for every plan.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import RangeError
from ..plants.stops import (
    PRESS_EPS,
    held_dynamics,
    release_pulled,
    stop_impulse,
    stop_push,
)
from . import replay_kernel

__all__ = [
    "LANDING_TOL",
    "METHODS",
    "PRESS_EPS",
    "STRIKE_SPEED",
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
#: Default landing tolerance of a plan: (angle [rad], velocity [rad/s]) = 0.01 deg, 0.01 deg/s.
LANDING_TOL = (math.radians(0.01), math.radians(0.01))
RTOL, ATOL = 1e-10, 1e-12
#: the one-link replay's methods: the compiled one where it covers the plan, the compiled one
#: only (an error where it does not), scipy's DOP853
METHODS = ("auto", "compiled", "scipy")


def check_tolerance(tol) -> tuple[float, float]:
    """Check a landing tolerance.

    Args:
        tol: (angle [rad], velocity [rad/s]).

    Returns:
        (angle [rad], velocity [rad/s]) as floats.

    Raises:
        RangeError: ``tol`` is not two numbers, or one of them is not finite and > 0.
    """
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
        method: the integrator, as the verdict names it ("DOP853" or "DP5(4), compiled").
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
    method: str = "DOP853"


def _scalar_tilt(traj, direction):
    """The tilt along the plant's tilt direction, as t -> (phi, dphi, ddphi) floats."""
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


def _one_link_stops(plant) -> tuple[float, float]:
    """(low, high) [rad] of a one-link plant's end stops, or (-inf, inf) without stops."""
    stops = getattr(plant, "stops", None)
    return (-math.inf, math.inf) if stops is None else tuple(stops[0])


class _Path:
    """The replay's samples: times [s] and rows (angles [rad], then rates [rad/s])."""

    def __init__(self, t0: float, y0):
        self.ts, self.ys = [t0], [list(y0)]

    def add(self, t: float, y) -> None:
        self.ts.append(t)
        self.ys.append(list(y))

    def extend(self, sol) -> None:
        """Append a solve_ivp solution's points after its first."""
        self.ts.extend(sol.t[1:].tolist())
        self.ys.extend(sol.y[:, 1:].T.tolist())


def _dop853(rhs, span, y, events=None):
    return solve_ivp(rhs, span, y, method="DOP853", rtol=RTOL, atol=ATOL, events=events or None)


def _released_single(rhs, pressed, t: float, th: float, tf: float, path: _Path):
    """Hold a link on its stop at ``th`` from t until it is pulled off, or until tf.

    The link is pressed into the stop (``pressed(t)`` >= 0).  Returns (t, theta, theta_dot, nfev,
    done), ``done`` when it is still held at tf.  The held force is scanned every 10 ms (at most
    tf / 400) and its turn located by brentq; a nudge of 1 us then leaves the stop (the event
    would fire at once on the stop itself).
    """
    step = min(1e-2, tf / 400.0)
    grid = np.linspace(t, tf, max(3, int(math.ceil((tf - t) / step)) + 1))
    vals = np.array([pressed(s) for s in grid])
    nfev = grid.size
    neg = np.flatnonzero(vals < 0.0)
    if neg.size == 0:
        path.add(tf, (th, 0.0))
        return tf, th, 0.0, nfev, True
    k = int(neg[0])
    t_rel = brentq(pressed, grid[k - 1], grid[k], xtol=1e-13) if k else t
    path.add(t_rel, (th, 0.0))
    sol = _dop853(rhs, (t_rel, min(tf, t_rel + 1e-6)), [th, 0.0])
    t, th, dth = float(sol.t[-1]), float(sol.y[0, -1]), float(sol.y[1, -1])
    path.add(t, (th, dth))
    return t, th, dth, nfev + sol.nfev, False


def _compiled_single(plant, traj, theta0, tf, target, dtheta0, method, t_wall):
    """The compiled replay (:mod:`~pin_snake.planning.replay_kernel`), or None: scipy's turn."""
    if not replay_kernel.covers(plant, traj, tf):
        if method == "compiled":
            raise RangeError(
                f"method = 'compiled' does not cover this plan ({type(traj).__name__} on "
                f"{getattr(plant, 'description', type(plant).__name__)}): use 'auto' or 'scipy'"
            )
        return None
    t, th, dth, ext, strike, nfev, status = replay_kernel.run(
        plant, traj, float(theta0), float(dtheta0), tf, RTOL, ATOL
    )
    if status != replay_kernel.OK:
        if method == "compiled":
            raise RangeError(f"the compiled replay stopped at t = {t[-1]:.6g} s (status {status})")
        return None
    path = _Path(0.0, (0.0, 0.0))
    path.ts, path.ys = t, np.column_stack((th, dth))
    rep = _replay(path, 1, target, strike, nfev, t_wall)
    rep.low, rep.high = ext[:1].copy(), ext[1:].copy()  # with the extrema between the samples
    rep.method = "DP5(4), compiled"
    return rep


def replay_single(
    plant, traj, theta0: float, tf: float, target: float, dtheta0: float = 0.0, method="auto"
):
    """Replay a one-free-link plan on ``plant`` with its end stops (``plant.stops``, if any).

    Args:
        plant: a one-link plant (``accel(th, dth, phi, dphi, ddphi)``, ``direction``).
        traj: the tilt trajectory (``evaluate(t)``).
        theta0: the initial joint reading [rad].
        tf: the trajectory's duration [s]; the replay runs over [0, tf].
        target: the target reading theta_f [rad].
        dtheta0: the initial joint rate [rad/s].
        method: one of :data:`METHODS`: "auto" (default) the compiled Dormand-Prince 5(4) where
            it covers the plan (:mod:`~pin_snake.planning.replay_kernel`), else scipy's DOP853;
            "compiled" that one or an error; "scipy" DOP853 always.

    Returns:
        A :class:`Replay` (its q, dq of shape (N, 1)).

    Raises:
        RangeError: an unknown ``method``, "compiled" on a plan it does not cover, the
            integrator failed, or the link chattered on its stop (1000 switches between held
            and free motion before tf).
    """
    t_wall = time.perf_counter()
    if method not in METHODS:
        raise RangeError(f"method = {method!r} must be one of {METHODS}")
    if method != "scipy":
        rep = _compiled_single(plant, traj, theta0, tf, target, dtheta0, method, t_wall)
        if rep is not None:
            return rep
    tilt = _scalar_tilt(traj, getattr(plant, "direction", None))
    acc = plant.accel
    lo, hi = _one_link_stops(plant)
    path = _Path(0.0, (float(theta0), float(dtheta0)))
    strike, nfev = 0.0, 0

    def rhs(t, y):
        return (y[1], acc(y[0], y[1], *tilt(t)))

    events = _reach_events(0, ((-1.0, lo), (1.0, hi)))
    t, th, dth = 0.0, float(theta0), float(dtheta0)
    for _ in range(1000):  # modes: free, held on a stop; each switch is an event
        if t >= tf - 1e-12:
            break
        side = -1.0 if th <= lo else (1.0 if th >= hi else 0.0)
        if side and dth * side >= 0.0:

            def pressed(s, side=side, th=th):
                return acc(th, 0.0, *tilt(s)) * side

            if pressed(t) >= 0.0:  # held: find where the link is pulled off the stop
                t, th, dth, n, done = _released_single(rhs, pressed, t, th, tf, path)
                nfev += n
                if done:
                    break
                continue
        sol = _dop853(rhs, (t, tf), [th, dth], events)
        nfev += sol.nfev
        path.extend(sol)
        t, th, dth = float(sol.t[-1]), float(sol.y[0, -1]), float(sol.y[1, -1])
        if sol.status == 1:  # reached a stop: stopped there
            strike = max(strike, abs(dth))
            th = lo if abs(th - lo) < abs(th - hi) else hi
            dth = 0.0
            path.add(t, (th, 0.0))
        elif sol.status != 0:
            raise RangeError(f"the replay's integrator failed: {sol.message}")
    _check_finished(t, tf)
    return _replay(path, 1, target, strike, nfev, t_wall)


def _check_finished(t: float, tf: float) -> None:
    if t < tf - 1e-9:
        raise RangeError(
            f"the replay switched between stop and free motion 1000 times and stopped at "
            f"t = {t:.6g} s of {tf:g} s (a link chattering on its stop)"
        )


def _replay(path: _Path, n_free: int, target, strike, nfev, t_wall, contacts=None) -> Replay:
    """The :class:`Replay` of the samples in ``path`` (rows: n_free angles, then rates)."""
    arr = np.array(path.ys)
    q, dq = arr[:, :n_free], arr[:, n_free:]
    return Replay(
        t=np.array(path.ts),
        q=q,
        dq=dq,
        error=q[-1] - np.asarray(target, float),
        velocity=dq[-1],
        strike=strike,
        low=q.min(axis=0),
        high=q.max(axis=0),
        nfev=int(nfev),
        seconds=time.perf_counter() - t_wall,
        contacts=[] if contacts is None else contacts,
    )


def _reach_events(k: int, sides):
    """Terminal solve_ivp events for joint k reaching each finite stop of ``sides``.

    ``sides`` is a sequence of (side, stop): -1 the low stop (approached downwards), +1 the
    high one.
    """
    events = []
    for side, stop in sides:
        if math.isfinite(stop):

            def ev(tt, yy, k=k, stop=stop):
                return yy[k] - stop

            ev.terminal, ev.direction = True, side
            events.append(ev)
    return events


class _TwoLinkReplay:
    """The state of a two-link replay.

    It holds the links' y = [q2, q3, d2, d3], which rest on their stops (``held``: joint index
    -> side, -1 low, +1 high), the contacts, strikes and right-hand-side evaluations.
    """

    def __init__(self, plant, traj, y):
        self.plant, self.traj = plant, traj
        stops = getattr(plant, "stops", None)
        self.lims = (
            [(-math.inf, math.inf)] * 2 if stops is None else [tuple(map(float, s)) for s in stops]
        )
        self.y = y
        self.t = 0.0
        self.held: dict[int, float] = {}
        self.contacts: list[dict] = []  # t, joint, stop [rad], kind (reach/hold/release), speed
        self.strike, self.nfev = 0.0, 0

    def tilt(self, t):
        p, dp, ddp = self.traj.evaluate(t)
        return (p[0], p[1], dp[0], dp[1], ddp[0], ddp[1])

    def pressed(self, t, y, held, k):
        return stop_push(self.plant, held, k, y, self.tilt(t))

    def consistent(self, t, y, held):
        return release_pulled(self.plant, held, y, self.tilt(t))

    def contact(self, joint: int, stop: float, kind: str, speed: float = 0.0) -> None:
        self.contacts.append(
            {"t": self.t, "joint": joint, "stop": stop, "kind": kind, "speed": speed}
        )

    def rhs_of(self, mode):
        plant, tilt = self.plant, self.tilt

        def rhs(tt, yy):
            a, _ = held_dynamics(plant, mode, *yy, *tilt(tt))
            return (0.0 if 0 in mode else yy[2], 0.0 if 1 in mode else yy[3], a[0], a[1])

        return rhs

    def start(self) -> None:
        """Hold the links that start on their stops, at rest or moving into them.

        A link moving into its stop is stopped with the same plastic impulse as later on, and
        counts as a strike.
        """
        y = self.y
        for k in (0, 1):
            for side, stop in ((-1.0, self.lims[k][0]), (1.0, self.lims[k][1])):
                if abs(y[k] - stop) < 1e-12 and y[2 + k] * side >= 0.0:
                    speed = abs(y[2 + k])
                    if speed > 0.0:  # arriving: the same plastic impulse as later on
                        self.strike = max(self.strike, speed)
                        if 1 - k not in self.held:
                            y[2], y[3] = stop_impulse(
                                self.plant, k, y[0], y[1], y[2], y[3], self.tilt(self.t)
                            )
                        self.contact(k, stop, "reach", speed)
                    y[k], y[2 + k] = stop, 0.0
                    self.held = {**self.held, k: side}
        self.held = self.consistent(self.t, y, self.held)
        for k in self.held:
            self.contact(k, y[k], "hold")

    def events(self, mode):
        """The mode's terminal events and what each means: (kind, joint, side)."""
        events, what = [], []
        for k in (0, 1):
            if k in mode:

                def ev(tt, yy, k=k, mode=mode):  # released once the stop would pull
                    return self.pressed(tt, yy, mode, k) + PRESS_EPS

                ev.terminal, ev.direction = True, -1.0
                events.append(ev)
                what.append(("release", k, 0.0))
                continue
            for side, stop in ((-1.0, self.lims[k][0]), (1.0, self.lims[k][1])):
                reach = _reach_events(k, ((side, stop),))
                events += reach
                what += [("reach", k, side)] * len(reach)
        return events, what

    def release(self, k: int, tf: float, path: _Path) -> None:
        """Link k pulled off its stop: free, after a nudge of 1 us past the event."""
        y = self.y
        del self.held[k]
        self.contact(k, y[k], "release")
        rest = self.consistent(self.t, y, self.held)  # the other's force changes with this one
        for j in sorted(set(self.held) - set(rest)):
            self.contact(j, y[j], "release")
        self.held = rest
        nudge = _dop853(self.rhs_of(dict(self.held)), (self.t, min(tf, self.t + 1e-6)), y)
        self.nfev += nudge.nfev
        self.t, y = float(nudge.t[-1]), [float(x) for x in nudge.y[:, -1]]
        lo, hi = self.lims[k]
        y[k] = min(max(y[k], lo), hi)
        self.y = y
        path.add(self.t, y)

    def reach(self, k: int, side: float, path: _Path) -> None:
        """Link k reached a stop: a plastic impulse stops it (and moves the other link)."""
        y = self.y
        stop = self.lims[k][0] if side < 0 else self.lims[k][1]
        speed = abs(y[2 + k])
        self.strike = max(self.strike, speed)
        if 1 - k not in self.held:
            y[2], y[3] = stop_impulse(self.plant, k, y[0], y[1], y[2], y[3], self.tilt(self.t))
        y[k], y[2 + k] = stop, 0.0
        self.contact(k, stop, "reach", speed)
        before = dict(self.held)
        self.held = self.consistent(self.t, y, {**self.held, k: side})  # the other may go now
        for j in sorted(set(before) - set(self.held)):
            self.contact(j, y[j], "release")
        if k in self.held:
            self.contact(k, stop, "hold")
        path.ys[-1] = list(y)  # the event's point, on the stop (not the integrator's hair past)


def replay_double(plant, traj, q0, dq0, tf: float, target):
    """Replay a two-free-link plan on ``plant`` with its end stops (``plant.stops``, if any).

    The plant gives ``mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy) -> ((m22, m23, m33),
    (r2, r3))`` with M ddq = r, and ``accel`` from it.  With ``plant.stops`` (the exact arm's end
    stops, one ``(low, high)`` per free joint) the links meet their stops as on the arm: a link that
    reaches a stop is stopped there by a plastic impulse (which also changes the other link's rate
    through M; its speed is a
    strike), and a link on its stop stays there while the stop must push to keep it (the
    constraint force lambda_k = M_ko a_o - r_k keeps its sign), the other link moving on the
    constrained dynamics.  Without stops (the double pendulum (3.22)) a path that leaves
    [0, 180] deg fails in :func:`verdict`.

    Args:
        plant: a two-link plant.
        traj: the tilt trajectory (``evaluate(t)``: (phi_x, phi_y) [rad] and derivatives).
        q0: the initial joint readings (theta2, theta3) [rad], shape (2,).
        dq0: the initial joint rates [rad/s], shape (2,).
        tf: the duration [s]; the replay runs over [0, tf].
        target: (theta2_f, theta3_f) [rad].

    Returns:
        A :class:`Replay` (q, dq of shape (N, 2)) with the contacts in time order.

    Raises:
        RangeError: the integrator failed, or the links chattered on their stops (1000 mode
            switches before tf).
    """
    t_wall = time.perf_counter()
    run = _TwoLinkReplay(plant, traj, [float(q0[0]), float(q0[1]), float(dq0[0]), float(dq0[1])])
    run.start()
    path = _Path(0.0, run.y)
    for _ in range(1000):  # modes: which links rest on their stops; each switch is an event
        if run.t >= tf - 1e-12:
            break
        mode = dict(run.held)
        events, what = run.events(mode)
        sol = _dop853(run.rhs_of(mode), (run.t, tf), run.y, events)
        run.nfev += sol.nfev
        if sol.status not in (0, 1):
            raise RangeError(f"the replay's integrator failed: {sol.message}")
        path.extend(sol)
        run.t, run.y = float(sol.t[-1]), [float(x) for x in sol.y[:, -1]]
        if sol.status == 0:
            break
        i = next(i for i, te in enumerate(sol.t_events) if te.size)
        kind, k, side = what[i]
        if kind == "release":
            run.release(k, tf, path)
        else:
            run.reach(k, side, path)
    _check_finished(run.t, tf)
    return _replay(path, 2, target, run.strike, run.nfev, t_wall, run.contacts)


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
    """Whether the replay lands within ``tol`` inside the joint range, and one line saying so.

    Args:
        rep: the replay.
        tol: the landing tolerance (angle [rad], velocity [rad/s]).
        joint_range: (low, high) [rad] the path must stay within.
        names: the free joints' names for the message (default "free joint 1", ...).

    Returns:
        (landed, message): ``landed`` is False on a strike faster than :data:`STRIKE_SPEED`, a
        path outside ``joint_range`` or a landing outside ``tol``; the message gives the
        landing error and the end-stop contacts (a strike names the joint, the stop, the time).
    """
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
            f"replay ({rep.method}, rtol {RTOL:g}) strikes an end stop at "
            f"{math.degrees(rep.strike):.3g} deg/s (more than "
            f"{math.degrees(STRIKE_SPEED):.3g} deg/s){where}"
        )
    err = float(np.max(np.abs(rep.error)))
    vel = float(np.max(np.abs(rep.velocity)))
    lo, hi = joint_range
    below = float(np.min(rep.low)) < lo - 1e-9
    above = float(np.max(rep.high)) > hi + 1e-9
    text = (
        f"replay ({rep.method}, rtol {RTOL:g}) lands {math.degrees(err):.3g} deg and "
        f"{math.degrees(vel):.3g} deg/s off (tolerance {math.degrees(a):.3g} deg, "
        f"{math.degrees(v):.3g} deg/s)"
    ) + _stop_text(rep, names)
    if below or above:
        ext = float(np.min(rep.low)) if below else float(np.max(rep.high))
        return False, text + f"; its path reaches {math.degrees(ext):.4g} deg, outside [0, 180]"
    return (err <= a and vel <= v), text
