"""``pin-snake design``: check a model against a payload, or propose brakes and drive for it."""

from __future__ import annotations

from pathlib import Path

from .common import finish


def add_parser(sp) -> None:
    """Add the ``design`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "design",
        help="brake margins, tilt drive, porthole fit for a payload at the end-effector "
        "(--propose: the smallest brakes and drive for --margin)",
    )
    p.add_argument(
        "model",
        nargs="?",
        default="hexapod4",
        metavar="MODEL_OR_SPEC",
        help="embedded model, spec (.json) or URDF (default hexapod4)",
    )
    p.add_argument("--payload", required=True, type=float, metavar="KG", help="payload [kg]")
    p.add_argument("--margin", type=float, default=1.5, metavar="M", help="margin (>= 1)")
    p.add_argument("--propose", action="store_true", help="size brakes and drive")
    p.add_argument("--out", type=Path, metavar="DIR", help="write the proposal's .json, .urdf")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_design)


def run(args) -> dict:
    """:func:`~pin_snake.task.design.check_design` or ``propose_design`` (with ``--propose``).

    Returns:
        The report's fields (``brakes``, ``drives``, ``legs``, ``porthole_fit``, ``reach_m``,
        ``coverage``, ``passes``), or with ``--propose`` the proposal's (``proposal``) and the
        ``written`` paths.
    """
    from .._checks import number
    from ..errors import RangeError
    from ..models import write_model
    from ..task.design import check_design, propose_design

    number("--payload", args.payload, "kg", lo=0.0)
    number("--margin", args.margin, lo=1.0)
    if args.out is not None and not args.propose:
        raise RangeError("--out writes a proposal: give --propose too")
    if not args.propose:
        return {
            "kind": "check",
            **check_design(args.model, args.payload, margin=args.margin).to_dict(),
        }
    prop = propose_design(args.model, args.payload, args.margin)
    written = []
    if args.out is not None:
        written = [str(p) for p in write_model(prop.spec, args.out)]
    return {
        "kind": "proposal",
        "proposal": prop.to_dict(),
        "passes": prop.recheck.passes,
        "written": written,
    }


def _report_text(r: dict) -> str:
    lines = [
        f"{r['model']}: {r['payload_kg']:g} kg at the end-effector, tilt bound "
        f"{r['tilt_bound_deg']:.1f} deg, margin asked {r['margin']:g}"
    ]
    for b in r["brakes"]:
        lines.append(
            f"  brake {b['joint']}: {b['rating_Nm']:.1f} N m, holds {b['holding_Nm']:.1f} static, "
            f"{b['dynamic_Nm']:.1f} on the tour: margin {b['margin']:.2f}"
        )
    for d in r["drives"]:
        tour = (
            ""
            if d["tour_torque_Nm"] is None
            else (f", {d['tour_torque_Nm']:.1f} N m / {d['tour_rate_rad_s']:.2f} rad/s on the tour")
        )
        lines.append(
            f"  drive {d['joint']}: holds {d['holding_Nm']:.1f} N m{tour} against "
            f"{d['effort_Nm']:.1f} N m: margin {d['margin']:.2f}"
        )
    if r["legs"]:
        lg = r["legs"]
        lines.append(
            f"  legs: {lg['force_N']:.0f} N of {lg['force_limit_N']:.0f}, "
            f"{lg['speed_m_s']:.3f} m/s of {lg['speed_limit_m_s']:.3f}: margin {lg['margin']:.2f}"
        )
    cov = "not computed" if r["coverage"] is None else f"{r['coverage']:.3f}"
    fit = "n/a" if r["porthole_fit"] is None else f"{r['porthole_fit']:.3f}"
    lines.append(f"  porthole fit {fit} (<= 1 passes), coverage {cov}")
    lines.append(f"  {'passes' if r['passes'] else 'FAILS'}")
    return "\n".join(lines) + "\n"


def render(out: dict) -> str:
    """The check, or the proposal's changes and its re-check."""
    if out["kind"] == "check":
        return _report_text(out)
    p = out["proposal"]
    lines = [
        f"proposal for {p['payload_kg']:g} kg at margin {p['margin']:g} ({p['iterations']} rounds):"
    ]
    for b in p["brakes"]:
        (r0, r1), (m0, m1), (a0, a1) = b["rating_Nm"], b["brake_mass_kg"], b["radius_m"]
        lines.append(
            f"  {b['joint']}: brake {r0:g} -> {r1:g} N m, {m0:.2f} -> {m1:.2f} kg, "
            f"radius {a0 * 1e3:.1f} -> {a1 * 1e3:.1f} mm"
        )
    e0, e1 = p["drive_effort_Nm"]
    lines.append(f"  drive {e0:g} -> {e1:g} N m (motor {p['motor_torque_Nm']:.2f} N m at 100:1)")
    if p["leg_rated_torque_Nm"] is not None:
        lines.append(f"  hexapod leg motor {p['leg_rated_torque_Nm']:.2f} N m")
    a0, a1 = p["arm_mass_kg"]
    f0, f1 = p["porthole_fit"]
    lines.append(f"  links {a0:.2f} -> {a1:.2f} kg, porthole fit {f0:.3f} -> {f1:.3f}")
    lines.append("re-check on the generated URDF:")
    lines.append(_report_text(p["recheck"]))
    return "\n".join(lines) + "\n" + "".join(f"wrote {w}\n" for w in out["written"])


def cmd_design(args) -> int:
    """``pin-snake design``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
