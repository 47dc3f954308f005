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

import numpy as np
from scipy.optimize import root

from ..errors import RangeError
from ..trajectory import SigmoidTilt, SinusoidTilt
from .certify import LANDING_TOL, STRIKE_SPEED, check_tolerance, replay_single, verdict
from .plan import Plan, certified, check_eta, finish_plan, tilt_bound_message
from .plants import planning_plant

__all__ = ["plan_sigmoid", "plan_sinusoid", "shoot"]


def _check_angle(name, x):
    if isinstance(x, bool) or not isinstance(x, (int, float, np.number)):
        raise RangeError(f"{name} = {x!r} must be an angle [rad] in [0, pi]")
    v = float(x)
    if not (0.0 <= v <= math.pi) or not math.isfinite(v):
        raise RangeError(f"{name} = {x!r} rad ({math.degrees(v):.4g} deg) is outside [0, pi]")
    return v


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


def shoot(plant, params, grid, table, theta0, keep=False):
    """Integrate the free link from rest at theta0 under phi = phi_a a(t) + phi_b b(t).

    ``table`` holds the basis at the grid points and midpoints (:func:`_tabulate`).  Fixed-step
    RK4.  Returns (theta(tf), theta_dot(tf)) and, with ``keep``, the arrays over ``grid``.

    On an exact plant the joint's end stops act as on the arm: a link at rest on its stop whose
    acceleration pushes into it stays there (at the fold, the tilt's inertial coupling
    H_i1 phi'' presses the link into its stop before gravity, growing with sin(phi), pulls it
    out), and a link that reaches a stop is stopped there (a plastic impact; the planner
    rejects a plan whose link strikes a stop, see :func:`_solve`).  The release is located
    inside its step (the root of the quadratic through the held link's acceleration at the
    step's ends and midpoint), and the rest of the step is one RK4 step from rest, the tilt
    interpolated quadratically from the table.
    """
    pa, pb = float(params[0]), float(params[1])
    if hasattr(plant, "shoot"):  # the pendulum: phi alone matters, the loop is inlined
        ths, dths = plant.shoot([pa * r[0] + pb * r[3] for r in table], grid, theta0)
        if keep:
            return (ths[-1], dths[-1]), np.array(ths), np.array(dths)
        return ths[-1], dths[-1]
    acc = plant.accel
    tilt = [
        (pa * a + pb * b, pa * da + pb * db, pa * dda + pb * ddb)
        for a, da, dda, b, db, ddb in table
    ]
    lo, hi = getattr(plant, "stops", (-math.inf, math.inf))
    th, dth = theta0, 0.0
    ths, dths = ([th], [dth]) if keep else (None, None)
    t0 = grid[0]
    for i in range(1, len(grid)):
        t1 = grid[i]
        h = t1 - t0
        f0, fm, f1 = tilt[2 * i - 2], tilt[2 * i - 1], tilt[2 * i]
        hh = 0.5 * h
        k1 = acc(th, dth, f0[0], f0[1], f0[2])
        side = -1.0 if th <= lo else (1.0 if th >= hi else 0.0)
        if side and dth * side >= 0.0 and k1 * side >= 0.0:
            # resting on the stop, pressed into it: held, or released inside this step
            am = acc(th, 0.0, fm[0], fm[1], fm[2]) * side
            a1 = acc(th, 0.0, f1[0], f1[1], f1[2]) * side
            if am >= 0.0 and a1 >= 0.0:
                dth = 0.0
            else:
                stop = th
                th, dth = _release(acc, th, f0, fm, f1, k1 * side, am, a1, h)
                if (th - stop) * side > 0.0:  # pushed back onto the stop within the step
                    th, dth = stop, 0.0
            t0 = t1
            if keep:
                ths.append(th)
                dths.append(dth)
            continue
        v2 = dth + hh * k1
        k2 = acc(th + hh * dth, v2, fm[0], fm[1], fm[2])
        v3 = dth + hh * k2
        k3 = acc(th + hh * v2, v3, fm[0], fm[1], fm[2])
        v4 = dth + h * k3
        k4 = acc(th + h * v3, v4, f1[0], f1[1], f1[2])
        th = th + h / 6.0 * (dth + 2 * v2 + 2 * v3 + v4)
        dth = dth + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if th < lo or th > hi:  # reached a stop: stopped there
            th, dth = (lo if th < lo else hi), 0.0
        t0 = t1
        if keep:
            ths.append(th)
            dths.append(dth)
    if keep:
        return (th, dth), np.array(ths), np.array(dths)
    return th, dth


