"""The ``pin-snake`` console script.

    pin-snake demo [--quick] [--out DIR] [--json]         (the main job)
    pin-snake reproduce [--quick] [--out DIR] [--json]    (analysis/ -> report.md, .json)
    pin-snake models [--json]
    pin-snake inspect MODEL [--free J ...] [--lock J=DEG ...] [--json]
    pin-snake simulate MODEL --free J --tilt DEG [--gamma DEG] [...] [--json] [--out F.npz]
    pin-snake simulate --A 32.8 --alpha 86.78 --tilt DEG [...]      (the approximate model)
    pin-snake simulate (MODEL | --A --alpha) --controller lyapunov --k K --k1 K1 --k2 S
                       --thetaf DEG [--tf1 S] [--max-tilt DEG] --theta0 DEG [...]
    pin-snake play RESULT.npz [--html OUT.html] [--png OUT.png] [--open]
    pin-snake show [MODEL] [--lock J=DEG ...] [--html OUT.html] [--png OUT.png] [--open]
    pin-snake plan {sigmoid,sinusoid,optimal,axis,concurrent} (MODEL --free J ... | --A S-2
                   --alpha DEG) --theta0 DEG ... --thetaf DEG ... --tf S [--eta E1 E2] [--json]

Angles on the command line and in reports are in degrees (fields end in ``_deg``); ``--json``
prints one JSON object on stdout and nothing else there.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from . import __version__  # noqa: F401 (re-exported for --version)
from .analysis.controllability import concurrent_singular_set, singular_free_angles
from .dynamics import modulating_report
from .errors import DataError, PinSnakeError, RangeError
from .model import DEFAULT_MODEL, EMBEDDED_MODELS, load
from .simulate import BrakeEvent, Effects, simulate
from .trajectory import RampHoldTilt

__all__ = ["main", "build_parser"]


def _parse_locks(items: list[str] | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise RangeError(f"--lock {item!r}: expected JOINT=DEG, for example joint3=30")
        try:
            deg = float(value)
        except ValueError:
            raise RangeError(f"--lock {item!r}: {value!r} is not a number of degrees") from None
        out[name] = math.radians(deg)
    return out


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _emit(obj: dict, as_json: bool, text: str) -> None:
    if as_json:
        sys.stdout.write(json.dumps(_jsonable(obj), sort_keys=False) + "\n")
    else:
        sys.stdout.write(text)


def cmd_models(args) -> int:
    rows = []
    for name in EMBEDDED_MODELS:
        arm = load(name)
        mass = sum(arm.model.inertias[j].mass for j in range(1, arm.model.njoints))
        rows.append(
            {
                "name": name,
                "links": arm.n_links,
                "tilt_joints": list(arm.tilt_joints),
                "passive_joints": list(arm.passive_joints),
                "mass_kg": mass,
                "default": name == DEFAULT_MODEL,
                "urdf": arm.source,
            }
        )
    lines = ["embedded models:\n"]
    for r in rows:
        star = " (default)" if r["default"] else ""
        lines.append(
            f"  {r['name']:<10} {r['links']} links, tilt {'+'.join(r['tilt_joints'])}, "
            f"passive {', '.join(r['passive_joints'])}, {r['mass_kg']:.2f} kg{star}\n"
        )
    _emit({"models": rows}, args.json, "".join(lines))
    return 0


def _single_link(arm, free: str, locked: dict[str, float]) -> dict:
    sub = arm.subsystem(free=[free], locked=locked)
    pend = sub.pendulum()
    rep = modulating_report(sub)
    h22 = float(sub.mass_matrix(np.zeros(sub.nq))[sub.n_tilt, sub.n_tilt])
    return {
        "joint": free,
        "A": pend.A,
        "alpha_deg": math.degrees(pend.alpha),
        "gamma_deg": math.degrees(pend.gamma),
        "H22": h22,
        "moving_mass_kg": pend.mass,
        "com_radius_m": pend.radius,
        "modulating_max": {
            "inertial_H12_over_H22": rep["max"]["inertial"],
            "centrifugal_f2_over_H22": rep["max"]["centrifugal"],
            "gravity_g2_over_H22_per_m": rep["max"]["gravity"],
            "gravity_accel_s-2": rep["max"]["gravity_accel"],
        },
        "gravity_dominant": rep["ordering_holds"],
        "singular_theta_deg": np.degrees(singular_free_angles(sub)).tolist(),
    }


def cmd_inspect(args) -> int:
    arm = load(args.model)
    locked = _parse_locks(args.lock)
    free = list(args.free) if args.free else [arm.passive_joints[0]]
    arm.subsystem(free=free, locked=locked)  # validates names and ranges once
    per = []
    for j in free:
        others = {n: locked.get(n, 0.0) for n in free if n != j}
        per.append(_single_link(arm, j, {**locked, **others}))
    out: dict = {
        "model": arm.name,
        "free": free,
        "locked_deg": {k: math.degrees(v) for k, v in locked.items()},
    }
    if len(per) == 1:
        out.update({k: v for k, v in per[0].items() if k != "joint"})
    else:
        for key in ("A", "alpha_deg", "gamma_deg", "H22", "singular_theta_deg"):
            out[key] = [p[key] for p in per]
        out["links"] = per
    if len(free) == 2:
        sub2 = arm.subsystem(free=free, locked=locked)
        dp = sub2.double_pendulum()
        out["double_pendulum"] = {
            "m2_kg": dp.m2,
            "m3_kg": dp.m3,
            "r2_m": dp.r2,
            "r3_m": dp.r3,
            "l2_m": dp.l2,
            "alpha2_deg": math.degrees(dp.alpha2),
            "alpha3_deg": math.degrees(dp.alpha3),
            "Izz2": dp.I2,
            "Izz3": dp.I3,
            "s": dp.s,
        }
        if sub2.n_tilt == 2:
            pts = concurrent_singular_set(sub2, [0.0], n=181)
            out["concurrent_singular_theta3_deg"] = np.degrees(pts[:, 1]).tolist()
    lines = [
        f"{arm.name}: free {', '.join(free)}; locked "
        + (
            ", ".join(f"{k}={math.degrees(v):g} deg" for k, v in locked.items())
            or "none (all at 0)"
        )
        + "\n"
    ]
    for p in per:
        m = p["modulating_max"]
        lines += [
            f"  {p['joint']}: A = {p['A']:.4f} s^-2, alpha = {p['alpha_deg']:.4f} deg, "
            f"H22 = {p['H22']:.6g} kg m^2, moving mass = {p['moving_mass_kg']:.4f} kg, "
            f"r = {p['com_radius_m']:.4f} m\n",
            f"    max |H12/H22| = {m['inertial_H12_over_H22']:.4g}, max |f2/H22| = "
            f"{m['centrifugal_f2_over_H22']:.4g}, max |g2/H22| = "
            f"{m['gravity_g2_over_H22_per_m']:.4g} 1/m "
            f"(gravity dominant: {p['gravity_dominant']})\n",
            f"    singular angles (g_i = 0): "
            f"{', '.join(f'{x:.4f}' for x in p['singular_theta_deg']) or 'none'} deg\n",
        ]
    if "double_pendulum" in out:
        d = out["double_pendulum"]
        lines.append(
            "  double pendulum (3.22): " + ", ".join(f"{k} = {v:.5g}" for k, v in d.items()) + "\n"
        )
        if "concurrent_singular_theta3_deg" in out:
            lines.append(
                "  concurrent singular set (3.41) at theta2 = 0: theta3 = "
                + ", ".join(f"{x:.4f}" for x in out["concurrent_singular_theta3_deg"])
                + " deg\n"
            )
    _emit(out, args.json, "".join(lines))
    return 0


def cmd_simulate(args) -> int:
    from .approximate import ModulatedPendulum

    if args.ideal and args.seed is not None:
        raise RangeError("--seed draws the plant error and noise, which --ideal switches off")
    effects = Effects.ideal() if args.ideal else Effects(seed=args.seed or 0)
    if args.viscous is not None:
        from dataclasses import replace

        effects = replace(effects, viscous=args.viscous)
    theta0 = [math.radians(x) for x in (args.theta0 or [])]
    # --gamma: the controller's axis relative to the arm (default the model's own), or the
    # open-loop profile's axis on the table (default 0: tilt_x, or the fixed axis)
    gamma = None if args.gamma is None else math.radians(args.gamma)
    model = _model_from_args(args)
    if isinstance(model, ModulatedPendulum):
        n_tilt = 1
        if not args.ideal and args.viscous is None:
            effects = Effects.ideal()
        free = ["theta"]
    else:
        free = list(model.free_joints)
        n_tilt = model.n_tilt
    ctrl = None
    if args.controller == "lyapunov":
        from .control import LyapunovController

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
            k2=args.k2,
            tf1=args.tf1,
            max_tilt=math.radians(args.max_tilt) if args.max_tilt is not None else None,
            gamma=gamma,
            filter_omega=("auto" if args.filter_omega is None else (args.filter_omega or None)),
        )
        driver = ctrl
        t_final = args.t_final if args.t_final is not None else (args.tf1 or 10.0) + 10.0
        target = [math.radians(args.thetaf)]
        if args.target:
            raise RangeError("with --controller the target is --thetaf; drop --target")
    else:
        for n in ("k", "k1", "k2", "thetaf", "tf1", "max_tilt", "filter_omega"):
            if getattr(args, n) is not None:
                raise RangeError(f"--{n.replace('_', '-')} needs --controller lyapunov")
        if args.tilt is None:
            raise RangeError("give --tilt DEG (open-loop profile) or --controller lyapunov")
        limit = 90.0 if isinstance(model, ModulatedPendulum) else math.degrees(model.tilt_limit)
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
    brake_events = []
    if args.release_after is not None:
        if isinstance(model, ModulatedPendulum):
            raise RangeError("--release-after needs an arm: the pendulum has no brake")
        if not (args.release_after >= 0 and math.isfinite(args.release_after)):
            raise RangeError(f"--release-after {args.release_after!r} s must be >= 0")
        brake_events = [
            ev
            for j in free
            for ev in (
                BrakeEvent(j, "engage", at=0.0),
                BrakeEvent(j, "release", at=args.release_after),
            )
        ]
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
    summ = res.summary()
    tol = math.radians(0.1)
    settle = {}
    for k, j in enumerate(free):
        x = res.joint(j)
        settle[j] = res.settle_time(j, target[k] if target else float(x[-1]), tol)
    out = {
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
        "events": summ["events"],
        "event_counts": summ["event_counts"],
        "final_error_deg": summ["phases"][0].get("error_deg") if summ["phases"] else None,
        "t_final_s": t_final,
        "wall_time_s": res.meta["wall_time_s"],
    }
    if ctrl is not None:
        j = free[0]
        x = res.joint(j)
        out["controller"] = {
            "law": "(5.16) sigmoid reference" if args.tf1 else "(5.1) fixed reference",
            "k": args.k,
            "k1": args.k1,
            "k2_s": args.k2,
            "thetaf_deg": args.thetaf,
            "tf1_s": args.tf1,
            "filter_omega_rad_s": ctrl.filter_omega,
            "initial_tilt_deg": math.degrees(ctrl.history()["phi_d"][0]),
            "tilt_bound": ctrl.bound_report(),
        }
        if args.tf1:
            k = int(np.searchsorted(res.t, args.tf1 - 1e-9))
            out["theta_at_tf1_deg"] = math.degrees(float(x[min(k, len(x) - 1)]))
        out["settle_time_1deg_s"] = res.settle_time(j, target[0], math.radians(1.0))
    if args.out:
        out["out"] = str(res.save(args.out))
    if args.csv:
        out["csv"] = str(res.to_csv(args.csv))
    counts: dict[str, int] = {}
    for e in res.events:
        counts[e["kind"]] = counts.get(e["kind"], 0) + 1
    lines = [
        f"{out['model']}: {t_final:g} s simulated in {out['wall_time_s']:.2f} s, "
        f"free {', '.join(free)}\n"
    ]
    for k, j in enumerate(free):
        err = f", error {out['final_error_deg'][k]:+.3f} deg" if out["final_error_deg"] else ""
        ref = "the target" if target else "its final angle"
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
    lines.append(
        "  events: " + (", ".join(f"{k} x{v}" for k, v in counts.items()) or "none") + "\n"
    )
    if ctrl is not None:
        c = out["controller"]
        lines.append(
            f"  controller {c['law']}: initial tilt {c['initial_tilt_deg']:.3f} deg, "
            f"within 1 deg after {out['settle_time_1deg_s']:.3f} s"
            + (f", {out['theta_at_tf1_deg']:.3f} deg at tf1" if args.tf1 else "")
            + (f", tilt bound active {c['tilt_bound']['active_s']:.3f} s" if args.max_tilt else "")
            + "\n"
        )
    for key in ("out", "csv"):
        if key in out:
            lines.append(f"  wrote {out[key]}\n")
    faults = [e for e in res.events if e["kind"] == "fault"]
    if faults:
        out["fault"] = faults[0]
        lines.append(
            f"  FAULT at {faults[0]['t']:.3f} s: {faults[0]['reason']}; the arm went to its safe "
            "state (brakes engaged, tilt levelled)\n"
        )
    _emit(out, args.json, "".join(lines))
    return 1 if faults else 0


def _model_from_args(args):
    """The approximate pendulum (--A, --alpha) or the subsystem MODEL --free --lock."""
    from .approximate import ModulatedPendulum

    if args.A is not None or args.alpha is not None:
        if args.model is not None:
            raise RangeError(
                "give either MODEL or --A/--alpha (the approximate pendulum), not both"
            )
        if args.A is None or args.alpha is None:
            raise RangeError("the approximate pendulum needs both --A (s^-2) and --alpha (deg)")
        return ModulatedPendulum(A=args.A, alpha=math.radians(args.alpha), inertia=args.inertia)
    if args.model is None:
        raise RangeError("give an embedded model (fixed3, hexapod4), a URDF path, or --A/--alpha")
    arm = load(args.model)
    free = list(args.free) if args.free else [arm.passive_joints[0]]
    return arm.subsystem(free=free, locked=_parse_locks(args.lock))


def cmd_plan(args) -> int:
    from .planning import plan_axis, plan_concurrent, plan_optimal, plan_sigmoid, plan_sinusoid

    model = _model_from_args(args)
    if args.kind == "concurrent":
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
            from .simulate import Effects

            res = simulate(
                model, plan, plan.duration, theta0=np.radians(args.theta0), effects=Effects.ideal()
            )
            out["replay_final_deg"] = [
                math.degrees(float(res.joint(j)[-1])) for j in model.free_joints
            ]
        text = (
            f"concurrent plan on {plan.model}: success {plan.success} ({plan.message})\n  "
            + ", ".join(
                f"{k} = {v:.4f}"
                for k, v in out.items()
                if k.startswith("phi_") and k.endswith("_deg")
            )
            + f"\n  max tilt {out['max_tilt_deg']:.4f} deg, {out['solve_ms']:.1f} ms\n"
        )
        _emit(out, args.json, text)
        return 0 if plan.success else 1
    if len(args.theta0) != 1 or len(args.thetaf) != 1:
        raise RangeError(f"plan {args.kind} moves one link: give one --theta0 and one --thetaf")
    args.theta0, args.thetaf = args.theta0[0], args.thetaf[0]
    th0, thf = math.radians(args.theta0), math.radians(args.thetaf)
    if args.kind == "axis":
        ap = plan_axis(model, th0, thf, math.radians(args.tilt))
        out = {
            "success": True,
            "gamma_deg": math.degrees(ap.gamma),
            "phi0_deg": math.degrees(ap.phi0),
            "phi_x_deg": math.degrees(ap.phi_xy[0]),
            "phi_y_deg": math.degrees(ap.phi_xy[1]),
            "max_tilt_deg": abs(math.degrees(ap.phi0)),
            "swing_time_s": ap.swing_time,
            "solve_ms": 1e3 * ap.solve_time,
        }
        if args.replay:
            from .deploy import deploy_axis
            from .simulate import Effects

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
        text = (
            f"axis plan (4.1.4): tilt {out['phi0_deg']:.4f} deg about gamma = "
            f"{out['gamma_deg']:.4f} deg (phi_x {out['phi_x_deg']:.4f}, phi_y "
            f"{out['phi_y_deg']:.4f} deg), swing {ap.swing_time:.3f} s\n"
        )
        if "replay_error_deg" in out:
            text += f"  replayed on the nominal arm: error {out['replay_error_deg']:+.4f} deg\n"
        _emit(out, args.json, text)
        return 0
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
        from .model import Subsystem
        from .simulate import Effects

        if isinstance(model, Subsystem):
            res = simulate(model, plan, plan.duration, theta0=th0, effects=Effects.ideal())
            j = model.free_joints[0]
            out["replay_final_deg"] = math.degrees(float(res.joint(j)[-1]))
            out["replay_error_deg"] = out["replay_final_deg"] - args.thetaf
    lines = [
        f"{args.kind} plan on {plan.model}: {args.theta0:g} -> {args.thetaf:g} deg\n",
        f"  success: {plan.success} ({plan.message})\n",
        f"  max tilt {out['max_tilt_deg']:.4f} deg, solved in {out['solve_ms']:.2f} ms "
        f"({plan.iterations} solver iterations)\n",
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
    _emit(out, args.json, "".join(lines))
    return 0 if plan.success else 1


def _wingbox(args):
    from .visualize import WingBox

    return WingBox(
        rib_spacing=args.rib_spacing, spar_spacing=args.spar_spacing, height=args.box_height
    )


def _probe_folder(folder: Path, flag: str, named: Path) -> None:
    """Make ``folder`` and write a scratch file in it, or a one-line DataError naming the
    option and the path (checked before any work)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".pin-snake-write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise DataError(f"{flag} {named}: cannot write there ({exc.strerror or exc})") from exc


