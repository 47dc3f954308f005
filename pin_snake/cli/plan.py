"""``pin-snake plan``."""

from __future__ import annotations

import math

import numpy as np

from ..errors import RangeError
from ..sim import simulate
from .common import finish, model_from_args


def add_parser(sp) -> None:
    """Add the ``plan`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser("plan", help="feed-forward tilt plans of Ch. 4")
    p.add_argument("kind", choices=("sigmoid", "sinusoid", "optimal", "axis", "concurrent"))
    p.add_argument("model", nargs="?", help="embedded model or URDF path (or use --A/--alpha)")
    p.add_argument("--free", nargs="+", metavar="J", help="the free joint (default joint2)")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="lock angles of braked joints")
    p.add_argument("--A", type=float, help="approximate pendulum: A [s^-2]")
    p.add_argument("--alpha", type=float, help="approximate pendulum: alpha [deg]")
    p.add_argument("--inertia", type=float, help="approximate pendulum: inertia [kg m^2]")
    p.add_argument("--theta0", type=float, nargs="+", required=True, metavar="DEG")
    p.add_argument("--thetaf", type=float, nargs="+", required=True, metavar="DEG")
    p.add_argument(
        "--cost",
        choices=("ddphi", "torque"),
        default="ddphi",
        help="optimal: J0 = int phiddot^2 or J0' = int tau^2",
    )
    p.add_argument("--tilt", type=float, default=1.0, metavar="DEG", help="axis: tilt magnitude")
    p.add_argument(
        "--approx",
        action="store_true",
        help="concurrent: plan on the double pendulum (3.22) of the model",
    )
    p.add_argument("--tf", type=float, metavar="S", help="duration")
    p.add_argument("--eta", type=float, nargs=2, default=(0.33, 0.67), metavar=("E1", "E2"))
    p.add_argument("--tf1", type=float, metavar="S", help="sinusoid: end of the first lobe")
    p.add_argument("--tf2", type=float, metavar="S", help="sinusoid: end of the second lobe")
    p.add_argument("--friction", type=float, default=0.0, metavar="NMS", help="b_v [N m s]")
    p.add_argument(
        "--gamma",
        type=float,
        default=None,
        metavar="DEG",
        help="tilt axis in the arm's plane (default the model's own: 0, or -azimuth for a "
        "fixed axis, --lock azimuth=DEG)",
    )
    p.add_argument("--max-tilt", type=float, metavar="DEG", help="bound on max |phi|")
    p.add_argument("--replay", action="store_true", help="replay on the nominal arm")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_plan)


def _concurrent(args, model) -> dict:
    """``plan concurrent``: both free links at once (4.2), optionally replayed."""
    from ..planning import plan_concurrent

    if len(args.theta0) != 2 or len(args.thetaf) != 2:
        raise RangeError("plan concurrent needs --theta0 and --thetaf with two angles each")
    if args.tf is None:
        raise RangeError("plan concurrent needs --tf (seconds)")
    m = model.double_pendulum() if args.approx else model
    plan = plan_concurrent(
        m,
        np.radians(args.theta0),
        np.radians(args.thetaf),
        args.tf,
        max_tilt=None if args.max_tilt is None else math.radians(args.max_tilt),
    )
    out = plan.summary()
    if args.replay and plan.success:
        from ..sim import Effects

        res = simulate(
            model, plan, plan.duration, theta0=np.radians(args.theta0), effects=Effects.ideal()
        )
        final = res.final_theta()
        out["replay_final_deg"] = [math.degrees(final[j]) for j in model.free_joints]
    return out


def _axis(args, model, th0: float, thf: float) -> dict:
    """``plan axis``: the constant tilt of 4.1.4, optionally deployed on the nominal arm."""
    from ..planning import plan_axis

    out = plan_axis(model, th0, thf, math.radians(args.tilt)).summary()
    if args.replay:
        from ..deploy import deploy_axis
        from ..sim import Effects

        d = deploy_axis(
            model.arm,
            model.free_joints[0],
            thf,
            q0={**model.locked, model.free_joints[0]: th0},
            phi0=math.radians(args.tilt),
            effects=Effects.ideal(),
            max_moves=1,
        )
        out["replay_final_deg"] = math.degrees(d.reached[-1])
        out["replay_error_deg"] = math.degrees(d.final_error)
    return out


def _one_link(args, model, th0: float, thf: float) -> dict:
    """``plan sigmoid|optimal|sinusoid`` for one link, optionally replayed on the arm."""
    from ..planning import plan_optimal, plan_sigmoid, plan_sinusoid

    common = dict(
        friction=args.friction,
        gamma=None if args.gamma is None else math.radians(args.gamma),
        max_tilt=None if args.max_tilt is None else math.radians(args.max_tilt),
    )
    if args.kind == "sigmoid":
        if args.tf is None:
            raise RangeError("plan sigmoid needs --tf (seconds)")
        plan = plan_sigmoid(model, th0, thf, args.tf, tuple(args.eta), **common)
    elif args.kind == "optimal":
        if args.tf is None:
            raise RangeError("plan optimal needs --tf (seconds)")
        plan = plan_optimal(model, th0, thf, args.tf, cost=args.cost, **common)
    else:
        tf1 = args.tf1 if args.tf1 is not None else (args.tf / 2 if args.tf else None)
        tf2 = args.tf2 if args.tf2 is not None else args.tf
        if tf1 is None or tf2 is None:
            raise RangeError("plan sinusoid needs --tf1 and --tf2 (or --tf, split in half)")
        plan = plan_sinusoid(model, th0, thf, tf1, tf2, **common)
    out = plan.summary()
    if args.replay and plan.success:
        from ..model import Subsystem
        from ..sim import Effects

        if isinstance(model, Subsystem):
            res = simulate(model, plan, plan.duration, theta0=th0, effects=Effects.ideal())
            j = model.free_joints[0]
            out["replay_final_deg"] = math.degrees(res.final_theta()[j])
            out["replay_error_deg"] = out["replay_final_deg"] - args.thetaf[0]
    return out


def run(args) -> dict:
    """The plan of ``args.kind`` as its summary (degrees in ``_deg``, ``success``, ...).

    ``replay_*`` fields follow ``--replay``; ``_kind``, ``_theta0``, ``_thetaf`` (the angles as
    typed [deg]) are for the text.
    """
    model = model_from_args(args)
    if args.kind == "concurrent":
        out = _concurrent(args, model)
    else:
        if len(args.theta0) != 1 or len(args.thetaf) != 1:
            raise RangeError(f"plan {args.kind} moves one link: give one --theta0 and one --thetaf")
        th0, thf = math.radians(args.theta0[0]), math.radians(args.thetaf[0])
        if args.kind == "axis":
            out = _axis(args, model, th0, thf)
        else:
            out = _one_link(args, model, th0, thf)
    out.update(_kind=args.kind, _theta0=args.theta0, _thetaf=args.thetaf)
    return out


def _render_concurrent(out: dict) -> str:
    return (
        f"concurrent plan on {out['model']}: success {out['success']} ({out['message']})\n  "
        + ", ".join(
            f"{k} = {v:.4f}" for k, v in out.items() if k.startswith("phi_") and k.endswith("_deg")
        )
        + f"\n  max tilt {out['max_tilt_deg']:.4f} deg, {out['solve_ms']:.1f} ms\n"
    )


def _render_axis(out: dict) -> str:
    text = (
        f"axis plan (4.1.4): tilt {out['phi0_deg']:.4f} deg about gamma = "
        f"{out['gamma_deg']:.4f} deg (phi_x {out['phi_x_deg']:.4f}, phi_y "
        f"{out['phi_y_deg']:.4f} deg), swing {out['swing_time_s']:.3f} s; {out['message']}\n"
    )
    if "replay_error_deg" in out:
        text += f"  replayed on the nominal arm: error {out['replay_error_deg']:+.4f} deg\n"
    return text


def render(out: dict) -> str:
    """The plan in a few lines: success, tilt parameters, max tilt, solve time, replay."""
    if out["_kind"] == "concurrent":
        return _render_concurrent(out)
    if out["_kind"] == "axis":
        return _render_axis(out)
    lines = [
        f"{out['_kind']} plan on {out['model']}: {out['_theta0'][0]:g} -> "
        f"{out['_thetaf'][0]:g} deg\n",
        f"  success: {out['success']} ({out['message']})\n",
        f"  max tilt {out['max_tilt_deg']:.4f} deg, solved in {out['solve_ms']:.2f} ms "
        f"({out['iterations']} solver iterations)\n",
    ]
    params = ", ".join(
        f"{k} = {v:.4f}" for k, v in out.items() if k.endswith("_deg") and k.startswith("phi")
    )
    if params:
        lines.insert(2, f"  {params}\n")
    if "replay_error_deg" in out:
        lines.append(
            f"  replayed on the nominal arm: lands at {out['replay_final_deg']:.4f} deg "
            f"(error {out['replay_error_deg']:+.4f} deg)\n"
        )
    return "".join(lines)


def cmd_plan(args) -> int:
    """Run ``pin-snake plan``: :func:`run`, printed as JSON or by :func:`render`.

    Returns:
        The exit code: 0, or 1 if the plan failed.
    """
    out = run(args)
    return finish(out, args, render, 0 if out["success"] else 1)
