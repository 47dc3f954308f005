"""``pin-snake simulate``."""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import DataError, RangeError
from ..sim import BrakeEvent, Effects, simulate
from ..trajectory import RampHoldTilt
from .common import check_writable, finish, model_from_args


def add_parser(sp) -> None:
    """Add the ``simulate`` subcommand to the subparsers ``sp``.

    Args:
        sp: the ``argparse`` subparsers action of the ``pin-snake`` parser.
    """
    p = sp.add_parser(
        "simulate",
        help="one move on the actual system: tilt to --tilt along --gamma, hold, return",
        description="Simulate one move on the actual system (exact model, brakes, friction, "
        "hose, sensors, drive limits). The tilt follows a quintic ramp to --tilt about the axis "
        "at --gamma, holds for --hold seconds and returns; with --lock-at-rest the free link's "
        "brake engages where its velocity crosses zero (4.1.4).",
    )
    p.add_argument("model", nargs="?", help="embedded model or URDF path (or use --A/--alpha)")
    p.add_argument("--free", nargs="+", metavar="J", help="joints to release (default joint2)")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="lock angles of braked joints")
    p.add_argument("--theta0", nargs="+", type=float, metavar="DEG", help="initial free angles")
    p.add_argument("--tilt", type=float, metavar="DEG", help="open-loop tilt amplitude")
    p.add_argument(
        "--controller",
        choices=("lyapunov",),
        help="feedback instead of the open-loop profile: the tilt law (5.1), or (5.16) with --tf1",
    )
    p.add_argument("--k", type=float, help="lyapunov: scale k >= 1")
    p.add_argument("--k1", type=float, help="lyapunov: stiffness k1 > 0")
    p.add_argument("--k2", type=float, metavar="S", help="lyapunov: damping k2bar > 0 [s]")
    p.add_argument("--thetaf", type=float, metavar="DEG", help="lyapunov: target angle")
    p.add_argument("--tf1", type=float, metavar="S", help="lyapunov: sigmoid reference (5.15)")
    p.add_argument("--max-tilt", type=float, metavar="DEG", help="lyapunov: bound on |phi|")
    p.add_argument(
        "--filter-omega",
        type=float,
        metavar="RAD_S",
        help="lyapunov: command filter frequency (default 40 on arms, none on --A; 0 = raw)",
    )
    p.add_argument(
        "--gamma",
        type=float,
        default=None,
        metavar="DEG",
        help="open loop: the table's tilt direction (hexapod, default 0; fixed axis: 0 or "
        "180); --controller: the axis in the arm's plane (default the model's own: 0, or "
        "-azimuth for a fixed axis)",
    )
    p.add_argument("--ramp", type=float, default=0.5, metavar="S", help="ramp duration")
    p.add_argument("--hold", type=float, default=4.0, metavar="S", help="hold duration")
    p.add_argument(
        "--t-final", type=float, metavar="S", help="simulated time (default: profile + 1 s)"
    )
    p.add_argument(
        "--target",
        nargs="+",
        type=float,
        metavar="DEG",
        help="target angle(s): final error, settle time against it",
    )
    p.add_argument("--lock-at-rest", action="store_true", help="brake at the first zero velocity")
    p.add_argument(
        "--lock-after", type=float, metavar="S", help="arm the lock after (default --ramp)"
    )
    p.add_argument(
        "--release-after",
        type=float,
        metavar="S",
        help="keep the free links braked until S seconds (4.1.4 tilts with the brake on; "
        "default: released at 0)",
    )
    p.add_argument("--ideal", action="store_true", help="no unmodelled effects")
    p.add_argument("--viscous", type=float, metavar="NMS", help="viscous friction b_v [N m s]")
    p.add_argument("--seed", type=int, help="seed of the plant error and sensor noise")
    p.add_argument("--servo", choices=("digital", "ideal"), help="default digital (arms)")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="control period")
    p.add_argument("--lam", type=float, default=100.0, help="servo gain lambda [1/s]")
    p.add_argument("--A", type=float, help="approximate pendulum: A [s^-2]")
    p.add_argument("--alpha", type=float, help="approximate pendulum: alpha [deg]")
    p.add_argument("--inertia", type=float, help="approximate pendulum: inertia [kg m^2]")
    p.add_argument("--out", metavar="FILE.npz", help="save the result")
    p.add_argument("--csv", metavar="FILE.csv", help="export the result as CSV")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_simulate)


