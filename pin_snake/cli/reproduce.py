"""``pin-snake reproduce``."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import DataError
from .common import check_out_dir, check_writable, finish


def add_parser(sp) -> None:
    """Add the ``reproduce`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "reproduce",
        help="run pin_snake/studies/ and write report.md, report.json: the thesis's numbers "
        "beside ours",
    )
    p.add_argument("--out", default="out/reproduce", help="output folder")
    p.add_argument("--quick", action="store_true", help="the scripts' short modes")
    p.add_argument(
        "--studies",
        "--analysis",
        dest="studies",
        help="a folder of study scripts (default: the package's pin_snake/studies)",
    )
    p.add_argument("--readme", metavar="README.md", help="also update its reproduce table")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_reproduce)


def _check_readme(readme: Path) -> None:
    """A one-line DataError unless ``readme`` can be read, written and has the markers."""
    from ..reproduce import BEGIN, END

    check_writable(readme, "--readme")
    try:
        text = readme.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"--readme {readme}: cannot read it ({exc})") from exc
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        raise DataError(
            f"--readme {readme} has no reproduce-table markers ({BEGIN} ... -->, then {END})"
        )


def run(args) -> dict:
    """Run the studies, write the report (and the README's table with ``--readme``).

    Returns:
        The paths of ``report.md`` and ``report.json``, the figure ids, the number of
        comparisons, ``total_seconds`` and ``finite`` (no inf in any number).
    """
    from ..reproduce import run_reproduce, studies_dir

    analysis = Path(args.studies) if args.studies else studies_dir()
    if args.readme is not None:
        _check_readme(Path(args.readme))
    check_out_dir(Path(args.out))  # after the README: a refused command makes no folder
    print(f"running the study scripts from {analysis} ...", file=sys.stderr, flush=True)
    rep = run_reproduce(
        analysis,
        args.out,
        quick=args.quick,
        progress=lambda s: print(s, file=sys.stderr, flush=True),
    )
    if args.readme:
        from ..reproduce import update_readme

        update_readme(args.readme, rep)
    return {
        "report_md": str(Path(args.out) / "report.md"),
        "report_json": str(Path(args.out) / "report.json"),
        "figures": sorted(rep.figures),
        "comparisons": len(rep.comparisons),
        "total_seconds": rep.total_seconds,
        "finite": rep.finite,
    }


def render(out: dict) -> str:
    """One line: what was written."""
    return (
        f"wrote {out['report_md']} and {out['report_json']}: {len(out['figures'])} figures, "
        f"{out['comparisons']} numbers beside the thesis's, in {out['total_seconds']:.0f} s\n"
    )


def cmd_reproduce(args) -> int:
    """``pin-snake reproduce``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
