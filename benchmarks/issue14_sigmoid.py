"""Row 1 of issue 14: the sigmoid plan on the pendulum against a compiled floor measured here.

The floor is written here (numba, ``cache=True``), not taken from the package: one shoot of
the modulated pendulum (3.9), theta'' = A sin(theta + alpha) sin(phi(t)), from rest, with the
sigmoid tilt phi = phi_a a(t) + phi_b b(t) of (4.8)/(4.9), by fixed-step RK4 on the planner's
own grid (``plan_sigmoid`` on a pendulum: 20 steps asked, each of the three segments
``max(4, round(20 * length / tf))`` steps, the knots on the grid: 21 steps for eta =
0.33/0.67), with the forward sensitivities d(theta, theta')/d(phi_a, phi_b) integrated beside it
(a 6-state RK4).  A whole compiled plan is the same shoot inside Newton's method from the
linear model's guess (the guess of ``plan_sigmoid``), to the planner's tolerance (1e-9 on both
residuals).

Timed: ``ps.plan_sigmoid`` on the same pendulum and move (its ``solve_time``, which excludes the
certificate) against the floor (target of issue 14: within 5x) and against the compiled plan;
the plan's certificate (``replay_time``: the independent replay, compiled Dormand-Prince 5(4)
with error control) against 10 plans (target: at most 10 plans' cost), and the same
certificate by scipy's DOP853 (``method="scipy"``, the path before) in the same run; the
exact single-link plan (the Fig. 4-1 subsystem, its coefficients tabulated for the compiled
kernels) against the pendulum's (target: at most 3x);
and a 10,000-move convergence map (``plan_sigmoid_batch``, random moves in [0, 180] deg^2,
planning only, no certificate) per 1,000 moves against the issue's budget of 1 s and against
1,000 one-move ``plan_sigmoid`` solves of the same run.
"""

from __future__ import annotations

import math
import time

import numpy as np
from issue14_common import TF, THETA0, THETAF, Row, fig41_subsystem, timed
from issue14_common import fmt_time as fmt
from numba import njit

import pin_snake as ps
from pin_snake.planning import plan_sigmoid_batch, replay_kernel
from pin_snake.planning.certify import replay_single
from pin_snake.plants import plant_of

ETA = (0.33, 0.67)
STEPS = 20  # PendulumPlant.default_steps
TOL = 1e-9


@njit(cache=True)
def _smooth(s):
    if s <= 0.0:
        return 0.0
    if s >= 1.0:
        return 1.0
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@njit(cache=True)
def _basis(t, tf, e1, e2):
    """(a, b) of the sigmoid (4.9) at t: phi = phi_a a + phi_b b."""
    t1, t2 = e1 * tf, e2 * tf
    if t <= 0.0 or t >= tf:
        return 0.0, 0.0
    if t <= t1:
        return _smooth(t / t1), 0.0
    if t <= t2:
        p = _smooth((t2 - t) / (t2 - t1))
        return p, 1.0 - p
    return 0.0, _smooth((tf - t) / (tf - t2))