def _release(acc, th, f0, fm, f1, a0, am, a1, h):
    """(theta, theta_dot) at the step's end for a link held on its stop at ``th`` until its
    acceleration (a0, am, a1 at 0, h/2, h, signed so that >= 0 presses into the stop) turns,
    then free: one RK4 step from rest over the remainder, the tilt interpolated."""
    # quadratic a(s) = a0 + b s + c s^2 on s in [0, 1]; first root where it turns negative
    c = 2.0 * (a1 - 2.0 * am + a0)
    b = a1 - a0 - c
    roots = np.roots([c, b, a0]) if abs(c) > 1e-300 else np.array([-a0 / b]) if b else []
    s0 = min(
        (
            float(r.real)
            for r in np.atleast_1d(roots)
            if abs(r.imag) < 1e-12 and 0.0 <= r.real <= 1.0
        ),
        default=0.0,
    )

    def at(s):  # tilt (phi, dphi, ddphi) at fraction s of the step, quadratic through 0, 1/2, 1
        w0 = 2.0 * (s - 0.5) * (s - 1.0)
        wm = -4.0 * s * (s - 1.0)
        w1 = 2.0 * s * (s - 0.5)
        return [w0 * x0 + wm * xm + w1 * x1 for x0, xm, x1 in zip(f0, fm, f1, strict=True)]

    hr = (1.0 - s0) * h
    g0, gm, g1 = at(s0), at(0.5 * (1.0 + s0)), at(1.0)
    hh = 0.5 * hr
    k1 = acc(th, 0.0, *g0)
    v2 = hh * k1
    k2 = acc(th, v2, *gm)
    v3 = hh * k2
    k3 = acc(th + hh * v2, v3, *gm)
    v4 = hr * k3
    k4 = acc(th + hr * v3, v4, *g1)
    return (
        th + hr / 6.0 * (2 * v2 + 2 * v3 + v4),
        hr / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4),
    )


def _strike_speed(plant, ths, dths) -> float:
    """Largest speed [rad/s] at which the shot link reached one of its end stops (0 if none)."""
    lo, hi = getattr(plant, "stops", (-math.inf, math.inf))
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


def _attempt(plant, traj_of, knots, theta0, thetaf, n_steps, tol, x0):
    """One shooting solve on an ``n_steps`` grid: (x, ths, dths, res, solver message, count)."""
    grid = _grid(knots, int(n_steps))
    table = _tabulate(traj_of, grid)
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
    x, solver_msg = _broyden(
        residual,
        np.asarray(x0, float),
        None if jac is None else jac / scale[:, None],
        tol / scale.max(),
    )
    if x is None:  # fall back on MINPACK's hybrid method
        sol = root(residual, x0, method="hybr", options={"xtol": 1e-12})
        x, solver_msg = sol.x, " ".join(sol.message.split())
    if "x" in last and np.array_equal(last["x"], x):
        ths, dths = last["ths"], last["dths"]
    else:
        count[0] += 1
        _, ths, dths = shoot(plant, x, grid, table, theta0, keep=True)
    res = np.array([ths[-1] - thetaf, dths[-1]])
    return np.asarray(x, float), grid, ths, dths, res, solver_msg, count[0]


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
    return tilt_bound_message(traj, max_tilt, getattr(plant, "tilt_limit", None))


