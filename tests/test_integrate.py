"""pin_snake.integrate: the RK4 kernels (order, agreement with each other, the held modes),
the cubic Hermite interpolant and event location on it, and that no other module keeps an RK4
of its own."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from pin_snake.integrate import (
    hermite,
    hermite_derivative,
    hermite_midpoint,
    hermite_midpoint_derivative,
    hermite_root,
    locate,
    rk4_pair,
    rk4_step,
    rk4_system,
    rk4_vector,
    shoot_sine,
    simpson,
)

from .conftest import REPO

W = 2.0  # the oscillator's angular frequency [rad/s]


def _oscillator_error(kernel, n: int, t_end: float = 3.0) -> float:
    """|error| of x'' = -W^2 x from (1, 0) after n steps to t_end (exact: cos W t)."""
    h = t_end / n
    x, v = 1.0, 0.0
    for _ in range(n):
        x, v = kernel(x, v, h)
    return math.hypot(x - math.cos(W * t_end), v + W * math.sin(W * t_end))


def _by_step(x, v, h):
    return rk4_step(lambda x, v: -W * W * x, x, v, h)


def _by_system(x, v, h):
    return tuple(rk4_system(lambda y, _: (y[1], -W * W * y[0]), [x, v], h))


def _by_pair(x, v, h):  # two copies of the oscillator, the second one ignored
    q, _, d, _ = rk4_pair(lambda a, b, da, db: (-W * W * a, -W * W * b), x, 0.5, v, 0.0, h)
    return q, d


def _by_vector(x, v, h, n=3):
    q, d = rk4_vector(lambda q, v, stage, t: -W * W * q, np.full(n, x), np.full(n, v), h, None, 0.0)
    return q[0], d[0]


@pytest.mark.parametrize(
    "kernel",
    [_by_step, _by_system, _by_pair, _by_vector, lambda x, v, h: _by_vector(x, v, h, 2)],
    ids=["rk4_step", "rk4_system", "rk4_pair", "rk4_vector", "rk4_vector_2"],
)
def test_every_kernel_is_fourth_order_on_a_linear_oscillator(kernel):
    e1, e2, e3 = (_oscillator_error(kernel, n) for n in (40, 80, 160))
    assert 14.0 < e1 / e2 < 18.0 and 14.0 < e2 / e3 < 18.0, (e1, e2, e3)
    assert e3 < 1e-6


def test_one_step_on_a_linear_system_is_the_taylor_polynomial_of_its_exponential():
    """RK4 on y' = M y is y + hM y + (hM)^2/2 y + (hM)^3/6 y + (hM)^4/24 y (every kernel)."""
    rng = np.random.default_rng(3)
    m = rng.normal(size=(4, 4))
    y0 = rng.normal(size=4)
    h = 0.07
    hm = h * m
    taylor = sum(np.linalg.matrix_power(hm, k) / math.factorial(k) for k in range(5)) @ y0
    y1 = rk4_system(lambda y, _: list(m @ np.asarray(y)), list(y0), h)
    np.testing.assert_allclose(y1, taylor, rtol=0, atol=1e-14)
    # second order, x'' = -K x - C x' (two coordinates): the state matrix [[0, I], [-K, -C]]
    k, c = rng.normal(size=(2, 2)), rng.normal(size=(2, 2))
    big = np.block([[np.zeros((2, 2)), np.eye(2)], [-k, -c]])
    taylor = sum(np.linalg.matrix_power(h * big, j) / math.factorial(j) for j in range(5)) @ y0

    def acc_arr(q, v, *_):
        return -k @ q - c @ v

    q, v = rk4_step(acc_arr, y0[:2], y0[2:], h)
    np.testing.assert_allclose(np.r_[q, v], taylor, rtol=0, atol=1e-14)
    q, v = rk4_vector(lambda q, v, stage, t: acc_arr(q, v), y0[:2], y0[2:], h)
    np.testing.assert_allclose(np.r_[q, v], taylor, rtol=0, atol=1e-14)
    pair = rk4_pair(lambda a, b, da, db: tuple(acc_arr(np.r_[a, b], np.r_[da, db])), *y0, h)
    np.testing.assert_allclose(pair, taylor, rtol=0, atol=1e-14)


