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
from typing import NamedTuple

import numpy as np

from .._checks import angle
from ..approximate import small_angle_tilt
from ..errors import RangeError
from ..plants import plant_of
from ..trajectory import PatchedSigmoidTilt, SigmoidTilt, TiltTrajectory
from .certify import LANDING_TOL, STRIKE_SPEED, check_tolerance, replay_double, verdict
from .plan import Outcome, Plan, PlanningError, check_eta, conclude, tilt_bound_message
from .sigmoid import _grid, solve_shooting

__all__ = ["XYSigmoidTilt", "plan_concurrent"]


class XYSigmoidTilt(TiltTrajectory):
    """The table tilts phi_x, phi_y as two three-segment sigmoids (4.9) of one duration and etas.

    With ``start`` each starts from a moving tilt through the quintic patch of 5.2.1
    (:class:`~pin_snake.trajectory.PatchedSigmoidTilt`).

    Args:
        p: the peaks and troughs (phi_xa, phi_xb, phi_ya, phi_yb) [rad].
        tf: duration [s].
        eta1: end of the first segment as a fraction of tf.
        eta2: end of the second segment as a fraction of tf (eta1 < eta2 < 1).
        start: ((phi, dphi, ddphi) of x, of y) [rad, rad/s, rad/s^2] at t = 0, or None to
            start from rest at 0.
    """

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
        """Duration tf [s]."""
        return self.tf

    def evaluate(self, t):
        """Tilt, rate and acceleration at t.

        Args:
            t: time [s].

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (2,) = (x, y).
        """
        px, dpx, ddpx = self.x._scalar(t)
        py, dpy, ddpy = self.y._scalar(t)
        return np.array([px, py]), np.array([dpx, dpy]), np.array([ddpx, ddpy])

    def max_abs(self) -> float:
        """Largest tilt magnitude, max over t of sqrt(phi_x^2 + phi_y^2) [rad], at 601 samples."""
        t = np.linspace(0.0, self.tf, 601)
        bx, by = self.x.basis_array(t), self.y.basis_array(t)
        px = self.x.phi_a * bx[0] + self.x.phi_b * bx[3]
        py = self.y.phi_a * by[0] + self.y.phi_b * by[3]
        if self.start is not None:
            px = px + self.x.offset_array(t)[0]
            py = py + self.y.offset_array(t)[0]
        return float(np.max(np.hypot(px, py)))

    def max_abs_ddphi(self) -> float:
        """Largest tilt acceleration, max over t of |(phi_x'', phi_y'')| [rad/s^2], 1201 samples."""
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
    """Shoot the two free links on ``plant`` from (q0, dq0) under the tilts of parameters p.

    The tilts ``off`` that do not depend on p (the patch from a moving tilt) are added.

    Returns:
        (q, dq), each of shape (N, 2) over ``grid``.
    """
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
    return plant.shoot(tilt, grid, q0, dq0)


def _linear(dp, traj_of, q0, qf, tf, dq0=(0.0, 0.0)):
    """Initial guess and Jacobian from theta_ddot = B(theta_bar) (phi_x, phi_y) (3.34).

    With an initial velocity and a patched start, the fixed part of the tilt (the patch to
    rest) and the drift dq0 t move to the right-hand side.
    """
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


class _Move(NamedTuple):
    """A checked concurrent move of (theta2, theta3).

    From q0 [rad] at rates dq0 [rad/s] to qf [rad] at rest; the tilt's start ((phi, phi',
    phi'') of x, of y) or None.
    """

    q0: np.ndarray
    qf: np.ndarray
    dq0: np.ndarray
    start: tuple | None


def _check_move(q0, qf, dq0, start, max_tilt) -> _Move:
    """The move's arrays, or RangeError naming the bad value."""
    q0 = np.asarray(q0, float)
    qf = np.asarray(qf, float)
    for name, v in (("q0", q0), ("qf", qf)):
        if v.shape != (2,):
            raise RangeError(f"{name} must have two angles (theta2, theta3), got shape {v.shape}")
        for i, x in enumerate(v):
            angle(f"{name}[{i}]", float(x))
    if max_tilt is not None and not max_tilt > 0:
        raise RangeError(f"max_tilt = {max_tilt!r} rad must be > 0")
    dq0 = np.zeros(2) if dq0 is None else np.asarray(dq0, float)
    if dq0.shape != (2,) or not np.all(np.isfinite(dq0)):
        raise RangeError(f"dq0 must be two finite velocities [rad/s], got {dq0!r}")
    if start is not None:
        start = tuple(tuple(float(v) for v in ax) for ax in start)
        if len(start) != 2 or any(len(ax) != 3 for ax in start):
            raise RangeError("start must be ((phi_x, dphi_x, ddphi_x), (phi_y, dphi_y, ddphi_y))")
    return _Move(q0, qf, dq0, start)


