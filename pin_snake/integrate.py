"""The fixed-step integrators, the step's cubic Hermite interpolant and event location on it.

Every RK4 of the package is here: the planners' shooting (:mod:`pin_snake.plants`), the
simulator's step between events (:mod:`pin_snake.sim.engine`) and the closed loop of 5.1
(:mod:`pin_snake.analysis.lyapunov`).  The kernels are one classical Runge-Kutta step written
for what each caller integrates (floats, a short sequence, numpy arrays):

    x_{n+1} = x_n + h/6 (v_1 + 2 v_2 + 2 v_3 + v_4)
    v_{n+1} = v_n + h/6 (a_1 + 2 a_2 + 2 a_3 + a_4)

for x'' = a(x, x') (v_i the stage rates, a_i the stage accelerations; the first-order
:func:`rk4_system` is the same step on y' = f(y)).  Each keeps the order of floating-point
operations of the code it replaced, so every result is unchanged to the bit.  There are two:
:func:`rk4_step` and :func:`shoot_sine` sum k_1 + 2 k_2 + 2 k_3 + k_4 from the left, and
:func:`rk4_system`, :func:`rk4_pair` and :func:`rk4_vector` sum k_1 + 2 (k_2 + k_3) + k_4 (the
two differ in the last bit); within each group the kernels give the same numbers.  Pure
Python and numpy: nothing of Pinocchio, nothing of pin_snake.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

__all__ = [
    "EVENT_XTOL",
    "hermite",
    "hermite_derivative",
    "hermite_midpoint",
    "hermite_midpoint_derivative",
    "hermite_root",
    "locate",
    "rk4_pair",
    "rk4_step",
    "rk4_system",
    "rk4_vector",
    "shoot_sine",
    "simpson",
]

#: the time tolerance [s] of an event located inside a step (brentq's xtol)
EVENT_XTOL = 1e-13


def rk4_step(acc, x, v, h, r0=(), rm=(), r1=(), a1=None):
    """One classical RK4 step of x'' = acc(x, x', *row) over h (floats or numpy arrays).

    Args:
        acc: the acceleration ``acc(x, v, *row)``.
        x: the coordinate at the step's start (float or array).
        v: its rate.
        h: the step [s].
        r0: the extra arguments of ``acc`` (a tilt row) at the step's start.
        rm: those at its midpoint.
        r1: those at its end.
        a1: ``acc(x, v, *r0)`` if the caller has it already.

    Returns:
        (x, v) at the step's end.
    """
    hh = 0.5 * h
    k1 = acc(x, v, *r0) if a1 is None else a1
    v2 = v + hh * k1
    k2 = acc(x + hh * v, v2, *rm)
    v3 = v + hh * k2
    k3 = acc(x + hh * v2, v3, *rm)
    v4 = v + h * k3
    k4 = acc(x + h * v3, v4, *r1)
    return x + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4), v + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def shoot_sine(big_a, offset, c, sin_phi, grid, x, v):
    """RK4 of x'' = A sin(x + offset) sin(phi) - c x' over a grid: the modulated pendulum (3.9).

    :func:`rk4_step` on every step with the model written inline (the one-link planner's inner
    loop, where a function call per stage makes a shoot 1.4 to 1.7 times as slow).

    Args:
        big_a: A [1/s^2].
        offset: alpha - gamma [rad].
        c: b_v / I [1/s].
        sin_phi: sin(phi) at the grid points and step midpoints (2 N - 1 floats).
        grid: times [s], N of them.
        x: theta [rad] at grid[0].
        v: theta' [rad/s] at grid[0].

    Returns:
        (theta, theta_dot) as lists of N floats.
    """
    sin = math.sin
    xs, vs = [x], [v]
    sp = sin_phi
    for i in range(1, len(grid)):
        h = grid[i] - grid[i - 1]
        hh = 0.5 * h
        s0, sm, s1 = sp[2 * i - 2], sp[2 * i - 1], sp[2 * i]
        k1 = big_a * sin(x + offset) * s0 - c * v
        v2 = v + hh * k1
        k2 = big_a * sin(x + hh * v + offset) * sm - c * v2
        v3 = v + hh * k2
        k3 = big_a * sin(x + hh * v2 + offset) * sm - c * v3
        v4 = v + h * k3
        k4 = big_a * sin(x + h * v3 + offset) * s1 - c * v4
        x = x + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs.append(x)
        vs.append(v)
    return xs, vs


def rk4_pair(acc, q2, q3, d2, d3, h, r0=(), rm=(), r1=()):
    """:func:`rk4_system` on two coordinates, floats, ``acc(q2, q3, d2, d3, *row)`` -> (a2, a3).

    The two-link planner's step (4.2), unrolled: through :func:`rk4_system` a concurrent plan
    on (3.22) takes a tenth longer.

    Args:
        acc: the accelerations ``acc(q2, q3, d2, d3, *row)``, a pair.
        q2: the first coordinate at the step's start.
        q3: the second.
        d2: the rate of the first.
        d3: the rate of the second.
        h: the step [s].
        r0: the extra arguments of ``acc`` (a tilt row) at the step's start.
        rm: those at its midpoint.
        r1: those at its end.

    Returns:
        (q2, q3, d2, d3) at the step's end.
    """
    hh = 0.5 * h
    k1 = acc(q2, q3, d2, d3, *r0)
    v2 = (d2 + hh * k1[0], d3 + hh * k1[1])
    k2 = acc(q2 + hh * d2, q3 + hh * d3, v2[0], v2[1], *rm)
    v3 = (d2 + hh * k2[0], d3 + hh * k2[1])
    k3 = acc(q2 + hh * v2[0], q3 + hh * v2[1], v3[0], v3[1], *rm)
    v4 = (d2 + h * k3[0], d3 + h * k3[1])
    k4 = acc(q2 + h * v3[0], q3 + h * v3[1], v4[0], v4[1], *r1)
    h6 = h / 6.0
    return (
        q2 + h6 * (d2 + 2 * (v2[0] + v3[0]) + v4[0]),
        q3 + h6 * (d3 + 2 * (v2[1] + v3[1]) + v4[1]),
        d2 + h6 * (k1[0] + 2 * (k2[0] + k3[0]) + k4[0]),
        d3 + h6 * (k1[1] + 2 * (k2[1] + k3[1]) + k4[1]),
    )


def rk4_system(f, y, h, r0=(), rm=(), r1=()):
    """One classical RK4 step of the first-order system y' = f(y, row) over h.

    With y = (x, x') and f = (x', a) this is :func:`rk4_step` but for the order of the sums:
    k1 + 2 (k2 + k3) + k4.

    Args:
        f: ``f(y, row)`` -> the rates, a sequence as long as y.
        y: the state at the step's start (a sequence of floats).
        h: the step [s].
        r0: the second argument of ``f`` at the step's start.
        rm: that at its midpoint.
        r1: that at its end.

    Returns:
        The state at the step's end, a list.
    """
    hh = 0.5 * h
    k1 = f(y, r0)
    k2 = f([x + hh * k for x, k in zip(y, k1, strict=True)], rm)
    k3 = f([x + hh * k for x, k in zip(y, k2, strict=True)], rm)
    k4 = f([x + h * k for x, k in zip(y, k3, strict=True)], r1)
    h6 = h / 6.0
    return [
        x + h6 * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(y, k1, k2, k3, k4, strict=True)
    ]


def rk4_vector(rhs, qm, vm, h, a1=None, t=0.0):
    """One classical RK4 step of (q, v) with accelerations ``rhs(q, v, stage, t)``.

    The simulator's step (numpy arrays of a phase's 2 to 5 moving coordinates in and out; the
    stage 0 to 3 lets ``rhs`` keep one work buffer per stage).  Written on Python floats: for
    so few coordinates that is twice as fast as numpy on tiny arrays, and gives the same
    numbers.

    Args:
        rhs: the accelerations ``rhs(q, v, stage, t)``, an array.
        qm: the coordinates at t, shape (n,).
        vm: their rates, shape (n,).
        h: the step [s].
        a1: ``rhs(qm, vm, 0, t)`` if the caller has it already.
        t: the step's start [s].

    Returns:
        (q, v) at t + h, arrays of shape (n,).
    """
    if a1 is None:
        a1 = rhs(qm, vm, 0, t)
    arr = np.array
    hh = 0.5 * h
    h6 = h / 6.0
    tm, te = t + hh, t + h
    if len(qm) == 2:
        q0, q1 = qm.tolist()
        v0, v1 = vm.tolist()
        k0, k1 = a1.tolist()
        b0, b1 = v0 + hh * k0, v1 + hh * k1
        c0, c1 = rhs(arr((q0 + hh * v0, q1 + hh * v1)), arr((b0, b1)), 1, tm).tolist()
        d0, d1 = v0 + hh * c0, v1 + hh * c1
        e0, e1 = rhs(arr((q0 + hh * b0, q1 + hh * b1)), arr((d0, d1)), 2, tm).tolist()
        f0, f1 = v0 + h * e0, v1 + h * e1
        g0, g1 = rhs(arr((q0 + h * d0, q1 + h * d1)), arr((f0, f1)), 3, te).tolist()
        return (
            arr((q0 + h6 * (v0 + 2 * (b0 + d0) + f0), q1 + h6 * (v1 + 2 * (b1 + d1) + f1))),
            arr((v0 + h6 * (k0 + 2 * (c0 + e0) + g0), v1 + h6 * (k1 + 2 * (c1 + e1) + g1))),
        )
    q, v, k1 = qm.tolist(), vm.tolist(), a1.tolist()
    r = range(len(q))
    v2 = [v[i] + hh * k1[i] for i in r]
    a2 = rhs(arr([q[i] + hh * v[i] for i in r]), arr(v2), 1, tm).tolist()
    v3 = [v[i] + hh * a2[i] for i in r]
    a3 = rhs(arr([q[i] + hh * v2[i] for i in r]), arr(v3), 2, tm).tolist()
    v4 = [v[i] + h * a3[i] for i in r]
    a4 = rhs(arr([q[i] + h * v3[i] for i in r]), arr(v4), 3, te).tolist()
    return (
        arr([q[i] + h6 * (v[i] + 2 * (v2[i] + v3[i]) + v4[i]) for i in r]),
        arr([v[i] + h6 * (k1[i] + 2 * (a2[i] + a3[i]) + a4[i]) for i in r]),
    )


def simpson(h, fa, fm, fb):
    """Simpson's rule over a step of length h: h/6 (f(a) + 4 f(m) + f(b)).

    Args:
        h: the step.
        fa: the integrand at the step's start (float or array).
        fm: at its midpoint.
        fb: at its end.
    """
    return h / 6.0 * (fa + 4.0 * fm + fb)


def hermite(t0, t1, x0, x1, d0, d1, tt):
    """The cubic Hermite interpolant at tt of a step [t0, t1].

    Args:
        t0: the step's start [s].
        t1: its end [s].
        x0: the value at t0 (float or array).
        x1: the value at t1.
        d0: the time derivative at t0.
        d1: the time derivative at t1.
        tt: the time [s].

    Returns:
        x(tt): the cubic with x(t0) = x0, x(t1) = x1, x'(t0) = d0, x'(t1) = d1.
    """
    h = t1 - t0
    s = (tt - t0) / h
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * x0
        + (s3 - 2 * s2 + s) * h * d0
        + (-2 * s3 + 3 * s2) * x1
        + (s3 - s2) * h * d1
    )


def hermite_derivative(t0, t1, x0, x1, d0, d1, tt):
    """The time derivative at tt of :func:`hermite` (same arguments)."""
    h = t1 - t0
    s = (tt - t0) / h
    s2 = s * s
    return (6 * s2 - 6 * s) * (x0 - x1) / h + (3 * s2 - 4 * s + 1) * d0 + (3 * s2 - 2 * s) * d1


def hermite_midpoint(h, x0, x1, d0, d1):
    """:func:`hermite` at the midpoint of a step of length h: (x0 + x1)/2 + h (d0 - d1)/8."""
    return 0.5 * (x0 + x1) + 0.125 * h * (d0 - d1)


def hermite_midpoint_derivative(h, x0, x1, d0, d1):
    """:func:`hermite_derivative` at the midpoint: 3 (x1 - x0) / (2 h) - (d0 + d1) / 4."""
    return 1.5 * (x1 - x0) / h - 0.25 * (d0 + d1)


def locate(f, a, b):
    """The root of f in [a, b] (f(a), f(b) of opposite signs) by brentq to :data:`EVENT_XTOL`."""
    return brentq(f, a, b, xtol=EVENT_XTOL)


def hermite_root(t0, t1, x0, x1, d0, d1, level=0.0, lo=None, hi=None):
    """The time in [lo, hi] (default the step) where the step's :func:`hermite` meets ``level``.

    Args:
        t0: the step's start [s].
        t1: its end [s].
        x0: the interpolated value at t0 (a float).
        x1: the value at t1.
        d0: its time derivative at t0.
        d1: its time derivative at t1.
        level: the value sought.
        lo: the bracket's start [s] (default t0); x - level changes sign across [lo, hi].
        hi: the bracket's end [s] (default t1).

    Returns:
        The time [s] (brentq, :data:`EVENT_XTOL`).
    """

    def f(tt):
        return hermite(t0, t1, x0, x1, d0, d1, tt) - level

    return locate(f, t0 if lo is None else lo, t1 if hi is None else hi)