def _effects(args) -> Effects:
    """The unmodelled effects the flags ask for (checked before the run)."""
    for flag, value in (("--out", args.out), ("--csv", args.csv)):
        if value:  # checked before the run, not after it
            check_writable(Path(value), flag)
    if args.ideal and args.seed is not None:
        raise RangeError("--seed draws the plant error and noise, which --ideal switches off")
    effects = Effects.ideal() if args.ideal else Effects(seed=args.seed or 0)
    if args.viscous is not None:
        from dataclasses import replace

        effects = replace(effects, viscous=args.viscous)
    return effects


def _controller(args, model, free: list[str], gamma):
    """The Lyapunov law of ``--controller lyapunov``: (controller, t_final [s], target [rad])."""
    from ..control import LyapunovController

    missing = [n for n in ("k", "k1", "k2", "thetaf") if getattr(args, n) is None]
    if missing:
        raise RangeError("--controller lyapunov needs " + ", ".join(f"--{n}" for n in missing))
    if args.tilt is not None:
        raise RangeError("--tilt sets the open-loop profile; the controller sets the tilt")
    if len(free) != 1:
        raise RangeError(f"the Lyapunov law steers one free link; --free gives {free}")
    ctrl = LyapunovController(
        model,
        math.radians(args.thetaf),
        k=args.k,
        k1=args.k1,
        k2bar=args.k2,
        tf1=args.tf1,
        max_tilt=math.radians(args.max_tilt) if args.max_tilt is not None else None,
        gamma=gamma,
        filter_omega=("auto" if args.filter_omega is None else (args.filter_omega or None)),
    )
    t_final = args.t_final if args.t_final is not None else (args.tf1 or 10.0) + 10.0
    if args.target:
        raise RangeError("with --controller the target is --thetaf; drop --target")
    return ctrl, t_final, [math.radians(args.thetaf)]


def _open_loop(args, arm, n_tilt: int, gamma):
    """The ramp-hold-return profile of ``--tilt``: (driver, t_final [s], target [rad] or None)."""
    for n in ("k", "k1", "k2", "thetaf", "tf1", "max_tilt", "filter_omega"):
        if getattr(args, n) is not None:
            raise RangeError(f"--{n.replace('_', '-')} needs --controller lyapunov")
    if args.tilt is None:
        raise RangeError("give --tilt DEG (open-loop profile) or --controller lyapunov")
    limit = math.degrees(min(min(abs(x) for x in arm.limits(j)) for j in arm.tilt_joints))
    if not math.isfinite(args.tilt):
        raise RangeError(f"--tilt {args.tilt} deg must be finite")
    if not abs(args.tilt) <= limit:
        raise RangeError(
            f"--tilt {args.tilt:g} deg is beyond the tilt joint's limit +-{limit:.4g} deg"
        )
    driver = RampHoldTilt(
        math.radians(args.tilt), args.ramp, args.hold, gamma=gamma or 0.0, n_tilt=n_tilt
    )
    t_final = args.t_final if args.t_final is not None else driver.duration + 1.0
    target = [math.radians(x) for x in args.target] if args.target else None
    return driver, t_final, target


def _brake_events(args, free: list[str]) -> list[BrakeEvent]:
    """``--release-after``: the free links braked from 0 and released then."""
    if args.release_after is None:
        return []
    if not (args.release_after >= 0 and math.isfinite(args.release_after)):
        raise RangeError(f"--release-after {args.release_after!r} s must be >= 0")
    return [
        ev
        for j in free
        for ev in (
            BrakeEvent(j, "engage", at=0.0),
            BrakeEvent(j, "release", at=args.release_after),
        )
    ]


