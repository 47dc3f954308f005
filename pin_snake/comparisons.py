"""The thesis's numbers beside ours, as a table of records (``pin-snake reproduce``).

Each :class:`Comparison` names the figure, the quantity, the thesis's value and the reason the
numbers differ; ``ours`` (and, where the study computes it, ``thesis`` or ``why``) is a
function of the studies' results, so every "ours" stays computed.  :func:`comparison_rows`
evaluates the table on the results of :data:`pin_snake.reproduce.SCRIPTS`.  Nothing here is
copied from the thesis except the ``thesis`` column.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["Comparison", "TABLE", "comparison_rows"]

#: results of the study scripts, keyed by script name (plus ``_sigmoid_ms``)
Results = dict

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


@dataclass(frozen=True)
class Comparison:
    """One row of the table.

    ``thesis`` and ``why`` are values or functions of the results; ``ours`` is always a
    function of them.

    Attributes:
        figure: the thesis's figure or section (``"fig4-3"``, ``"4.1"``).
        quantity: what is compared, with its unit.
        thesis: the thesis's number(s), or a function of the results giving them.
        ours: the results -> our number(s) (None if not computed).
        why: why the numbers differ, or a function of the results giving it.
    """

    figure: str
    quantity: str
    thesis: Any
    ours: Callable[[Results], Any]
    why: str | Callable[[Results], str]

    def row(self, r: Results) -> dict:
        """The row on the results ``r``: figure, quantity, thesis, ours, why."""
        return {
            "figure": self.figure,
            "quantity": self.quantity,
            "thesis": self.thesis(r) if callable(self.thesis) else self.thesis,
            "ours": self.ours(r),
            "why": self.why(r) if callable(self.why) else self.why,
        }


def _get(d, *path):
    for p in path:
        if d is None:
            return None
        d = d.get(p) if isinstance(d, dict) else None
    return d


def _p4(r, *path):
    return _get(r.get("planners_ch4", {}), *path)


def _fb(r, *path):
    return _get(r.get("feedback_ch5", {}), *path)


def _phi_ab(e):
    return [e["phi_a"], e["phi_b"]] if e and e.get("success") else None


def _fig4_3(eta: str, model: str, why: str) -> Comparison:
    return Comparison(
        "fig4-3",
        f"phi_a, phi_b [deg], eta {eta}, 0 -> 60, {model}",
        [1.10, -1.51] if eta == "0.33/0.67" else [1.51, -1.26],
        lambda r: _phi_ab(_p4(r, f"fig4-3 eta {eta}", model)),
        why,
    )


def _why_fig5_4(r) -> str:
    f54 = _fb(r, "fig5-4", G612[0])
    return (
        "the peak is the initial tilt (5.14), "
        + (f"{f54['initial_tilt_deg']:.3g} deg" if f54 else "not computed")
        + " on the identified pendulum (alpha = 86.78 deg; -3.22 deg would give 0.78 deg)"
    )


def _why_fig5_5(r) -> str:
    sweep = _fb(r, "fig5-5", "sigmoid k=5 max tilt vs b_v") or {}
    return (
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
        )
    )


def _ours_fig5_5(r):
    f55s, f55f = (
        _fb(r, "fig5-5", "k=5, sigmoid tf1=10 s"),
        _fb(r, "fig5-5", "k=5, fixed reference"),
    )
    return [f55s and f55s["max_tilt_deg"], f55f and f55f["max_tilt_deg"]]


def _fig6_3(gains: str, thesis: float) -> Comparison:
    return Comparison(
        "fig6-3",
        f"convergence time [s] ({gains})",
        thesis,
        lambda r: (e := _fb(r, "6.1.2", gains)) and e["settle_1deg_s"],
        "we count within 1 deg; the dead band of stiction plus hose differs (" + WHY_PROTO + ")",
    )


def _fig6_5(key: str, lab: str) -> tuple[Comparison, Comparison]:
    why = (
        "joint 3 at 0 (our alpha 82.96 deg): the link lags the reference against our "
        "friction, stiction and hose; " + WHY_PROTO
        if "0 (" in lab
        else "the identified model of 6.1.2; the link lags the reference against our "
        "friction, stiction and hose"
    )
    return (
        Comparison(
            "fig6-5",
            f"theta2 at 12 s [deg], {lab}",
            69.7,
            lambda r: (e := _fb(r, "6.1.2", key)) and e["theta_at_tf1_deg"],
            why,
        ),
        Comparison(
            "fig6-5",
            f"max tilt [deg], {lab}",
            1.1,
            lambda r: (e := _fb(r, "6.1.2", key)) and e["max_tilt_deg"],
            WHY_PROTO,
        ),
    )


def _fig6_9(key: str) -> Comparison:
    def c622(r):
        return r.get("concurrent_6_2_2", {}).get(key)

    def why(r):
        e = c622(r) or {}
        if isinstance(e.get("plan_friction"), dict):
            how = "planned with the simulated hexapod4's per-joint viscous 0.66, 0.27 N m s"
        else:
            how = (
                "planned with one b_v = 0.2 N m s (no plan of this move with the simulated "
                "per-joint 0.66, 0.27 N m s: its path leaves the joint range)"
            )
        return f"open loop on our simulated friction and plant error, {how}; " + WHY_PROTO

    return Comparison(
        "fig6-9",
        f"final [theta2, theta3] [deg], {key.split()[-1]}",
        lambda r: (e := c622(r)) and e["thesis_final_deg"],
        lambda r: (e := c622(r)) and e["final_deg"],
        why,
    )


def _fig4_8_9(fig: str, thesis: list[float]) -> Comparison:
    def ours(r):
        e = _p4(r, fig, "double_pendulum")
        return [e[k] for k in ("phi_xa", "phi_xb", "phi_ya", "phi_yb")] if e else None

    def why(r):
        same = _p4(r, fig, "double_pendulum_from_thesis_start", "same_root")
        return (
            "on (3.22); our tilt_x, tilt_y are the thesis's phi_X, phi_Y term by term"
            + (
                "; started from the thesis's values the solve lands on ours (one root)"
                if same
                else "; started from the thesis's values the solve finds another root"
                if same is False
                else ""
            )
            + "; "
            + WHY_PROTO
        )

    return Comparison(fig, "phi_xa, phi_xb, phi_ya, phi_yb [deg]", thesis, ours, why)


def _fig5_8_9(fig: str) -> Comparison:
    return Comparison(
        fig,
        "landing error after the update [deg] (model)",
        [0.0, 0.0],
        lambda r: (
            (e := _get(r.get("intermittent_5_2", {}), fig, "model")) and e["landing_error_deg"]
        ),
        "the thesis shows the landing; ours is computed",
    )


#: every number the thesis states that the studies compute, in the report's order
TABLE: tuple[Comparison, ...] = (
    *(
        _fig4_3(eta, model, why)
        for eta in ("0.33/0.67", "0.20/0.50")
        for model, why in (("pendulum", WHY_PEND), ("exact", WHY_EXACT))
    ),
    Comparison(
        "fig6-2",
        "phi_a, phi_b [deg], 0 -> 50, b_v 0.2",
        [1.10, -1.10],
        lambda r: _phi_ab(_p4(r, "6.1.1")),
        "the exact fixed3 with joint 3 at 0 (A = 32.9 s^-2, alpha = 82.96 deg), b_v = 0.2 "
        "N m s in the plan; " + WHY_PROTO,
    ),
    Comparison(
        "fig6-2",
        "final position [deg] (experiment; ours: the plan open loop on the simulated arm)",
        51.0,
        lambda r: (e := _p4(r, "6.1.1")) and e.get("actual_final_deg"),
        "our simulated friction (b_v 0.2 planned, Coulomb, stiction, hose) and 5 % plant "
        "error; " + WHY_PROTO,
    ),
    Comparison(
        "4.1",
        "optimal control solve time [ms]",
        1000.0,
        lambda r: (oc := _p4(r, "fig4-1", "ddphi")) and oc["solve_ms"],
        "solve_bvp on 21 nodes with analytic Jacobians (a fixed-axis model fitted to Pinocchio)",
    ),
    Comparison(
        "4.1",
        "parameterized plan solve time [ms]",
        450.0,
        lambda r: r.get("_sigmoid_ms"),
        "compiled RK4 shooting with sensitivities and Newton (numba; the median of five plans)",
    ),
    Comparison(
        "fig5-4",
        "max tilt [deg], k=12, k1=1.2",
        1.3,
        lambda r: (e := _fb(r, "fig5-4", G612[0])) and e["max_tilt_deg"],
        _why_fig5_4,
    ),
    Comparison(
        "fig5-5",
        "max tilt [deg], sigmoid ref / fixed ref (k = 5)",
        [0.4, 10.0],
        _ours_fig5_5,
        _why_fig5_5,
    ),
    *(_fig6_3(g, t) for g, t in zip(G612, (6.5, 4.0, 2.5), strict=True)),
    Comparison(
        "fig6-3",
        "max tilt [deg] (k=12, k1=1.2)",
        1.3,
        lambda r: (e := _fb(r, "6.1.2", G612[0])) and e["max_tilt_deg"],
        WHY_PROTO,
    ),
    *_fig6_5(TV0, "joint 3 at 0 (thesis setup)"),
    *_fig6_5(TV30, "joint 3 at 30"),
    Comparison(
        "fig6-8",
        "final position [deg], 0 -> 90",
        87.75,
        lambda r: (e := _p4(r, "6.2.1 actual system")) and e["reached_deg"][-1],
        "ours adds corrections and a feedback stage (the thesis suggests it, 6.2.1)",
    ),
    _fig6_9("fig6-9 in-phase"),
    _fig6_9("fig6-9 out-of-phase"),
    _fig4_8_9("fig4-8", [-0.05, -0.20, -0.35, 0.44]),
    _fig4_8_9("fig4-9", [-0.39, 0.38, -0.38, 0.32]),
    _fig5_8_9("fig5-8"),
    _fig5_8_9("fig5-9"),
)


def _start_inside_rows(r: Results) -> list[dict]:
    """Fig. 5-1: one row per start of 6.1.2 the Lyapunov study checked (as many as it ran)."""
    rows = []
    for key, e in (_get(r.get("lyapunov_ch5", {}), "6.1.2_start_inside") or {}).items():
        margin = e["V_start"] / e["level_direct"] - 1 if e["level_direct"] else None
        rows.append(
            {
                "figure": "fig5-1",
                "quantity": f"6.1.2 start inside the estimated domain ({key})",
                "thesis": True,
                "ours": e["inside_direct"],
                "why": "direct level-set estimate (Appendix E's l is about 10x smaller); "
                "pendulum angles 121.78 -> 136.78 deg; V(start) "
                + (f"{100 * margin:+.1f} % from the level" if margin is not None else "n/a")
                + ("; the start converges on (5.3)" if e.get("start_converges") else ""),
            }
        )
    return rows


def comparison_rows(r: Results) -> list[dict]:
    """(figure, quantity, thesis, ours, why) rows for every number the thesis states.

    Args:
        r: the studies' results, keyed by script name (missing scripts give ``None``).

    Returns:
        The rows of :data:`TABLE`, then one per checked start of Fig. 5-1.
    """
    return [c.row(r) for c in TABLE] + _start_inside_rows(r)
