"""``pin-snake inspect``."""

from __future__ import annotations

import math

import numpy as np

from ..analysis.controllability import concurrent_singular_set, singular_free_angles
from ..model import EMBEDDED_MODELS, load
from ..reports import double_pendulum_summary, link_summary
from .common import finish, parse_locks


def add_parser(sp) -> None:
    """Add the ``inspect`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "inspect", help="pendulum parameters, modulating coefficients, singular angles"
    )
    p.add_argument("model", help=f"embedded model ({', '.join(EMBEDDED_MODELS)}) or URDF path")
    p.add_argument("--free", nargs="+", metavar="J", help="joints to release (default joint2)")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="lock angles of braked joints")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_inspect)


def _link(arm, joint: str, locked: dict[str, float]) -> dict:
    sub = arm.subsystem(free=[joint], locked=locked)
    return {
        "joint": joint,
        **link_summary(sub),
        "singular_theta_deg": np.degrees(singular_free_angles(sub)).tolist(),
    }


def run(args) -> dict:
    """The ``inspect`` report: each free link's pendulum, coefficients and singular angles.

    With two free links it adds the double pendulum (3.22) and the concurrent singular set
    (3.41).  Angles are in degrees in ``_deg`` fields.
    """
    arm = load(args.model)
    locked = parse_locks(args.lock)
    free = list(args.free) if args.free else [arm.passive_joints[0]]
    arm.subsystem(free=free, locked=locked)  # validates names and ranges once
    per = []
    for j in free:
        others = {n: locked.get(n, 0.0) for n in free if n != j}
        per.append(_link(arm, j, {**locked, **others}))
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
        out["double_pendulum"] = double_pendulum_summary(sub2.double_pendulum())
        if sub2.n_tilt == 2:
            pts = concurrent_singular_set(sub2, [0.0], n=181)
            out["concurrent_singular_theta3_deg"] = np.degrees(pts[:, 1]).tolist()
    out["_per"] = per
    return out


def render(out: dict) -> str:
    """The text of :func:`run`'s result."""
    locked = out["locked_deg"]
    lines = [
        f"{out['model']}: free {', '.join(out['free'])}; locked "
        + (", ".join(f"{k}={v:g} deg" for k, v in locked.items()) or "none (all at 0)")
        + "\n"
    ]
    for p in out["_per"]:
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
    return "".join(lines)


def cmd_inspect(args) -> int:
    """``pin-snake inspect``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
