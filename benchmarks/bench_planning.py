"""Speed of the sigmoid planner (4.1.2) against what a user would write with scipy alone.

Same problem (fixed3, link 2, joint 3 at 30 deg: 20 -> 50 deg in 4 s, eta = 0.33/0.67), same
tilt primitive; measured in one run, best of 5:

* pin_snake's ``plan_sigmoid`` on the modulated pendulum and on the exact subsystem;
* baseline 1: shooting with ``solve_ivp`` (RK45, rtol 1e-9) and ``fsolve``;
* baseline 2: ``solve_bvp`` with (phi_a, phi_b) as unknown parameters.

Targets (issue 4): pendulum <= 1 ms, exact <= 10 ms (the thesis: about 450 ms), for the solve.
Since issue 12 a plan is certified by an independent DOP853 replay before it may succeed; the
table gives the solve (``plan.solve_time``) and the certified plan's wall time (solve +
replay) separately, and the ratios against the scipy baselines for the certified plan.  Also timed:
the optimal control (4.1.1, J0, same move; target 100 ms, the thesis: about 1000 ms) and the
concurrent plan (4.2) on the exact hexapod subsystem, (30, 60) -> (90, 100) deg in 8 s (target
50 ms).

    python benchmarks/bench_planning.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.integrate import solve_bvp, solve_ivp
from scipy.optimize import fsolve

import pin_snake as ps
from pin_snake.planning import plan_sigmoid
from pin_snake.plants import ExactPlant, PendulumPlant
from pin_snake.trajectory import SigmoidTilt


def best(fn, repeat):
    t = math.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t = min(t, time.perf_counter() - t0)
    return t, out


def baselines(plant, th0, thf, tf):
    def f(t, y, p):
        tr = SigmoidTilt(p[0], p[1], tf)
        ph, dph, ddph = (float(x[0]) for x in tr.evaluate(t))
        return [y[1], plant.accel(y[0], y[1], ph, dph, ddph)]

    def shooting():
        def r(p):
            s = solve_ivp(f, (0, tf), [th0, 0.0], args=(p,), rtol=1e-9, atol=1e-11)
            return [s.y[0, -1] - thf, s.y[1, -1]]

        return fsolve(r, [math.radians(1.0), math.radians(-1.0)], xtol=1e-10)

    def bvp():
        x = np.linspace(0, tf, 41)
        mu = x / tf
        y0 = th0 + (10 * mu**3 - 15 * mu**4 + 6 * mu**5) * (thf - th0)
        y = np.vstack([y0, np.gradient(y0, x)])

        def fun(t, yy, p):
            return np.array([f(ti, yi, p) for ti, yi in zip(t, yy.T, strict=True)]).T

        def bc(ya, yb, p):
            return np.array([ya[0] - th0, ya[1], yb[0] - thf, yb[1]])

        s = solve_bvp(fun, bc, x, y, p=[math.radians(1.0), math.radians(-1.0)], tol=1e-6)
        return s.p

    return shooting, bvp


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args(argv)
    rep = 1 if args.quick else 5
    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    pend = sub.pendulum()
    th0, thf, tf = math.radians(20), math.radians(50), 4.0
    rows = []
    out = {}
    for name, model, plant in (
        ("pendulum", pend, PendulumPlant(pend)),
        ("exact", sub, ExactPlant(sub)),
    ):
        t_ours, plan = best(lambda m=model: plan_sigmoid(m, th0, thf, tf), rep)
        shooting, bvp = baselines(plant, th0, thf, tf)
        t_shoot, p_shoot = best(shooting, rep)
        t_bvp, p_bvp = best(bvp, 1 if name == "exact" else rep)
        rows.append((name, t_ours, t_shoot, t_bvp, plan, p_shoot, p_bvp))
        out[name] = {"ours_ms": 1e3 * t_ours, "shooting_ms": 1e3 * t_shoot, "bvp_ms": 1e3 * t_bvp}
    print(
        f"{'model':<10}{'plan_sigmoid':>14}{'solve_ivp+fsolve':>18}{'solve_bvp':>12}"
        f"{'ratio shoot':>13}{'ratio bvp':>11}  target"
    )
    for name, t, ts, tb, plan, ps_, pb in rows:
        target = 1.0 if name == "pendulum" else 10.0
        solve = plan.solve_time
        met = "met" if 1e3 * solve <= target else "NOT met"
        print(
            f"{name:<10}{1e3 * t:>11.2f} ms{1e3 * ts:>15.2f} ms{1e3 * tb:>9.2f} ms"
            f"{ts / t:>12.1f}x{tb / t:>10.1f}x  solve {1e3 * solve:.2f} ms <= {target:g} ms: "
            f"{met}; replay {1e3 * plan.replay_time:.2f} ms"
        )
        out[name]["solve_ms"] = 1e3 * solve
        out[name]["replay_ms"] = 1e3 * plan.replay_time
        print(
            f"{'':<10}phi_a, phi_b [deg]: ours {math.degrees(plan.params['phi_a']):.5f}, "
            f"{math.degrees(plan.params['phi_b']):.5f}; shooting {math.degrees(ps_[0]):.5f}, "
            f"{math.degrees(ps_[1]):.5f}; bvp {math.degrees(pb[0]):.5f}, {math.degrees(pb[1]):.5f}"
        )
    from pin_snake.planning import plan_concurrent, plan_optimal

    t_oc, oc = best(lambda: plan_optimal(sub, th0, thf, tf), 1 if args.quick else 3)
    hexa = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    q0, qf = np.radians([30.0, 60.0]), np.radians([90.0, 100.0])
    t_cc, cc = best(lambda: plan_concurrent(hexa, q0, qf, 8.0), rep)
    for name, t, target, plan in (
        ("optimal control J0", t_oc, 100.0, oc),
        ("concurrent, exact", t_cc, 50.0, cc),
    ):
        met = "met" if 1e3 * t <= target else "NOT met"
        print(f"{name:<22}{1e3 * t:>9.1f} ms   success {plan.success}   <= {target:g} ms: {met}")
    out["optimal_ms"] = 1e3 * t_oc
    out["concurrent_ms"] = 1e3 * t_cc
    return out


if __name__ == "__main__":
    main()
