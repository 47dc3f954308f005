"""``pin-snake show``."""

from __future__ import annotations

from ..model import DEFAULT_MODEL, load
from .common import (
    add_clearance_args,
    add_visual_args,
    finish,
    parse_locks,
    render_visual,
    visual_outputs,
)


def add_parser(sp) -> None:
    """Add the ``show`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser("show", help="a model at rest in the wing-box (HTML, PNG or live)")
    p.add_argument("model", nargs="?", default=DEFAULT_MODEL, help="embedded model or URDF")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="joint angles to show")
    add_visual_args(p)
    add_clearance_args(p)
    p.set_defaults(func=cmd_show)


def run(args) -> dict:
    """The model at rest drawn as ``--html`` / ``--png`` / ``--open``; what was written."""
    arm = load(args.model)
    q = arm.configuration(parse_locks(args.lock))
    return visual_outputs(args, arm, None, q, f"{arm.name}.html")


render = render_visual


def cmd_show(args) -> int:
    """``pin-snake show``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
