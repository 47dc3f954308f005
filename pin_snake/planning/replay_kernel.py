"""The certificate's compiled replay: Dormand-Prince 5(4) with error control, in numba (issue 14).

:func:`replay` integrates one free link under a planned sigmoid (4.9) or sin^3 (4.10)-(4.11)
tilt over [0, tf] with its end stops, the same job as
:func:`pin_snake.planning.certify.replay_single`'s scipy path (``solve_ivp``, DOP853) and on
the same tolerances (rtol, atol of :mod:`~pin_snake.planning.certify`):

* the method is the embedded Dormand-Prince 5(4) pair (the tableau of scipy's RK45, FSAL, its
  4th-order error estimate, the standard step-size control: safety 0.9, factors in [0.2, 10],
  Hairer's initial step), the steps clipped to the tilt's knots (where its third derivative
  jumps);
* a stop is located by bisection on the step's continuous extension (the 4th-order dense output
  of Dormand and Prince) and the link stopped there (its speed is the strike); a link resting on
  its stop and pressed into it stays there: the held acceleration is scanned every 10 ms (at
  most tf / 400) and its turn bisected to 1e-13 s, as the scipy path does with brentq.

Why this is an independent check of the PLAN, although the exact link's model here is the same
tabulation (:mod:`pin_snake.plants.tabulated`) the planner's Newton shoots: what a certificate
must catch is the planner's integration error (a fixed RK4 grid too coarse for the move, the
landing then missed) and a tilt or stop the grid did not resolve.  This replay shares neither
the planner's integrator (RK4 on a fixed grid) nor its grid, nor its basis table (the tilt is
evaluated here from its closed form at every stage time) nor its acceleration code (the
coefficient series are summed here, values only), and it controls its own error.  The model it
shares is exact to rounding: a rigid link's coefficients are trigonometric polynomials of
degree 2 in theta, interpolated from 16 Pinocchio readings and checked against Pinocchio off
the samples when the table is built (4e-16 of the terms; a table above 1e-9 is refused and the
replay takes the scipy path on Pinocchio).  ``tests/test_certify.py`` compares this replay with
the scipy DOP853 replay on Pinocchio, move by move (landing errors agree to 1e-9 rad).

Covered: the pendulum plant and an exact single link with one tilt joint whose table is
tabulated (:func:`pin_snake.plants.tabulated.kernel_of`), under a fixed-axis
:class:`~pin_snake.trajectory.SigmoidTilt` or :class:`~pin_snake.trajectory.SinusoidTilt`, with
the end stops (reach, hold, release).  Not covered (the scipy path replays them): the hexapod's
two tilt joints, other tilt trajectories (the optimal control's), two free links; and a replay
that overflows its samples, whose step fails or that chatters on a stop.  Every kernel is
cached (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..plants.tabulated import kernel_of
from ..trajectory import SigmoidTilt, SinusoidTilt

__all__ = [
    "CHATTER",
    "OK",
    "OVERFLOW",
    "SIGMOID",
    "SINUSOID",
    "STEP_FAILED",
    "covers",
    "replay",
    "run",
]

#: the status codes of :func:`replay`
OK, OVERFLOW, STEP_FAILED, CHATTER = 0, 1, 2, 3
#: the tilt families of :func:`replay`
SIGMOID, SINUSOID = 0, 1

# Dormand-Prince 5(4): nodes, stages, 5th-order weights, error weights (7 stages, FSAL)
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
        [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
)
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
# the continuous extension: y(t + s h) = y + h sum_j (K^T P)_j s^(j + 1)
_P = np.array(
    [
        [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)


@njit(cache=True)
def _smooth(s):
    """The quintic (4.8) and its first two derivatives in s, clamped outside [0, 1]."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        s * s * s * (10.0 + s * (-15.0 + 6.0 * s)),
        30.0 * s * s * (1.0 - s) ** 2,
        (60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)),
    )