def _shooting_solve(plant, move: _Move, traj_of, grid, table, off, tol, x0):
    """Broyden from the linear model (3.34) (or from x0), then MINPACK's hybrid method.

    Returns (x, q, dq over the grid, solver message, shooting integrations).
    """
    q0, qf, dq0 = move.q0, move.qf, move.dq0
    tf = grid[-1]
    scale = np.array([1.0, 1.0, 1.0 / max(1.0, tf), 1.0 / max(1.0, tf)])
    count = [0]
    last = {}

    def residual(p):
        count[0] += 1
        qs, dqs = _shoot(plant, p, grid, table, q0, dq0, off)
        last.update(p=np.array(p, float), qs=qs, dqs=dqs)
        return np.r_[qs[-1] - qf, dqs[-1]] / scale

    jac = None
    if x0 is None:
        x0, jac = _linear(plant.approximation, traj_of, q0, qf, tf, dq0)
    x, msg = solve_shooting(residual, x0, jac, scale, tol, 20)
    if "p" in last and np.array_equal(last["p"], x):
        qs, dqs = last["qs"], last["dqs"]
    else:
        count[0] += 1
        qs, dqs = _shoot(plant, x, grid, table, q0, dq0, off)
    return x, qs, dqs, msg, count[0]


def _grid_status(plant, qs, res, msg, traj, tol, max_tilt):
    """The (status, message) of a solve on its grid: 1 not converged, 2 a bound broken, else 0.

    The bounds are the joint range of a model without stops and the tilt bounds.
    """
    ok = bool(np.all(np.isfinite(res))) and np.max(np.abs(res)) < tol
    if not ok:
        return 1, f"did not converge ({msg}): max residual {np.max(np.abs(res)):.3e}"
    if plant.stops is None and (qs.min() < -1e-9 or qs.max() > math.pi + 1e-9):
        k = int(np.argmax(np.maximum(-qs.min(axis=0), qs.max(axis=0) - math.pi)))
        ext = qs[:, k].min() if qs[:, k].min() < 0 else qs[:, k].max()
        return 2, (
            f"the planned path leaves the joint range [0, 180] deg: joint "
            f"{k + 2} reaches {math.degrees(ext):.4g} deg (the arm's end stop "
            "would change the motion)"
        )
    broken = tilt_bound_message(traj, max_tilt, plant.tilt_limit)
    if broken is not None:
        return broken
    return 0, f"converged: max residual {np.max(np.abs(res)):.2e}"


def _family(tf: float, eta, start):
    """The checked duration and etas, and the plan's tilt as a function of its parameters.

    Returns (tf [s], eta1, eta2, traj_of), traj_of(p) the :class:`XYSigmoidTilt` of
    parameters p (from ``start``).
    """
    e1, e2 = check_eta(eta)
    tf = SigmoidTilt(0.0, 0.0, tf, e1, e2).tf  # validates tf

    def traj_of(p):
        return XYSigmoidTilt(p, tf, e1, e2, start=start)

    return tf, e1, e2, traj_of


def _shooting_grid(tf: float, e1: float, e2: float, n: int, start, traj_of):
    """The shooting grid [s] of about n RK4 steps aligned with the segments.

    Returns (grid, the sigmoid basis on it, the patch's tilts or None from rest).
    """
    grid = _grid([0.0, e1 * tf, e2 * tf, tf], n)
    table = _table(tf, grid, e1, e2)
    off = None if start is None else _offsets(traj_of([0.0] * 4), grid)
    return grid, table, off


def _certificate(plant, traj, move: _Move, tf: float, found, landing_tol, certify, may_refine):
    """The independent replay of a converged plan.

    Returns (status, message, replay or None, whether to solve again on a finer grid).
    ``found`` = (status, message, RK4 steps) on the grid; ``certify`` False for an internal
    seed; ``may_refine`` False after two refinements.
    """
    status, message, n = found
    if status != 0:
        return status, message, None, False
    if not certify:  # an internal seed: converged, never a success
        return 4, message + "; not certified (no replay)", None, False
    rep = replay_double(plant, traj, move.q0, move.dq0, tf, move.qf)
    ok, text = verdict(rep, landing_tol, names=list(plant.joints))
    if ok:
        return 0, message + f" on {n} RK4 steps; certified: {text}", rep, False
    if may_refine and rep.strike <= STRIKE_SPEED:  # a coarse grid; a strike stays
        return status, message, rep, True
    return 3, f"converged on {n} RK4 steps, but its {text}", rep, False


