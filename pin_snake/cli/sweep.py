"""``pin-snake sweep {robustness,convergence,roa}``: the sweeps of ``pin_snake.sweeps``."""

from __future__ import annotations

import json
from pathlib import Path

from .._json import to_plain
from ..errors import DataError, RangeError
from .common import check_out_dir, finish

#: --runs when not given: runs per cell (robustness), grid resolution (convergence, roa)
DEFAULT_RUNS = {"robustness": 50, "convergence": 7, "roa": 19}


def add_parser(sp) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "sweep",
        help="run a sweep serially or on Dask: robustness (success rates under plant errors), "
        "convergence (the planners' convergence map), roa (region of attraction of (5.1))",
    )
    p.add_argument("study", choices=sorted(DEFAULT_RUNS))
    p.add_argument(
        "--runs",
        type=int,
        help="runs per cell (robustness, default 50) or grid resolution (convergence 7, roa 19)",
    )
    p.add_argument(
        "--scheduler",
        default="local",
        help="'local' (a LocalCluster, the default), 'serial', or an address tcp://HOST:PORT",
    )
    p.add_argument("--workers", type=int, default=2, help="workers of the local cluster")
    p.add_argument("--store", help="a folder for the resumable parquet store")
    p.add_argument("--seed", type=int, default=0, help="the sweep's seed (>= 0)")
    p.add_argument("--out", help="write <study>.json and <study>.md into this folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_sweep)


def _check(args) -> int:
    from ..sweeps import check_scheduler

    runs = DEFAULT_RUNS[args.study] if args.runs is None else args.runs
    if runs <= 0:
        raise RangeError(f"--runs {runs} must be >= 1")
    if args.workers <= 0:
        raise RangeError(f"--workers {args.workers} must be >= 1")
    if args.seed < 0:
        raise RangeError(f"--seed {args.seed} must be >= 0")
    check_scheduler(args.scheduler)
    if args.store is not None:
        store = Path(args.store)
        if store.exists() and not store.is_dir():
            raise DataError(f"--store {store} exists and is not a folder")
        check_out_dir(store, "--store")
    if args.out is not None:
        check_out_dir(Path(args.out))
    return runs


def run(args) -> dict:
    """Run the sweep; with ``--out`` write ``<study>.json`` and ``<study>.md`` there.

    Returns:
        ``study``, ``runs``, ``scheduler``, ``workers``, ``wall_s``, ``ran`` and ``skipped``
        (tasks read back from ``--store``), and the study's ``table`` (robustness) or
        ``summary`` (convergence: solved fractions; roa: the attracted start angles).
    """
    from .. import sweeps

    runs = _check(args)
    kw = {
        "scheduler": args.scheduler,
        "n_workers": args.workers,
        "store": args.store,
        "progress": not args.no_progress,
    }
    if args.study == "robustness":
        res, table = sweeps.robustness(runs, seed=args.seed, **kw)
        body = {"table": table}
    elif args.study == "convergence":
        res, body = sweeps.convergence(runs, **kw)
        body = {"summary": {"solved_fraction": body}}
    else:
        res, body = sweeps.roa(runs, seed=args.seed, **kw)
        body = {"summary": body}
    out = {
        "study": args.study,
        "runs": runs,
        "seed": args.seed,
        "scheduler": res.scheduler,
        "workers": res.n_workers,
        "tasks": len(res.rows),
        "ran": res.ran,
        "skipped": res.skipped,
        "wall_s": res.wall_s,
        **body,
    }
    if args.out is not None:
        out["files"] = _write(Path(args.out), out)
    return out


def _write(folder: Path, out: dict) -> list[str]:
    """``<study>.json`` and ``<study>.md`` in ``folder``."""
    js, md = folder / f"{out['study']}.json", folder / f"{out['study']}.md"
    try:
        js.write_text(json.dumps(to_plain(out), indent=1) + "\n")
        md.write_text(render(out))
    except OSError as exc:
        raise DataError(f"--out {folder}: cannot write ({exc.strerror or exc})") from exc
    return [str(js), str(md)]


def render(out: dict) -> str:
    """The study's table or summary, and one line of what ran."""
    from ..sweeps import robustness_markdown

    head = (
        f"{out['study']}: {out['tasks']} tasks ({out['ran']} run, {out['skipped']} from the "
        f"store) on {out['scheduler']} with {out['workers']} worker(s) in {out['wall_s']:.0f} s, "
        f"seed {out['seed']}\n\n"
    )
    if out["study"] == "robustness":
        return head + robustness_markdown(out["table"])
    s = out["summary"]
    if out["study"] == "convergence":
        lines = [f"| planner | solved fraction ({out['runs']} x {out['runs']} grid) |", "|---|---|"]
        lines += [f"| {k} | {v:.3f} |" for k, v in s["solved_fraction"].items()]
        return head + "\n".join(lines) + "\n"
    lines = ["| theta0 [deg] | final error [deg] |", "|---|---|"]
    lines += [
        f"| {a:.1f} | {e:.3f} |" for a, e in zip(s["theta0_deg"], s["final_error_deg"], strict=True)
    ]
    return head + (
        f"attracted to {s['thetaf_deg']:g} deg within {s['tol_deg']:g} deg: "
        f"{s['attracted_fraction']:.0%} of the start angles; within 1 deg: "
        f"{s['attracted_1deg_fraction']:.0%}\n\n" + "\n".join(lines) + "\n"
    )


def cmd_sweep(args) -> int:
    """``pin-snake sweep``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