@njit(cache=True)
def tilt(fam, par, t):
    """(phi, phi', phi'') at t of the family's closed form (0 outside the move).

    ``fam`` ``SIGMOID``: par = (phi_a, phi_b, eta1 tf, eta2 tf, tf); ``SINUSOID``: par =
    (phi_a, phi_b, tf1, tf2).
    """
    pa, pb = par[0], par[1]
    if fam == SIGMOID:
        t1, t2, tf = par[2], par[3], par[4]
        if t <= 0.0 or t >= tf:
            return 0.0, 0.0, 0.0
        if t <= t1:
            p, dp, ddp = _smooth(t / t1)
            return pa * p, pa * dp / t1, pa * ddp / (t1 * t1)
        if t <= t2:
            d = t2 - t1
            p, dp, ddp = _smooth((t2 - t) / d)
            return pa * p + pb * (1.0 - p), (pb - pa) * dp / d, (pa - pb) * ddp / (d * d)
        d = tf - t2
        p, dp, ddp = _smooth((tf - t) / d)
        return pb * p, -pb * dp / d, pb * ddp / (d * d)
    tf1, tf2 = par[2], par[3]
    if t <= 0.0 or t >= tf2:
        return 0.0, 0.0, 0.0
    if t <= tf1:
        w, x, amp = math.pi / tf1, math.pi * t / tf1, pa
    else:
        w, amp = math.pi / (tf2 - tf1), pb
        x = w * (t - tf1)
    s, c = math.sin(x), math.cos(x)
    return amp * s**3, amp * 3.0 * s * s * c * w, amp * w * w * (6.0 * s * c * c - 3.0 * s**3)


@njit(cache=True)
def accel(kind, coef, b, th, dth, p, dp, ddp):
    """The acceleration theta'' [rad/s^2]: kind 0 the pendulum (3.9), 1 the exact link (3.6).

    The models of :mod:`pin_snake._kernels` (``coef`` as there), values only.
    """
    if kind == 0:
        return coef[0, 0] * math.sin(th + coef[0, 1]) * math.sin(p) - b * dth
    c = np.empty(8)
    for r in range(8):
        c[r] = coef[r, 0]
    for k in range(1, (coef.shape[1] - 1) // 2 + 1):
        ck, sk = math.cos(k * th), math.sin(k * th)
        for r in range(8):
            c[r] += coef[r, 2 * k - 1] * ck + coef[r, 2 * k] * sk
    num = c[1] * ddp + c[2] * dp * dp + c[3] * dp * dth + c[4] * dth * dth + c[5]
    num += c[6] * math.cos(p) + c[7] * math.sin(p) + b * dth
    return -num / c[0]


@njit(cache=True)
def _f(kind, coef, b, fam, par, t, th, dth):
    p, dp, ddp = tilt(fam, par, t)
    return accel(kind, coef, b, th, dth, p, dp, ddp)


@njit(cache=True)
def _step(kind, coef, b, fam, par, t, y, h, k, out, rtol, atol):
    """One Dormand-Prince step from (t, y) with k[0] = f(t, y).

    It fills k[1:] and the new y in ``out``, and returns the error's RMS norm scaled by
    atol + rtol max(|y|, |y_new|).
    """
    for i in range(1, 7):
        y0, y1 = y[0], y[1]
        for j in range(i):
            y0 += h * _A[i, j] * k[j, 0]
            y1 += h * _A[i, j] * k[j, 1]
        k[i, 0] = y1
        k[i, 1] = _f(kind, coef, b, fam, par, t + _C[i] * h, y0, y1)
        if i == 6:
            out[0], out[1] = y0, y1
    err = 0.0
    for c in range(2):
        e = 0.0
        for i in range(7):
            e += _E[i] * k[i, c]
        sc = atol + rtol * max(abs(y[c]), abs(out[c]))
        err += (h * e / sc) ** 2
    return math.sqrt(0.5 * err)


@njit(cache=True)
def _dense(y, k, h, s, c):
    """Component c of the continuous extension at the fraction s of the step."""
    acc, sp = 0.0, s
    for j in range(4):
        q = 0.0
        for i in range(7):
            q += k[i, c] * _P[i, j]
        acc += q * sp
        sp *= s
    return y[c] + h * acc


@njit(cache=True)
def _first_step(kind, coef, b, fam, par, t, y, f0, rtol, atol, span):
    """Hairer's initial step (as scipy's ``select_initial_step``, error order 4)."""
    d0 = d1 = 0.0
    for c in range(2):
        sc = atol + abs(y[c]) * rtol
        d0 += (y[c] / sc) ** 2
        d1 += (f0[c] / sc) ** 2
    d0, d1 = math.sqrt(0.5 * d0), math.sqrt(0.5 * d1)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, span)
    y0, y1 = y[0] + h0 * f0[0], y[1] + h0 * f0[1]
    g1 = _f(kind, coef, b, fam, par, t + h0, y0, y1)
    d2 = 0.0
    for c, fc in ((0, y1), (1, g1)):
        sc = atol + abs(y[c]) * rtol
        d2 += ((fc - f0[c]) / sc) ** 2
    d2 = math.sqrt(0.5 * d2) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.2
    return min(100.0 * h0, h1, span)