def _small_angle_error(plant, traj, qf, tf: float) -> float:
    """Largest difference [rad] between (4.17)-(4.18) and the exact tilt of the table.

    Both as (phi cos gamma, phi sin gamma), along the plan with the links at qf; 0 on (3.22).
    """
    sub = plant.subsystem
    small_err = 0.0
    if sub is None:
        return small_err
    for t in np.linspace(0.0, tf, 41):
        phi_xy = traj.phi(t)
        qq = np.r_[phi_xy, qf]
        ph, ga = sub.tilt_state(qq)
        ps_, gs_ = small_angle_tilt(*phi_xy)
        ux = np.array([ph * math.cos(ga), ph * math.sin(ga)])
        us = np.array([ps_ * math.cos(gs_), ps_ * math.sin(gs_)])
        small_err = max(small_err, float(np.abs(ux - us).max()))
    return small_err


def _params(plant, x, move: _Move, traj, tf: float, e1: float, e2: float) -> dict:
    """The concurrent plan's parameters (radians, seconds), with its small-angle error."""
    q0, qf, dq0 = move.q0, move.qf, move.dq0
    small_err = _small_angle_error(plant, traj, qf, tf)
    return {
        "phi_xa": float(x[0]),
        "phi_xb": float(x[1]),
        "phi_ya": float(x[2]),
        "phi_yb": float(x[3]),
        "tf": tf,
        "theta2_0": float(q0[0]),
        "theta3_0": float(q0[1]),
        "theta2_f": float(qf[0]),
        "theta3_f": float(qf[1]),
        "small_angle_error": small_err,
        "eta1": e1,
        "eta2": e2,
        "dtheta2_0": float(dq0[0]),
        "dtheta3_0": float(dq0[1]),
        "patched": move.start is not None,
        "friction": _friction_param(plant),
    }


def _friction_param(plant):
    """The plan's ``friction``: b_v [N m s], or {joint: b} when the joints' differ."""
    if isinstance(plant.friction, tuple):
        return {j: float(b) for j, b in zip(plant.joints, plant.friction, strict=True)}
    return float(plant.friction)


#: the concurrent plan's parameters, in the order of x
_KEYS = ("phi_xa", "phi_xb", "phi_ya", "phi_yb")


