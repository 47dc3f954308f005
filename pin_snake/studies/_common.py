"""What the study scripts share: their command line, their output folder and their figures.

Imported as ``pin_snake.studies._common`` (absolutely), so a script loaded by path, as
:func:`pin_snake.reproduce.run_reproduce` loads them, finds it too.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: Where the studies write their figures unless ``--out`` says otherwise.
OUT_DEFAULT = Path("out/analysis")


def parser(
    description: str | None, quick_help: str, out_default: Path = OUT_DEFAULT
) -> argparse.ArgumentParser:
    """Build a study's parser: ``--quick`` (a short run) and ``--out`` (the output folder).

    Args:
        description: the script's module docstring, shown as written by ``--help``.
        quick_help: the help text of ``--quick`` (what the short run leaves out).
        out_default: the default of ``--out``.

    Returns:
        The parser; a script with more flags adds them before parsing.
    """
    p = argparse.ArgumentParser(
        description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--quick", action="store_true", help=quick_help)
    p.add_argument("--out", type=Path, default=out_default, help="output folder")
    return p


def parse(
    argv: list[str] | None,
    description: str | None,
    quick_help: str,
    out_default: Path = OUT_DEFAULT,
) -> argparse.Namespace:
    """Parse a study's ``--quick`` and ``--out`` (see :func:`parser`).

    Args:
        argv: the command-line arguments (None: ``sys.argv[1:]``).
        description: the script's module docstring.
        quick_help: the help text of ``--quick``.
        out_default: the default of ``--out``.

    Returns:
        The namespace, with ``quick`` (bool) and ``out`` (Path).
    """
    return parser(description, quick_help, out_default).parse_args(argv)


def out_dir(args: argparse.Namespace) -> Path:
    """Make the output folder ``args.out`` (and its parents) if missing.

    Args:
        args: the parsed arguments, with ``out`` a Path.

    Returns:
        ``args.out``.
    """
    args.out.mkdir(parents=True, exist_ok=True)
    return args.out


class _Figures:
    """``subplots`` and ``close`` as the studies use them, on matplotlib Figure objects.

    No pyplot and no ``matplotlib.use()``, so a study run inside a user's session
    (``run_reproduce``) leaves their backend alone.
    """

    @staticmethod
    def subplots(nrows: int = 1, ncols: int = 1, *, figsize=None, **kw):
        """A new figure and its axes, as ``pyplot.subplots`` returns them."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, **kw)

    @staticmethod
    def close(fig) -> None:
        """Nothing to release: no pyplot holds the figure."""


def figures() -> type[_Figures]:
    """The studies' figure factory (``subplots``, ``close``), with no backend switch.

    Returns:
        An object with ``subplots`` and ``close`` as ``matplotlib.pyplot`` has them.
    """
    return _Figures