@njit(cache=True)
def _rec(ts, ys, n, t, th, dth):
    """Write a sample at row n; the next row, or -1 when the arrays are full."""
    if n < 0 or n >= ts.size:
        return -1
    ts[n], ys[n, 0], ys[n, 1] = t, th, dth
    return n + 1


@njit(cache=True)
def _crossing(y, k, h, stop, side):
    """The fraction s of the step where the continuous extension reaches ``stop`` (bisection)."""
    a, c = 0.0, 1.0
    while (c - a) * h > 1e-14 and c - a > 1e-16:
        m = 0.5 * (a + c)
        if (_dense(y, k, h, m, 0) - stop) * side < 0.0:
            a = m
        else:
            c = m
    return 0.5 * (a + c)


@njit(cache=True)
def _extremum(y, k, h, ext):
    """Widen ext = (min, max) of theta by its extremum inside the step (where theta' turns)."""
    a, c = 0.0, 1.0
    sa = _dense(y, k, h, 0.0, 1)
    while (c - a) * h > 1e-14 and c - a > 1e-16:
        m = 0.5 * (a + c)
        if _dense(y, k, h, m, 1) * sa > 0.0:
            a = m
        else:
            c = m
    th = _dense(y, k, h, 0.5 * (a + c), 0)
    ext[0], ext[1] = min(ext[0], th), max(ext[1], th)


@njit(cache=True)
def _accepted(kind, coef, b, fam, par, t, y, h, span, k, ynew, rtol, atol):
    """Steps until one is accepted: (step taken, next step, at the knot, evaluations, ok)."""
    rejected, nfev = False, 0
    while True:
        hs = min(h, span)
        at_knot = hs >= span * (1.0 - 1e-9)
        if at_knot:
            hs = span
        if hs < 1e-14 * max(1.0, abs(t)):
            return hs, h, at_knot, nfev, False
        err = _step(kind, coef, b, fam, par, t, y, hs, k, ynew, rtol, atol)
        nfev += 6
        if err < 1.0:
            fac = 10.0 if err == 0.0 else min(10.0, 0.9 * err**-0.2)
            if rejected:
                fac = min(1.0, fac)
            return hs, hs * fac, at_knot, nfev, True
        h = hs * max(0.2, 0.9 * err**-0.2)
        rejected = True


