"""``pin-snake export``: an arm (or a braked subsystem of it) as MuJoCo MJCF."""

from __future__ import annotations

from pathlib import Path

from ..errors import DataError
from ..mjcf import to_mjcf
from ..model import EMBEDDED_MODELS, load
from .common import check_writable, finish, parse_locks


def add_parser(sp) -> None:
    """Add the ``export`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser("export", help="write an arm as a MuJoCo model (MJCF)")
    p.add_argument("model", help=f"embedded model ({', '.join(EMBEDDED_MODELS)}) or URDF path")
    p.add_argument("--mjcf", required=True, type=Path, metavar="OUT.xml", help="MJCF file")
    p.add_argument("--force", action="store_true", help="replace OUT.xml if it exists")
    p.add_argument(
        "--free",
        nargs="+",
        metavar="J",
        help="export the subsystem with these joints released (the rest welded; default: "
        "the whole arm, every joint moving)",
    )
    p.add_argument("--lock", nargs="+", metavar="J=DEG", help="lock angles of welded joints")
    p.add_argument("--timestep", type=float, default=1e-3, metavar="S", help="MuJoCo timestep")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_export)


def run(args) -> dict:
    """Check the output path, build the MJCF, write it.

    Returns:
        ``model``, ``mjcf`` (the file), ``bytes``, the MJCF's ``joints`` and the ``welded``
        (locked) ones.
    """
    out: Path = args.mjcf
    if out.is_dir():
        raise DataError(f"--mjcf {out} is a folder; give a file name")
    if out.exists() and not args.force:
        raise DataError(f"--mjcf {out} exists; --force replaces it")
    blocker = next((p for p in out.parents if p.exists() and not p.is_dir()), None)
    if blocker is not None:
        raise DataError(f"--mjcf {out}: cannot write there ({blocker} is a file, not a folder)")
    arm = load(args.model)
    if args.free is None and args.lock:
        raise DataError("--lock needs --free: the whole arm has no welded joints")
    model = (
        arm.subsystem(free=list(args.free), locked=parse_locks(args.lock))
        if args.free is not None
        else arm
    )
    text = to_mjcf(model, timestep=args.timestep)
    # the folder is made (as every output option makes it) only once the MJCF is built
    check_writable(out, "--mjcf")
    try:
        out.write_text(text)
    except OSError as exc:
        raise DataError(f"--mjcf {out}: cannot write ({exc.strerror or exc})") from exc
    joints = list(model.model.names[1:])
    return {
        "model": arm.name,
        "mjcf": str(out),
        "bytes": len(text.encode()),
        "joints": joints,
        "welded": sorted(getattr(model, "locked", {})),
    }


def render(rep: dict) -> str:
    """One line: the file written, its size, the joints and the welded ones."""
    welded = f"; welded {', '.join(rep['welded'])}" if rep["welded"] else ""
    return (
        f"{rep['model']}: wrote {rep['mjcf']} ({rep['bytes']} bytes; joints "
        f"{', '.join(rep['joints'])}{welded})\n"
    )


def cmd_export(args) -> int:
    """``pin-snake export``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
