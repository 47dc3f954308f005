"""``pin-snake show``."""

from __future__ import annotations

from ..model import DEFAULT_MODEL, load
from .common import (
    _add_visual_args,
    _emit_visual,
    _parse_locks,
    _visual_outputs,
)


def add_parser(sp) -> None:
    """Add the ``show`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser("show", help="a model at rest in the wing-box (HTML, PNG or live)")
    p.add_argument("model", nargs="?", default=DEFAULT_MODEL, help="embedded model or URDF")
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="joint angles to show")
    _add_visual_args(p)
    p.set_defaults(func=cmd_show)


def cmd_show(args) -> int:
    arm = load(args.model)
    q = arm.configuration(_parse_locks(args.lock))
    out = _visual_outputs(args, arm, None, q, f"{arm.name}.html")
    _emit_visual(out, args.json)
    return 0
