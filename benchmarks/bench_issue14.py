"""Issue 14's "done when" table: every row our time, the peer's, and the ratio, from one run.

Targets of issue 14 are ratios against a baseline timed in the same run, never absolute times
(the machine is shared and its load moves absolute times by 2x and more).  Each ratio is ours
/ peer, both the median over interleaved repeats (a load spike can make one repeat fast as
well as slow; the minima are in the notes, every sample in the JSON):

1. ``issue14_sigmoid``: ``plan_sigmoid`` on the modulated pendulum against a compiled floor
   written here with numba (one RK4 shoot with sensitivities on the planner's grid; target
   <= 5) and a compiled Newton plan; the plan's certificate (its replay) against 10 plans
   (target <= 1).
2. ``issue14_optimal``: ``plan_optimal`` on Fig. 4-1 against crocoddyl FDDP at equal landing
   accuracy (target <= 1), crocoddyl in its own environment after a check of its dynamics
   against ``pinocchio.aba`` (skipped, with the reason, when no environment passes).
3. ``issue14_simulate``: ``ps.simulate`` for 10 s at 1 kHz against MuJoCo with a Python
   computed-torque callback (M1; target <= 1 with every effect on), a Python ``mj_step`` loop
   (M2) and ``mujoco.rollout`` (M3).

Usage::

    python benchmarks/bench_issue14.py [--quick] [--rows 1,2,3] [--json PATH|-]
                                       [--croc-python PYTHON ...]

``--quick`` runs each row in a few seconds (a 1 s simulation, few repeats: for the test, not
for the numbers).  Prints the Markdown table; ``--json PATH`` also writes every measurement
(``-``: the JSON on stdout, the table on stderr).  Needs the ``bench`` extra (numba, mujoco).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import issue14_common as common  # noqa: E402

ROWS = {"1": "issue14_sigmoid", "2": "issue14_optimal", "3": "issue14_simulate"}


def machine() -> dict:
    """When and where: date (UTC), load average, CPU, and the versions that matter."""
    import mujoco
    import numba
    import numpy
    import pinocchio
    import scipy

    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "cpus": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "pinocchio": pinocchio.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "mujoco": mujoco.__version__,
    }


def run(quick: bool, rows=("1", "2", "3"), croc_python=()) -> dict:
    """Measure the chosen rows; {"machine", "rows": [Row as dict], "details": {row: ...}}."""
    import importlib

    out_rows, details = [], {}
    start = machine()
    for key in rows:
        mod = importlib.import_module(ROWS[key])
        if key == "2":
            got, det = mod.measure(quick, croc_python)
        else:
            got, det = mod.measure(quick)
        out_rows.extend(got)
        details[ROWS[key]] = det
    end_load = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return {
        "machine": {**start, "load_average_end": end_load},
        "quick": quick,
        "rows": [r.as_dict() for r in out_rows],
        "table": common.markdown(out_rows),
        "details": details,
    }


def header(result: dict) -> str:
    """One line on when, where and under what load the table was measured."""
    m = result["machine"]
    load = " -> ".join(
        f"{x[0]:.1f}" for x in (m["load_average"], m["load_average_end"]) if x is not None
    )
    return (
        f"{m['date_utc']}, {m['cpus']} CPUs ({m['cpu']}), load {load}; pin {m['pinocchio']}, "
        f"numba {m['numba']}, mujoco {m['mujoco']}, numpy {m['numpy']}, Python {m['python']}"
        + ("; --quick (not for the numbers)" if result["quick"] else "")
    )


def main(argv=None) -> dict:
    """Command line: run the rows, print the table (and the JSON)."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="a few seconds per row")
    parser.add_argument("--rows", default="1,2,3", help="rows to run, e.g. 1,3")
    parser.add_argument("--json", metavar="PATH", help="write the JSON there ('-': stdout)")
    parser.add_argument(
        "--croc-python",
        action="append",
        default=[],
        metavar="PYTHON",
        help="a Python with crocoddyl to try first (repeatable)",
    )
    args = parser.parse_args(argv)
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad:
        parser.error(f"--rows: unknown {bad}; choose from {sorted(ROWS)}")
    result = run(args.quick, rows, args.croc_python)
    text = header(result) + "\n\n" + result["table"]
    if args.json == "-":
        print(text, file=sys.stderr)
        json.dump(result, sys.stdout, indent=1, default=float)
        print()
    else:
        print(text)
        if args.json:
            Path(args.json).write_text(json.dumps(result, indent=1, default=float) + "\n")
    return result


if __name__ == "__main__":
    main()
