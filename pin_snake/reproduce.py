"""``pin-snake reproduce``: run the analysis scripts and write ``report.md`` and ``report.json``.

The report sets the thesis's numbers beside ours, with one line on each difference.

The scripts are the package's :mod:`pin_snake.studies` (one per chapter section; each also
runs alone, ``python -m pin_snake.studies.planners_ch4``), so ``pin-snake reproduce`` works
from a wheel as from a checkout.  A figure id (``"fig4-3"``) maps to the numbers its script
computed and the PNG it wrote.  Nothing here is copied from the thesis except the ``thesis`` column.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

from ._json import float_default
from ._record import Record
from .comparisons import comparison_rows
from .errors import PinSnakeError

__all__ = ["SCRIPTS", "FIGURES", "ReproduceReport", "run_reproduce"]

#: analysis scripts, in the order they run
SCRIPTS = (
    "fig3_2_modulating_coefficients",
    "controllability_3_3",
    "approximations_ch3",
    "planners_ch4",
    "convergence_map",
    "lyapunov_ch5",
    "feedback_ch5",
    "intermittent_5_2",
    "concurrent_6_2_2",
)

#: figure id -> (script, keys of its result, PNG file)
FIGURES = {
    "fig3-2": ("fig3_2_modulating_coefficients", ["joint3_30deg", "joint3_0deg"], "fig3-2.png"),
    "ctrl3-3": ("controllability_3_3", None, "controllability-3-3.png"),
    "fig4-1": ("planners_ch4", ["fig4-1"], "planners-ch4.png"),
    "fig4-3": (
        "planners_ch4",
        ["fig4-3 eta 0.33/0.67", "fig4-3 eta 0.20/0.50", "fig4-3 optimal from the fold"],
        "planners-ch4.png",
    ),
    "fig4-4": ("planners_ch4", ["fig4-4"], "planners-ch4.png"),
    "fig4-5": ("planners_ch4", ["fig4-5"], "planners-ch4.png"),
    "fig4-8": ("planners_ch4", ["fig4-8"], "planners-ch4.png"),
    "fig4-9": ("planners_ch4", ["fig4-9"], "planners-ch4.png"),
    "map7-2": ("convergence_map", None, "convergence-map.png"),
    "fig5-1": ("lyapunov_ch5", ["fig5-1"], "fig5-1.png"),
    "fig5-2": ("lyapunov_ch5", ["fig5-2"], "fig5-2.png"),
    "fig5-3": ("lyapunov_ch5", ["fig5-3"], "fig5-3.png"),
    "fig5-4": ("feedback_ch5", ["fig5-4"], "fig5-4.png"),
    "fig5-5": ("feedback_ch5", ["fig5-5"], "fig5-5.png"),
    "fig5-8": ("intermittent_5_2", ["fig5-8"], "fig5-8.png"),
    "fig5-9": ("intermittent_5_2", ["fig5-9"], "fig5-9.png"),
    "fig6-2": ("planners_ch4", ["6.1.1", "6.1.1 optimal from the fold"], "planners-ch4.png"),
    "fig6-3": ("feedback_ch5", ["6.1.2"], "fig6-3.png"),
    "fig6-4": ("feedback_ch5", ["fig6-4"], "fig6-4.png"),
    "fig6-5": ("feedback_ch5", ["6.1.2"], "fig6-3.png"),
    "fig6-8": ("planners_ch4", ["6.2.1", "6.2.1 actual system"], "planners-ch4.png"),
    "fig6-9": ("concurrent_6_2_2", ["fig6-9 in-phase", "fig6-9 out-of-phase"], "fig6-9.png"),
}


def _finite(x) -> bool:
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return True
    if isinstance(x, (int, float)):
        return math.isfinite(x) or math.isnan(x)  # NaN marks 'never' (e.g. no settling)
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(_finite(v) for v in x)
    return True


def _fmt(v) -> str:
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return "never" if isinstance(v, float) and math.isnan(v) else f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _diff(a, b):
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        return None
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return b - a
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)) and len(a) == len(b):
        out = [_diff(x, y) for x, y in zip(a, b, strict=True)]
        return None if any(x is None for x in out) else out
    return None


def comparison_table(comps: list[dict]) -> list[str]:
    """The comparisons as Markdown table lines.

    Args:
        comps: rows with ``figure``, ``quantity``, ``thesis``, ``ours``, ``difference`` and
            ``why``.

    Returns:
        The table's lines: the header, the rule, one line per row.
    """
    lines = [
        "| figure | quantity | thesis | ours | difference | why they differ |",
        "|---|---|---|---|---|---|",
    ]
    for c in comps:
        lines.append(
            f"| {c['figure']} | {c['quantity']} | {_fmt(c['thesis'])} | {_fmt(c['ours'])} | "
            f"{_fmt(c['difference'])} | {c['why']} |"
        )
    return lines


@dataclass(frozen=True)
class ReproduceReport(Record):
    """What :func:`run_reproduce` computed and wrote (``report.json`` holds all but ``finite``).

    Attributes:
        figures: figure id -> ``script`` (its path in the package), ``numbers`` (what the
            script computed for it, plain JSON) and ``png`` (the file it wrote).
        comparisons: rows of figure, quantity, thesis, ours, why and ``difference`` (ours
            minus the thesis's, or None).
        quick: whether the scripts ran in their short modes.
        script_seconds: wall-clock seconds [s] per script.
        total_seconds: wall-clock seconds [s] of the whole run.
        finite: no inf in any figure's numbers (NaN marks 'never').
    """

    figures: dict
    comparisons: list
    quick: bool
    script_seconds: dict
    total_seconds: float
    finite: bool


def studies_dir() -> Path:
    """The folder of the installed :mod:`pin_snake.studies` scripts."""
    return Path(__file__).resolve().parent / "studies"


def _run_script(analysis_dir: Path, name: str, out: Path, quick: bool):
    """Run the script ``<name>.py`` of ``analysis_dir`` and return what its ``main`` returns.

    Its stdout is swallowed; it gets ``--out`` if it takes it, and ``--quick``.
    """
    spec = importlib.util.spec_from_file_location(
        f"_pin_snake_studies_{name}", analysis_dir / f"{name}.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    src = (analysis_dir / f"{name}.py").read_text()
    # a script takes --out if it adds the flag itself or parses with _common (which adds it)
    takes_out = '"--out"' in src or "_common.pars" in src
    argv = (["--out", str(out)] if takes_out else []) + (["--quick"] if quick else [])
    with contextlib.redirect_stdout(io.StringIO()):
        return mod.main(argv)


def _sigmoid_ms() -> float:
    """Median solve time [ms] of five sigmoid plans on fixed3 (20 -> 50 deg in 4 s)."""
    import numpy as np

    import pin_snake as ps

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    ms = []
    for _ in range(5):
        p = ps.plan_sigmoid(sub, math.radians(20), math.radians(50), 4.0)
        ms.append(1e3 * p.solve_time)
    return float(np.median(ms))


def _markdown(report: dict, comps: list[dict], quick: bool) -> str:
    """``report.md``: the comparison table and the figures' scripts and PNGs."""
    lines = [
        "# pin_snake: the thesis's numbers beside ours",
        "",
        f"Generated by `pin-snake reproduce{' --quick' if quick else ''}` in "
        f"{report['total_seconds']:.0f} s. Every 'ours' is computed by the scripts in "
        "`pin_snake/studies/`; 'none' means no converged result (the reason is in the last "
        "column).",
        "",
        *comparison_table(comps),
    ]
    lines += ["", "## Figures", ""]
    for fig, e in report["figures"].items():
        lines.append(f"- **{fig}**: `{e['script']}` -> `{Path(e['png']).name}`")
    return "\n".join(lines) + "\n"


def run_reproduce(analysis_dir, out, quick: bool = False, progress=None) -> ReproduceReport:
    """Run every script of ``SCRIPTS`` and write the report to ``out``.

    Args:
        analysis_dir: the folder of the scripts; None takes the package's own
            (:func:`studies_dir`).
        out: the output folder (made if missing).
        quick: run each script's short mode.
        progress: a callable taking one line of progress text, or None.

    Returns:
        A :class:`ReproduceReport` (also written as ``report.json``).

    Raises:
        PinSnakeError: ``analysis_dir`` does not hold the study scripts.
    """
    analysis_dir = studies_dir() if analysis_dir is None else Path(analysis_dir)
    out = Path(out)
    if not (analysis_dir / f"{SCRIPTS[0]}.py").exists():
        raise PinSnakeError(
            f"the study scripts are not in {analysis_dir}: give the folder that holds "
            f"{SCRIPTS[0]}.py, or leave out --studies to run the package's own"
        )
    say = progress or (lambda s: None)
    out.mkdir(parents=True, exist_ok=True)
    results: dict = {}
    timing: dict = {}
    t_all = time.perf_counter()
    for name in SCRIPTS:
        t0 = time.perf_counter()
        results[name] = _run_script(analysis_dir, name, out, quick)
        timing[name] = time.perf_counter() - t0
        say(f"  {name:<34} {timing[name]:6.1f} s")
    results["_sigmoid_ms"] = _sigmoid_ms()
    figures = {}
    for fig, (script, keys, png) in FIGURES.items():
        res = results.get(script, {})
        nums = res if keys is None else {k: res.get(k) for k in keys}
        figures[fig] = {
            "script": f"pin_snake/studies/{script}.py",
            "numbers": float_default(nums),
            "png": str(out / png),
        }
    comps = comparison_rows(results)
    for c in comps:
        c["difference"] = _diff(c["thesis"], c["ours"])
    report = {
        "figures": figures,
        "comparisons": float_default(comps),
        "quick": quick,
        "script_seconds": timing,
        "total_seconds": time.perf_counter() - t_all,
    }
    (out / "report.json").write_text(json.dumps(report, indent=1, default=float))
    (out / "report.md").write_text(_markdown(report, comps, quick))
    return ReproduceReport(**report, finite=all(_finite(e["numbers"]) for e in figures.values()))


BEGIN, END = "<!-- reproduce-table:begin", "<!-- reproduce-table:end -->"


def update_readme(readme, report: ReproduceReport) -> None:
    """Replace the table between the README's reproduce-table markers with the report's.

    Args:
        readme: path of the README, rewritten in place.
        report: what :func:`run_reproduce` returned.

    Raises:
        PinSnakeError: the README has no reproduce-table markers.
    """
    path = Path(readme)
    text = path.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise PinSnakeError(f"{path} has no reproduce-table markers")
    head = text[: text.index("\n", i) + 1]
    body = (
        f"<!-- generated by `pin-snake reproduce{' --quick' if report.quick else ''} "
        f"--readme README.md` in {report.total_seconds:.0f} s -->\n"
        + "\n".join(comparison_table(report.comparisons))
        + "\n"
    )
    path.write_text(head + body + text[j:])