@njit(cache=True)
def grid_table(tf, e1, e2, n):
    """The planner's grid (every knot a grid point) and the basis at its points and midpoints."""
    knots = np.array([0.0, e1 * tf, e2 * tf, tf])
    counts = np.empty(3, np.int64)
    for s in range(3):
        counts[s] = max(4, int(round(n * (knots[s + 1] - knots[s]) / tf)))
    grid = np.empty(counts.sum() + 1)
    grid[0] = 0.0
    k = 1
    for s in range(3):
        for j in range(1, counts[s] + 1):
            grid[k] = knots[s] + (knots[s + 1] - knots[s]) * j / counts[s]
            k += 1
    ta = np.empty(2 * grid.size - 1)
    tb = np.empty(2 * grid.size - 1)
    for i in range(2 * grid.size - 1):
        t = grid[i // 2] if i % 2 == 0 else 0.5 * (grid[i // 2] + grid[i // 2 + 1])
        ta[i], tb[i] = _basis(t, tf, e1, e2)
    return grid, ta, tb


@njit(cache=True)
def _stage(y, off, asp, acp, a, b):
    """(3.9) and its variational equations at one RK4 stage: d/dt y.

    y = (theta, theta', d theta / d phi_a, its rate, d theta / d phi_b, its rate) [rad, rad/s];
    asp, acp = A sin(phi), A cos(phi) [1/s^2]; a, b the basis values there.
    """
    st, ct = math.sin(y[0] + off), math.cos(y[0] + off)
    jt = ct * asp  # d theta'' / d theta
    jp = st * acp  # d theta'' / d phi
    return (y[1], st * asp, y[3], jt * y[2] + jp * a, y[5], jt * y[4] + jp * b)


@njit(cache=True)
def _ahead(y, k, h):
    """y + h k for 6-tuples."""
    return (
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
        y[4] + h * k[4],
        y[5] + h * k[5],
    )


@njit(cache=True)
def shoot_sens(big_a, off, th0, pa, pb, grid, ta, tb):
    """One RK4 shoot from rest with sensitivities, on tuples of scalars.

    Returns:
        (theta(tf), theta'(tf), d theta / d phi_a, d theta / d phi_b, d theta' / d phi_a,
        d theta' / d phi_b) at tf.
    """
    y = (th0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(1, grid.size):
        h = grid[i] - grid[i - 1]
        a0, am, a1 = ta[2 * i - 2], ta[2 * i - 1], ta[2 * i]
        b0, bm, b1 = tb[2 * i - 2], tb[2 * i - 1], tb[2 * i]
        p0, pm, p1 = pa * a0 + pb * b0, pa * am + pb * bm, pa * a1 + pb * b1
        sm, cm = big_a * math.sin(pm), big_a * math.cos(pm)
        k1 = _stage(y, off, big_a * math.sin(p0), big_a * math.cos(p0), a0, b0)
        k2 = _stage(_ahead(y, k1, 0.5 * h), off, sm, cm, am, bm)
        k3 = _stage(_ahead(y, k2, 0.5 * h), off, sm, cm, am, bm)
        k4 = _stage(_ahead(y, k3, h), off, big_a * math.sin(p1), big_a * math.cos(p1), a1, b1)
        k23 = _ahead(k2, k3, 1.0)
        y = _ahead(_ahead(y, _ahead(k1, k4, 1.0), h / 6.0), k23, h / 3.0)
    return y[0], y[1], y[2], y[4], y[3], y[5]


@njit(cache=True)
def repeat_shoot(k, big_a, off, th0, pa, pb, grid, ta, tb):
    """``k`` shoots inside compiled code (no Python call per shoot); the sum of the ends."""
    acc = 0.0
    for i in range(k):
        r = shoot_sens(big_a, off, th0, pa + 1e-15 * i, pb, grid, ta, tb)
        acc += r[0] + r[1]
    return acc


@njit(cache=True)
def _linear_guess(big_a, off, th0, thf, tf, e1, e2):
    """(phi_a, phi_b) of theta'' = A sin(theta + alpha) phi along the quintic (4.8)."""
    n = 81
    m = np.zeros((2, 2))
    for i in range(n):
        t = tf * i / (n - 1)
        mu = t / tf
        th = th0 + (10 * mu**3 - 15 * mu**4 + 6 * mu**5) * (thf - th0)
        w = big_a * math.sin(th + off) * (0.5 if i == 0 or i == n - 1 else 1.0) * tf / (n - 1)
        a, b = _basis(t, tf, e1, e2)
        m[0, 0] += w * a
        m[0, 1] += w * b
        m[1, 0] += (tf - t) * w * a
        m[1, 1] += (tf - t) * w * b
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    r = thf - th0
    return -m[0, 1] * r / det, m[0, 0] * r / det


@njit(cache=True)
def newton_plan(big_a, off, th0, thf, tf, e1, e2, n, tol):
    """A compiled plan: grid, guess, Newton with sensitivities; (phi_a, phi_b, shoots, ok)."""
    grid, ta, tb = grid_table(tf, e1, e2, n)
    pa, pb = _linear_guess(big_a, off, th0, thf, tf, e1, e2)
    for it in range(1, 30):
        th, dth, ja, jb, jc, jd = shoot_sens(big_a, off, th0, pa, pb, grid, ta, tb)
        r0, r1 = th - thf, dth
        if abs(r0) < tol and abs(r1) < tol:
            return pa, pb, it, True
        det = ja * jd - jb * jc  # Jacobian [[ja, jb], [jc, jd]]
        pa -= (jd * r0 - jb * r1) / det
        pb -= (ja * r1 - jc * r0) / det
    return pa, pb, 30, False


def _compile(big_a, off) -> tuple[float, bool]:
    """First calls: (wall time [s], whether every kernel came from numba's cache)."""
    t0 = time.perf_counter()
    grid, ta, tb = grid_table(TF, *ETA, STEPS)
    shoot_sens(big_a, off, THETA0, 0.01, -0.01, grid, ta, tb)
    repeat_shoot(1, big_a, off, THETA0, 0.01, -0.01, grid, ta, tb)
    newton_plan(big_a, off, THETA0, THETAF, TF, *ETA, STEPS, TOL)
    wall = time.perf_counter() - t0
    kernels = (grid_table, shoot_sens, repeat_shoot, newton_plan)
    return wall, all(sum(f.stats.cache_hits.values()) > 0 for f in kernels)


def _compile_replay(pend) -> tuple[float, bool]:
    """The compiled replay's first call: (wall time [s], whether it came from numba's cache)."""
    plant = plant_of(pend, 0.0, None, n_free=1, user="the benchmark")
    plan = ps.plan_sigmoid(pend, THETA0, THETAF, TF, ETA, _certify=False)
    t0 = time.perf_counter()
    replay_single(plant, plan.trajectory, THETA0, TF, THETAF, method="compiled")
    wall = time.perf_counter() - t0
    return wall, sum(replay_kernel.replay.stats.cache_hits.values()) > 0


def _samples(pend, big_a, off, quick: bool) -> dict:
    """Interleaved repeats of plan_sigmoid, the floor and the compiled plan [s each]."""
    rep = 5 if quick else 25
    k = 2000 if quick else 20000  # shoots per floor sample, plans per Newton sample / 20
    grid, ta, tb = grid_table(TF, *ETA, STEPS)
    pa, pb, _, _ = newton_plan(big_a, off, THETA0, THETAF, TF, *ETA, STEPS, TOL)
    ps.plan_sigmoid(pend, THETA0, THETAF, TF, ETA)  # warm-up
    plant = plant_of(pend, 0.0, None, n_free=1, user="the benchmark")
    out = {k_: [] for k_ in ("solve", "replay", "scipy", "wall", "floor", "newton")}
    for _ in range(rep):  # interleaved: a load spike hits both
        t_ours, plan = timed(lambda: ps.plan_sigmoid(pend, THETA0, THETAF, TF, ETA), 1)
        out["wall"].append(t_ours.best)
        out["solve"].append(plan.solve_time)
        out["replay"].append(plan.replay_time)
        out["scipy"].append(  # the same certificate by the scipy path (the one before issue 14)
            replay_single(plant, plan.trajectory, THETA0, TF, THETAF, method="scipy").seconds
        )
        t0 = time.perf_counter()
        repeat_shoot(k, big_a, off, THETA0, pa, pb, grid, ta, tb)
        out["floor"].append((time.perf_counter() - t0) / k)
        tn, _ = timed(
            lambda: newton_plan(big_a, off, THETA0, THETAF, TF, *ETA, STEPS, TOL), 1, k // 20
        )
        out["newton"].append(tn.best)
    out["plan"] = plan
    return out


def _exact_samples(sub, pend, quick: bool) -> dict:
    """Interleaved solve times [s] of the exact and the pendulum plan of the same move."""
    rep = 5 if quick else 25
    ps.plan_sigmoid(sub, THETA0, THETAF, TF, ETA)  # warm-up (the table is built once)
    out = {"exact": [], "pend": []}
    for _ in range(rep):
        out["exact"].append(ps.plan_sigmoid(sub, THETA0, THETAF, TF, ETA).solve_time)
        out["pend"].append(ps.plan_sigmoid(pend, THETA0, THETAF, TF, ETA).solve_time)
    return out


def _map_samples(sub, pend, quick: bool) -> dict:
    """Batched maps: planning time [s] per 1,000 moves of a 10,000-move map, each model."""
    n = 1000 if quick else 10_000
    rng = np.random.default_rng(14)
    th0, thf = rng.uniform(0.0, math.pi, (2, n))
    out = {}
    for name, model in (("pendulum", pend), ("exact", sub)):
        plan_sigmoid_batch(model, th0[:10], thf[:10], TF, ETA, certify="none")  # compile/table
        times, conv = [], 0.0
        for _ in range(1 if quick else 3):
            got = plan_sigmoid_batch(model, th0, thf, TF, ETA, certify="none")
            times.append(got.solve_time * 1000 / n)
            conv = float(got.converged.mean())
        out[name] = (times, conv, n)
    return out


def sensitivity_error(big_a, off, pa, pb) -> float:
    """Largest relative difference of the shoot's sensitivities from central differences."""
    grid, ta, tb = grid_table(TF, *ETA, STEPS)
    r = shoot_sens(big_a, off, THETA0, pa, pb, grid, ta, tb)
    jac = np.array([[r[2], r[3]], [r[4], r[5]]])
    h = 1e-7
    fd = np.empty((2, 2))
    for j, (da, db) in enumerate(((h, 0.0), (0.0, h))):
        up = shoot_sens(big_a, off, THETA0, pa + da, pb + db, grid, ta, tb)
        dn = shoot_sens(big_a, off, THETA0, pa - da, pb - db, grid, ta, tb)
        fd[:, j] = (np.array(up[:2]) - np.array(dn[:2])) / (2 * h)
    return float(np.max(np.abs(jac - fd)) / np.max(np.abs(jac)))


def measure(quick: bool) -> tuple[list[Row], dict]:
    """Row 1's measurements: (rows, details for the JSON)."""
    pend = fig41_subsystem().pendulum()
    big_a, off = float(pend.A), float(pend.alpha - pend.axis_sign * pend.gamma)
    compile_s, cached = _compile(big_a, off)
    replay_s, replay_cached = _compile_replay(pend)
    first_replay = (
        f"its numba first call {replay_s:.2f} s ({'its cache' if replay_cached else 'compiling'})"
    )
    grid, _, _ = grid_table(TF, *ETA, STEPS)
    pa, pb, shoots, ok = newton_plan(big_a, off, THETA0, THETAF, TF, *ETA, STEPS, TOL)
    smp = _samples(pend, big_a, off, quick)
    plan = smp.pop("plan")
    dev = max(abs(pa - plan.params["phi_a"]), abs(pb - plan.params["phi_b"]))
    med = {k: float(np.median(v)) for k, v in smp.items()}
    low = {k: min(v) for k, v in smp.items()}
    work = f"sigmoid plan, pendulum (3.9), {grid.size - 1} RK4 steps"
    first = f"numba first call {compile_s:.2f} s ({'its cache' if cached else 'compiling'})"
    rows = [
        Row(
            work,
            "plan_sigmoid solve",
            med["solve"],
            "numba: 1 shoot + sensitivities (floor)",
            med["floor"],
            5.0,
            f"min {fmt(low['solve'])} / {fmt(low['floor'])}",
        ),
        Row(
            work,
            "plan_sigmoid solve",
            med["solve"],
            f"numba Newton plan ({shoots} shoots)",
            med["newton"],
            None,
            f"min {fmt(low['solve'])} / {fmt(low['newton'])}; same root to "
            f"{math.degrees(dev):.1e} deg; {first}",
        ),
        Row(
            "certificate of that plan",
            "replay (compiled DP5(4))",
            med["replay"],
            "10 x plan_sigmoid solve",
            10 * med["solve"],
            1.0,
            f"min {fmt(low['replay'])} / {fmt(10 * low['solve'])}; {first_replay}",
        ),
        Row(
            "certificate of that plan",
            "replay (compiled DP5(4))",
            med["replay"],
            "10 x numba Newton plan",
            10 * med["newton"],
            None,
            "the same budget once plans are compiled",
        ),
        Row(
            "certificate of that plan",
            "replay (scipy DOP853, method='scipy')",
            med["scipy"],
            "10 x plan_sigmoid solve",
            10 * med["solve"],
            None,
            f"min {fmt(low['scipy'])} / {fmt(10 * low['solve'])}; the certificate before",
        ),
    ]
    sub = fig41_subsystem()
    ex = _exact_samples(sub, pend, quick)
    rows.append(
        Row(
            "sigmoid plan, exact single link (3.6) vs pendulum (3.9)",
            "plan_sigmoid solve, exact (tabulated)",
            float(np.median(ex["exact"])),
            "plan_sigmoid solve, pendulum",
            float(np.median(ex["pend"])),
            3.0,
            f"min {fmt(min(ex['exact']))} / {fmt(min(ex['pend']))}",
        )
    )
    maps = _map_samples(sub, pend, quick)
    for name, (times, conv, n) in maps.items():
        work = f"convergence map, {n} moves, {name}: per 1,000 moves"
        rows.append(
            Row(
                work,
                "plan_sigmoid_batch (planning)",
                float(np.median(times)),
                "the issue's budget, 1 s",
                1.0,
                1.0,
                f"{conv:.0%} converged on the grid; no certificate",
            )
        )
        single = med["solve"] if name == "pendulum" else float(np.median(ex["exact"]))
        rows.append(
            Row(
                work,
                "plan_sigmoid_batch (planning)",
                float(np.median(times)),
                "1,000 x plan_sigmoid solve",
                1000 * single,
                None,
                "the one-move planner's solve of this run, x 1,000",
            )
        )
    details = {"A": big_a, "offset": off, "grid_steps": int(grid.size - 1)}
    details.update(exact_solve_s=ex["exact"], pendulum_solve_s=ex["pend"])
    details.update({f"map_{k}_per_1000_s": v[0] for k, v in maps.items()})
    details.update(newton_shoots=int(shoots), newton_ok=bool(ok), max_param_deviation_rad=dev)
    details["sensitivity_vs_central_differences"] = sensitivity_error(big_a, off, pa, pb)
    details.update(numba_first_call_s=compile_s, numba_cache_loaded=cached)
    details.update(replay_first_call_s=replay_s, replay_cache_loaded=replay_cached)
    details.update({f"{k}_s": v for k, v in smp.items()}, plan_success=bool(plan.success))
    return rows, details
