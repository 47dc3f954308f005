"""``pin-snake demo``."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ..errors import RangeError
from ..model import DEFAULT_MODEL, load
from .common import (
    _check_out_dir,
    _emit,
)


def add_parser(sp) -> None:
    """Add the ``demo`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "demo",
        help="the main job: deploy hexapod4 in the wing-box, closed loop, then fold it again",
    )
    p.add_argument("model", nargs="?", default=DEFAULT_MODEL, help="a hexapod model")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--quick", action="store_true", help="a shorter run (three phases)")
    p.add_argument("--fps", type=float, default=10.0, help="playback frames per second")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_demo)


def cmd_demo(args) -> int:
    import time

    from ..demo import demo_arm, run_demo
    from ..viz import export_html

    t0 = time.perf_counter()

    def say(msg):
        print(msg, file=sys.stderr, flush=True)

    demo_arm(args.model)  # a bad model fails now, before any folder is made
    if not (0 < args.fps <= 240):
        raise RangeError(f"--fps {args.fps:g} must be in (0, 240] frames per second")
    _check_out_dir(Path(args.out))  # before the run, not after it
    res = run_demo(args.model, quick=args.quick, progress=say)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    say("writing the result, the playback and the plots ...")
    npz = res.result.save(out_dir / "demo.npz")
    arm = load(args.model)
    html = export_html(
        out_dir / "playback.html",
        arm,
        res.result,
        fps=args.fps,
        title="pin_snake demo: hexapod4 in the wing-box",
    )
    from matplotlib.figure import Figure  # no pyplot, no backend switch

    r = res.result
    fig = Figure(figsize=(9, 4))
    ax = fig.subplots()
    for j in r.passive_joints:
        ax.plot(r.t, np.degrees(r.joint(j)), label=j)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.legend()
    ax.set_title("demo: passive joints")
    fig.tight_layout()
    fig.savefig(out_dir / "joints.png", dpi=110)
    fig = Figure(figsize=(9, 3.5))
    ax = fig.subplots()
    for k, j in enumerate(r.tilt_joints):
        ax.plot(r.t, np.degrees(r.q[:, k]), label=j)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tilt [deg]")
    ax.legend()
    ax.set_title("demo: table tilt")
    fig.tight_layout()
    fig.savefig(out_dir / "tilt.png", dpi=110)
    rows = [
        {
            "phase": p.name,
            "links": p.joints,
            "target_deg": p.target_deg,
            "reached_deg": p.reached_deg,
            "error_deg": p.error_deg,
            "max_tilt_deg": p.max_tilt_deg,
            "duration_s": p.duration_s,
            "brake_events": p.brake_events,
        }
        for p in res.phases
    ]
    summary = {
        "phases": len(rows),
        "simulated_s": float(r.t[-1]),
        "wall_s": time.perf_counter() - t0,
        "max_tilt_deg": max(p.max_tilt_deg for p in res.phases),
        # folded again: every passive joint's final angle (target 0)
        "final_fold_error_deg": [math.degrees(float(r.joint(j)[-1])) for j in r.passive_joints],
    }
    out = {
        "model": args.model,
        "table": rows,
        "summary": summary,
        "fasteners": res.fasteners,
        "files": {
            "result": str(npz),
            "playback": html["html"],
            "joints_png": str(out_dir / "joints.png"),
            "tilt_png": str(out_dir / "tilt.png"),
        },
    }
    lines = [
        f"{'phase':<25} {'links':<15} {'target':>14} {'reached':>16} {'error':>14} "
        f"{'max tilt':>8} {'time':>6} {'brakes':>6}"
    ]
    for row in rows:

        def f(v, w=1):
            return "/".join(f"{x:.{w}f}" for x in v)

        lines.append(
            f"{row['phase']:<25} {','.join(row['links']):<15} {f(row['target_deg']):>14} "
            f"{f(row['reached_deg'], 2):>16} {f(row['error_deg'], 2):>14} "
            f"{row['max_tilt_deg']:>8.2f} {row['duration_s']:>6.1f} {row['brake_events']:>6d}"
        )
    lines.append(
        f"summary: {summary['phases']} phases, {summary['simulated_s']:.1f} s simulated in "
        f"{summary['wall_s']:.1f} s, max tilt {summary['max_tilt_deg']:.2f} deg, folded again "
        f"within {max(abs(x) for x in summary['final_fold_error_deg']):.2f} deg; wrote "
        f"{out_dir}/ (demo.npz, playback.html, joints.png, tilt.png)"
    )
    _emit(out, args.json, "\n".join(lines) + "\n")
    return 0
