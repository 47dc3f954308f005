"""The three sweeps: their task lists, their runs through :func:`run_sweep`, their tables.

:func:`robustness` is the study the thesis does not have: the success rate within 0.1 deg of
each strategy under plant errors of 5, 10 and 20 % (``tasks`` module docstring), with a
Clopper-Pearson (exact binomial) 95 % interval per cell.  :func:`convergence` is the
convergence map of 7.2 at a chosen resolution, :func:`roa` the region of attraction of (5.1)
by simulation.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import RangeError
from .core import run_sweep, task_seeds
from .tasks import (
    CONVERGENCE_PLANNERS,
    STRATEGIES,
    ConvergenceTask,
    RoaTask,
    RobustnessTask,
    run_convergence,
    run_roa,
    run_robustness,
    succeeded,
)

__all__ = [
    "ERROR_LEVELS",
    "TOLERANCES_DEG",
    "robustness_tasks",
    "convergence_tasks",
    "roa_tasks",
    "robustness",
    "convergence",
    "roa",
    "binomial_interval",
    "robustness_table",
    "robustness_markdown",
]

ERROR_LEVELS = (0.05, 0.10, 0.20)
#: the tolerance the issue asks for first, and two coarser ones the table also shows
TOLERANCES_DEG = (0.1, 0.5, 1.0)


def _positive(name: str, n) -> int:
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
        raise RangeError(f"{name} {n!r} must be an integer >= 1")
    return int(n)


def robustness_tasks(runs: int, seed: int = 0, strategies=None, levels=ERROR_LEVELS) -> list:
    """``runs`` tasks per (strategy, error level), seeded from ``seed``.

    Run i of every cell has the i-th seed of ``task_seeds(seed, runs)`` (common random
    numbers: the strategies meet the same plants).
    """
    runs = _positive("runs", runs)
    names = list(STRATEGIES) if strategies is None else list(strategies)
    for s in names:
        if s not in STRATEGIES:
            raise RangeError(f"strategy {s!r}: one of {', '.join(STRATEGIES)}")
    seeds = task_seeds(seed, runs)
    return [
        RobustnessTask(f"{s}/{lvl:g}/{i}", s, float(lvl), seeds[i])
        for s in names
        for lvl in levels
        for i in range(runs)
    ]


def convergence_tasks(n: int, planners=None, max_tilt_deg: float = 5.0) -> list:
    """The off-diagonal cells of an ``n`` x ``n`` grid over [0, 180] deg^2 per planner."""
    n = _positive("resolution", n)
    if n < 2:
        raise RangeError(f"resolution {n} must be >= 2 (a grid of moves)")
    names = list(CONVERGENCE_PLANNERS) if planners is None else list(planners)
    for p in names:
        if p not in CONVERGENCE_PLANNERS:
            raise RangeError(f"planner {p!r}: one of {', '.join(CONVERGENCE_PLANNERS)}")
    grid = np.linspace(0.0, 180.0, n)
    return [
        ConvergenceTask(f"{p}/{i}/{j}", p, float(a), float(b), float(max_tilt_deg))
        for p in names
        for i, a in enumerate(grid)
        for j, b in enumerate(grid)
        if i != j
    ]


def roa_tasks(n: int, seed: int = 0, thetaf_deg: float = 50.0) -> list:
    """``n`` start angles evenly in [5, 175] deg, each with its plant seed."""
    n = _positive("resolution", n)
    seeds = task_seeds(seed, n)
    grid = np.linspace(5.0, 175.0, n)
    return [RoaTask(f"roa/{i}", float(a), float(thetaf_deg), seeds[i]) for i, a in enumerate(grid)]


def binomial_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The Clopper-Pearson (exact) interval of a success probability from k of n."""
    from scipy.stats import beta

    a = (1.0 - level) / 2.0
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1.0 - a, k + 1, n - k))
    return lo, hi


