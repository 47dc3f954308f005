"""``pin-snake reproduce``: run the analysis scripts and write ``report.md`` and
``report.json``, the thesis's numbers beside ours with one line on each difference.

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
from pathlib import Path

from .errors import PinSnakeError

__all__ = ["SCRIPTS", "FIGURES", "run_reproduce"]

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

G612 = ["k=12, k1=1.2, k2=0.2 s", "k=12, k1=1.0, k2=0.4 s", "k=12, k1=0.8, k2=0.4 s"]
TV0 = "(5.16) 10 -> 70, joint3 = 0, k=5, k1=1, k2=0.2 s, tf1=12 s"
TV30 = "(5.16) 10 -> 70, joint3 = 30, k=5, k1=1, k2=0.2 s, tf1=12 s"
WHY_PEND = (
    "the identified pendulum (3.9), A = 32.8 s^-2, alpha = 86.78 deg (the thesis's -3.22 deg in "
    "the frame of its figures); the thesis gives no solver tolerance"
)
WHY_EXACT = (
    "the exact fixed3 (inertial and centrifugal coupling; the tilt's inertial coupling first "
    "presses the link into its fold stop)"
)
WHY_PROTO = "our prototype's dimensions and friction are our choices; the thesis's are unpublished"


def _get(d, *path):
    for p in path:
        if d is None:
            return None
        d = d.get(p) if isinstance(d, dict) else None
    return d


def _comparisons(r: dict) -> list[dict]:
    """(figure, quantity, thesis, ours, why) rows for every number the thesis states."""
    p4, fb, lc = r.get("planners_ch4", {}), r.get("feedback_ch5", {}), r.get("lyapunov_ch5", {})
    c622 = r.get("concurrent_6_2_2", {})
    rows = []

    def add(fig, what, thesis, ours, why):
        rows.append({"figure": fig, "quantity": what, "thesis": thesis, "ours": ours, "why": why})

    for eta, th in (("0.33/0.67", [1.10, -1.51]), ("0.20/0.50", [1.51, -1.26])):
        for model, why in (("pendulum", WHY_PEND), ("exact", WHY_EXACT)):
            e = _get(p4, f"fig4-3 eta {eta}", model)
            ours = [e["phi_a"], e["phi_b"]] if e and e.get("success") else None
            add("fig4-3", f"phi_a, phi_b [deg], eta {eta}, 0 -> 60, {model}", th, ours, why)
    e = _get(p4, "6.1.1")
    add(
        "fig6-2",
        "phi_a, phi_b [deg], 0 -> 50, b_v 0.2",
        [1.10, -1.10],
        [e["phi_a"], e["phi_b"]] if e and e.get("success") else None,
        "the exact fixed3 with joint 3 at 0 (A = 32.9 s^-2, alpha = 82.96 deg), b_v = 0.2 "
        "N m s in the plan; " + WHY_PROTO,
    )
    add(
        "fig6-2",
        "final position [deg] (experiment; ours: the plan open loop on the simulated arm)",
        51.0,
        e and e.get("actual_final_deg"),
        "our simulated friction (b_v 0.2 planned, Coulomb, stiction, hose) and 5 % plant "
        "error; " + WHY_PROTO,
    )
    oc = _get(p4, "fig4-1", "ddphi")
    add(
        "4.1",
        "optimal control solve time [ms]",
        1000.0,
        oc and oc["solve_ms"],
        "Pinocchio's analytic derivatives and solve_bvp on 21 nodes",
    )
    add(
        "4.1",
        "parameterized plan solve time [ms]",
        450.0,
        r.get("_sigmoid_ms"),
        "RK4 shooting with Broyden from the linear model's Jacobian",
    )
    f54 = _get(fb, "fig5-4", G612[0])
    add(
        "fig5-4",
        "max tilt [deg], k=12, k1=1.2",
        1.3,
        f54 and f54["max_tilt_deg"],
        "the peak is the initial tilt (5.14), "
        + (f"{f54['initial_tilt_deg']:.3g} deg" if f54 else "not computed")
        + " on the identified pendulum (alpha = 86.78 deg; -3.22 deg would give 0.78 deg)",
    )
    f55s, f55f = (
        _get(fb, "fig5-5", "k=5, sigmoid tf1=10 s"),
        _get(fb, "fig5-5", "k=5, fixed reference"),
    )
    sweep = _get(fb, "fig5-5", "sigmoid k=5 max tilt vs b_v") or {}
    add(
        "fig5-5",
        "max tilt [deg], sigmoid ref / fixed ref (k = 5)",
        [0.4, 10.0],
        [f55s and f55s["max_tilt_deg"], f55f and f55f["max_tilt_deg"]],
        "Fig. 5-5's gains and friction are not given: k = 5 is 6.1.2's for (5.16); the "
        "sigmoid reference's tilt grows with friction"
        + (
            " (b_v "
            + " / ".join(sweep)
            + " N m s: "
            + " / ".join(f"{v:.2f}" for v in sweep.values())
            + " deg)"
            if sweep
            else ""
        ),
    )
    for g, t in zip(G612, (6.5, 4.0, 2.5), strict=True):
        e = _get(fb, "6.1.2", g)
        add(
            "fig6-3",
            f"convergence time [s] ({g})",
            t,
            e and e["settle_1deg_s"],
            "we count within 1 deg; the dead band of stiction plus hose differs ("
            + WHY_PROTO
            + ")",
        )
    e = _get(fb, "6.1.2", G612[0])
    add("fig6-3", "max tilt [deg] (k=12, k1=1.2)", 1.3, e and e["max_tilt_deg"], WHY_PROTO)
    for key, lab in ((TV0, "joint 3 at 0 (thesis setup)"), (TV30, "joint 3 at 30")):
        e = _get(fb, "6.1.2", key)
        add(
            "fig6-5",
            f"theta2 at 12 s [deg], {lab}",
            69.7,
            e and e["theta_at_tf1_deg"],
            "joint 3 at 0 (our alpha 82.96 deg): the link lags the reference against our "
            "friction, stiction and hose; " + WHY_PROTO
            if "0 (" in lab
            else "the identified model of 6.1.2; the link lags the reference against our "
            "friction, stiction and hose",
        )
        add("fig6-5", f"max tilt [deg], {lab}", 1.1, e and e["max_tilt_deg"], WHY_PROTO)
    e = _get(p4, "6.2.1 actual system")
    add(
        "fig6-8",
        "final position [deg], 0 -> 90",
        87.75,
        e and e["reached_deg"][-1],
        "ours adds corrections and a feedback stage (the thesis suggests it, 6.2.1)",
    )
    for key, fig in (("fig6-9 in-phase", "fig6-9"), ("fig6-9 out-of-phase", "fig6-9")):
        e = c622.get(key)
        add(
            fig,
            f"final [theta2, theta3] [deg], {key.split()[-1]}",
            e and e["thesis_final_deg"],
            e and e["final_deg"],
            "open loop on our simulated friction and plant error; " + WHY_PROTO,
        )
    for fig, th in (
        ("fig4-8", [-0.05, -0.20, -0.35, 0.44]),
        ("fig4-9", [-0.39, 0.38, -0.38, 0.32]),
    ):
        e = _get(p4, fig, "double_pendulum")
        ours = [e[k] for k in ("phi_xa", "phi_xb", "phi_ya", "phi_yb")] if e else None
        same = _get(p4, fig, "double_pendulum_from_thesis_start", "same_root")
        add(
            fig,
            "phi_xa, phi_xb, phi_ya, phi_yb [deg]",
            th,
            ours,
            "on (3.22); our tilt_x, tilt_y are the thesis's phi_X, phi_Y term by term"
            + (
                "; started from the thesis's values the solve lands on ours (one root)"
                if same
                else "; started from the thesis's values the solve finds another root"
                if same is False
                else ""
            )
            + "; "
            + WHY_PROTO,
        )
    for fig in ("fig5-8", "fig5-9"):
        e = _get(r.get("intermittent_5_2", {}), fig, "model")
        add(
            fig,
            "landing error after the update [deg] (model)",
            [0.0, 0.0],
            e and e["landing_error_deg"],
            "the thesis shows the landing; ours is computed",
        )
    for key, e in (_get(lc, "6.1.2_start_inside") or {}).items():
        margin = e["V_start"] / e["level_direct"] - 1 if e["level_direct"] else None
        add(
            "fig5-1",
            f"6.1.2 start inside the estimated domain ({key})",
            True,
            e["inside_direct"],
            "direct level-set estimate (Appendix E's l is about 10x smaller); pendulum angles "
            "121.78 -> 136.78 deg; V(start) "
            + (f"{100 * margin:+.1f} % from the level" if margin is not None else "n/a")
            + ("; the start converges on (5.3)" if e.get("start_converges") else ""),
        )
    return rows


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
    """The comparisons as Markdown table lines."""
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


def studies_dir() -> Path:
    """The folder of the installed :mod:`pin_snake.studies` scripts."""
    return Path(__file__).resolve().parent / "studies"


def run_reproduce(analysis_dir, out, quick: bool = False, progress=None) -> dict:
    """Run every script of ``SCRIPTS`` and write the report to ``out``.

    Args:
        analysis_dir: the folder of the scripts; None takes the package's own
            (:func:`studies_dir`).
        out: the output folder (made if missing).
        quick: run each script's short mode.
        progress: a callable taking one line of progress text, or None.

    Returns:
        The report as a dict (also written as ``report.json``).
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
        spec = importlib.util.spec_from_file_location(
            f"_pin_snake_studies_{name}", analysis_dir / f"{name}.py"
        )
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        src = (analysis_dir / f"{name}.py").read_text()
        argv = (["--out", str(out)] if '"--out"' in src else []) + (["--quick"] if quick else [])
        with contextlib.redirect_stdout(io.StringIO()):
            results[name] = mod.main(argv)
        timing[name] = time.perf_counter() - t0
        say(f"  {name:<34} {timing[name]:6.1f} s")
    import numpy as np

    import pin_snake as ps

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    ms = []
    for _ in range(5):
        p = ps.plan_sigmoid(sub, math.radians(20), math.radians(50), 4.0)
        ms.append(1e3 * p.solve_time)
    results["_sigmoid_ms"] = float(np.median(ms))
    figures = {}
    for fig, (script, keys, png) in FIGURES.items():
        res = results.get(script, {})
        nums = res if keys is None else {k: res.get(k) for k in keys}
        figures[fig] = {
            "script": f"pin_snake/studies/{script}.py",
            "numbers": json.loads(json.dumps(nums, default=float)),
            "png": str(out / png),
        }
    comps = _comparisons(results)
    for c in comps:
        c["difference"] = _diff(c["thesis"], c["ours"])
    report = {
        "figures": figures,
        "comparisons": json.loads(json.dumps(comps, default=float)),
        "quick": quick,
        "script_seconds": timing,
        "total_seconds": time.perf_counter() - t_all,
    }
    (out / "report.json").write_text(json.dumps(report, indent=1, default=float))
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
    for fig, e in figures.items():
        lines.append(f"- **{fig}**: `{e['script']}` -> `{Path(e['png']).name}`")
    (out / "report.md").write_text("\n".join(lines) + "\n")
    report["finite"] = all(_finite(e["numbers"]) for e in figures.values())
    return report


BEGIN, END = "<!-- reproduce-table:begin", "<!-- reproduce-table:end -->"


def update_readme(readme, report: dict) -> None:
    """Replace the table between the README's reproduce-table markers with the report's."""
    path = Path(readme)
    text = path.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise PinSnakeError(f"{path} has no reproduce-table markers")
    head = text[: text.index("\n", i) + 1]
    body = (
        f"<!-- generated by `pin-snake reproduce{' --quick' if report['quick'] else ''} "
        f"--readme README.md` in {report['total_seconds']:.0f} s -->\n"
        + "\n".join(comparison_table(report["comparisons"]))
        + "\n"
    )
    path.write_text(head + body + text[j:])
