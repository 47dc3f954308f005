"""The parameterized sigmoid and sinusoid planners of 4.1.2.

Fix eta1, eta2 and tf (or tf1, tf2); solve the boundary value problem theta(0) = theta0,
theta_dot(0) = 0, theta(tf) = theta_f, theta_dot(tf) = 0 for (phi_a, phi_b) by shooting: the
free link's ODE (3.6) (exact) or (3.9) (pendulum) is integrated by fixed-step RK4 on a grid
aligned with the segments, and scipy's ``root`` (hybr) solves the two residuals.  The initial
guess comes from the linear model theta_ddot = A s(t) phi(t), with s(t) = sin(theta(t) + alpha)
along the quintic guess path (4.8), so it keeps the right signs when g2 changes sign during
the motion (the case of Fig. 4-5).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from scipy.optimize import root

from .._checks import angle
from ..errors import RangeError
from ..plants import plant_of
from ..trajectory import SigmoidTilt, SinusoidTilt
from .certify import LANDING_TOL, STRIKE_SPEED, check_tolerance, replay_single, verdict
from .compiled import guess_basis, newton_attempt
from .plan import Outcome, Plan, check_eta, conclude, tilt_bound_message

__all__ = ["plan_sigmoid", "plan_sinusoid", "shoot"]


def _check_angle(name, x):
    return angle(name, x)


def _grid(knots, n):
    """Time grid with ~n steps over [knots[0], knots[-1]], every knot a grid point."""
    total = knots[-1] - knots[0]
    pts = [knots[0]]
    for a, b in zip(knots[:-1], knots[1:], strict=True):
        k = max(4, int(round(n * (b - a) / total)))
        pts.extend(np.linspace(a, b, k + 1)[1:].tolist())
    return np.array(pts)


def _tabulate(traj_of, grid):
    """Basis values (a, a', a'', b, b', b'') at the grid points and step midpoints, as lists."""
    unit = traj_of((1.0, 1.0))
    times = np.empty(2 * len(grid) - 1)
    times[0::2] = grid
    times[1::2] = 0.5 * (grid[:-1] + grid[1:])
    return unit.basis_array(times).T.tolist()


_TABLES: dict = {}


def _grid_table(prob, n: int):
    """(grid, basis table, guess basis) of ``prob``'s family on ``n`` steps, cached.

    The table as an array (:func:`_tabulate`), the guess basis that of
    :func:`pin_snake.planning.compiled.guess_basis`; all read-only.
    """
    key = (tuple(sorted(prob.family.items())), n)
    got = _TABLES.get(key)
    if got is None:
        if len(_TABLES) > 256:
            _TABLES.clear()
        grid = _grid(prob.knots, n)
        got = (grid, np.array(_tabulate(prob.traj_of, grid)), *guess_basis(prob.traj_of, grid[-1]))
        for a in got:
            a.flags.writeable = False
        _TABLES[key] = got
    return got


def shoot(plant, params, grid, table, theta0, keep=False):
    """Integrate the free link from rest at theta0 under phi = phi_a a(t) + phi_b b(t).

    ``table`` holds the basis at the grid points and midpoints (:func:`_tabulate`); the plant
    integrates (fixed-step RK4, :meth:`~pin_snake.plants.Plant.shoot`; on an exact plant the
    joint's end stops act as on the arm, see :func:`pin_snake.plants.single.shoot_with_stops`).

    Args:
        plant: a one-link plant.
        params: (phi_a, phi_b) [rad].
        grid: times [s], shape (N,).
        table: the basis (a, a', a'', b, b', b'') at the grid points and step midpoints, 2 N - 1
            rows.
        theta0: initial joint reading [rad] (at rest).
        keep: also return the motion over the grid.

    Returns:
        (theta(tf), theta_dot(tf)) and, with ``keep``, the arrays theta, theta_dot of shape (N,).
    """
    pa, pb = float(params[0]), float(params[1])
    tilt = [
        (pa * a + pb * b, pa * da + pb * db, pa * dda + pb * ddb)
        for a, da, dda, b, db, ddb in table
    ]
    qs, dqs = plant.shoot(tilt, grid, theta0)
    ths, dths = qs[:, 0], dqs[:, 0]
    if keep:
        return (ths[-1], dths[-1]), ths, dths
    return ths[-1], dths[-1]


def _strike_speed(plant, ths, dths) -> float:
    """Largest speed [rad/s] at which the shot link reached one of its end stops (0 if none)."""
    lo, hi = plant.stops[0] if plant.stops is not None else (-math.inf, math.inf)
    at = (ths <= lo) | (ths >= hi)
    hits = np.flatnonzero(at[1:] & ~at[:-1]) + 1
    return float(np.max(np.abs(dths[hits - 1]))) if hits.size else 0.0


def _linear_guess(plant, traj_of, grid, theta0, thetaf):
    """(phi_a, phi_b) of the linear model theta_ddot = A s(t) phi(t) along the guess (4.8)."""
    tf = grid[-1]
    t = np.linspace(0.0, tf, 81)
    mu = t / tf
    guess = theta0 + (10 * mu**3 - 15 * mu**4 + 6 * mu**5) * (thetaf - theta0)
    s = np.sin(guess + plant.offset)
    basis = traj_of((1.0, 1.0)).basis_array(t)
    a, b = basis[0], basis[3]
    w = plant.A * s
    m = np.array(
        [
            [np.trapezoid(w * a, t), np.trapezoid(w * b, t)],
            [np.trapezoid((tf - t) * w * a, t), np.trapezoid((tf - t) * w * b, t)],
        ]
    )
    rhs = np.array([0.0, thetaf - theta0])
    jac = np.array([m[1], m[0]])  # d(theta(tf), theta_dot(tf)) / d(phi_a, phi_b), linear model
    try:
        x = np.linalg.solve(m, rhs)
        if np.all(np.isfinite(x)) and np.max(np.abs(x)) < math.radians(30):
            return x, jac
    except np.linalg.LinAlgError:
        pass
    d = math.copysign(math.radians(1.0), (thetaf - theta0) * (s.mean() or 1.0))
    return np.array([d, -d]), None


def solve_shooting(residual, x0, jac, scale, tol: float, max_iter: int = 12):
    """Solve the shooting equations ``residual(x) = 0`` (scaled by ``scale``).

    Broyden's method from the linear model's Jacobian ``jac``, then MINPACK's hybrid method
    (scipy ``root``, hybr) if it fails.

    Args:
        residual: x -> the scaled boundary residual, shape (m,).
        x0: the initial guess, shape (m,).
        jac: d(residual * scale)/dx at x0 (unscaled), shape (m, m), or None: no Broyden.
        scale: the residual's scale, shape (m,).
        tol: tolerance on the unscaled residual.
        max_iter: Broyden iterations.

    Returns:
        (x, the solver's message).
    """
    x, msg = _broyden(
        residual,
        np.asarray(x0, float),
        None if jac is None else jac / scale[:, None],
        tol / scale.max(),
        max_iter,
    )
    if x is None:  # fall back on MINPACK's hybrid method
        sol = root(residual, x0, method="hybr", options={"xtol": 1e-12})
        x, msg = sol.x, " ".join(sol.message.split())
    return x, msg


def _broyden(fun, x, jac, tol, max_iter=12):
    """Broyden's method from the linear model's Jacobian; (x, message) or (None, message)."""
    if jac is None or not np.all(np.isfinite(jac)) or abs(np.linalg.det(jac)) < 1e-300:
        return None, "no Jacobian"
    r = fun(x)
    for _ in range(max_iter):
        if np.max(np.abs(r)) < tol:
            return x, "Broyden converged"
        if len(x) == 2:  # closed form: np.linalg.solve costs more than the rest here
            det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
            if not det or not math.isfinite(det):
                return None, "singular Jacobian"
            dx = (
                -np.array(
                    [jac[1, 1] * r[0] - jac[0, 1] * r[1], jac[0, 0] * r[1] - jac[1, 0] * r[0]]
                )
                / det
            )
        else:
            try:
                dx = -np.linalg.solve(jac, r)
            except np.linalg.LinAlgError:
                return None, "singular Jacobian"
        x_new = x + dx
        r_new = fun(x_new)
        if not np.all(np.isfinite(r_new)):
            return None, "non-finite residual"
        jac = jac + np.outer(r_new - r - jac @ dx, dx) / (dx @ dx)
        x, r = x_new, r_new
    if np.max(np.abs(r)) < tol:
        return x, "Broyden converged"
    return None, "Broyden did not converge"


class _Problem(NamedTuple):
    """A one-link shooting problem of 4.1.2: the plant, the tilt family, the move.

    ``traj_of(x)`` is the tilt of parameters x = (phi_a, phi_b); ``knots`` its segment
    boundaries [s]; ``family`` the family's own parameters for the plan (etas, durations).
    """

    plant: object
    traj_of: Callable
    knots: list
    theta0: float
    thetaf: float
    family: dict

    def params_of(self, x) -> dict:
        """The plan's parameters for the solution x [rad]."""
        return {
            "phi_a": float(x[0]),
            "phi_b": float(x[1]),
            **self.family,
            "theta0": self.theta0,
            "thetaf": self.thetaf,
            "gamma": float(self.plant.gamma),
            "friction": float(self.plant.friction),
        }


class _Options(NamedTuple):
    """The keywords every one-link shooting planner takes (see :func:`plan_sigmoid`)."""

    max_tilt: float | None
    n_steps: int | None
    tol: float
    strict: bool
    x0: object
    landing_tol: tuple
    certify: bool


class _Attempt(NamedTuple):
    """One shooting solve: its parameters x [rad], grid [s], motion, residual and report.

    The residual is (theta(tf) - theta_f [rad], theta_dot(tf) [rad/s]); the report the solver's
    message and the shooting integrations used.
    """

    x: np.ndarray
    grid: np.ndarray
    ths: np.ndarray
    dths: np.ndarray
    res: np.ndarray
    solver_msg: str
    count: int


def _attempt(prob: _Problem, n_steps: int, tol: float, x0) -> _Attempt:
    """One shooting solve on an ``n_steps`` grid.

    Compiled Newton with the exact Jacobian where the kernels cover the move
    (:mod:`pin_snake.planning.compiled`), else Broyden, then MINPACK's hybrid method.
    """
    plant, traj_of, knots = prob.plant, prob.traj_of, prob.knots
    theta0, thetaf = prob.theta0, prob.thetaf
    grid, basis, *guess = _grid_table(prob, int(n_steps))
    fast = newton_attempt(prob, grid, basis, guess, tol, x0)
    table = basis.tolist()
    if fast is not None:
        x, ths, dths, solver_msg, count = fast
        res = np.array([ths[-1] - thetaf, dths[-1]])
        return _Attempt(x, grid, ths, dths, res, solver_msg, count)
    scale = np.array([1.0, 1.0 / max(1.0, knots[-1])])
    count = [0]
    last = {}

    def residual(x):
        count[0] += 1
        (th, dth), ths, dths = shoot(plant, x, grid, table, theta0, keep=True)
        last.update(x=np.array(x, float), ths=ths, dths=dths)
        return np.array([th - thetaf, dth]) / scale

    jac = None
    if x0 is None:
        x0, jac = _linear_guess(plant, traj_of, grid, theta0, thetaf)
    x, solver_msg = solve_shooting(residual, x0, jac, scale, tol)
    if "x" in last and np.array_equal(last["x"], x):
        ths, dths = last["ths"], last["dths"]
    else:
        count[0] += 1
        _, ths, dths = shoot(plant, x, grid, table, theta0, keep=True)
    res = np.array([ths[-1] - thetaf, dths[-1]])
    return _Attempt(np.asarray(x, float), grid, ths, dths, res, solver_msg, count[0])


def _bounds_message(plant, traj, ths, dths, max_tilt):
    """The first broken bound of a converged plan, as (status, message), or None."""
    speed = _strike_speed(plant, ths, dths)
    if speed > STRIKE_SPEED:
        return 2, (
            f"the planned link strikes its end stop at {math.degrees(speed):.3g} deg/s "
            f"(more than {math.degrees(STRIKE_SPEED):.3g} deg/s)"
        )
    if ths.min() < -1e-9 or ths.max() > math.pi + 1e-9:
        ext = ths.min() if ths.min() < -1e-9 else ths.max()
        return 2, (
            f"the planned path leaves the joint range [0, 180] deg: it reaches "
            f"{math.degrees(ext):.4g} deg (the arm's end stop would change the motion)"
        )
    return tilt_bound_message(traj, max_tilt, plant.tilt_limit)


#: how near a singular angle an end of a failed move is named in its message [rad]
SINGULAR_NOTE = math.radians(3.0)


def _singular_note(plant, theta0, thetaf, within=SINGULAR_NOTE) -> str:
    """A note for a failed move's message when an end of it lies near a singular angle (3.29).

    Returns '; theta0 = .. deg is .. deg from the singular angle .. deg ...' when an end lies
    within ``within`` [rad] of a joint reading where gravity cannot move the link, else ''.
    """
    star = plant.pend.singular_theta(plant.gamma)
    notes = []
    for name, x in (("theta0", theta0), ("thetaf", thetaf)):
        if star.size:
            s = float(star[np.argmin(np.abs(star - x))])
            if abs(x - s) <= within:
                notes.append(
                    f"{name} = {math.degrees(x):.4g} deg is {math.degrees(abs(x - s)):.3g} deg "
                    f"from the singular angle {math.degrees(s):.4g} deg, where gravity has no "
                    "torque on the link (3.29)"
                )
    return ("; " + "; ".join(notes)) if notes else ""


def _grid_verdict(prob: _Problem, att: _Attempt, traj, tol, max_tilt, n: int, missed: str):
    """The (status, message) of a solve on its grid: 1 not converged, 2 a bound broken, 0 ok.

    ``missed`` is what the replay of a coarser grid said.
    """
    res = att.res
    converged = bool(np.all(np.isfinite(res))) and abs(res[0]) < tol and abs(res[1]) < tol
    if not converged:
        return 1, (
            f"did not converge ({att.solver_msg}): residual "
            f"{res[0]:.3e} rad, {res[1]:.3e} rad/s (tolerance {tol:g}){missed}"
        )
    broken = _bounds_message(prob.plant, traj, att.ths, att.dths, max_tilt)
    if broken is not None:
        return broken[0], broken[1] + missed
    return 0, (
        f"converged: |theta(tf) - theta_f| = {abs(res[0]):.2e} rad, "
        f"|theta_dot(tf)| = {abs(res[1]):.2e} rad/s on {n} RK4 steps"
    )


def _check_steps(n_steps, default: int) -> int:
    """The shooting grid's steps: ``n_steps`` (default ``default``), an integer in [8, 1e5]."""
    if n_steps is None:
        n_steps = default
    if not (isinstance(n_steps, (int, np.integer)) or float(n_steps).is_integer()) or not (
        8 <= n_steps <= 100_000
    ):
        raise RangeError(f"n_steps = {n_steps!r} must be an integer in [8, 100000]")
    return int(n_steps)


def _solve(prob: _Problem, opts: _Options) -> Plan:
    """Shoot, check the bounds, replay to certify.

    A replay that misses solves again on a 4x, then a 16x finer grid from the last solution
    (status 3 if all miss).
    """
    t_start = time.perf_counter()
    n = _check_steps(opts.n_steps, prob.plant.default_steps)
    tol = opts.tol
    if not (tol > 0 and math.isfinite(tol)):
        raise RangeError(f"tol = {tol!r} must be finite and > 0")
    landing_tol = check_tolerance(opts.landing_tol)
    att = _attempt(prob, n, tol, opts.x0)
    iterations = att.count
    replay_time = 0.0
    missed = ""  # what the replay of a coarser grid said, when a finer one is tried
    for refine in range(3):
        traj = prob.traj_of(att.x)
        rep = None
        status, message = _grid_verdict(prob, att, traj, tol, opts.max_tilt, n, missed)
        if status != 0:
            break
        if not opts.certify:  # an internal seed: converged on the grid, never a success
            status, message = 4, message + "; not certified (no replay)"
            break
        rep = replay_single(prob.plant, traj, prob.theta0, prob.knots[-1], prob.thetaf)
        replay_time += rep.seconds
        ok, text = verdict(rep, landing_tol)
        if ok:
            message += f"; certified: {text}"
            break
        if refine == 2:
            status, message = 3, f"converged on {n} RK4 steps, but its {text}"
            break
        # the grid was too coarse for this move: solve again on a finer one from here
        missed = f" (on {4 * n} RK4 steps, after {n} steps converged but their {text})"
        n *= 4
        att = _attempt(prob, n, tol, att.x)
        iterations += att.count
    if status == 1:
        message += _singular_note(prob.plant, prob.theta0, prob.thetaf)
    outcome = Outcome(status, message, att.res, iterations, att.grid, att.ths, att.dths)
    return conclude(
        t_start,
        prob.traj_of(att.x),
        prob.params_of(att.x),
        outcome,
        prob.plant.description,
        (rep, landing_tol, replay_time),
        opts.strict,
    )


def _one_link(model, friction, gamma, theta0, thetaf, max_tilt):
    """The plant of ``model`` and the checked move: (plant, theta0, thetaf)."""
    plant = plant_of(model, friction, gamma, n_free=1, user="a one-link planner")
    th0, thf = _check_angle("theta0", theta0), _check_angle("thetaf", thetaf)
    if max_tilt is not None and not max_tilt > 0:
        raise RangeError(f"max_tilt = {max_tilt!r} rad must be > 0")
    return plant, th0, thf


def _reverse_seed(plant, th0, thf, tf, e1, e2, n_steps, tol):
    """(phi_a, phi_b) of a move into an end stop from the time reverse of the way out, or None.

    Into a stop the residuals vanish once the link is stopped there, so the linear guess finds
    plans that strike it; the way in is the time reverse of the way out (4.1.2: phi'(t) =
    phi(tf - t); exact without friction, a seed with it).
    """
    stops = plant.stops
    if stops is None:
        return None
    at_stop = [min(abs(x - b) for b in stops[0]) < 1e-9 for x in (th0, thf)]
    if not (at_stop[1] and not at_stop[0]):
        return None
    out = plan_sigmoid(
        plant, thf, th0, tf, (1.0 - e2, 1.0 - e1), n_steps=n_steps, tol=tol, _certify=False
    )
    if out.status in (0, 4):
        return (out.params["phi_b"], out.params["phi_a"])
    return None


def plan_sigmoid(
    model,
    theta0: float,
    thetaf: float,
    tf: float,
    eta=(0.33, 0.67),
    *,
    friction: float = 0.0,
    gamma: float | None = None,
    max_tilt: float | None = None,
    n_steps: int | None = None,
    tol: float = 1e-9,
    strict: bool = False,
    x0=None,
    landing_tol=LANDING_TOL,
    _certify: bool = True,
) -> Plan:
    """The parameterized sigmoid plan (4.9) of 4.1.2 from theta0 to thetaf in tf seconds.

    Args:
        model: a ModulatedPendulum, a Subsystem with one free joint, or a one-link plant
            (:func:`pin_snake.plants.plant_of`).
        theta0: initial joint reading [rad], in [0, pi] (the link starts at rest).
        thetaf: target joint reading [rad], in [0, pi].
        tf: duration [s].
        eta: (eta1, eta2), 0 < eta1 < eta2 < 1: the segments switch at eta1 tf and eta2 tf.
        friction: viscous b_v in the planning model [N m s] (6.1.1 uses 0.2).
        gamma: tilt axis [rad] (default the model's own: 0, or -azimuth on a fixed axis).
        max_tilt: bound on max |phi| [rad]; a solution beyond it fails (status 2).
        n_steps: RK4 steps of the shooting integration (default 20 on the pendulum, 60 on the
            exact model: the parameters then agree with 2000 steps to about 1e-5 deg).
        tol: tolerance on both boundary residuals of the shooting grid.
        strict: raise PlanningError instead of returning a failed plan.
        x0: initial (phi_a, phi_b) [rad] (default: the linear guess).
        landing_tol: (angle [rad], velocity [rad/s]) within which the plan must land in the
            independent replay (:mod:`pin_snake.planning.certify`) to succeed (default 0.01
            deg, 0.01 deg/s); a miss solves again on a 4x and a 16x finer grid, then fails
            with status 3.

    Returns:
        A :class:`Plan`; ``success`` means certified: converged, inside the joint range and
        every tilt bound (the tilt joint's limit from the URDF, ``max_tilt``), and landed in
        the replay.

    Raises:
        RangeError: a bad argument (theta0, thetaf outside [0, pi], tf, eta, max_tilt,
            n_steps, tol, landing_tol), or a model without one free joint.
        PlanningError: ``strict`` and the plan did not succeed.
    """
    plant, th0, thf = _one_link(model, friction, gamma, theta0, thetaf, max_tilt)
    probe = SigmoidTilt(0.0, 0.0, tf, *check_eta(eta))  # validates tf and eta
    e1, e2, tf = probe.eta1, probe.eta2, probe.tf
    if x0 is None:
        x0 = _reverse_seed(plant, th0, thf, tf, e1, e2, n_steps, tol)

    def traj_of(x):
        return SigmoidTilt(x[0], x[1], tf, e1, e2, plant.direction)

    family = {"eta1": e1, "eta2": e2, "tf": tf}
    prob = _Problem(plant, traj_of, [0.0, e1 * tf, e2 * tf, tf], th0, thf, family)
    return _solve(prob, _Options(max_tilt, n_steps, tol, strict, x0, landing_tol, _certify))


def plan_sinusoid(
    model,
    theta0: float,
    thetaf: float,
    tf1: float,
    tf2: float,
    *,
    friction: float = 0.0,
    gamma: float | None = None,
    max_tilt: float | None = None,
    n_steps: int | None = None,
    tol: float = 1e-9,
    strict: bool = False,
    x0=None,
    landing_tol=LANDING_TOL,
    _certify: bool = True,
) -> Plan:
    """The sin^3 plan of Remark 4.1.1, (4.10)-(4.11), from theta0 to thetaf.

    The tilt is phi_a sin^3 on [0, tf1] and phi_b sin^3 on [tf1, tf2]; the other arguments are
    as :func:`plan_sigmoid`'s.

    Args:
        model: a ModulatedPendulum, a Subsystem with one free joint, or a one-link plant.
        theta0: initial joint reading [rad], in [0, pi] (the link starts at rest).
        thetaf: target joint reading [rad], in [0, pi].
        tf1: end of the first lobe [s], > 0.
        tf2: end of the second lobe, the duration [s], > tf1.
        friction: viscous b_v in the planning model [N m s].
        gamma: tilt axis [rad] (default the model's own).
        max_tilt: bound on max |phi| [rad]; a solution beyond it fails (status 2).
        n_steps: RK4 steps of the shooting integration (default the plant's).
        tol: tolerance on both boundary residuals of the shooting grid.
        strict: raise PlanningError instead of returning a failed plan.
        x0: initial (phi_a, phi_b) [rad] (default: the linear guess).
        landing_tol: (angle [rad], velocity [rad/s]) of the independent replay.

    Returns:
        A :class:`Plan`, certified as :func:`plan_sigmoid`'s.

    Raises:
        RangeError: a bad argument, as :func:`plan_sigmoid`.
        PlanningError: ``strict`` and the plan did not succeed.
    """
    plant, th0, thf = _one_link(model, friction, gamma, theta0, thetaf, max_tilt)
    probe = SinusoidTilt(0.0, 0.0, tf1, tf2)
    tf1, tf2 = probe.tf1, probe.tf2

    def traj_of(x):
        return SinusoidTilt(x[0], x[1], tf1, tf2, plant.direction)

    prob = _Problem(plant, traj_of, [0.0, tf1, tf2], th0, thf, {"tf1": tf1, "tf2": tf2})
    return _solve(prob, _Options(max_tilt, n_steps, tol, strict, x0, landing_tol, _certify))