def _summary(res, free: list[str], target, t_final: float) -> dict:
    """The result's summary for the free links (settling within 0.1 deg)."""
    summ = res.summary()
    settle = res.settle_times(free, target or None, math.radians(0.1))
    return {
        "model": res.meta["model"],
        "free": free,
        "final_theta_deg": {j: summ["final_theta_deg"][j] for j in free}
        if set(free) <= set(summ["final_theta_deg"])
        else summ["final_theta_deg"],
        "max_tilt_deg": summ["max_tilt_deg"],
        "settle_time_s": settle,
        "saturated": summ["saturated"],
        "max_tilt_torque_Nm": summ["max_tilt_torque_Nm"],
        "kinetic_energy_lost_J": summ["kinetic_energy_lost_J"],
        "energy_J": summ["energy_J"],
        "brake_stops": summ["brake_stops"],
        "events": summ["events"],
        "event_counts": summ["event_counts"],
        "final_error_deg": summ["phases"][0].get("error_deg") if summ["phases"] else None,
        "t_final_s": t_final,
        "wall_time_s": res.meta["wall_time_s"],
    }


def _controller_report(args, ctrl, res, joint: str, target: float) -> dict:
    """The Lyapunov law's part of the summary.

    The law, its gains, the first tilt and the tilt bound's report; theta at tf1 and the
    time to settle within 1 deg.
    """
    out = {
        "controller": {
            "law": "(5.16) sigmoid reference" if args.tf1 else "(5.1) fixed reference",
            "k": args.k,
            "k1": args.k1,
            "k2_s": args.k2,
            "thetaf_deg": args.thetaf,
            "tf1_s": args.tf1,
            "filter_omega_rad_s": ctrl.filter_omega,
            "initial_tilt_deg": math.degrees(ctrl.history().initial_tilt),
            "tilt_bound": ctrl.bound_report().as_dict(),
        }
    }
    if args.tf1:
        out["theta_at_tf1_deg"] = math.degrees(res.joint_at(joint, args.tf1))
    out["settle_time_1deg_s"] = res.settle_time(joint, target, math.radians(1.0))
    return out


def run(args) -> dict:
    """One move on the actual system (open loop or the Lyapunov law), summarised.

    Args:
        args: the parsed command line (:func:`add_parser`'s flags; angles in degrees).

    Returns:
        The summary (degrees in ``_deg``, seconds in ``_s``), with ``controller`` and its
        numbers under ``--controller``, ``out``/``csv`` for the files written and ``fault``
        (the first fault event) if the arm went to its safe state; ``_has_target`` and
        ``_max_tilt`` (the flag's value [deg] or None) are for the text.

    Raises:
        RangeError: flags that do not go together or are out of range (and the checks of
            :func:`~pin_snake.sim.simulate`).
        DataError: ``--out`` or ``--csv`` cannot be written.
    """
    from ..model import PendulumArm, pendulum_arm

    effects = _effects(args)
    theta0 = [math.radians(x) for x in (args.theta0 or [])]
    # --gamma: the controller's axis relative to the arm (default the model's own), or the
    # open-loop profile's axis on the table (default 0: tilt_x, or the fixed axis)
    gamma = None if args.gamma is None else math.radians(args.gamma)
    model = model_from_args(args)
    arm = model.arm if hasattr(model, "arm") else pendulum_arm(model)  # a Subsystem's, or
    free = list(getattr(model, "free_joints", arm.passive_joints))  # the pendulum's
    n_tilt = len(arm.tilt_joints)
    if isinstance(arm, PendulumArm):
        if not args.ideal:  # the pendulum takes viscous friction only: no brake, stiction,
            # hose or plant error (with --viscous it failed on the brakes' engagement time)
            effects = Effects.ideal()
            if args.viscous is not None:
                from dataclasses import replace

                effects = replace(effects, viscous=args.viscous)
    ctrl = None
    if args.controller == "lyapunov":
        ctrl, t_final, target = _controller(args, model, free, gamma)
        driver = ctrl
    else:
        driver, t_final, target = _open_loop(args, arm, n_tilt, gamma)
    brake_events = _brake_events(args, free)
    lock_after = args.lock_after if args.lock_after is not None else args.ramp
    if args.release_after is not None:
        lock_after = max(lock_after, args.release_after)
    res = simulate(
        model,
        driver,
        t_final,
        theta0=theta0 or None,
        effects=effects,
        dt=args.dt,
        lam=args.lam,
        servo=args.servo,
        lock_at_rest=args.lock_at_rest,
        lock_after=lock_after,
        brake_events=brake_events,
        target=target,
    )
    out = _summary(res, free, target, t_final)
    if ctrl is not None:
        out.update(_controller_report(args, ctrl, res, free[0], target[0]))
    try:
        if args.out:
            out["out"] = str(res.save(args.out))
        if args.csv:
            out["csv"] = str(res.to_csv(args.csv))
    except OSError as exc:
        raise DataError(f"cannot write {exc.filename}: {exc.strerror or exc}") from exc
    faults = [e for e in res.events if e["kind"] == "fault"]
    if faults:
        out["fault"] = faults[0]
    out.update(_has_target=target is not None, _max_tilt=args.max_tilt)
    return out