@njit(cache=True)
def _free(kind, coef, b, fam, par, knots, t, y, lo, hi, h, rtol, atol, ts, ys, n, ext):
    """Free motion from (t, y) until tf or an end stop; y is updated in place.

    ``ext`` (min, max of theta) is widened by every step's end and extremum.

    Returns:
        (t, samples n, next step h, evaluations, stop reached: -1 low / +1 high / 0, status).
    """
    tf = knots[-1]
    k = np.empty((7, 2))
    ynew = np.empty(2)
    k[0, 0], k[0, 1] = y[1], _f(kind, coef, b, fam, par, t, y[0], y[1])
    nfev = 1
    if h <= 0.0:
        h = _first_step(kind, coef, b, fam, par, t, y, k[0], rtol, atol, tf - t)
        nfev += 1
    seg = 1
    while seg < knots.size - 1 and knots[seg] <= t:
        seg += 1
    while t < tf:
        span = knots[seg] - t
        hs, h, at_knot, m, ok = _accepted(
            kind, coef, b, fam, par, t, y, h, span, k, ynew, rtol, atol
        )
        nfev += m
        if not ok:
            return t, n, h, nfev, 0, STEP_FAILED
        if ynew[0] < lo or ynew[0] > hi:  # reached a stop inside the step: locate it
            side = -1.0 if ynew[0] < lo else 1.0
            s = _crossing(y, k, hs, lo if side < 0 else hi, side)
            th, dth = _dense(y, k, hs, s, 0), _dense(y, k, hs, s, 1)
            t = t + s * hs
            y[0], y[1] = th, dth
            ext[0], ext[1] = min(ext[0], th), max(ext[1], th)
            n = _rec(ts, ys, n, t, th, dth)
            return t, n, h, nfev, int(side), OK if n > 0 else OVERFLOW
        if y[1] * ynew[1] < 0.0:
            _extremum(y, k, hs, ext)
        ext[0], ext[1] = min(ext[0], ynew[0]), max(ext[1], ynew[0])
        t = knots[seg] if at_knot else t + hs
        if at_knot and seg < knots.size - 1:
            seg += 1
        y[0], y[1] = ynew[0], ynew[1]
        k[0, 0], k[0, 1] = k[6, 0], k[6, 1]  # first same as last
        n = _rec(ts, ys, n, t, y[0], y[1])
        if n < 0:
            return t, n, h, nfev, 0, OVERFLOW
    return t, n, h, nfev, 0, OK


@njit(cache=True)
def _release_time(kind, coef, b, fam, par, t, th, side, tf):
    """When a link held on its stop at ``th`` is pulled off: (time, evaluations); -1: held to tf.

    The held acceleration (signed: >= 0 presses into the stop) is scanned every 10 ms (at most
    tf / 400), and its first turn bisected to 1e-13 s (the returned time pulls).
    """
    m = max(3, int(math.ceil((tf - t) / min(1e-2, tf / 400.0))) + 1)
    prev = t
    for i in range(m):
        s = tf if i == m - 1 else t + i * ((tf - t) / (m - 1))
        if _f(kind, coef, b, fam, par, s, th, 0.0) * side < 0.0:
            if i == 0:
                return s, 1
            a, c, nfev = prev, s, i + 1
            while c - a > 1e-13:
                mid = 0.5 * (a + c)
                nfev += 1
                if _f(kind, coef, b, fam, par, mid, th, 0.0) * side < 0.0:
                    c = mid
                else:
                    a = mid
            return c, nfev
        prev = s
    return -1.0, m