def _check_writable(path: Path, flag: str) -> None:
    """A one-line DataError if the file ``path`` cannot be written."""
    if path.is_dir():
        raise DataError(f"{flag} {path} is a folder; give a file name")
    _probe_folder(path.parent if str(path.parent) else Path("."), flag, path)


def _check_out_dir(path: Path, flag: str = "--out") -> None:
    """A one-line DataError if the folder ``path`` cannot be written."""
    if path.exists() and not path.is_dir():
        raise DataError(f"{flag} {path} exists and is not a folder")
    _probe_folder(path, flag, path)


def _visual_outputs(args, arm, result, q, default_html: str) -> dict:
    import tempfile

    from .visualize import (
        configuration_at,
        export_html,
        find_browser,
        live,
        screenshot,
        snapshot_matplotlib,
    )

    out: dict = {"model": arm.name}
    box = _wingbox(args)
    if not (0 < args.fps <= 240):
        raise RangeError(f"--fps {args.fps:g} must be in (0, 240] frames per second")
    for flag in ("html", "png"):
        target = getattr(args, flag)
        if target is not None:
            _check_writable(Path(target), f"--{flag}")
    scratch = None
    if args.html:
        html = args.html
    elif args.png:  # the snapshot's page is a scratch file: nothing is written unasked
        scratch = tempfile.TemporaryDirectory()
        html = str(Path(scratch.name) / "scene.html")
    elif args.open:
        html = None
    else:
        html = default_html
        if Path(html).exists():
            raise DataError(f"{html} exists; name the page with --html OUT.html to replace it")
    if html:
        rep = export_html(html, arm, result, q, wingbox=box, fps=args.fps)
        if scratch is None:
            out.update(rep)
    if args.png:
        if html and find_browser():
            at = args.at if args.at is not None else (float(result.t[-1]) if result else 0.5)
            out["png"] = str(screenshot(html, args.png, at_s=at))
            out["png_renderer"] = "chromium"
        else:
            qq = q if result is None else configuration_at(arm, result, len(result.t) - 1)
            out["png"] = str(snapshot_matplotlib(args.png, arm, qq, box))
            out["png_renderer"] = "matplotlib"
    if scratch is not None:
        scratch.cleanup()
    if args.open:
        vis, rep = live(arm, result, q, wingbox=box, fps=args.fps)
        out["url"] = rep["url"]
        print(f"meshcat: {rep['url']} (Ctrl-C to stop)", file=sys.stderr)
        if not args.json:
            import time

            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
    return out


