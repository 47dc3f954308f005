"""``pin-snake task``: the coverage of a bay and the simulated tour of its reached fasteners."""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

from ..errors import RangeError
from .common import check_out_dir, finish

#: default number of fasteners (the command then runs in about 2 minutes)
DEFAULT_FASTENERS = 4


def add_parser(sp) -> None:
    """Add the ``task`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "task",
        help="reach the bay's fasteners, plan and simulate the tour, write task.json, the "
        "coverage picture and the playback",
    )
    p.add_argument(
        "--bay", type=Path, metavar="SPEC", help="bay spec file (default the default bay)"
    )
    p.add_argument("--model", default="hexapod4", metavar="M", help="a hexapod model")
    p.add_argument("--out", type=Path, default=Path("out/task"), metavar="DIR",
                   help="output folder (default out/task)")  # fmt: skip
    p.add_argument("--fasteners", default=str(DEFAULT_FASTENERS), metavar="N|all",
                   help=f"how many fasteners (default {DEFAULT_FASTENERS}: the nearest to the "
                   "demo's working tool position, the three types in turn) or all")  # fmt: skip
    p.add_argument("--dwell", type=float, default=10.0, metavar="S",
                   help="dwell per fastener [s] (default 10)")  # fmt: skip
    p.add_argument("--margin", type=float, default=0.01, metavar="M",
                   help="clearance asked [m] (default 0.01)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_task)


def pick(arm, items, n):
    """``n`` fasteners nearest the demo's working tool position, the joint types in turn."""
    import numpy as np
    import pinocchio as pin

    from ..demo import WORKING

    m = arm.model
    d = m.createData()
    pin.framesForwardKinematics(
        m, d, arm.configuration({k: math.radians(v) for k, v in WORKING.items()})
    )
    tip = d.oMf[m.getFrameId("tool")].translation
    by_type: dict[str, list] = {}
    for f in sorted(items, key=lambda f: float(np.linalg.norm(np.asarray(f.position) - tip))):
        by_type.setdefault(f.type, []).append(f)
    out, k = [], 0
    while len(out) < min(n, len(items)):
        for rows in by_type.values():
            if k < len(rows) and len(out) < n:
                out.append(rows[k])
        k += 1
    return out


def _count(value: str, total: int) -> int:
    if value == "all":
        return total
    try:
        n = int(value)
    except ValueError:
        raise RangeError(f"--fasteners {value!r}: a number >= 1 or 'all'") from None
    if n < 1:
        raise RangeError(f"--fasteners {n}: must be >= 1 (or 'all')")
    return n


def run(args) -> dict:
    """Coverage (:mod:`pin_snake.task.coverage`), the tour (:func:`~pin_snake.task.tour.plan_tour`).

    Returns:
        ``model``, ``fasteners`` (per fastener: id, type, position [m], reached, reason,
        configuration {joint: rad}, table_translation_m, clearance_m), the ``summary`` and the
        ``files`` written (``task.json``, ``coverage.png``, ``playback.html``); ``_moves``
        (the arm moves) is for the text.
    """
    from ..demo import demo_arm
    from ..task import BaySpec, bay_for, fasteners
    from ..task.tour import plan_tour

    t0 = time.perf_counter()
    if args.dwell < 0 or not math.isfinite(args.dwell):
        raise RangeError(f"--dwell {args.dwell:g}: must be >= 0 seconds")
    if args.margin < 0 or not math.isfinite(args.margin):
        raise RangeError(f"--margin {args.margin:g}: must be >= 0 m")
    arm = demo_arm(args.model)
    spec = bay_for(arm, BaySpec.from_file(args.bay) if args.bay is not None else None)
    items = fasteners(spec)
    chosen = pick(arm, items, _count(args.fasteners, len(items)))
    check_out_dir(args.out)
    from ..task.coverage import coverage

    say = _say(args)
    say(f"reach: {len(chosen)} fastener(s) of {len(items)} ...")
    report = coverage(arm, spec, chosen, margin=args.margin)
    say("tour: grouping, ordering, simulating the arm's moves ...")
    tour = plan_tour(arm, report, dwell_s=args.dwell, margin=args.margin, fasteners=chosen,
                     bay=spec, progress=say)  # fmt: skip
    rows = [_row(arm, r) for r in tour.rows]
    summary = {**tour.summary(), "wall_s": time.perf_counter() - t0}
    files = _write(args.out, arm, tour, report, rows, summary, spec, chosen)
    return {"model": args.model, "fasteners": rows, "summary": summary, "files": files,
            "_moves": [m.row() for m in tour.moves]}  # fmt: skip


