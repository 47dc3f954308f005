"""Do random successful plans land?  (issue 12: ``success`` means certified, DESIGN.md section 6.)

Random moves (fixed seed) go through every feed-forward planner on the approximate and the
exact models.  Each plan that reports ``success`` is replayed by this study's own integration,
never the planner's or its certifier's:

* the pendulum (3.9) and the double pendulum (3.22): scipy ``solve_ivp`` (DOP853, rtol 1e-11)
  on the model's public ``acceleration`` / ``acceleration_xy``;
* the exact arms (fixed3 with joint3 locked at 30 deg; hexapod4 with joints 2 and 3 free): the
  simulator (``ps.simulate``, nominal arm, ideal servo, ``Effects.ideal()``), whose end stops and
  events are its own code, at 1 kHz RK4.

A success "lands" when its replay ends within the plan's tolerance (0.01 deg, 0.01 deg/s), plus
1e-3 deg / 1e-3 deg/s for the simulator's own RK4 error.  Failures are counted by status.  The
axis planner (4.1.4) is not here: its plan is a constant tilt and a brake at rest, not a
landing claim (``deploy_axis`` reports its landings).

    python scripts/plan_landing_share.py            # about 10 min on 2 cores
    python scripts/plan_landing_share.py --quick    # about 1 min
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.planning import plan_concurrent, plan_optimal, plan_sigmoid, plan_sinusoid

D = math.radians
#: the simulator's own RK4 error allowance on top of the plan's tolerance
SIM_SLACK = (D(1e-3), D(1e-3))


def _pendulum_replay(pend, plan, th0, tf):
    sol = solve_ivp(
        lambda t, y: [y[1], pend.acceleration(y[0], y[1], float(plan.phi(t)[0]))],
        (0.0, tf),
        [th0, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    return np.array([sol.y[0, -1]]), np.array([sol.y[1, -1]])


def _double_replay(dp, plan, q0, tf):
    def f(t, y):
        (px, py), _, _ = plan.trajectory.evaluate(t)
        return [y[2], y[3], *dp.acceleration_xy(y[:2], y[2:], px, py)]

    sol = solve_ivp(f, (0.0, tf), [*q0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.y[:2, -1], sol.y[2:, -1]


def _sim_replay(sub, plan, q0, tf):
    res = ps.simulate(sub, plan, tf, theta0=q0, effects=ps.Effects.ideal(), servo="ideal")
    cols = [res.names.index(j) for j in sub.free_joints]
    return res.q[-1, cols], res.dq[-1, cols]


def _cases(rng, n, two=False):
    for _ in range(n):
        if two:
            yield (
                rng.uniform(0.0, 180.0, 2),
                rng.uniform(0.0, 180.0, 2),
                float(rng.uniform(3.0, 10.0)),
            )
        else:
            yield (
                float(rng.uniform(0.0, 180.0)),
                float(rng.uniform(0.0, 180.0)),
                float(rng.uniform(1.0, 8.0)),
            )


def run(n_scale: float = 1.0, seed: int = 12) -> dict:
    rng = np.random.default_rng(seed)
    fixed3 = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})
    hexa = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    pend = fixed3.pendulum()
    dp = hexa.double_pendulum()

    def n(k):
        return max(2, int(round(k * n_scale)))

    studies = [
        ("sigmoid", "pendulum", n(300), lambda a, b, tf: plan_sigmoid(pend, a, b, tf), "pend"),
        (
            "sinusoid",
            "pendulum",
            n(100),
            lambda a, b, tf: plan_sinusoid(pend, a, b, tf / 2, tf),
            "pend",
        ),
        ("optimal J0", "pendulum", n(60), lambda a, b, tf: plan_optimal(pend, a, b, tf), "pend"),
        ("sigmoid", "fixed3 exact", n(100), lambda a, b, tf: plan_sigmoid(fixed3, a, b, tf), "sim"),
        (
            "optimal J0",
            "fixed3 exact",
            n(30),
            lambda a, b, tf: plan_optimal(fixed3, a, b, tf),
            "sim",
        ),
        (
            "concurrent",
            "double pendulum",
            n(60),
            lambda a, b, tf: plan_concurrent(dp, a, b, tf),
            "dp",
        ),
        (
            "concurrent",
            "hexapod4 exact",
            n(30),
            lambda a, b, tf: plan_concurrent(hexa, a, b, tf),
            "sim2",
        ),
    ]
    rows = []
    for planner, model, count, make, replay in studies:
        t_wall = time.perf_counter()
        row = {
            "planner": planner,
            "model": model,
            "tried": count,
            "success": 0,
            "landed": 0,
            "refused": 0,
            "status": {},
            "worst_miss_deg": 0.0,
            "worst_rate_deg_s": 0.0,
            "misses": [],
        }
        two = replay in ("dp", "sim2")
        for a, b, tf in _cases(rng, count, two):
            q0, qf = np.radians(a), np.radians(b)
            try:
                p = make(q0, qf, tf)
            except ps.PinSnakeError:
                row["refused"] += 1
                continue
            row["status"][str(p.status)] = row["status"].get(str(p.status), 0) + 1
            if not p.success:
                continue
            row["success"] += 1
            slack = (0.0, 0.0)
            if replay == "pend":
                q, v = _pendulum_replay(pend, p, q0, tf)
                slack = (1e-7, 1e-7)
            elif replay == "dp":
                q, v = _double_replay(dp, p, q0, tf)
                slack = (1e-7, 1e-7)
            else:
                q, v = _sim_replay(fixed3 if replay == "sim" else hexa, p, q0, tf)
                slack = SIM_SLACK
            err = float(np.max(np.abs(np.atleast_1d(q) - qf)))
            rate = float(np.max(np.abs(v)))
            row["worst_miss_deg"] = max(row["worst_miss_deg"], math.degrees(err))
            row["worst_rate_deg_s"] = max(row["worst_rate_deg_s"], math.degrees(rate))
            if err <= p.tolerance[0] + slack[0] and rate <= p.tolerance[1] + slack[1]:
                row["landed"] += 1
            else:
                row["misses"].append(
                    {
                        "theta0_deg": np.atleast_1d(a).tolist(),
                        "thetaf_deg": np.atleast_1d(b).tolist(),
                        "tf": tf,
                        "miss_deg": math.degrees(err),
                        "rate_deg_s": math.degrees(rate),
                        "message": p.message,
                    }
                )
        row["seconds"] = time.perf_counter() - t_wall
        rows.append(row)
        print(
            f"{planner:>11} on {model:<16} tried {row['tried']:4d}  success {row['success']:4d}"
            f"  landed {row['landed']:4d}  worst miss {row['worst_miss_deg']:.2e} deg"
            f"  ({row['seconds']:.0f} s)",
            file=sys.stderr,
        )
    total_s = sum(r["success"] for r in rows)
    total_l = sum(r["landed"] for r in rows)
    return {
        "seed": seed,
        "rows": rows,
        "successes": total_s,
        "landed": total_l,
        "share_landed": total_l / total_s if total_s else None,
    }


def markdown(out: dict) -> str:
    lines = [
        "| planner | model | tried | refused | success | landed | worst miss [deg] | failures "
        "by status |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in out["rows"]:
        fails = ", ".join(f"{k}: {v}" for k, v in sorted(r["status"].items()) if k != "0")
        lines.append(
            f"| {r['planner']} | {r['model']} | {r['tried']} | {r['refused']} | {r['success']} | "
            f"{r['landed']} | {r['worst_miss_deg']:.2g} | {fails or '-'} |"
        )
    lines.append(
        f"\n{out['landed']} of {out['successes']} successes landed "
        f"({100 * (out['share_landed'] or 0):.1f} %)."
    )
    return "\n".join(lines)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a tenth of the moves")
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--out", type=Path, help="write the JSON result here")
    args = ap.parse_args(argv)
    out = run(0.1 if args.quick else 1.0, args.seed)
    text = json.dumps(out, indent=2)
    if args.out:
        args.out.write_text(text + "\n")
    print(markdown(out))
    return out


if __name__ == "__main__":
    main()