def test_held_mode_steps_against_a_direct_computation():
    """The held link of plants/double.py: its rate forced to 0, it stays where it is, and the
    other coordinates follow RK4 of the reduced linear system (Taylor polynomial); a step from
    rest (the release of plants/single.py) is the same polynomial with v = 0."""
    rng = np.random.default_rng(5)
    k = rng.normal(size=(2, 2))
    h = 0.05
    y0 = [0.3, 1.1, 0.0, -0.4]  # link 0 held (at rest on its stop), link 1 free

    def f(y, _):
        a = -k @ np.array(y[:2])
        return (0.0, y[3], 0.0, float(a[1]))

    y1 = rk4_system(f, y0, h)
    assert y1[0] == y0[0] and y1[2] == 0.0  # held exactly
    # the free link: x'' = -k11 x - k10 * 0.3 (the held one a constant input)
    red = np.array([[0.0, 1.0, 0.0], [-k[1, 1], 0.0, -k[1, 0] * y0[0]], [0.0, 0.0, 0.0]])
    z0 = np.array([y0[1], y0[3], 1.0])
    taylor = sum(np.linalg.matrix_power(h * red, j) / math.factorial(j) for j in range(5)) @ z0
    np.testing.assert_allclose([y1[1], y1[3]], taylor[:2], rtol=0, atol=1e-15)
    # from rest under x'' = -W^2 x + g
    g = 3.0
    x, v = rk4_step(lambda x, v: -W * W * x + g, 0.2, 0.0, h)
    big = np.array([[0.0, 1.0, 0.0], [-W * W, 0.0, g], [0.0, 0.0, 0.0]])
    taylor = sum(np.linalg.matrix_power(h * big, j) / math.factorial(j) for j in range(5)) @ [
        0.2,
        0.0,
        1.0,
    ]
    np.testing.assert_allclose([x, v], taylor[:2], rtol=0, atol=1e-15)


def test_the_kernels_give_the_same_numbers_to_the_bit():
    """Nonlinear, time-varying: the unrolled kernels are the generic steps, operation for
    operation (what keeps the golden outputs of the planners and the simulator): shoot_sine is
    rk4_step, and rk4_vector and rk4_pair are rk4_system (which sums k1 + 2 (k2 + k3) + k4)."""
    big_a, off, c = 32.8, 1.51, 0.2
    grid = np.linspace(0.0, 4.0, 41)
    times = np.linspace(0.0, 4.0, 81)
    sp = [math.sin(0.3 * math.sin(t)) for t in times]
    xs, vs = shoot_sine(big_a, off, c, sp, grid, 0.35, 0.1)

    def acc(x, v, s):
        return big_a * math.sin(x + off) * s - c * v

    x, v = 0.35, 0.1
    for i in range(1, len(grid)):
        r = (sp[2 * i - 2],), (sp[2 * i - 1],), (sp[2 * i],)
        x, v = rk4_step(acc, x, v, grid[i] - grid[i - 1], *r)
        assert (x, v) == (xs[i], vs[i])
        y = rk4_system(
            lambda y, r: (y[1], acc(y[0], y[1], *r)),
            [xs[i - 1], vs[i - 1]],
            grid[i] - grid[i - 1],
            *r,
        )
        # the other summation order, k1 + 2 (k2 + k3) + k4: the same to rounding
        np.testing.assert_allclose(y, [xs[i], vs[i]], rtol=1e-15, atol=1e-15)
    # the engine's step on two and on three coordinates, the two-link step, the list step
    rng = np.random.default_rng(11)
    q0, v0 = rng.normal(size=3), rng.normal(size=3)

    def rhs(q, v, stage=0, t=0.0):
        return np.sin(q) * np.cos(t) - 0.3 * v * q[::-1]

    h = 0.01
    for n in (2, 3):
        q, v = rk4_vector(rhs, q0[:n], v0[:n], h, None, 0.4)
        y = rk4_system(
            lambda y, t, n=n: list(np.r_[y[n:], rhs(np.array(y[:n]), np.array(y[n:]), 0, t)]),
            list(np.r_[q0[:n], v0[:n]]),
            h,
            0.4,
            0.4 + 0.5 * h,
            0.4 + h,
        )
        assert np.r_[q, v].tolist() == y
        if n == 2:
            p = rk4_pair(
                lambda a, b, da, db, t: tuple(rhs(np.array([a, b]), np.array([da, db]), 0, t)),
                *q0[:2],
                *v0[:2],
                h,
                (0.4,),
                (0.4 + 0.5 * h,),
                (0.4 + h,),
            )
            assert list(p) == y