def _continuation(model, q0, qf, tf, strict, kw) -> Plan:
    """The direct solve, or continuation if it does not converge (see :func:`plan_concurrent`).

    The continuation solves from a quarter (then half) of the way and carries the solution
    back to the true start in 8 steps.
    """
    t_all = time.perf_counter()
    direct = plan_concurrent(model, q0, qf, tf, continuation=False, **kw)
    if direct.status != 1:
        if strict and not direct.success:
            raise PlanningError(direct.message)
        return direct
    a0, b0 = np.asarray(q0, float), np.asarray(qf, float)
    for frac in (0.25, 0.5):
        qs = a0 + frac * (b0 - a0)
        p = plan_concurrent(model, qs, qf, tf, continuation=False, _certify=False, **kw)
        for s in np.linspace(0.0, 1.0, 9)[1:]:
            if p.status == 1:
                break
            x = [p.params[k] for k in _KEYS]
            last = s == 1.0  # the true start: certified
            p = plan_concurrent(
                model, qs + s * (a0 - qs), qf, tf, continuation=False, x0=x, _certify=last, **kw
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
    friction=0.0,
    continuation: bool = True,
    landing_tol=LANDING_TOL,
    _certify: bool = True,
    _refine: int = 0,
) -> Plan:
    """Concurrent plan (4.2.1) taking (theta2, theta3) from ``q0`` to ``qf`` at rest in tf.

    Args:
        model: a ``ModulatedDoublePendulum``, a hexapod ``Subsystem`` with two free joints,
            or a two-link plant (:func:`pin_snake.plants.plant_of`).
        q0: initial joint readings (theta2, theta3) [rad], shape (2,), each in [0, pi].
        qf: target joint readings (theta2, theta3) [rad], shape (2,), each in [0, pi].
        tf: duration [s]; the segments switch at eta[0] tf and eta[1] tf.
        max_tilt: bound on max |(phi_x, phi_y)| [rad]; a solution beyond it fails (status 2).
        n_steps: RK4 steps of the shooting integration (default the plant's, 90).
        tol: tolerance on the largest scaled boundary residual of the shooting grid.
        strict: raise PlanningError instead of returning a failed plan.
        x0: initial (phi_xa, phi_xb, phi_ya, phi_yb) [rad] (default: the linear guess (3.34)).
        dq0: initial velocities [rad/s] (default rest): a replan from a measured state (5.2).
        start: the tilt's state at t = 0, ((phi_x, phi_x', phi_x''), (phi_y, ...)) [rad,
            rad/s, rad/s^2]: the first segments then start with the quintic patch of 5.2.1
            from it (default: from rest at 0, (4.9)).
        eta: (eta1, eta2), 0 < eta1 < eta2 < 1: where the segments switch, as fractions of tf.
        friction: viscous friction of the planning model's free joints [N m s]: b_v at both,
            a pair (b2, b3), {joint name: b} (the torque -diag(b2, b3) dq in (3.22) and
            (3.14)), or ``"actual"`` on a ``Subsystem``: the simulator's defaults
            (:func:`~pin_snake.model.friction.default_viscous`; hexapod4 0.657, 0.266 N m s).
            The plan's ``params["friction"]`` is b_v, or {joint: b} when they differ.
        continuation: if the direct solve does not converge (and no ``x0`` is given), solve
            from a start a quarter (then half) of the way to the target, where the linear
            guess is good, and carry that solution back to the true start in 8 steps, each
            seeding the next.  This finds the plans of moves that start next to the singular
            set (3.41), such as Fig. 4-9's from the fold.
        landing_tol: (angle [rad], velocity [rad/s]) within which both links must land in the
            independent replay (:mod:`pin_snake.planning.certify`; default 0.01 deg, 0.01
            deg/s); a miss solves again on a 4x and a 16x finer grid, then fails (status 3).

    Returns:
        A :class:`Plan`; ``success`` means certified: converged, inside the joint ranges and
        every tilt bound (the tilt joints' limits, ``max_tilt``), and landed in the replay.

    Raises:
        RangeError: a bad argument (q0, qf outside [0, pi] or not of shape (2,), max_tilt,
            dq0, start, tf, eta, landing_tol, friction), or a model without two free
            joints.
        JointNameError: a friction mapping naming a joint that is not a free joint.
        PlanningError: ``strict`` and the plan did not succeed.
    """
    if isinstance(friction, str):  # "actual": resolved once, not again on every step
        friction = plant_of(model, friction, n_free=2, user="plan_concurrent").friction
    kw = dict(max_tilt=max_tilt, n_steps=n_steps, tol=tol, landing_tol=landing_tol)
    kw.update(dq0=dq0, start=start, eta=eta, friction=friction)
    if continuation and x0 is None:
        return _continuation(model, q0, qf, tf, strict, kw)
    t_start = time.perf_counter()
    plant = plant_of(model, friction, n_free=2, user="plan_concurrent")
    move = _check_move(q0, qf, dq0, start, max_tilt)
    tf_, e1, e2, traj_of = _family(tf, eta, move.start)
    n = int(n_steps or plant.default_steps)
    grid, table, off = _shooting_grid(tf_, e1, e2, n, move.start, traj_of)
    x, qs, dqs, msg, count = _shooting_solve(plant, move, traj_of, grid, table, off, tol, x0)
    res = np.r_[qs[-1] - move.qf, dqs[-1]]
    traj = traj_of(x)
    status, message = _grid_status(plant, qs, res, msg, traj, tol, max_tilt)
    landing_tol = check_tolerance(landing_tol)
    found = (status, message, n)
    status, message, rep, refine = _certificate(
        plant, traj, move, tf_, found, landing_tol, _certify, _refine < 2
    )
    replay_time = 0.0 if rep is None else rep.seconds
    if refine:  # a coarse grid: solve again on a 4x finer one from here
        kw.update(n_steps=4 * n, landing_tol=landing_tol, dq0=move.dq0, strict=strict)
        finer = plan_concurrent(
            model, q0, qf, tf, x0=x, continuation=False, _refine=_refine + 1, **kw
        )
        finer.replay_time += replay_time
        return finer
    params = _params(plant, x, move, traj, tf_, e1, e2)
    outcome = Outcome(status, message, res, count, grid, qs, dqs)
    certificate = (rep, landing_tol, replay_time)
    return conclude(t_start, traj, params, outcome, plant.description, certificate, strict)