def _emit_visual(out: dict, as_json: bool) -> None:
    lines = [f"{out['model']}:"]
    if "html" in out:
        lines.append(
            f" wrote {out['html']} ({out['bytes'] / 1e6:.1f} MB, plays offline"
            + (f", {out['frames']} frames" if "frames" in out else "")
            + ")"
        )
    if "png" in out:
        lines.append(f" snapshot {out['png']} ({out['png_renderer']})")
    if out.get("legs_out_of_stroke_s"):
        t = out["legs_out_of_stroke_s"]
        lines.append(
            f" hexapod legs out of their +-{1e3 * out['stroke_m']:.0f} mm stroke in "
            f"{len(t)} frames ({t[0]:.2f}-{t[-1]:.2f} s)"
        )
    _emit(out, as_json, "\n".join(lines) + "\n")


def cmd_play(args) -> int:
    from .simulate import SimulationResult

    res = SimulationResult.load(args.result)
    name = args.model or res.meta.get("model", "")
    if name not in EMBEDDED_MODELS and not str(name).endswith(".urdf"):
        raise RangeError(
            f"the result was made on {name!r}, which is no arm model to draw "
            "(give --model NAME|URDF for a result made on a URDF)"
        )
    arm = load(name)
    out = _visual_outputs(args, arm, res, None, str(Path(args.result).with_suffix(".html")))
    _emit_visual(out, args.json)
    return 0


