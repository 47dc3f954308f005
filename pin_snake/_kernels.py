"""Compiled (numba) shooting of one free link with its sensitivities, and Newton on it.

The one-link planners of 4.1.2 solve theta(tf) = theta_f, theta'(tf) = 0 for the tilt
parameters x = (phi_a, phi_b) of phi(t) = phi_a a(t) + phi_b b(t).  Here the shoot (fixed-step
RK4 on the planner's grid, the same operations as :func:`pin_snake.integrate.shoot_sine` and
:func:`pin_snake.integrate.rk4_step`) carries the variational equations beside the motion:

    S_j'' = f_theta S_j + f_theta' S_j' + f_phi a_j + f_phi' a_j' + f_phi'' a_j''

(S_j = d theta / d x_j, a_j the basis), so Newton gets the exact Jacobian of the shooting map
on the grid instead of finite differences.  Two models (``kind``):

* 0, the modulated pendulum (3.9): theta'' = A sin(theta + offset) sin(phi) - c theta';
  ``coef`` = [[A, offset]], ``b`` = c.
* 1, an exact single link (3.6) whose table tilts about one axis:

      theta'' = -(H_ft phi'' + C_pp phi'^2 + C_pt phi' theta' + C_tt theta'^2
                  + G_0 + G_c cos(phi) + G_s sin(phi) + b theta') / H_ff,

  the eight modulating coefficients functions of theta alone (the tilt joint comes first in
  the chain, so the mass matrix does not depend on phi, and gravity in the tilted frame is
  linear in 1, cos(phi), sin(phi)).  ``coef`` holds their trigonometric interpolants
  c(theta) = c_0 + sum_k (c_2k-1 cos k theta + c_2k sin k theta), rows in the order above
  (:mod:`pin_snake.plants.tabulated` builds them from Pinocchio and measures their error).

The joint's end stops are not handled here: a shoot that starts pressed into a stop or reaches
one returns the flag ``STOP`` and the caller integrates that move with the Python plant.
Nothing of Pinocchio and nothing of pin_snake is imported; every kernel is cached
(``cache=True``) so only the first call on a machine compiles.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["OK", "NOT_CONVERGED", "STOP", "SINGULAR", "shoot", "newton", "linear_guess", "batch"]

#: the status codes of :func:`newton` (and of every move of :func:`batch`)
OK, NOT_CONVERGED, STOP, SINGULAR = 0, 1, 2, 3
#: halvings of a Newton step that does not reduce the residual before Newton gives up
HALVINGS = 5


@njit(cache=True)
def _acc(kind, coef, b, th, dth, p, dp, ddp):
    """The acceleration theta'' and its partials (f, f_theta, f_theta', f_phi, f_phi', f_phi'')."""
    if kind == 0:
        big_a, off = coef[0, 0], coef[0, 1]
        st, sp = math.sin(th + off), math.sin(p)
        f = big_a * st * sp - b * dth
        return f, big_a * math.cos(th + off) * sp, -b, big_a * st * math.cos(p), 0.0, 0.0
    # the eight series c_r(theta) and their derivatives, sharing cos k theta, sin k theta
    hff, hft, cpp, cpt = coef[0, 0], coef[1, 0], coef[2, 0], coef[3, 0]
    ctt, g0, gc, gs = coef[4, 0], coef[5, 0], coef[6, 0], coef[7, 0]
    dhff = dhft = dcpp = dcpt = dctt = dg0 = dgc = dgs = 0.0
    c1, s1 = math.cos(th), math.sin(th)
    ck, sk = 1.0, 0.0
    for k in range(1, (coef.shape[1] - 1) // 2 + 1):
        ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        i, j = 2 * k - 1, 2 * k
        kc, ks = k * ck, k * sk
        hff += coef[0, i] * ck + coef[0, j] * sk
        dhff += coef[0, j] * kc - coef[0, i] * ks
        hft += coef[1, i] * ck + coef[1, j] * sk
        dhft += coef[1, j] * kc - coef[1, i] * ks
        cpp += coef[2, i] * ck + coef[2, j] * sk
        dcpp += coef[2, j] * kc - coef[2, i] * ks
        cpt += coef[3, i] * ck + coef[3, j] * sk
        dcpt += coef[3, j] * kc - coef[3, i] * ks
        ctt += coef[4, i] * ck + coef[4, j] * sk
        dctt += coef[4, j] * kc - coef[4, i] * ks
        g0 += coef[5, i] * ck + coef[5, j] * sk
        dg0 += coef[5, j] * kc - coef[5, i] * ks
        gc += coef[6, i] * ck + coef[6, j] * sk
        dgc += coef[6, j] * kc - coef[6, i] * ks
        gs += coef[7, i] * ck + coef[7, j] * sk
        dgs += coef[7, j] * kc - coef[7, i] * ks
    cp, sp = math.cos(p), math.sin(p)
    num = hft * ddp + cpp * dp * dp + cpt * dp * dth + ctt * dth * dth + g0 + gc * cp + gs * sp
    num += b * dth
    f = -num / hff
    dnum = dhft * ddp + dcpp * dp * dp + dcpt * dp * dth + dctt * dth * dth + dg0
    dnum += dgc * cp + dgs * sp
    return (
        f,
        -(dnum + f * dhff) / hff,
        -(cpt * dp + 2.0 * ctt * dth + b) / hff,
        -(gs * cp - gc * sp) / hff,
        -(2.0 * cpp * dp + cpt * dth) / hff,
        -hft / hff,
    )


@njit(cache=True)
def _stage(kind, coef, b, th, dth, sa, dsa, sb, dsb, pa, pb, row):
    """One RK4 stage: (theta'', S_a'', S_b'') at the state and the basis ``row``."""
    p = pa * row[0] + pb * row[3]
    dp = pa * row[1] + pb * row[4]
    ddp = pa * row[2] + pb * row[5]
    f, ft, fv, fp, fdp, fddp = _acc(kind, coef, b, th, dth, p, dp, ddp)
    ga = ft * sa + fv * dsa + fp * row[0] + fdp * row[1] + fddp * row[2]
    gb = ft * sb + fv * dsb + fp * row[3] + fdp * row[4] + fddp * row[5]
    return f, ga, gb


@njit(cache=True)
def shoot(kind, coef, b, th, dth, pa, pb, grid, table, lo, hi, ths, dths):
    """RK4 from (theta, theta') with the sensitivities to (phi_a, phi_b), from zero.

    Args:
        kind: 0 pendulum, 1 tabulated exact link (module docstring).
        coef: the model's coefficients, 2-d.
        b: the friction coefficient (c = b_v / I on the pendulum, b_v on the exact link).
        th: theta [rad] at grid[0].
        dth: theta' [rad/s] there.
        pa: phi_a [rad].
        pb: phi_b [rad].
        grid: times [s], shape (N,).
        table: the basis (a, a', a'', b, b', b'') at the grid points and step midpoints,
            shape (2 N - 1, 6).
        lo: the low end stop [rad] (-inf: none).
        hi: the high end stop [rad] (inf: none).
        ths: theta at the grid points is written here, shape (N,) (or shape (0,): not kept).
        dths: theta' likewise.

    Returns:
        (theta(tf), theta'(tf), d theta/d phi_a, d theta/d phi_b, d theta'/d phi_a,
        d theta'/d phi_b, min theta, max theta, flag): flag ``STOP`` if the link started a
        step pressed into a stop or reached one (the rest is then not the plant's motion).
    """
    keep = ths.size > 0
    sa, dsa, sb, dsb = 0.0, 0.0, 0.0, 0.0
    tmin, tmax = th, th
    if keep:
        ths[0], dths[0] = th, dth
    for i in range(1, grid.size):
        h = grid[i] - grid[i - 1]
        hh = 0.5 * h
        r0, rm, r1 = table[2 * i - 2], table[2 * i - 1], table[2 * i]
        k1, ka1, kb1 = _stage(kind, coef, b, th, dth, sa, dsa, sb, dsb, pa, pb, r0)
        if th <= lo or th >= hi:
            side = -1.0 if th <= lo else 1.0
            if dth * side >= 0.0 and k1 * side >= 0.0:
                return th, dth, sa, sb, dsa, dsb, tmin, tmax, STOP
        v2, va2, vb2 = dth + hh * k1, dsa + hh * ka1, dsb + hh * kb1
        k2, ka2, kb2 = _stage(
            kind, coef, b, th + hh * dth, v2, sa + hh * dsa, va2, sb + hh * dsb, vb2, pa, pb, rm
        )
        v3, va3, vb3 = dth + hh * k2, dsa + hh * ka2, dsb + hh * kb2
        k3, ka3, kb3 = _stage(
            kind, coef, b, th + hh * v2, v3, sa + hh * va2, va3, sb + hh * vb2, vb3, pa, pb, rm
        )
        v4, va4, vb4 = dth + h * k3, dsa + h * ka3, dsb + h * kb3
        k4, ka4, kb4 = _stage(
            kind, coef, b, th + h * v3, v4, sa + h * va3, va4, sb + h * vb3, vb4, pa, pb, r1
        )
        h6 = h / 6.0
        th = th + h6 * (dth + 2 * v2 + 2 * v3 + v4)
        dth = dth + h6 * (k1 + 2 * k2 + 2 * k3 + k4)
        sa = sa + h6 * (dsa + 2 * va2 + 2 * va3 + va4)
        dsa = dsa + h6 * (ka1 + 2 * ka2 + 2 * ka3 + ka4)
        sb = sb + h6 * (dsb + 2 * vb2 + 2 * vb3 + vb4)
        dsb = dsb + h6 * (kb1 + 2 * kb2 + 2 * kb3 + kb4)
        if th < lo or th > hi:
            return th, dth, sa, sb, dsa, dsb, tmin, tmax, STOP
        tmin, tmax = min(tmin, th), max(tmax, th)
        if keep:
            ths[i], dths[i] = th, dth
    return th, dth, sa, sb, dsa, dsb, tmin, tmax, OK


@njit(cache=True)
def linear_guess(big_a, off, th0, thf, t, ga, gb):
    """(phi_a, phi_b, ok) of the linear model theta'' = A sin(theta + offset) phi (4.8).

    The guess of :func:`pin_snake.planning.sigmoid._linear_guess` (trapezoidal moments along
    the quintic guess path at the times ``t`` with the basis values ``ga``, ``gb`` there).
    Not ok: the fallback (+-1 deg, signed) of that function.
    """
    tf = t[-1]
    m00, m01, m10, m11, ssum = 0.0, 0.0, 0.0, 0.0, 0.0
    n = t.size
    wa = np.empty(n)
    wb = np.empty(n)
    wc = np.empty(n)
    wd = np.empty(n)
    for i in range(n):
        mu = t[i] / tf
        g = th0 + (10 * mu**3 - 15 * mu**4 + 6 * mu**5) * (thf - th0)
        s = math.sin(g + off)
        ssum += s
        w = big_a * s
        wa[i], wb[i] = w * ga[i], w * gb[i]
        wc[i], wd[i] = (tf - t[i]) * w * ga[i], (tf - t[i]) * w * gb[i]
    for i in range(n - 1):
        dt = 0.5 * (t[i + 1] - t[i])
        m00 += dt * (wa[i] + wa[i + 1])
        m01 += dt * (wb[i] + wb[i + 1])
        m10 += dt * (wc[i] + wc[i + 1])
        m11 += dt * (wd[i] + wd[i + 1])
    det = m00 * m11 - m01 * m10
    r = thf - th0
    if det != 0.0:
        xa, xb = -m01 * r / det, m00 * r / det
        if math.isfinite(xa) and math.isfinite(xb) and max(abs(xa), abs(xb)) < math.radians(30):
            return xa, xb, True
    mean = ssum / n
    d = math.copysign(math.radians(1.0), r * (mean if mean != 0.0 else 1.0))
    return d, -d, False


@njit(cache=True)
def newton(kind, coef, b, th0, thf, pa, pb, grid, table, lo, hi, tol, max_iter):
    """Newton's method on the shooting map with the exact Jacobian, from (pa, pb).

    Converged when |theta(tf) - theta_f| < tol and |theta'(tf)| max(1, tf) < tol (the scaled
    residual of the Python planner).  A step that does not reduce the scaled residual is halved
    (up to ``HALVINGS`` times; then Newton has stalled: not converged).

    Returns:
        (phi_a, phi_b, theta(tf) - theta_f, theta'(tf), shoots, status, min theta, max theta)
        with status ``OK``, ``NOT_CONVERGED``, ``STOP`` (a shoot met an end stop) or
        ``SINGULAR`` (a zero or non-finite Jacobian or residual).
    """
    sc = max(1.0, grid[-1] - grid[0])
    none = np.empty(0)
    th, dth, ja, jb, jc, jd, tmin, tmax, flag = shoot(
        kind, coef, b, th0, 0.0, pa, pb, grid, table, lo, hi, none, none
    )
    shoots = 1
    if flag != OK:
        return pa, pb, th - thf, dth, shoots, STOP, tmin, tmax
    r0, r1 = th - thf, dth
    for _ in range(max_iter):
        if abs(r0) < tol and abs(r1) * sc < tol:
            return pa, pb, r0, r1, shoots, OK, tmin, tmax
        det = ja * jd - jb * jc  # Jacobian [[ja, jb], [jc, jd]]
        if det == 0.0 or not math.isfinite(det):
            return pa, pb, r0, r1, shoots, SINGULAR, tmin, tmax
        da = -(jd * r0 - jb * r1) / det
        db = -(ja * r1 - jc * r0) / det
        norm = max(abs(r0), abs(r1) * sc)
        lam = 1.0
        for _ in range(HALVINGS + 1):
            out = shoot(kind, coef, b, th0, 0.0, pa + lam * da, pb + lam * db, grid, table, lo,
                        hi, none, none)  # fmt: skip
            shoots += 1
            if out[8] != OK:
                return pa + lam * da, pb + lam * db, out[0] - thf, out[1], shoots, STOP, tmin, tmax
            n_new = max(abs(out[0] - thf), abs(out[1]) * sc)
            if math.isfinite(n_new) and n_new < norm:
                break
            lam *= 0.5
        else:  # no step along Newton's direction reduces the residual: stalled
            return pa, pb, r0, r1, shoots, NOT_CONVERGED, tmin, tmax
        pa, pb = pa + lam * da, pb + lam * db
        th, dth, ja, jb, jc, jd, tmin, tmax = out[:8]
        r0, r1 = th - thf, dth
    if abs(r0) < tol and abs(r1) * sc < tol:
        return pa, pb, r0, r1, shoots, OK, tmin, tmax
    return pa, pb, r0, r1, shoots, NOT_CONVERGED, tmin, tmax


@njit(cache=True, parallel=True)
def batch(kind, coef, b, th0s, thfs, grid, table, big_a, off, tg, ga, gb, lo, hi, tol, max_iter):
    """:func:`linear_guess` then :func:`newton` for every move (theta0s[i], thetafs[i]).

    One compiled call over the moves (``prange``: the moves are split over the cores).

    Returns:
        (params (n, 2) [rad], residuals (n, 2) [rad, rad/s], status (n,), shoots (n,),
        theta range (n, 2) [rad] over the grid).
    """
    n = th0s.size
    params = np.empty((n, 2))
    res = np.empty((n, 2))
    status = np.empty(n, np.int64)
    shoots = np.empty(n, np.int64)
    span = np.empty((n, 2))
    for i in prange(n):
        xa, xb, _ = linear_guess(big_a, off, th0s[i], thfs[i], tg, ga, gb)
        out = newton(kind, coef, b, th0s[i], thfs[i], xa, xb, grid, table, lo, hi, tol, max_iter)
        params[i, 0], params[i, 1] = out[0], out[1]
        res[i, 0], res[i, 1] = out[2], out[3]
        shoots[i], status[i] = out[4], out[5]
        span[i, 0], span[i, 1] = out[6], out[7]
    return params, res, status, shoots, span
