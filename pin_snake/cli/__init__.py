"""The ``pin-snake`` console script.

    pin-snake demo [--quick] [--out DIR] [--json]         (the main job)
    pin-snake reproduce [--quick] [--out DIR] [--json]    (studies/ -> report.md, .json)
    pin-snake export ARM --mjcf OUT.xml [--free J ...] [--lock J=DEG ...]   (MuJoCo model)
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
    pin-snake design [MODEL_OR_SPEC] --payload KG [--margin M] [--propose] [--out DIR] [--json]
    pin-snake task [--bay SPEC] [--model M] [--out DIR] [--fasteners N|all] [--dwell S] [--json]
    pin-snake sweep {robustness,convergence,roa} [--runs N] [--scheduler local|serial|ADDRESS]
                    [--workers N] [--store DIR] [--seed S] [--out DIR] [--json]   (on Dask)

Angles on the command line and in reports are in degrees (fields end in ``_deg``); ``--json``
prints one JSON object on stdout and nothing else there.
"""

from __future__ import annotations

import argparse
import sys

from .. import __version__
from ..errors import PinSnakeError
from . import (
    demo,
    design,
    export,
    generate,
    inspect,
    models,
    plan,
    play,
    reproduce,
    show,
    simulate,
    sweep,
    task,
)

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    """The ``pin-snake`` parser: one subcommand per module of this package."""
    parser = argparse.ArgumentParser(
        prog="pin-snake",
        description="Gravity-assisted underactuated snake arm: models, dynamics, analysis.",
    )
    parser.add_argument("--version", action="version", version=f"pin-snake {__version__}")
    sp = parser.add_subparsers(dest="command", required=True)
    for mod in (
        models,
        inspect,
        simulate,
        plan,
        demo,
        reproduce,
        play,
        generate,
        show,
        export,
        sweep,
        design,
        task,
    ):
        mod.add_parser(sp)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``pin-snake``.

    Args:
        argv: the arguments after the program name (default ``sys.argv[1:]``).

    Returns:
        The exit code: the subcommand's, or 2 after a one-line error for bad input.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except PinSnakeError as exc:
        print(f"pin-snake {args.command}: error: {exc}", file=sys.stderr)
        return 2
