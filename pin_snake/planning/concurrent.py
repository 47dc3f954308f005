"""Concurrent multi-link deployment (4.2): two free links steered together by the table tilts.

phi_x and phi_y each follow three sigmoid segments of tf / 3 (4.9 with eta = 1/3, 2/3), with
peaks and troughs (phi_xa, phi_xb, phi_ya, phi_yb): four parameters for the eight boundary
conditions (4.15) on (theta2, theta3).  The boundary value problem is solved by shooting (RK4
on a grid aligned with the segments) and Broyden's method started from the linear model
theta_ddot = B(theta_bar(t)) (phi_x, phi_y) (3.34), B along the quintic guess path, which also
gives the initial guess.  The planning model is the modulated double pendulum (3.22) (tilts
combined by (4.17)-(4.18)) or the exact hexapod subsystem with two free joints.  The
small-angle assumption of 4.2.1 is checked a posteriori: the plan reports its largest tilt and
the largest difference between (4.17)-(4.18) and the exact tilt of the table.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..approximate import ModulatedDoublePendulum
from ..errors import RangeError
from ..model import Subsystem
from ..trajectory import PatchedSigmoidTilt, SigmoidTilt, TiltTrajectory
from .certify import (
    LANDING_TOL,
    PRESS_EPS,
    STRIKE_SPEED,
    check_tolerance,
    held_dynamics,
    release_pulled,
    replay_double,
    stop_impulse,
    stop_push,
    verdict,
)
from .plan import Plan, PlanningError, certified, check_eta, finish_plan, tilt_bound_message
from .plants import _DoublePendulumPlant, _ExactTwoLinkPlant
from .sigmoid import _broyden, _grid

__all__ = ["XYSigmoidTilt", "plan_concurrent"]


class XYSigmoidTilt(TiltTrajectory):
    """phi_x, phi_y as two three-segment sigmoids (4.9) of the same duration and etas; with
    ``start`` = ((phi, dphi, ddphi) of x, of y) each starts from a moving tilt through the
    quintic patch of 5.2.1 (:class:`~pin_snake.trajectory.PatchedSigmoidTilt`)."""

    def __init__(self, p, tf: float, eta1: float = 1 / 3, eta2: float = 2 / 3, start=None):
        p = [float(x) for x in p]
        self.params = p
        self.start = start
        if start is None:
            self.x = SigmoidTilt(p[0], p[1], tf, eta1, eta2)
            self.y = SigmoidTilt(p[2], p[3], tf, eta1, eta2)
        else:
            self.x = PatchedSigmoidTilt(start[0], p[0], p[1], tf, eta1, eta2)
            self.y = PatchedSigmoidTilt(start[1], p[2], p[3], tf, eta1, eta2)
        self.tf = self.x.tf

    @property
    def duration(self) -> float:
        return self.tf

    def evaluate(self, t):
        px, dpx, ddpx = self.x._scalar(t)
        py, dpy, ddpy = self.y._scalar(t)
        return np.array([px, py]), np.array([dpx, dpy]), np.array([ddpx, ddpy])

    def max_abs(self) -> float:
        """max over t of sqrt(phi_x^2 + phi_y^2) [rad], sampled finely."""
        t = np.linspace(0.0, self.tf, 601)
        bx, by = self.x.basis_array(t), self.y.basis_array(t)
        px = self.x.phi_a * bx[0] + self.x.phi_b * bx[3]
        py = self.y.phi_a * by[0] + self.y.phi_b * by[3]
        if self.start is not None:
            px = px + self.x.offset_array(t)[0]
            py = py + self.y.offset_array(t)[0]
        return float(np.max(np.hypot(px, py)))

    def max_abs_ddphi(self) -> float:
        """max over t of |(phi_x'', phi_y'')| [rad/s^2], sampled finely."""
        t = np.linspace(0.0, self.tf, 1201)
        return float(max(np.hypot(*self.evaluate(x)[2]) for x in t))


def _times(grid):
    times = np.empty(2 * len(grid) - 1)
    times[0::2] = grid
    times[1::2] = 0.5 * (grid[:-1] + grid[1:])
    return times


def _table(tf, grid, eta1=1 / 3, eta2=2 / 3):
    """Basis (a, a', a'', b, b', b'') of the sigmoid at grid points and midpoints."""
    return SigmoidTilt(1.0, 1.0, tf, eta1, eta2).basis_array(_times(grid)).T.tolist()


def _offsets(traj, grid):
    """(c_x, c_y, c_x', c_y', c_x'', c_y'') of a patched plan at grid points and midpoints."""
    t = _times(grid)
    ox, oy = traj.x.offset_array(t), traj.y.offset_array(t)
    return np.array([ox[0], oy[0], ox[1], oy[1], ox[2], oy[2]]).T.tolist()


def _shoot(plant, p, grid, table, q0, dq0=(0.0, 0.0), off=None):
    """RK4 of the two free links from (q0, dq0) under the tilts of parameters p (floats),
    plus the tilts ``off`` that do not depend on p (the patch from a moving tilt)."""
    xa, xb, ya, yb = (float(x) for x in p)
    tilt = [
        (
            xa * a + xb * b,
            ya * a + yb * b,
            xa * da + xb * db,
            ya * da + yb * db,
            xa * dda + xb * ddb,
            ya * dda + yb * ddb,
        )
        for a, da, dda, b, db, ddb in table
    ]
    if off is not None:
        tilt = [
            tuple(u + w for u, w in zip(row, o, strict=True))
            for row, o in zip(tilt, off, strict=True)
        ]
    if plant.stops is not None:
        return _shoot_stops(plant, tilt, grid, q0, dq0)
    acc = plant.accel
    q2, q3 = float(q0[0]), float(q0[1])
    d2, d3 = float(dq0[0]), float(dq0[1])
    out = [(q2, q3, d2, d3)]
    for i in range(1, len(grid)):
        h = grid[i] - grid[i - 1]
        hh = 0.5 * h
        f0, fm, f1 = tilt[2 * i - 2], tilt[2 * i - 1], tilt[2 * i]
        k1 = acc(q2, q3, d2, d3, *f0)
        v2 = (d2 + hh * k1[0], d3 + hh * k1[1])
        k2 = acc(q2 + hh * d2, q3 + hh * d3, v2[0], v2[1], *fm)
        v3 = (d2 + hh * k2[0], d3 + hh * k2[1])
        k3 = acc(q2 + hh * v2[0], q3 + hh * v2[1], v3[0], v3[1], *fm)
        v4 = (d2 + h * k3[0], d3 + h * k3[1])
        k4 = acc(q2 + h * v3[0], q3 + h * v3[1], v4[0], v4[1], *f1)
        h6 = h / 6.0
        q2 += h6 * (d2 + 2 * (v2[0] + v3[0]) + v4[0])
        q3 += h6 * (d3 + 2 * (v2[1] + v3[1]) + v4[1])
        d2 += h6 * (k1[0] + 2 * (k2[0] + k3[0]) + k4[0])
        d3 += h6 * (k1[1] + 2 * (k2[1] + k3[1]) + k4[1])
        out.append((q2, q3, d2, d3))
    arr = np.array(out)
    return arr[:, :2], arr[:, 2:]


def _interp(f0, fm, f1, s):
    """The tilt row at fraction s of a step, quadratic through its ends and midpoint."""
    w0 = 2.0 * (s - 0.5) * (s - 1.0)
    wm = -4.0 * s * (s - 1.0)
    w1 = 2.0 * s * (s - 0.5)
    return tuple(w0 * a + wm * b + w1 * c for a, b, c in zip(f0, fm, f1, strict=True))


def _rk4_held(plant, held, y, f0, fm, f1, h):
    """One RK4 step of the two links with the links in ``held`` resting on their stops."""

    def f(yy, ff):
        a, _ = held_dynamics(plant, held, *yy, *ff)
        return (0.0 if 0 in held else yy[2], 0.0 if 1 in held else yy[3], a[0], a[1])

    hh = 0.5 * h
    k1 = f(y, f0)
    k2 = f([x + hh * k for x, k in zip(y, k1, strict=True)], fm)
    k3 = f([x + hh * k for x, k in zip(y, k2, strict=True)], fm)
    k4 = f([x + h * k for x, k in zip(y, k3, strict=True)], f1)
    h6 = h / 6.0
    return [
        x + h6 * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(y, k1, k2, k3, k4, strict=True)
    ]


def _shoot_stops(plant, tilt, grid, q0, dq0):
    """:func:`_shoot` on an arm with end stops (``plant.stops``), as the arm moves: a link
    that reaches its stop is stopped by a plastic impulse (:func:`stop_impulse`), and a link on
    its stop stays there while the stop pushes it (:func:`held_dynamics`); the release is
    located inside its step by the stop force's linear interpolation and the rest of the step
    is free, the tilt interpolated quadratically from the table."""
    lims = [tuple(map(float, st)) for st in plant.stops]

    def pressed(held, y, f, k):
        return stop_push(plant, held, k, y, f)

    def settle(held, y, f):
        """Stop every free link at or past its stop (a plastic impulse); hold the ones pressed
        into it, and let go any held link whose stop would have to pull (as the replay)."""
        for k in (0, 1):
            if k in held:
                continue
            lo, hi = lims[k]
            side = -1.0 if y[k] <= lo else (1.0 if y[k] >= hi else 0.0)
            if not side:
                continue
            stop = lo if side < 0 else hi
            if y[2 + k] * side < 0.0:  # past the stop, already moving away: back on it
                y[k] = stop
                continue
            if 1 - k not in held:
                y[2], y[3] = stop_impulse(plant, k, *y, f)
            y[k], y[2 + k] = stop, 0.0
            held = {**held, k: side}
        return release_pulled(plant, held, y, f)

    y = [float(q0[0]), float(q0[1]), float(dq0[0]), float(dq0[1])]
    held = settle({}, y, tilt[0])
    out = [tuple(y)]
    for i in range(1, len(grid)):
        h = grid[i] - grid[i - 1]
        f0, fm, f1 = tilt[2 * i - 2], tilt[2 * i - 1], tilt[2 * i]
        y1 = _rk4_held(plant, held, y, f0, fm, f1, h)
        if held:
            turns = []
            for k in held:
                p0 = pressed(held, y, f0, k) + PRESS_EPS
                p1 = pressed(held, y1, f1, k) + PRESS_EPS
                if p1 < 0.0 or p0 < 0.0:
                    turns.append((0.0 if p0 <= 0.0 else p0 / (p0 - p1), k))
            if turns:
                s0, k = min(turns)
                if s0 > 0.0:
                    y = _rk4_held(
                        plant,
                        held,
                        y,
                        f0,
                        _interp(f0, fm, f1, 0.5 * s0),
                        _interp(f0, fm, f1, s0),
                        s0 * h,
                    )
                held = {j: side for j, side in held.items() if j != k}
                g0 = _interp(f0, fm, f1, s0)
                y1 = _rk4_held(
                    plant, held, y, g0, _interp(f0, fm, f1, 0.5 * (1.0 + s0)), f1, (1.0 - s0) * h
                )
        y = y1
        held = settle(held, y, f1)
        out.append(tuple(y))
    arr = np.array(out)
    return arr[:, :2], arr[:, 2:]


def _linear(dp, traj_of, q0, qf, tf, dq0=(0.0, 0.0)):
    """Initial guess and Jacobian from theta_ddot = B(theta_bar) (phi_x, phi_y) (3.34).

    With an initial velocity and a patched start, the fixed part of the tilt (the patch to
    rest) and the drift dq0 t move to the right-hand side."""
    t = np.linspace(0.0, tf, 121)
    mu = t / tf
    s = 10 * mu**3 - 15 * mu**4 + 6 * mu**5
    path = np.asarray(q0)[None, :] + s[:, None] * (np.asarray(qf) - np.asarray(q0))[None, :]
    unit = traj_of([1.0, 1.0, 1.0, 1.0])
    fixed = None
    if getattr(unit, "start", None) is not None:
        fixed = np.array([unit.x.offset_array(t)[0], unit.y.offset_array(t)[0]])  # 2 x n
    bx = unit.x.basis_array(t)
    a, b = bx[0], bx[3]
    cols = [(a, 0), (b, 0), (a, 1), (b, 1)]  # d phi / d p_k: (basis, which axis)
    dt = t[1] - t[0]
    wts = np.full(t.size, dt)
    wts[0] = wts[-1] = dt / 2
    jac = np.zeros((4, 4))  # rows: theta(tf) - theta0 (2), theta_dot(tf) (2); trapezoid rule
    for i, ti in enumerate(t):
        bm = dp.input_matrix(path[i])  # 2 x 2: d theta_ddot / d (phi_x, phi_y)
        for k, (basis, ax) in enumerate(cols):
            g = bm[:, ax] * basis[i] * wts[i]
            jac[:2, k] += g * (tf - ti)
            jac[2:, k] += g
    dq0 = np.asarray(dq0, float)
    rhs = np.r_[np.asarray(qf) - np.asarray(q0) - dq0 * tf, -dq0]
    if fixed is not None:
        for i, ti in enumerate(t):
            g = dp.input_matrix(path[i]) @ fixed[:, i] * wts[i]
            rhs[:2] -= g * (tf - ti)
            rhs[2:] -= g
    try:
        x = np.linalg.solve(jac, rhs)
    except np.linalg.LinAlgError:
        x = np.full(4, math.radians(0.3))
    return x, jac


def plan_concurrent(
    model,
    q0,
    qf,
    tf: float,
    *,
    max_tilt: float | None = None,
    n_steps: int | None = None,
    tol: float = 1e-8,
    strict: bool = False,
    x0=None,
    dq0=None,
    start=None,
    eta=(1 / 3, 2 / 3),
    friction: float = 0.0,
    continuation: bool = True,
    landing_tol=LANDING_TOL,
    _certify: bool = True,
    _refine: int = 0,
) -> Plan:
    """Concurrent plan (4.2.1) taking (theta2, theta3) from ``q0`` to ``qf`` at rest in tf.

    Args:
        model: a ``ModulatedDoublePendulum`` or a hexapod ``Subsystem`` with two free joints.
        q0, qf: joint readings (theta2, theta3) [rad], each in [0, pi].
        tf: duration [s]; the segments switch at eta[0] tf and eta[1] tf.
        max_tilt, n_steps, tol, strict, x0: as :func:`pin_snake.planning.plan_sigmoid`.
        dq0: initial velocities [rad/s] (default rest): a replan from a measured state (5.2).
        start: the tilt's state at t = 0, ((phi_x, phi_x', phi_x''), (phi_y, ...)) [rad,
            rad/s, rad/s^2]: the first segments then start with the quintic patch of 5.2.1
            from it (default: from rest at 0, (4.9)).
        friction: viscous friction b_v at both free joints in the planning model [N m s].
        continuation: if the direct solve does not converge (and no ``x0`` is given), solve
            from a start a quarter (then half) of the way to the target, where the linear
            guess is good, and carry that solution back to the true start in 8 steps, each
            seeding the next.  This finds the plans of moves that start next to the singular
            set (3.41), such as Fig. 4-9's from the fold.
        landing_tol: (angle [rad], velocity [rad/s]) within which both links must land in the
            independent replay (:mod:`pin_snake.planning.certify`; default 0.01 deg, 0.01
            deg/s); a miss solves again on a 4x and a 16x finer grid, then fails (status 3).

    ``success`` means certified: converged, inside the joint ranges and every tilt bound (the
    tilt joints' limits, ``max_tilt``), and landed in the replay.
    """
    if continuation and x0 is None:
        t_all = time.perf_counter()
        kw = dict(
            max_tilt=max_tilt,
            n_steps=n_steps,
            tol=tol,
            landing_tol=landing_tol,
            dq0=dq0,
            start=start,
            eta=eta,
            friction=friction,
        )
        direct = plan_concurrent(model, q0, qf, tf, continuation=False, **kw)
        if direct.status != 1:
            if strict and not direct.success:
                raise PlanningError(direct.message)
            return direct
        keys = ("phi_xa", "phi_xb", "phi_ya", "phi_yb")
        a0, b0 = np.asarray(q0, float), np.asarray(qf, float)
        for frac in (0.25, 0.5):
            qs = a0 + frac * (b0 - a0)
            p = plan_concurrent(model, qs, qf, tf, continuation=False, _certify=False, **kw)
            for s in np.linspace(0.0, 1.0, 9)[1:]:
                if p.status == 1:
                    break
                x = [p.params[k] for k in keys]
                last = s == 1.0  # the true start: certified
                p = plan_concurrent(
                    model,
                    qs + s * (a0 - qs),
                    qf,
                    tf,
                    continuation=False,
                    x0=x,
                    _certify=last,
                    **kw,
                )
            if p.status != 1:
                p.params["continuation_from"] = frac
                p.message += f" (by continuation from {frac:g} of the way)"
                p.solve_time = time.perf_counter() - t_all
                if strict and not p.success:
                    raise PlanningError(p.message)
                return p
        if strict:
            raise PlanningError(direct.message)
        return direct
    t_start = time.perf_counter()
    if not (friction >= 0 and math.isfinite(friction)):
        raise RangeError(f"friction = {friction!r} N m s must be >= 0")
    q0 = np.asarray(q0, float)
    qf = np.asarray(qf, float)
    for name, v in (("q0", q0), ("qf", qf)):
        if v.shape != (2,):
            raise RangeError(f"{name} must have two angles (theta2, theta3), got shape {v.shape}")
        for x in v:
            if not 0.0 <= x <= math.pi:
                raise RangeError(
                    f"{name} angle {x!r} rad ({math.degrees(x):.4g} deg) is outside [0, pi]"
                )
    if isinstance(model, ModulatedDoublePendulum):
        plant, dp, sub = _DoublePendulumPlant(model, friction), model, None
    elif isinstance(model, Subsystem):
        plant = _ExactTwoLinkPlant(model, friction)
        dp, sub = model.double_pendulum(), model
    else:
        raise RangeError(
            "plan_concurrent takes a ModulatedDoublePendulum or a Subsystem, got "
            f"{type(model).__name__}"
        )
    e1, e2 = check_eta(eta)
    probe = SigmoidTilt(0.0, 0.0, tf, e1, e2)
    if max_tilt is not None and not max_tilt > 0:
        raise RangeError(f"max_tilt = {max_tilt!r} rad must be > 0")
    dq0 = np.zeros(2) if dq0 is None else np.asarray(dq0, float)
    if dq0.shape != (2,) or not np.all(np.isfinite(dq0)):
        raise RangeError(f"dq0 must be two finite velocities [rad/s], got {dq0!r}")
    if start is not None:
        start = tuple(tuple(float(v) for v in ax) for ax in start)
        if len(start) != 2 or any(len(ax) != 3 for ax in start):
            raise RangeError("start must be ((phi_x, dphi_x, ddphi_x), (phi_y, dphi_y, ddphi_y))")

    def traj_of(p):
        return XYSigmoidTilt(p, probe.tf, e1, e2, start=start)

    n = int(n_steps or plant.default_steps)
    grid = _grid([0.0, e1 * probe.tf, e2 * probe.tf, probe.tf], n)
    scale = np.array([1.0, 1.0, 1.0 / max(1.0, probe.tf), 1.0 / max(1.0, probe.tf)])
    count = [0]
    last = {}
    table = _table(probe.tf, grid, e1, e2)
    off = None if start is None else _offsets(traj_of([0.0] * 4), grid)

    def residual(p):
        count[0] += 1
        qs, dqs = _shoot(plant, p, grid, table, q0, dq0, off)
        last.update(p=np.array(p, float), qs=qs, dqs=dqs)
        return np.r_[qs[-1] - qf, dqs[-1]] / scale

    jac = None
    if x0 is None:
        x0, jac = _linear(dp, traj_of, q0, qf, probe.tf, dq0)
    x, msg = _broyden(
        residual,
        np.asarray(x0, float),
        None if jac is None else jac / scale[:, None],
        tol / scale.max(),
        20,
    )
    if x is None:
        from scipy.optimize import root

        sol = root(residual, x0, method="hybr", options={"xtol": 1e-12})
        x, msg = sol.x, " ".join(sol.message.split())
    if "p" in last and np.array_equal(last["p"], x):
        qs, dqs = last["qs"], last["dqs"]
    else:
        count[0] += 1
        qs, dqs = _shoot(plant, x, grid, table, q0, dq0, off)
    res = np.r_[qs[-1] - qf, dqs[-1]]
    traj = traj_of(x)
    ok = bool(np.all(np.isfinite(res))) and np.max(np.abs(res)) < tol
    status, message = 0, f"converged: max residual {np.max(np.abs(res)):.2e}"
    if not ok:
        status, message = 1, f"did not converge ({msg}): max residual {np.max(np.abs(res)):.3e}"
    elif plant.stops is None and (qs.min() < -1e-9 or qs.max() > math.pi + 1e-9):
        k = int(np.argmax(np.maximum(-qs.min(axis=0), qs.max(axis=0) - math.pi)))
        ext = qs[:, k].min() if qs[:, k].min() < 0 else qs[:, k].max()
        status, message = (
            2,
            (
                f"the planned path leaves the joint range [0, 180] deg: joint "
                f"{k + 2} reaches {math.degrees(ext):.4g} deg (the arm's end stop "
                "would change the motion)"
            ),
        )
    else:
        limit = None
        if sub is not None:
            limit = sub.tilt_limit
        broken = tilt_bound_message(traj, max_tilt, limit)
        if broken is not None:
            status, message = broken
    landing_tol = check_tolerance(landing_tol)
    rep, replay_time = None, 0.0
    if status == 0 and not _certify:  # an internal seed: converged, never a success
        status, message = 4, message + "; not certified (no replay)"
    elif status == 0:
        rep = replay_double(plant, traj, q0, dq0, probe.tf, qf)
        replay_time = rep.seconds
        names = list(sub.free_joints) if sub is not None else ["joint 2", "joint 3"]
        ok, text = verdict(rep, landing_tol, names=names)
        if ok:
            message += f" on {n} RK4 steps; certified: {text}"
        elif _refine < 2 and rep.strike <= STRIKE_SPEED:  # a coarse grid; a strike stays
            finer = plan_concurrent(
                model,
                q0,
                qf,
                tf,
                max_tilt=max_tilt,
                n_steps=4 * n,
                tol=tol,
                strict=strict,
                x0=x,
                dq0=dq0,
                start=start,
                eta=eta,
                friction=friction,
                continuation=False,
                landing_tol=landing_tol,
                _refine=_refine + 1,
            )
            finer.replay_time += replay_time
            return finer
        else:
            status, message = 3, f"converged on {n} RK4 steps, but its {text}"
    small_err = 0.0
    if sub is not None:
        for t in np.linspace(0.0, probe.tf, 41):
            phi_xy = traj.phi(t)
            qq = np.r_[phi_xy, qf]
            ph, ga = sub.tilt_state(qq)
            ps_, gs_ = math.hypot(*phi_xy), math.atan2(phi_xy[1], phi_xy[0])
            ux = np.array([ph * math.cos(ga), ph * math.sin(ga)])
            us = np.array([ps_ * math.cos(gs_), ps_ * math.sin(gs_)])
            small_err = max(small_err, float(np.abs(ux - us).max()))
    params = {
        "phi_xa": float(x[0]),
        "phi_xb": float(x[1]),
        "phi_ya": float(x[2]),
        "phi_yb": float(x[3]),
        "tf": probe.tf,
        "theta2_0": float(q0[0]),
        "theta3_0": float(q0[1]),
        "theta2_f": float(qf[0]),
        "theta3_f": float(qf[1]),
        "small_angle_error": small_err,
        "eta1": e1,
        "eta2": e2,
        "dtheta2_0": float(dq0[0]),
        "dtheta3_0": float(dq0[1]),
        "patched": start is not None,
        "friction": float(friction),
    }
    plan = finish_plan(
        strict=False,
        t_start=t_start,
        trajectory=traj,
        params=params,
        status=status,
        message=message,
        residual=res,
        iterations=count[0],
        t=grid,
        theta=qs,
        dtheta=dqs,
        model=plant.describe,
    )
    return certified(plan, rep, landing_tol, replay_time, strict)
