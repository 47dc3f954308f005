"""``pin-snake demo``."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..errors import RangeError
from ..model import DEFAULT_MODEL
from .common import check_out_dir, finish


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


def run(args) -> dict:
    """Run the demo and write its files to ``--out``.

    Returns:
        ``model``, the phase ``table``, the ``summary`` (``wall_s`` counts the whole command),
        the ``fasteners`` and the ``files`` written (``_out_dir``, the folder, and
        ``_max_fold_error_deg`` are for the text).
    """
    from ..demo import demo_arm, run_demo, save_demo

    t0 = time.perf_counter()

    def say(msg):
        print(msg, file=sys.stderr, flush=True)

    demo_arm(args.model)  # a bad model fails now, before any folder is made
    if not (0 < args.fps <= 240):
        raise RangeError(f"--fps {args.fps:g} must be in (0, 240] frames per second")
    check_out_dir(Path(args.out))  # before the run, not after it
    res = run_demo(args.model, quick=args.quick, progress=say)
    say("writing the result, the playback and the plots ...")
    files = save_demo(res, Path(args.out), args.model, fps=args.fps)
    return {
        "model": args.model,
        "table": [p.row() for p in res.phases],
        "summary": res.summary(wall_s=time.perf_counter() - t0),
        "fasteners": res.fasteners,
        "files": files,
        "_out_dir": str(Path(args.out)),
        "_max_fold_error_deg": res.max_fold_error_deg,
    }


def _fmt(v, w=1) -> str:
    return "/".join(f"{x:.{w}f}" for x in v)


def render(out: dict) -> str:
    """The phase table and a summary line."""
    lines = [
        f"{'phase':<25} {'links':<15} {'target':>14} {'reached':>16} {'error':>14} "
        f"{'max tilt':>8} {'time':>6} {'brakes':>6}"
    ]
    for row in out["table"]:
        lines.append(
            f"{row['phase']:<25} {','.join(row['links']):<15} {_fmt(row['target_deg']):>14} "
            f"{_fmt(row['reached_deg'], 2):>16} {_fmt(row['error_deg'], 2):>14} "
            f"{row['max_tilt_deg']:>8.2f} {row['duration_s']:>6.1f} {row['brake_events']:>6d}"
        )
    summary = out["summary"]
    out_dir = out["_out_dir"]
    lines.append(
        f"summary: {summary['phases']} phases, {summary['simulated_s']:.1f} s simulated in "
        f"{summary['wall_s']:.1f} s, max tilt {summary['max_tilt_deg']:.2f} deg, folded again "
        f"within {out['_max_fold_error_deg']:.2f} deg; wrote "
        f"{out_dir}/ (demo.npz, playback.html, joints.png, tilt.png)"
    )
    return "\n".join(lines) + "\n"


def cmd_demo(args) -> int:
    """``pin-snake demo``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