@njit(cache=True)
def replay(kind, coef, b, fam, par, knots, th0, dth0, lo, hi, rtol, atol, ts, ys, ext):
    """Replay one free link over [knots[0], knots[-1]] from (th0, dth0) with its end stops.

    Args:
        kind: 0 pendulum, 1 tabulated exact link (:mod:`pin_snake._kernels`).
        coef: the model's coefficients, 2-d.
        b: friction (c = b_v / I on the pendulum, b_v on the exact link).
        fam: ``SIGMOID`` or ``SINUSOID``.
        par: the family's parameters (:func:`tilt`).
        knots: the tilt's segment boundaries [s], from 0 to tf; steps end on each.
        th0: theta [rad] at 0.
        dth0: theta' [rad/s] at 0.
        lo: the low end stop [rad] (-inf: none).
        hi: the high end stop [rad] (inf: none).
        rtol: relative tolerance (of theta, theta').
        atol: absolute tolerance.
        ts: the sample times are written here, shape (M,).
        ys: the samples (theta, theta') likewise, shape (M, 2).
        ext: (min, max) of theta over the replay is written here, shape (2,): the samples and
            every step's extremum (where the continuous extension's theta' turns).

    Returns:
        (samples n, strike [rad/s], evaluations, status, t reached [s]): status ``OK``,
        ``OVERFLOW`` (more than M samples), ``STEP_FAILED`` (the step fell below 1e-14 t) or
        ``CHATTER`` (1000 switches between held and free motion before tf).
    """
    y = np.array([th0, dth0])
    tf = knots[-1]
    t = knots[0]
    n = _rec(ts, ys, 0, t, th0, dth0)
    ext[0], ext[1] = th0, th0
    strike, nfev, h = 0.0, 0, 0.0
    for _ in range(1000):  # modes: free, held on a stop; each switch is an event
        if t >= tf - 1e-12:
            return n, strike, nfev, OK, t
        th = y[0]
        side = -1.0 if th <= lo else (1.0 if th >= hi else 0.0)
        if side != 0.0 and y[1] * side >= 0.0:
            nfev += 1
            if _f(kind, coef, b, fam, par, t, th, 0.0) * side >= 0.0:  # held until pulled off
                t_rel, m = _release_time(kind, coef, b, fam, par, t, th, side, tf)
                nfev += m
                t = tf if t_rel < 0.0 else t_rel
                y[1] = 0.0
                n = _rec(ts, ys, n, t, th, 0.0)
                if n < 0:
                    return n, strike, nfev, OVERFLOW, t
                h = 0.0
                continue
        t, n, h, m, hit, status = _free(
            kind, coef, b, fam, par, knots, t, y, lo, hi, h, rtol, atol, ts, ys, n, ext
        )
        nfev += m
        if status != OK:
            return n, strike, nfev, status, t
        if hit != 0:  # reached a stop: stopped there
            strike = max(strike, abs(y[1]))
            y[0], y[1] = (lo if hit < 0 else hi), 0.0
            ext[0], ext[1] = min(ext[0], y[0]), max(ext[1], y[0])
            n = _rec(ts, ys, n, t, y[0], 0.0)
            if n < 0:
                return n, strike, nfev, OVERFLOW, t
            h = 0.0
    if t >= tf - 1e-12:
        return n, strike, nfev, OK, t
    return n, strike, nfev, CHATTER, t


#: the first sample arrays' length; an overflow retries with 8x, twice
SAMPLES = 4096


def _family(traj, tf: float):
    """(family, parameters, knots) of a fixed-axis sigmoid or sin^3 tilt over [0, tf], or None."""
    if getattr(traj, "direction", None) is not None or abs(traj.duration - tf) > 1e-12 * tf:
        return None
    if type(traj) is SigmoidTilt:
        t1, t2 = traj.breakpoints
        par = np.array([traj.phi_a, traj.phi_b, t1, t2, traj.tf])
        return SIGMOID, par, np.array([0.0, t1, t2, traj.tf])
    if type(traj) is SinusoidTilt:
        par = np.array([traj.phi_a, traj.phi_b, traj.tf1, traj.tf2])
        return SINUSOID, par, np.array([0.0, traj.tf1, traj.tf2])
    return None


def covers(plant, traj, tf: float) -> bool:
    """Whether :func:`run` replays this plan (a kernel plant, a fixed-axis sigmoid or sinusoid)."""
    return getattr(plant, "direction", None) is None and (
        kernel_of(plant) is not None and _family(traj, tf) is not None
    )


def run(plant, traj, theta0: float, dtheta0: float, tf: float, rtol: float, atol: float):
    """The compiled replay of a covered plan (:func:`covers`).

    Returns:
        (t [s], theta [rad], theta' [rad/s], (min, max) of theta [rad], strike [rad/s],
        evaluations, status): the arrays of the samples, the range with the extrema between
        them; status ``OK`` or why the replay stopped (the arrays then partial).
    """
    kind, coef, b, lo, hi = kernel_of(plant)
    fam, par, knots = _family(traj, tf)
    size = SAMPLES
    for _ in range(3):
        ts, ys, ext = np.empty(size), np.empty((size, 2)), np.empty(2)
        n, strike, nfev, status, _ = replay(
            kind, coef, b, fam, par, knots, theta0, dtheta0, lo, hi, rtol, atol, ts, ys, ext
        )
        if status != OVERFLOW:
            break
        size *= 8
    n = max(n, 0)
    return ts[:n], ys[:n, 0], ys[:n, 1], ext, strike, nfev, status
