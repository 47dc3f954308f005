"""``pin-snake models``."""

from __future__ import annotations

from ..model import DEFAULT_MODEL, EMBEDDED_MODELS, load
from .common import finish


def add_parser(sp) -> None:
    """Add the ``models`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser("models", help="list the embedded models")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_models)


def run(args) -> dict:
    """``{"models": [...]}``: each embedded model's links, joints, mass [kg] and URDF."""
    rows = []
    for name in EMBEDDED_MODELS:
        arm = load(name)
        rows.append(
            {
                "name": name,
                "links": arm.n_links,
                "tilt_joints": list(arm.tilt_joints),
                "passive_joints": list(arm.passive_joints),
                "mass_kg": arm.mass,
                "default": name == DEFAULT_MODEL,
                "urdf": arm.source,
            }
        )
    return {"models": rows}


def render(out: dict) -> str:
    """One line per model."""
    lines = ["embedded models:\n"]
    for r in out["models"]:
        star = " (default)" if r["default"] else ""
        lines.append(
            f"  {r['name']:<10} {r['links']} links, tilt {'+'.join(r['tilt_joints'])}, "
            f"passive {', '.join(r['passive_joints'])}, {r['mass_kg']:.2f} kg{star}\n"
        )
    return "".join(lines)


def cmd_models(args) -> int:
    """``pin-snake models``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
