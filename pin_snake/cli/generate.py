"""``pin-snake generate``."""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import PinSnakeError
from ..model import load
from .common import finish


def add_parser(sp) -> None:
    """Add the ``generate`` subcommand to the subparsers ``sp``."""
    p = sp.add_parser(
        "generate",
        help="a nested-channel arm's URDF from its parameter file "
        "(see pin_snake/models/data/hexapod4.json)",
    )
    p.add_argument("--spec", required=True, type=Path, metavar="SPEC.json", help="parameters")
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder")
    p.add_argument("--force", action="store_true", help="replace existing files in --out")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_generate)


def _read_spec(path: Path):
    """The :class:`~pin_snake.models.ArmSpec` in the JSON file ``path``.

    Raises a one-line GeometryError naming the file if it cannot be read or is not a spec.
    """
    from ..errors import GeometryError
    from ..models import ArmSpec

    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise GeometryError(f"cannot read the spec {path}: {exc}") from exc
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GeometryError(f"the spec {path} is not JSON: {exc}") from exc
    try:
        spec = ArmSpec.from_dict(raw)
    except PinSnakeError as exc:
        raise GeometryError(f"the spec {path}: {exc}") from exc
    except KeyError as exc:
        raise GeometryError(f"the spec {path} lacks the field {exc}") from exc
    except (TypeError, ValueError, AttributeError) as exc:
        raise GeometryError(f"the spec {path} is not an arm's parameter file: {exc}") from exc
    return spec


def run(args) -> dict:
    """Validate the spec, check it loads, then write <name>.json and <name>.urdf to --out.

    Returns:
        ``name``, ``porthole_fit`` (<= 1 passes), ``reach_m`` and the ``written`` paths.
    """
    import tempfile

    from ..errors import GeometryError
    from ..models import build_urdf, deployed_reach, porthole_margin, write_model

    spec = _read_spec(args.spec)
    with tempfile.TemporaryDirectory() as tmp:  # it must load before anything is written
        probe = Path(tmp) / f"{spec.name}.urdf"
        probe.write_text(build_urdf(spec))
        load(probe)
    out = args.out
    if out.exists() and not out.is_dir():
        raise GeometryError(f"--out {out} exists and is not a folder")
    targets = [out / f"{spec.name}.json", out / f"{spec.name}.urdf"]
    present = [str(t) for t in targets if t.exists()]
    if present and not args.force:
        raise GeometryError(f"{', '.join(present)} exist; --force replaces them")
    try:
        written = write_model(spec, out)
    except OSError as exc:
        raise GeometryError(f"cannot write to --out {out}: {exc}") from exc
    return {
        "name": spec.name,
        "porthole_fit": porthole_margin(spec),
        "reach_m": deployed_reach(spec),
        "written": [str(p) for p in written],
    }


def render(out: dict) -> str:
    """The fit, the reach and the files written."""
    return (
        f"{out['name']}: porthole fit {out['porthole_fit']:.3f} (<= 1 passes), reach "
        f"{out['reach_m']:.3f} m\n" + "".join(f"wrote {p}\n" for p in out["written"])
    )


def cmd_generate(args) -> int:
    """``pin-snake generate``: :func:`run`, printed as JSON or :func:`render`."""
    return finish(run(args), args, render)
