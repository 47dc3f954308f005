"""Golden outputs that a restructuring must leave unchanged to the digit (issue 13, Part 1).

A set of plans and simulations (fast; checked by ``tests/test_golden.py`` in every run), and,
with ``--slow``, the demo's phase table (``run_demo(quick=True)``) and every number of
``reproduce --quick``.  Numbers are kept as ``repr`` of the float (17 significant digits):
a move that changes the arithmetic shows here.

    python scripts/golden.py --write          # pin the fast set (tests/golden/fast.json)
    python scripts/golden.py --check          # compare the fast set
    python scripts/golden.py --slow --write   # also pin demo + reproduce (tests/golden/slow.json)
    python scripts/golden.py --slow --check   # about 4 min on 2 cores
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
GOLDEN = HERE.parent / "tests" / "golden"
D = math.radians


def _num(x):
    """Floats as their repr (every digit), recursively; arrays as lists."""
    if isinstance(x, dict):
        return {str(k): _num(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_num(v) for v in x]
    if isinstance(x, np.ndarray):
        return _num(x.tolist())
    if isinstance(x, (np.floating, float)):
        return repr(float(x))
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def _plan(p) -> dict:
    keys = sorted(k for k, v in p.params.items() if isinstance(v, (int, float, bool)))
    return {
        "success": p.success,
        "status": p.status,
        "params": {k: p.params[k] for k in keys},
        "landing_error": p.landing_error,
        "phi_samples": [p.phi(t) for t in np.linspace(0.0, p.duration, 9)],
    }


def _sim(res) -> dict:
    counts: dict[str, int] = {}
    for e in res.events:
        counts[e["kind"]] = counts.get(e["kind"], 0) + 1
    return {
        "n": int(res.t.size),
        "final_q": res.q[-1],
        "final_dq": res.dq[-1],
        "max_tilt": res.max_tilt,
        "q_sum": float(np.sum(res.q)),
        "tau_abs_sum": float(np.sum(np.abs(res.tau))),
        "event_counts": dict(sorted(counts.items())),
        "first_events": [{k: e[k] for k in ("t", "kind") if k in e} for e in res.events[:5]],
    }


def fast() -> dict:
    import pin_snake as ps
    from pin_snake.control import LyapunovController
    from pin_snake.planning import plan_axis, plan_concurrent, plan_optimal
    from pin_snake.trajectory import RampHoldTilt

    out = {}
    pend = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297)
    fixed3 = ps.load("fixed3")
    sub30 = fixed3.subsystem(free=["joint2"], locked={"joint3": D(30)})
    hexa = ps.load("hexapod4")
    h23 = hexa.subsystem(free=["joint2", "joint3"])
    out["plan sigmoid pendulum 20-50"] = _plan(ps.plan_sigmoid(pend, D(20), D(50), 4.0))
    out["plan sinusoid pendulum 30-60"] = _plan(ps.plan_sinusoid(pend, D(30), D(60), 2.0, 4.0))
    out["plan sigmoid fixed3 0-60"] = _plan(ps.plan_sigmoid(sub30, 0.0, D(60), 4.0))
    out["plan optimal pendulum 20-50"] = _plan(plan_optimal(pend, D(20), D(50), 4.0))
    out["plan optimal fixed3 20-50 torque"] = _plan(
        plan_optimal(sub30, D(20), D(50), 4.0, cost="torque")
    )
    out["plan concurrent dp 30,60-90,100"] = _plan(
        plan_concurrent(h23.double_pendulum(), np.radians([30, 60]), np.radians([90, 100]), 8.0)
    )
    out["plan concurrent hexapod fig4-8"] = _plan(
        plan_concurrent(h23, np.radians([0, 80]), np.radians([60, 25]), 8.0)
    )
    ax = plan_axis(hexa.subsystem(free=["joint3"], locked={"joint2": D(70)}), D(20), D(100))
    out["plan axis hexapod joint3 20-100"] = {"phi_xy": ax.phi_xy, "gamma": ax.gamma}
    p = ps.plan_sigmoid(sub30, D(20), D(50), 4.0)
    out["sim fixed3 plan 20-50 actual"] = _sim(ps.simulate(sub30, p, 5.0, theta0=D(20)))
    out["sim fixed3 plan 20-50 ideal"] = _sim(
        ps.simulate(sub30, p, 4.0, theta0=D(20), effects=ps.Effects.ideal())
    )
    out["sim pendulum ramp to stop"] = _sim(
        ps.simulate(pend, RampHoldTilt(D(-1.0), ramp=0.5, hold=5.0), 7.0, theta0=D(20))
    )
    c = LyapunovController(sub30, D(50), k=12, k1=1.2, k2bar=0.2)
    out["sim fixed3 lyapunov 35-50"] = _sim(ps.simulate(sub30, c, 8.0, theta0=D(35)))
    cp = plan_concurrent(h23, np.radians([30, 60]), np.radians([90, 100]), 8.0)
    out["sim hexapod concurrent 30,60-90,100"] = _sim(
        ps.simulate(h23, cp, 8.5, theta0=np.radians([30, 60]))
    )
    return _num(out)


def slow() -> dict:
    from pin_snake.demo import run_demo
    from pin_snake.reproduce import run_reproduce

    out = {}
    d = run_demo(quick=True)
    out["demo quick phases"] = [
        {"name": ph.name, "reached_deg": ph.reached_deg, "error_deg": ph.error_deg}
        for ph in d.phases
    ]
    with tempfile.TemporaryDirectory() as tmp:
        rep = run_reproduce(None, Path(tmp), quick=True)
    out["reproduce quick comparisons"] = [
        {k: c.get(k) for k in ("figure", "quantity", "ours")} for c in rep["comparisons"]
    ]
    out["reproduce quick figures"] = {k: e["numbers"] for k, e in rep["figures"].items()}
    return _stable(_num(out))


#: wall-clock fields and temporary paths, which differ from run to run
_VOLATILE = ("solve_ms", "update_solve_ms", "mean_solve_ms", "png", "wall_s", "seconds")


def _stable(x):
    """``x`` without its wall-clock timings and temporary paths."""
    if isinstance(x, dict):
        return {k: _stable(v) for k, v in x.items() if k not in _VOLATILE}
    if isinstance(x, list):
        return [_stable(v) for v in x if not _is_timing_row(v)]
    return x


def _is_timing_row(v) -> bool:
    return isinstance(v, dict) and "solve time [ms]" in str(v.get("quantity", ""))


def _diff(a, b, path=""):
    """Paths where a and b differ (at most 20)."""
    out = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}/{k}: only in {'golden' if k in a else 'new'}")
            else:
                out += _diff(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            out += _diff(x, y, f"{path}[{i}]")
    elif a != b:
        out.append(f"{path}: golden {a!r}, now {b!r}")
    return out[:20]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true")
    g.add_argument("--check", action="store_true")
    ap.add_argument("--slow", action="store_true", help="also demo --quick and reproduce --quick")
    args = ap.parse_args(argv)
    sets = [("fast", fast)] + ([("slow", slow)] if args.slow else [])
    bad = 0
    for name, make in sets:
        path = GOLDEN / f"{name}.json"
        now = make()
        if args.write:
            GOLDEN.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
            print(f"wrote {path}")
            continue
        diffs = _diff(json.loads(path.read_text()), now)
        for d in diffs:
            print(f"{name}: {d}")
        bad += bool(diffs)
        print(f"{name}: {'unchanged' if not diffs else 'CHANGED'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
