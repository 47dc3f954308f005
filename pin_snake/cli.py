"""The ``pin-snake`` console script.

    pin-snake models [--json]
    pin-snake inspect MODEL [--free J ...] [--lock J=DEG ...] [--json]

Angles on the command line and in reports are in degrees (fields end in ``_deg``); ``--json``
prints one JSON object on stdout and nothing else there.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from . import __version__  # noqa: F401 (re-exported for --version)
from .analysis.controllability import concurrent_singular_set, singular_free_angles
from .dynamics import modulating_report
from .errors import PinSnakeError, RangeError
from .model import DEFAULT_MODEL, EMBEDDED_MODELS, load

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
        for key in ("A", "alpha_deg", "H22", "singular_theta_deg"):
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
    return parser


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