#: how near a singular angle an end of a failed move is named in its message [rad]
SINGULAR_NOTE = math.radians(3.0)


def _singular_note(plant, theta0, thetaf, within=SINGULAR_NOTE) -> str:
    """'; theta0 = .. deg is .. deg from the singular angle .. deg ...' when an end of the move
    lies within ``within`` of a joint reading where gravity cannot move the link (3.29)."""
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


def _solve(
    plant,
    traj_of,
    knots,
    theta0,
    thetaf,
    n_steps,
    tol,
    max_tilt,
    strict,
    params_of,
    x0=None,
    landing_tol=LANDING_TOL,
    certify=True,
):
    t_start = time.perf_counter()
    if n_steps is None:
        n_steps = plant.default_steps
    if not (isinstance(n_steps, (int, np.integer)) or float(n_steps).is_integer()) or not (
        8 <= n_steps <= 100_000
    ):
        raise RangeError(f"n_steps = {n_steps!r} must be an integer in [8, 100000]")
    if not (tol > 0 and math.isfinite(tol)):
        raise RangeError(f"tol = {tol!r} must be finite and > 0")
    landing_tol = check_tolerance(landing_tol)
    n = int(n_steps)
    iterations = 0
    x, grid, ths, dths, res, solver_msg, k = _attempt(
        plant, traj_of, knots, theta0, thetaf, n, tol, x0
    )
    iterations += k
    rep = None
    replay_time = 0.0
    missed = ""  # what the replay of a coarser grid said, when a finer one is tried
    for refine in range(3):
        traj = traj_of(x)
        rep = None
        converged = bool(np.all(np.isfinite(res))) and abs(res[0]) < tol and abs(res[1]) < tol
        if not converged:
            status, message = (
                1,
                (
                    f"did not converge ({solver_msg}): residual "
                    f"{res[0]:.3e} rad, {res[1]:.3e} rad/s (tolerance {tol:g}){missed}"
                ),
            )
            break
        broken = _bounds_message(plant, traj, ths, dths, max_tilt)
        if broken is not None:
            status, message = broken[0], broken[1] + missed
            break
        status, message = (
            0,
            (
                f"converged: |theta(tf) - theta_f| = {abs(res[0]):.2e} rad, "
                f"|theta_dot(tf)| = {abs(res[1]):.2e} rad/s on {n} RK4 steps"
            ),
        )
        if not certify:  # an internal seed: converged on the grid, never a success
            status, message = 4, message + "; not certified (no replay)"
            break
        rep = replay_single(plant, traj, theta0, knots[-1], thetaf)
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
        x, grid, ths, dths, res, solver_msg, k = _attempt(
            plant, traj_of, knots, theta0, thetaf, n, tol, x
        )
        iterations += k
    if status == 1:
        message += _singular_note(plant, theta0, thetaf)
    plan = finish_plan(
        strict=False,
        t_start=t_start,
        trajectory=traj_of(x),
        params=params_of(x),
        status=status,
        message=message,
        residual=res,
        iterations=iterations,
        t=grid,
        theta=ths,
        dtheta=dths,
        model=plant.describe,
    )
    return certified(plan, rep, landing_tol, replay_time, strict)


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
        model: a ModulatedPendulum or a Subsystem with one free joint.
        theta0, thetaf: joint readings [rad] in [0, pi].
        tf: duration [s]; eta: (eta1, eta2), 0 < eta1 < eta2 < 1.
        friction: viscous b_v in the planning model [N m s] (6.1.1 uses 0.2).
        gamma: tilt axis [rad] (default the model's own: 0, or -azimuth on a fixed axis).
        max_tilt: bound on max |phi| [rad]; a solution beyond it fails (status 2).
        n_steps: RK4 steps of the shooting integration (default 40 on the pendulum, 60 on the
            exact model: the parameters then agree with 2000 steps to about 1e-5 deg).
        tol: tolerance on both boundary residuals of the shooting grid.
        strict: raise PlanningError instead of returning a failed plan.
        x0: initial (phi_a, phi_b) [rad] (default: the linear guess).
        landing_tol: (angle [rad], velocity [rad/s]) within which the plan must land in the
            independent replay (:mod:`pin_snake.planning.certify`) to succeed (default 0.01
            deg, 0.01 deg/s); a miss solves again on a 4x and a 16x finer grid, then fails
            with status 3.

    ``success`` means certified: converged, inside the joint range and every tilt bound (the
    tilt joint's limit from the URDF, ``max_tilt``), and landed in the replay.
    """
    plant = planning_plant(model, friction, gamma)
    th0, thf = _check_angle("theta0", theta0), _check_angle("thetaf", thetaf)
    probe = SigmoidTilt(0.0, 0.0, tf, *check_eta(eta))  # validates tf and eta
    if max_tilt is not None and not max_tilt > 0:
        raise RangeError(f"max_tilt = {max_tilt!r} rad must be > 0")
    e1, e2 = probe.eta1, probe.eta2
    direction = plant.direction
    stops = getattr(plant, "stops", None)
    at_stop = [stops is not None and min(abs(x - b) for b in stops) < 1e-9 for x in (th0, thf)]
    if x0 is None and at_stop[1] and not at_stop[0]:
        # into an end stop the residuals vanish once the link is stopped there, so the linear
        # guess finds plans that strike it; the way in is the time reverse of the way out
        # (4.1.2: phi'(t) = phi(tf - t); exact without friction, a seed with it)
        out = plan_sigmoid(
            plant, thf, th0, tf, (1.0 - e2, 1.0 - e1), n_steps=n_steps, tol=tol, _certify=False
        )
        if out.status in (0, 4):
            x0 = (out.params["phi_b"], out.params["phi_a"])

    def traj_of(x):
        return SigmoidTilt(x[0], x[1], probe.tf, e1, e2, direction)

    def params_of(x):
        return {
            "phi_a": float(x[0]),
            "phi_b": float(x[1]),
            "eta1": e1,
            "eta2": e2,
            "tf": probe.tf,
            "theta0": th0,
            "thetaf": thf,
            "gamma": float(plant.gamma),
            "friction": float(friction),
        }

    knots = [0.0, e1 * probe.tf, e2 * probe.tf, probe.tf]
    return _solve(
        plant,
        traj_of,
        knots,
        th0,
        thf,
        n_steps,
        tol,
        max_tilt,
        strict,
        params_of,
        x0,
        landing_tol,
        _certify,
    )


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
    """The sin^3 plan of Remark 4.1.1, (4.10)-(4.11): phi_a sin^3 on [0, tf1], phi_b sin^3 on
    [tf1, tf2]; arguments as :func:`plan_sigmoid`."""
    plant = planning_plant(model, friction, gamma)
    th0, thf = _check_angle("theta0", theta0), _check_angle("thetaf", thetaf)
    probe = SinusoidTilt(0.0, 0.0, tf1, tf2)
    if max_tilt is not None and not max_tilt > 0:
        raise RangeError(f"max_tilt = {max_tilt!r} rad must be > 0")
    direction = plant.direction

    def traj_of(x):
        return SinusoidTilt(x[0], x[1], probe.tf1, probe.tf2, direction)

    def params_of(x):
        return {
            "phi_a": float(x[0]),
            "phi_b": float(x[1]),
            "tf1": probe.tf1,
            "tf2": probe.tf2,
            "theta0": th0,
            "thetaf": thf,
            "gamma": float(plant.gamma),
            "friction": float(friction),
        }

    knots = [0.0, probe.tf1, probe.tf2]
    return _solve(
        plant,
        traj_of,
        knots,
        th0,
        thf,
        n_steps,
        tol,
        max_tilt,
        strict,
        params_of,
        x0,
        landing_tol,
        _certify,
    )
