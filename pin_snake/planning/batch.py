"""Many one-link sigmoid or sinusoid moves at once in one compiled call (issue 14).

:func:`plan_sigmoid_batch` and :func:`plan_sinusoid_batch` solve the shooting problem of
:func:`~pin_snake.planning.plan_sigmoid` for every (theta0[i], thetaf[i]) of a shared family
(tf, eta or tf1, tf2) by :func:`pin_snake._kernels.batch`: the linear model's guess, then
Newton with the exact Jacobian, the moves split over the cores.  Each move gives the same
parameters as the compiled path of the one-move planner (same guess, same iterations).

``success`` means certified, as everywhere: only the moves replayed by the independent DOP853
replay (:func:`~pin_snake.planning.certify.replay_single`) can succeed.  ``certify`` chooses
which: ``"all"`` (each converged move in bounds, a few tens of ms each), an integer n (a
random sample of n of them) or ``"none"``.  Moves the kernels leave (an end stop, no
convergence, a move into an end stop on the exact model) are reported with status ``STOP``
or ``NOT_CONVERGED``, and a replay that misses leaves its move uncertified (the one-move
planner would solve it again on a finer grid); ``fallback=True`` plans all of these one at a
time with the one-move planner, whose result then counts.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import _kernels
from ..errors import RangeError
from ..plants.tabulated import kernel_of
from ..trajectory import SigmoidTilt, SinusoidTilt
from .certify import LANDING_TOL, check_tolerance, replay_single, verdict
from .compiled import MAX_ITER
from .plan import check_eta
from .sigmoid import _check_steps, _grid_table, _one_link, _Problem, plan_sigmoid, plan_sinusoid

__all__ = ["BatchPlan", "plan_sigmoid_batch", "plan_sinusoid_batch"]


@dataclass
class BatchPlan:
    """The moves of one batch; arrays of length n (moves) unless said.

    Attributes:
        theta0, thetaf: the moves [rad].
        params: (phi_a, phi_b) [rad] of each move, shape (n, 2).
        residual: (theta(tf) - theta_f [rad], theta_dot(tf) [rad/s]) on the grid, (n, 2).
        status: ``_kernels`` status (0 converged, 1 not converged, 2 end stop, 3 singular),
            or, for a move planned again one at a time, the plan's status + 10.
        converged: converged on the grid.
        in_bounds: converged, inside [0, pi] and max |phi| within the bound(s).
        certified: replayed and landed within ``landing_tol``.
        replayed: the replay ran (``certify`` chose the move).
        landing_error: (angle [rad], velocity [rad/s]) of the replay (nan if none).
        shoots: compiled shoots per move.
        solve_time: wall time of the compiled call [s] (all moves).
        replay_time: wall time of the replays [s].
        fallback_time: wall time of the one-at-a-time plans of left moves [s].
    """

    theta0: np.ndarray
    thetaf: np.ndarray
    params: np.ndarray
    residual: np.ndarray
    status: np.ndarray
    converged: np.ndarray
    in_bounds: np.ndarray
    certified: np.ndarray
    replayed: np.ndarray
    landing_error: np.ndarray
    shoots: np.ndarray
    solve_time: float
    replay_time: float = 0.0
    fallback_time: float = 0.0
    messages: dict = field(default_factory=dict, repr=False)

    @property
    def success(self) -> np.ndarray:
        """Certified moves (``success`` means certified)."""
        return self.certified


def _moves(theta0s, thetafs):
    th0 = np.ascontiguousarray(np.atleast_1d(np.asarray(theta0s, float)))
    thf = np.ascontiguousarray(np.atleast_1d(np.asarray(thetafs, float)))
    if th0.shape != thf.shape or th0.ndim != 1:
        raise RangeError(f"theta0s {th0.shape} and thetafs {thf.shape} must be equal 1-d shapes")
    bad = ~((th0 >= 0) & (th0 <= math.pi) & (thf >= 0) & (thf <= math.pi))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise RangeError(
            f"move {i}: theta0 = {th0[i]!r}, thetaf = {thf[i]!r} rad must lie in [0, pi]"
        )
    return th0, thf


def _run(prob, th0, thf, n_steps, tol, max_tilt):
    """The compiled call and the bounds: (BatchPlan without certificates)."""
    model = kernel_of(prob.plant)
    if model is None:
        raise RangeError(f"the compiled kernels do not cover {prob.plant.description}")
    kind, coef, b, lo, hi = model
    grid, table, tg, ga, gb = _grid_table(prob, n_steps)
    plant = prob.plant
    t0 = time.perf_counter()
    params, res, status, shoots, span = _kernels.batch(
        kind,
        coef,
        b,
        th0,
        thf,
        grid,
        table,
        plant.A,
        plant.offset,
        tg,
        ga,
        gb,
        lo,
        hi,
        tol,
        MAX_ITER,
    )
    solve = time.perf_counter() - t0
    if kind == 1:  # into a stop from off it: the one-move planner seeds from the way out
        at0, at1 = (np.minimum(abs(x - lo), abs(x - hi)) < 1e-9 for x in (th0, thf))
        status[at1 & ~at0] = _kernels.STOP
    conv = status == _kernels.OK
    bound = min(x for x in (max_tilt, plant.tilt_limit, math.inf) if x is not None)
    tilt = np.max(np.abs(params), axis=1)  # the sigmoid's and the sinusoid's max |phi|
    ok = conv & (span[:, 0] >= -1e-9) & (span[:, 1] <= math.pi + 1e-9) & (tilt <= bound)
    n = th0.size
    return BatchPlan(
        th0,
        thf,
        params,
        res,
        status,
        conv,
        ok,
        np.zeros(n, bool),
        np.zeros(n, bool),
        np.full((n, 2), np.nan),
        shoots,
        solve,
    )


def _certify(out: BatchPlan, prob_of, certify, landing_tol, seed) -> None:
    """Replay the chosen in-bounds moves (``certify``: "all", "none" or a sample size)."""
    cand = np.flatnonzero(out.in_bounds)
    if certify == "none":
        return
    if certify != "all":
        k = int(certify)
        if k < 0:
            raise RangeError(f"certify = {certify!r} must be 'all', 'none' or a sample size >= 0")
        cand = np.sort(np.random.default_rng(seed).permutation(cand)[:k])
    t0 = time.perf_counter()
    for i in cand:
        prob = prob_of(out.theta0[i], out.thetaf[i])
        rep = replay_single(
            prob.plant, prob.traj_of(out.params[i]), prob.theta0, prob.knots[-1], prob.thetaf
        )
        ok, text = verdict(rep, landing_tol)
        out.replayed[i], out.certified[i] = True, ok
        out.landing_error[i] = (np.max(np.abs(rep.error)), np.max(np.abs(rep.velocity)))
        if not ok:
            out.messages[int(i)] = text
    out.replay_time = time.perf_counter() - t0


def _fallback(out: BatchPlan, plan_one) -> None:
    """Plan again one at a time the moves the kernels left or whose replay missed.

    The one-move planner's result then counts (it falls back on the Python path, and solves
    a missed move again on finer grids).
    """
    t0 = time.perf_counter()
    for i in np.flatnonzero(~out.converged | (out.replayed & ~out.certified)):
        p = plan_one(out.theta0[i], out.thetaf[i])
        out.params[i] = (p.params["phi_a"], p.params["phi_b"])
        out.residual[i] = p.residual
        out.status[i] = 10 + p.status
        out.converged[i] = p.status in (0, 2, 3)
        out.in_bounds[i] = p.status in (0, 3)
        out.certified[i] = out.replayed[i] = p.success
        if p.landing_error is not None:
            out.landing_error[i] = p.landing_error
        out.messages[int(i)] = p.message
    out.fallback_time = time.perf_counter() - t0


def _batch(
    model,
    th0s,
    thfs,
    family,
    one,
    *,
    friction,
    gamma,
    max_tilt,
    n_steps,
    tol,
    certify,
    fallback,
    landing_tol,
    seed,
):
    """One planner's batch: ``family(plant)`` gives its (traj_of, knots, params).

    ``one`` = (planner, shape): the one-move planner and its arguments after theta0, thetaf,
    the fallback's.
    """
    plant, _, _ = _one_link(model, friction, gamma, 0.0, 0.0, max_tilt)
    th0, thf = _moves(th0s, thfs)
    n = _check_steps(n_steps, plant.default_steps)
    if not (tol > 0 and math.isfinite(tol)):
        raise RangeError(f"tol = {tol!r} must be finite and > 0")
    landing_tol = check_tolerance(landing_tol)
    traj_of, knots, fam = family(plant)

    def prob_of(a, b):
        return _Problem(plant, traj_of, knots, float(a), float(b), fam)

    out = _run(prob_of(0.0, 0.0), th0, thf, n, tol, max_tilt)
    _certify(out, prob_of, certify, landing_tol, seed)
    if fallback:
        planner, shape = one

        def plan_one(a, b):
            return planner(
                plant,
                a,
                b,
                *shape,
                max_tilt=max_tilt,
                n_steps=n_steps,
                tol=tol,
                landing_tol=landing_tol,
            )

        _fallback(out, plan_one)
    return out


def plan_sigmoid_batch(
    model,
    theta0s,
    thetafs,
    tf: float,
    eta=(0.33, 0.67),
    *,
    friction: float = 0.0,
    gamma: float | None = None,
    max_tilt: float | None = None,
    n_steps: int | None = None,
    tol: float = 1e-9,
    certify="all",
    fallback: bool = False,
    landing_tol=LANDING_TOL,
    seed: int = 0,
) -> BatchPlan:
    """:func:`~pin_snake.planning.plan_sigmoid` for many moves in one compiled call.

    Args:
        model: a ModulatedPendulum, a Subsystem with one free joint that tilts about one
            axis, or such a plant (the compiled kernels' cover: not the hexapod).
        theta0s: initial readings [rad], shape (n,), in [0, pi].
        thetafs: target readings [rad], shape (n,), in [0, pi].
        tf: duration [s].
        eta: (eta1, eta2) of every move.
        friction: viscous b_v [N m s].
        gamma: tilt axis [rad].
        max_tilt: bound on max |phi| [rad].
        n_steps: RK4 steps (default the plant's).
        tol: tolerance on both residuals.
        certify: "all", "none", or the size of a random sample of the in-bounds moves to
            replay; only replayed moves can succeed.
        fallback: plan the moves the kernels left (end stop, no convergence) one at a time.
        landing_tol: (angle [rad], velocity [rad/s]) of the replay.
        seed: the sample's random seed.

    Returns:
        A :class:`BatchPlan`.

    Raises:
        RangeError: a bad argument, or a plant the kernels do not cover.
    """
    e1, e2 = check_eta(eta)
    probe = SigmoidTilt(0.0, 0.0, tf, e1, e2)
    tf = probe.tf

    def family(plant):
        def traj_of(x):
            return SigmoidTilt(x[0], x[1], tf, e1, e2, plant.direction)

        return traj_of, [0.0, e1 * tf, e2 * tf, tf], {"eta1": e1, "eta2": e2, "tf": tf}

    return _batch(
        model,
        theta0s,
        thetafs,
        family,
        (plan_sigmoid, (tf, (e1, e2))),
        friction=friction,
        gamma=gamma,
        max_tilt=max_tilt,
        n_steps=n_steps,
        tol=tol,
        certify=certify,
        fallback=fallback,
        landing_tol=landing_tol,
        seed=seed,
    )


def plan_sinusoid_batch(
    model,
    theta0s,
    thetafs,
    tf1: float,
    tf2: float,
    *,
    friction: float = 0.0,
    gamma: float | None = None,
    max_tilt: float | None = None,
    n_steps: int | None = None,
    tol: float = 1e-9,
    certify="all",
    fallback: bool = False,
    landing_tol=LANDING_TOL,
    seed: int = 0,
) -> BatchPlan:
    """:func:`~pin_snake.planning.plan_sinusoid` for many moves in one compiled call.

    The arguments are :func:`plan_sigmoid_batch`'s with the lobes' ends tf1 < tf2 [s] in
    place of tf and eta.
    """
    probe = SinusoidTilt(0.0, 0.0, tf1, tf2)
    tf1, tf2 = probe.tf1, probe.tf2

    def family(plant):
        def traj_of(x):
            return SinusoidTilt(x[0], x[1], tf1, tf2, plant.direction)

        return traj_of, [0.0, tf1, tf2], {"tf1": tf1, "tf2": tf2}

    return _batch(
        model,
        theta0s,
        thetafs,
        family,
        (plan_sinusoid, (tf1, tf2)),
        friction=friction,
        gamma=gamma,
        max_tilt=max_tilt,
        n_steps=n_steps,
        tol=tol,
        certify=certify,
        fallback=fallback,
        landing_tol=landing_tol,
        seed=seed,
    )