def cmd_show(args) -> int:
    arm = load(args.model)
    q = arm.configuration(_parse_locks(args.lock))
    out = _visual_outputs(args, arm, None, q, f"{arm.name}.html")
    _emit_visual(out, args.json)
    return 0


def cmd_demo(args) -> int:
    import time

    from .demo import run_demo
    from .visualize import export_html

    t0 = time.perf_counter()

    def say(msg):
        print(msg, file=sys.stderr, flush=True)

    _check_out_dir(Path(args.out))  # before the run, not after it
    if not (0 < args.fps <= 240):
        raise RangeError(f"--fps {args.fps:g} must be in (0, 240] frames per second")
    load(args.model)  # a bad model fails now, not after the run
    res = run_demo(args.model, quick=args.quick, progress=say)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    say("writing the result, the playback and the plots ...")
    npz = res.result.save(out_dir / "demo.npz")
    arm = load(args.model)
    html = export_html(
        out_dir / "playback.html",
        arm,
        res.result,
        fps=args.fps,
        title="pin_snake demo: hexapod4 in the wing-box",
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = res.result
    fig, ax = plt.subplots(figsize=(9, 4))
    for j in r.passive_joints:
        ax.plot(r.t, np.degrees(r.joint(j)), label=j)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.legend()
    ax.set_title("demo: passive joints")
    fig.tight_layout()
    fig.savefig(out_dir / "joints.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    for k, j in enumerate(r.tilt_joints):
        ax.plot(r.t, np.degrees(r.q[:, k]), label=j)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tilt [deg]")
    ax.legend()
    ax.set_title("demo: table tilt")
    fig.tight_layout()
    fig.savefig(out_dir / "tilt.png", dpi=110)
    plt.close(fig)
    rows = [
        {
            "phase": p.name,
            "links": p.joints,
            "target_deg": p.target_deg,
            "reached_deg": p.reached_deg,
            "error_deg": p.error_deg,
            "max_tilt_deg": p.max_tilt_deg,
            "duration_s": p.duration_s,
            "brake_events": p.brake_events,
        }
        for p in res.phases
    ]
    summary = {
        "phases": len(rows),
        "simulated_s": float(r.t[-1]),
        "wall_s": time.perf_counter() - t0,
        "max_tilt_deg": max(p.max_tilt_deg for p in res.phases),
        # folded again: every passive joint's final angle (target 0)
        "final_fold_error_deg": [math.degrees(float(r.joint(j)[-1])) for j in r.passive_joints],
    }
    out = {
        "model": args.model,
        "table": rows,
        "summary": summary,
        "fasteners": res.fasteners,
        "files": {
            "result": str(npz),
            "playback": html["html"],
            "joints_png": str(out_dir / "joints.png"),
            "tilt_png": str(out_dir / "tilt.png"),
        },
    }
    lines = [
        f"{'phase':<25} {'links':<15} {'target':>14} {'reached':>16} {'error':>14} "
        f"{'max tilt':>8} {'time':>6} {'brakes':>6}"
    ]
    for row in rows:

        def f(v, w=1):
            return "/".join(f"{x:.{w}f}" for x in v)

        lines.append(
            f"{row['phase']:<25} {','.join(row['links']):<15} {f(row['target_deg']):>14} "
            f"{f(row['reached_deg'], 2):>16} {f(row['error_deg'], 2):>14} "
            f"{row['max_tilt_deg']:>8.2f} {row['duration_s']:>6.1f} {row['brake_events']:>6d}"
        )
    lines.append(
        f"summary: {summary['phases']} phases, {summary['simulated_s']:.1f} s simulated in "
        f"{summary['wall_s']:.1f} s, max tilt {summary['max_tilt_deg']:.2f} deg, folded again "
        f"within {max(abs(x) for x in summary['final_fold_error_deg']):.2f} deg; wrote "
        f"{out_dir}/ (demo.npz, playback.html, joints.png, tilt.png)"
    )
    _emit(out, args.json, "\n".join(lines) + "\n")
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import run_reproduce

    analysis = (
        Path(args.analysis) if args.analysis else Path(__file__).resolve().parents[1] / ("analysis")
    )
    _check_out_dir(Path(args.out))
    if args.readme is not None:
        _check_writable(Path(args.readme), "--readme")
    print(f"running the analysis scripts from {analysis} ...", file=sys.stderr, flush=True)
    rep = run_reproduce(
        analysis,
        args.out,
        quick=args.quick,
        progress=lambda s: print(s, file=sys.stderr, flush=True),
    )
    if args.readme:
        from .reproduce import update_readme

        update_readme(args.readme, rep)
    out = {
        "report_md": str(Path(args.out) / "report.md"),
        "report_json": str(Path(args.out) / "report.json"),
        "figures": sorted(rep["figures"]),
        "comparisons": len(rep["comparisons"]),
        "total_seconds": rep["total_seconds"],
        "finite": rep["finite"],
    }
    _emit(
        out,
        args.json,
        f"wrote {out['report_md']} and {out['report_json']}: {len(out['figures'])} figures, "
        f"{out['comparisons']} numbers beside the thesis's, in {out['total_seconds']:.0f} s\n",
    )
    return 0


def _add_visual_args(p) -> None:
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained HTML file")
    p.add_argument("--png", metavar="OUT.png", help="write a PNG snapshot")
    p.add_argument("--at", type=float, metavar="S", help="snapshot time (default: the end)")
    p.add_argument("--open", action="store_true", help="show it live on a meshcat server")
    p.add_argument("--fps", type=float, default=25.0, help="animation frames per second")
    p.add_argument("--rib-spacing", type=float, default=1.2, metavar="M")
    p.add_argument("--spar-spacing", type=float, default=1.5, metavar="M")
    p.add_argument("--box-height", type=float, default=0.5, metavar="M")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pin-snake",
        description="Gravity-assisted underactuated snake arm: models, dynamics, analysis.",
    )
    parser.add_argument("--version", action="version", version=f"pin-snake {__version__}")
    sp = parser.add_subparsers(dest="command", required=True)
    p = sp.add_parser("models", help="list the embedded models")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_models)
    p = sp.add_parser(
        "inspect", help="pendulum parameters, modulating coefficients, singular angles"
    )
    p.add_argument("model", help=f"embedded model ({', '.join(EMBEDDED_MODELS)}) or URDF path")
    p.add_argument("--free", nargs="+", metavar="J", help="joints to release (default joint2)")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="lock angles of braked joints")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_inspect)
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
    p.add_argument("--servo", choices=("digital", "ideal"), default="digital")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="control period")
    p.add_argument("--lam", type=float, default=100.0, help="servo gain lambda [1/s]")
    p.add_argument("--A", type=float, help="approximate pendulum: A [s^-2]")
    p.add_argument("--alpha", type=float, help="approximate pendulum: alpha [deg]")
    p.add_argument("--inertia", type=float, help="approximate pendulum: inertia [kg m^2]")
    p.add_argument("--out", metavar="FILE.npz", help="save the result")
    p.add_argument("--csv", metavar="FILE.csv", help="export the result as CSV")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_simulate)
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
    p = sp.add_parser(
        "demo",
        help="the main job: deploy hexapod4 in the wing-box, closed loop, then fold it again",
    )
    p.add_argument("model", nargs="?", default=DEFAULT_MODEL, help="a hexapod model")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--quick", action="store_true", help="a shorter run (three phases)")
    p.add_argument("--fps", type=float, default=10.0, help="playback frames per second")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_demo)
    p = sp.add_parser(
        "reproduce",
        help="run analysis/ and write report.md, report.json: the thesis's numbers beside ours",
    )
    p.add_argument("--out", default="out/reproduce", help="output folder")
    p.add_argument("--quick", action="store_true", help="the scripts' short modes")
    p.add_argument("--analysis", help="the analysis/ folder (default: the checkout's)")
    p.add_argument("--readme", metavar="README.md", help="also update its reproduce table")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_reproduce)
    p = sp.add_parser(
        "play",
        help="3D playback of a simulation result in the wing-box (HTML that plays offline)",
    )
    p.add_argument("result", help="a result file written by `pin-snake simulate --out F.npz`")
    p.add_argument("--model", help="the arm (default: the one named in the result)")
    _add_visual_args(p)
    p.set_defaults(func=cmd_play)
    p = sp.add_parser(
        "generate",
        help="a nested-channel arm's URDF from its parameter file (see urdf/hexapod4.json)",
    )
    p.add_argument("--spec", required=True, type=Path, metavar="SPEC.json", help="parameters")
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder")
    p.add_argument("--force", action="store_true", help="replace existing files in --out")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_generate)
    p = sp.add_parser("show", help="a model at rest in the wing-box (HTML, PNG or live)")
    p.add_argument("model", nargs="?", default=DEFAULT_MODEL, help="embedded model or URDF")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="joint angles to show")
    _add_visual_args(p)
    p.set_defaults(func=cmd_show)
    return parser