def _say(args):
    def say(msg):
        print(msg, file=sys.stderr, flush=True)

    return say


def _row(arm, r: dict) -> dict:
    cfg = {n: float(r["configuration"].get(n, 0.0)) for n in arm.joint_names}
    return {"id": r["id"], "type": r["type"], "position": list(r["position"]),
            "reached": r["reached"], "reason": r["reason"], "configuration": cfg,
            "table_translation_m": list(r["table_translation"]),
            "clearance_m": r["clearance_m"]}  # fmt: skip


def _write(out: Path, arm, tour, report, rows, summary, spec, chosen) -> dict:
    """task.json, coverage.png and playback.html in ``out``."""
    from ..task.coverage import save_coverage_png
    from ..viz import export_html

    out.mkdir(parents=True, exist_ok=True)
    doc = {"fasteners": rows, "summary": summary, "moves": [m.row() for m in tour.moves]}
    (out / "task.json").write_text(json.dumps(doc, indent=1, default=str) + "\n")
    files = {"json": str(out / "task.json")}
    save_coverage_png(report, out / "coverage.png")
    files["coverage_png"] = str(out / "coverage.png")
    if tour.result is not None:
        # the playback marks collisions in red and shows the clearance over time (viz.clearance),
        # with the chosen fasteners coloured by reached
        html = export_html(out / "playback.html", arm, tour.result, fps=2.0,
                           title="pin_snake task: the tour of the bay", clearance=True,
                           fasteners=list(chosen), bay=spec,
                           reached={r["id"]: r["reached"] for r in rows})  # fmt: skip
        files["playback"] = html.html
    return files


def render(out: dict) -> str:
    """The arm moves, the coverage and the tour's numbers."""
    s = out["summary"]
    lines = [f"{'stage':<15} {'move':<8} {'joint':<8} {'target':>7} {'reached':>8} {'time':>6} "
             f"{'clear mm':>8}"]  # fmt: skip
    for m in out["_moves"]:
        lines.append(
            f"{m['stage']:<15} {m['kind']:<8} {m['joint']:<8} {m['target_deg']:>7.2f} "
            f"{m['reached_deg']:>8.2f} {m['duration_s']:>6.1f} {m['bay_clearance_m'] * 1e3:>8.1f}"
        )
    per = ", ".join(f"{t} {d['reached']}/{d['total']}" for t, d in s["coverage_per_type"].items())
    lines.append(f"coverage {s['reached']}/{s['fasteners']} ({per})")
    lines.append(
        f"tour: {s['visited']} visited in {s['groups']} group(s), {s['reconfigurations']} "
        f"reconfiguration(s), {s['total_s']:.1f} s (arm {s['arm_s']:.1f}, table {s['table_s']:.1f}"
        f", dwell {s['dwell_s']:.1f}), {s['fasteners_per_hour']:.1f} fasteners/h"
    )
    lines.append(
        "min clearance "
        + ("n/a" if s["min_clearance_m"] is None else f"{s['min_clearance_m'] * 1e3:.1f} mm")
        + f" ({s['min_clearance_at']}), max tilt "
        f"{s['max_tilt_deg']:.2f} deg, {'no failure' if s['success'] else 'FAILURES:'}"
    )
    lines += [f"  {f}" for f in s["failures"]]
    lines += [f"wrote {v}" for v in out["files"].values()]
    return "\n".join(lines) + "\n"


def cmd_task(args) -> int:
    """``pin-snake task``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
