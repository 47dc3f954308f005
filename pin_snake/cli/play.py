"""``pin-snake play``."""

from __future__ import annotations

from pathlib import Path

from ..errors import RangeError
from ..model import EMBEDDED_MODELS, load
from .common import add_clearance_args, add_visual_args, finish, render_visual, visual_outputs


def add_parser(sp) -> None:
    """Add the ``play`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "play",
        help="3D playback of a simulation result in the wing-box (HTML that plays offline)",
    )
    p.add_argument("result", help="a result file written by `pin-snake simulate --out F.npz`")
    p.add_argument("--model", help="the arm (default: the one named in the result)")
    add_visual_args(p)
    add_clearance_args(p)
    p.set_defaults(func=cmd_play)


def run(args) -> dict:
    """The saved result played in the wing-box (``--html`` / ``--png`` / ``--open``)."""
    from ..sim import SimulationResult

    res = SimulationResult.load(args.result)
    name = args.model or res.meta.get("model", "")
    if name not in EMBEDDED_MODELS and not str(name).endswith(".urdf"):
        raise RangeError(
            f"the result was made on {name!r}, which is no arm model to draw "
            "(give --model NAME|URDF for a result made on a URDF)"
        )
    arm = load(name)
    if tuple(res.names) != tuple(arm.joint_names):
        raise RangeError(
            f"the result's joints {list(res.names)} are not those of {arm.name} "
            f"{list(arm.joint_names)}: give the model it was made on with --model"
        )
    return visual_outputs(args, arm, res, None, str(Path(args.result).with_suffix(".html")))


render = render_visual


def cmd_play(args) -> int:
    """``pin-snake play``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