def cmd_generate(args) -> int:
    """Validate the spec, check it loads, then write <name>.json and <name>.urdf to --out."""
    import tempfile

    from .errors import GeometryError
    from .generator import ArmSpec, build_urdf, deployed_reach, porthole_margin, write_model

    try:
        text = args.spec.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise GeometryError(f"cannot read the spec {args.spec}: {exc}") from exc
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GeometryError(f"the spec {args.spec} is not JSON: {exc}") from exc
    try:
        spec = ArmSpec.from_dict(raw)
    except PinSnakeError as exc:
        raise GeometryError(f"the spec {args.spec}: {exc}") from exc
    except KeyError as exc:
        raise GeometryError(f"the spec {args.spec} lacks the field {exc}") from exc
    except (TypeError, ValueError, AttributeError) as exc:
        raise GeometryError(f"the spec {args.spec} is not an arm's parameter file: {exc}") from exc
    with tempfile.TemporaryDirectory() as tmp:  # it must load before anything is written
        probe = Path(tmp) / f"{spec.name}.urdf"
        probe.write_text(build_urdf(spec))
        load(probe)
    out = args.out
    if out.exists() and not out.is_dir():
        raise GeometryError(f"--out {out} exists and is not a folder")
    targets = [out / f"{spec.name}.json", out / f"{spec.name}.urdf"]
    present = [str(t) for t in targets if t.exists()]
    if present and not args.force:
        raise GeometryError(f"{', '.join(present)} exist; --force replaces them")
    try:
        written = write_model(spec, out)
    except OSError as exc:
        raise GeometryError(f"cannot write to --out {out}: {exc}") from exc
    result = {
        "name": spec.name,
        "porthole_fit": porthole_margin(spec),
        "reach_m": deployed_reach(spec),
        "written": [str(p) for p in written],
    }
    _emit(
        result,
        args.json,
        f"{spec.name}: porthole fit {result['porthole_fit']:.3f} (<= 1 passes), reach "
        f"{result['reach_m']:.3f} m\n" + "".join(f"wrote {p}\n" for p in written),
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except PinSnakeError as exc:
        print(f"pin-snake {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