def test_the_hermite_interpolant_is_exact_on_cubics():
    rng = np.random.default_rng(7)
    coef = rng.normal(size=(4, 3))  # three cubics at once (arrays in, arrays out)

    def p(t):
        return coef[0] + coef[1] * t + coef[2] * t**2 + coef[3] * t**3

    def dp(t):
        return coef[1] + 2 * coef[2] * t + 3 * coef[3] * t**2

    t0, t1 = 0.4, 1.3
    for tt in np.linspace(t0, t1, 11):
        x = hermite(t0, t1, p(t0), p(t1), dp(t0), dp(t1), tt)
        d = hermite_derivative(t0, t1, p(t0), p(t1), dp(t0), dp(t1), tt)
        np.testing.assert_allclose(x, p(tt), rtol=0, atol=1e-13)
        np.testing.assert_allclose(d, dp(tt), rtol=0, atol=1e-12)
    h, tm = t1 - t0, 0.5 * (t0 + t1)
    np.testing.assert_allclose(hermite_midpoint(h, p(t0), p(t1), dp(t0), dp(t1)), p(tm), atol=1e-14)
    np.testing.assert_allclose(
        hermite_midpoint_derivative(h, p(t0), p(t1), dp(t0), dp(t1)), dp(tm), atol=1e-13
    )
    # not exact on a quartic: the interpolant is a cubic, not any function through the ends
    assert abs(hermite(0.0, 1.0, 0.0, 1.0, 0.0, 4.0, 0.5) - 0.5**4) > 1e-3


def test_simpson_is_exact_on_cubics():
    def p(t):
        return 2.0 - t + 3.0 * t**2 - 0.7 * t**3

    a, b = 0.3, 1.9
    exact = (2.0 * b - b**2 / 2 + b**3 - 0.7 * b**4 / 4) - (
        2.0 * a - a**2 / 2 + a**3 - 0.7 * a**4 / 4
    )
    assert simpson(b - a, p(a), p(0.5 * (a + b)), p(b)) == pytest.approx(exact, rel=1e-14)


def test_event_location_on_the_interpolant_finds_the_known_root():
    # x(t) = (t - 0.3)(t^2 + 1) on [0, 1]: a cubic, so the interpolant is x itself
    def x(t):
        return (t - 0.3) * (t * t + 1.0)

    def dx(t):
        return 3 * t * t - 0.6 * t + 1.0

    assert hermite_root(0.0, 1.0, x(0.0), x(1.0), dx(0.0), dx(1.0)) == pytest.approx(0.3, abs=1e-12)
    # a level and a bracket: t^3 = 0.125 at 0.5, looked for inside [0.2, 0.9] of [0, 1]
    t = hermite_root(0.0, 1.0, 0.0, 1.0, 0.0, 3.0, 0.125, 0.2, 0.9)
    assert t == pytest.approx(0.5, abs=1e-12)
    assert locate(math.cos, 0.0, 2.0) == pytest.approx(math.pi / 2, abs=1e-12)
    with pytest.raises(ValueError):  # no sign change in the bracket: brentq refuses
        hermite_root(0.0, 1.0, x(0.0), x(1.0), dx(0.0), dx(1.0), 0.0, 0.5, 1.0)


#: the combination x + h/6 (k1 + 2 k2 + 2 k3 + k4) of a classical RK4 step, as written
RK4_PATTERNS = (re.compile(r"/\s*6(\.0)?\s*\*\s*\("), re.compile(r"\bh6\s*=\s*\w+\s*/\s*6"))
#: files allowed their own RK4, each with its reason
ALLOWED = {
    # the numba-compiled twin of integrate.shoot_sine (with its sensitivities), which numba cannot
    # call into from pure Python; tests/test_kernels_compiled.py holds it equal to the Python
    # shoot to 1e-12
    "pin_snake/_kernels.py",
}


def test_no_module_but_integrate_writes_an_rk4_step():
    home = REPO / "pin_snake" / "integrate.py"
    assert all(p.search(home.read_text()) for p in RK4_PATTERNS)  # the patterns do find one
    bad = []
    for path in sorted((REPO / "pin_snake").rglob("*.py")):
        rel = path.relative_to(REPO).as_posix()
        if path == home or rel in ALLOWED:
            continue
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if any(p.search(line) for p in RK4_PATTERNS):
                bad.append(f"{rel}:{i}: {line.strip()}")
    assert not bad, "an RK4 step outside pin_snake/integrate.py:\n" + "\n".join(bad)
