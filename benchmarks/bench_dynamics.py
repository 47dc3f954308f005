"""Cost of the exact terms: pin_snake's wrappers against raw Pinocchio and Appendix A in Python.

Prints microseconds per call and ratios against baselines measured in the same run:

* ``sub.terms`` (crba + nonLinearEffects + gravity, symmetrised) against the three raw
  Pinocchio calls: the wrapper's overhead;
* ``sub.free_acceleration`` (3.6) against ``pinocchio.aba``;
* ``appendix_a.terms`` (the closed forms (A.1)-(A.7) in plain Python) against ``sub.terms``.

    python benchmarks/bench_dynamics.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pinocchio as pin

import pin_snake as ps
from pin_snake import appendix_a
from pin_snake.model import model_path


def per_call(fn, n: int) -> float:
    """Best of 5 repeats of n calls, seconds per call (time.perf_counter)."""
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="fewer calls (smoke run)")
    args = parser.parse_args(argv)
    n = 200 if args.quick else 5000
    lock = {"joint3": math.radians(30)}
    sub = ps.load("fixed3").subsystem(free=["joint2"], locked=lock)
    m, d = sub.model, sub.model.createData()
    q, dq = np.array([0.01, 0.8]), np.array([0.02, 0.3])
    dh = appendix_a.dh_parameters(model_path("fixed3"), lock)

    def raw():
        pin.crba(m, d, q)
        pin.nonLinearEffects(m, d, q, dq)
        pin.computeGeneralizedGravity(m, d, q)

    t_terms = per_call(lambda: sub.terms(q, dq), n)
    t_raw = per_call(raw, n)
    t_free = per_call(lambda: sub.free_acceleration(q, dq, [0.1]), n)
    t_aba = per_call(lambda: pin.aba(m, d, q, dq, np.zeros(2)), n)
    t_cf = per_call(lambda: appendix_a.terms(dh, q[0], q[1], dq[0], dq[1]), n)
    rows = [
        ("sub.terms", t_terms, "raw pinocchio (crba+nle+gravity)", t_raw),
        ("sub.free_acceleration", t_free, "pinocchio.aba", t_aba),
        ("appendix_a.terms (Python)", t_cf, "sub.terms", t_terms),
    ]
    print(f"{'measured':<28}{'us/call':>10}  {'baseline':<34}{'us/call':>10}{'ratio':>8}")
    out = {}
    for name, t, base, tb in rows:
        print(f"{name:<28}{t * 1e6:>10.2f}  {base:<34}{tb * 1e6:>10.2f}{t / tb:>8.2f}")
        out[name] = {"us": t * 1e6, "baseline_us": tb * 1e6, "ratio": t / tb}
    return out


if __name__ == "__main__":
    main()