def _stop_line(b: dict) -> str:
    """One line of text for a brake stop of ``SimulationResult.summary()["brake_stops"]``."""
    how = "locked" if b["locked"] else "not locked"
    travel = "" if b["travel_deg"] is None else f", travel {b['travel_deg']:+.4f} deg"
    took = "" if b["stop_duration_s"] is None else f" in {b['stop_duration_s']:.4f} s"
    return (
        f"  brake {b['joint']} at {b['t']:.3f} s, {b['velocity_deg_s']:+.3f} deg/s{travel}"
        f"{took}, {how}\n"
    )


def render(out: dict) -> str:
    """The run in a few lines: final angles and settling, tilt, events, controller, files.

    Args:
        out: the summary of :func:`run`.

    Returns:
        The text, one line per item, each ending in a newline.
    """
    free, settle = out["free"], out["settle_time_s"]
    lines = [
        f"{out['model']}: {out['t_final_s']:g} s simulated in {out['wall_time_s']:.2f} s, "
        f"free {', '.join(free)}\n"
    ]
    for k, j in enumerate(free):
        err = f", error {out['final_error_deg'][k]:+.3f} deg" if out["final_error_deg"] else ""
        ref = "the target" if out["_has_target"] else "its final angle"
        when = (
            f"settled within 0.1 deg of {ref} after {settle[j]:.3f} s"
            if math.isfinite(settle[j])
            else f"not within 0.1 deg of {ref} at the end"
        )
        lines.append(f"  {j}: final {out['final_theta_deg'][j]:.3f} deg{err}, {when}\n")
    lines.append(
        f"  max tilt {out['max_tilt_deg']:.3f} deg, max tilt torque "
        f"{out['max_tilt_torque_Nm']:.3f} N m, saturated: {out['saturated']}\n"
    )
    counts = out["event_counts"]
    lines.append(
        "  events: " + (", ".join(f"{k} x{v}" for k, v in counts.items()) or "none") + "\n"
    )
    lines += [_stop_line(b) for b in out["brake_stops"]]
    if "controller" in out:
        c = out["controller"]
        lines.append(
            f"  controller {c['law']}: initial tilt {c['initial_tilt_deg']:.3f} deg, "
            f"within 1 deg after {out['settle_time_1deg_s']:.3f} s"
            + (f", {out['theta_at_tf1_deg']:.3f} deg at tf1" if c["tf1_s"] else "")
            + (
                f", tilt bound active {c['tilt_bound']['active_s']:.3f} s"
                if out["_max_tilt"]
                else ""
            )
            + "\n"
        )
    for key in ("out", "csv"):
        if key in out:
            lines.append(f"  wrote {out[key]}\n")
    if "fault" in out:
        f = out["fault"]
        lines.append(
            f"  FAULT at {f['t']:.3f} s: {f['reason']}; the arm went to its safe "
            "state (brakes engaged, tilt levelled)\n"
        )
    return "".join(lines)


def cmd_simulate(args) -> int:
    """``pin-snake simulate``: :func:`run`, printed as JSON or :func:`render`.

    Args:
        args: the parsed command line (:func:`add_parser`'s flags).

    Returns:
        The exit status: 1 after a fault (the arm went to its safe state), else 0.
    """
    out = run(args)
    return finish(out, args, render, 1 if "fault" in out else 0)