def robustness_table(rows: list[dict], tolerances=TOLERANCES_DEG) -> list[dict]:
    """The robustness table: one entry per (strategy, error).

    Each holds runs, successes and rate within each tolerance with its 95 % interval, the
    median and 90th percentile of the final error [deg], settled runs and faults.
    """
    cells: dict[tuple, list] = {}
    for r in rows:
        cells.setdefault((r["strategy"], r["error"]), []).append(r)
    table = []
    for (s, lvl), rs in cells.items():
        err = np.array([r["final_error_deg"] for r in rs])
        entry = {
            "strategy": s,
            "error": lvl,
            "runs": len(rs),
            "faults": sum(bool(r["fault"]) for r in rs),
            "settled": sum(bool(r["settled"]) for r in rs),
            "median_error_deg": float(np.median(err)),
            "p90_error_deg": float(np.percentile(err, 90)),
        }
        for tol in tolerances:
            k = sum(succeeded(r, tol) for r in rs)
            lo, hi = binomial_interval(k, len(rs))
            entry[f"success_{tol:g}deg"] = {"k": k, "rate": k / len(rs), "ci95": [lo, hi]}
        table.append(entry)
    return table


def robustness_markdown(table: list[dict], wall_s: float | None = None, note: str = "") -> str:
    """The table as markdown: one row per (strategy, error), the rates as % [95 % interval]."""
    tols = [k for k in table[0] if k.startswith("success_")] if table else []
    head = ["strategy", "plant error", "runs", *[f"within {t[8:-3]} deg" for t in tols]]
    head += ["median error [deg]", "p90 error [deg]", "settled", "faults"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e in table:
        cells = [e["strategy"], f"{100 * e['error']:g} %", str(e["runs"])]
        for t in tols:
            c = e[t]
            cells.append(
                f"{100 * c['rate']:.0f} % [{100 * c['ci95'][0]:.0f}, {100 * c['ci95'][1]:.0f}]"
            )
        cells += [f"{e['median_error_deg']:.3f}", f"{e['p90_error_deg']:.3f}"]
        cells += [str(e["settled"]), str(e["faults"])]
        lines.append("| " + " | ".join(cells) + " |")
    if wall_s is not None:
        lines.append(f"\nwall time {wall_s:.0f} s. {note}".rstrip())
    return "\n".join(lines) + "\n"


def robustness(runs: int, *, seed: int = 0, strategies=None, levels=ERROR_LEVELS, **sweep_kw):
    """Run the robustness study (``runs`` per cell) through :func:`run_sweep`.

    Returns:
        (the :class:`SweepResult`, :func:`robustness_table` of its rows).
    """
    tasks = robustness_tasks(runs, seed, strategies, levels)
    res = run_sweep(tasks, run_robustness, label="robustness", **sweep_kw)
    return res, robustness_table(res.rows)


def convergence(n: int, *, planners=None, max_tilt_deg: float = 5.0, **sweep_kw):
    """Run the convergence map at resolution ``n``.

    Returns:
        (the :class:`SweepResult`, {planner: solved fraction of its off-diagonal moves}).
    """
    res = run_sweep(
        convergence_tasks(n, planners, max_tilt_deg),
        run_convergence,
        label="convergence",
        **sweep_kw,
    )
    frac: dict[str, list] = {}
    for r in res.rows:
        frac.setdefault(r["planner"], []).append(bool(r["success"]))
    return res, {p: float(np.mean(v)) for p, v in frac.items()}


def roa(n: int, *, seed: int = 0, thetaf_deg: float = 50.0, tol_deg: float = 0.1, **sweep_kw):
    """Run the simulated region of attraction of (5.1) over ``n`` start angles.

    Returns:
        (the :class:`SweepResult`, {"thetaf_deg", "tol_deg", "attracted_fraction",
        "attracted_deg": the start angles that end within ``tol_deg``, and the same for 1 deg}).
    """
    if not math.isfinite(tol_deg) or tol_deg <= 0:
        raise RangeError(f"tolerance {tol_deg!r} deg must be > 0")
    res = run_sweep(roa_tasks(n, seed, thetaf_deg), run_roa, label="roa", **sweep_kw)
    summary: dict = {"thetaf_deg": thetaf_deg, "tol_deg": tol_deg}
    for tol, key in ((tol_deg, "attracted"), (1.0, "attracted_1deg")):
        ok = [r["theta0_deg"] for r in res.rows if succeeded(r, tol)]
        summary[f"{key}_fraction"] = len(ok) / len(res.rows)
        summary[f"{key}_deg"] = ok
    summary["final_error_deg"] = [r["final_error_deg"] for r in res.rows]
    summary["theta0_deg"] = [r["theta0_deg"] for r in res.rows]
    return res, summary
