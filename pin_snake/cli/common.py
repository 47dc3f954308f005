"""Helpers shared by the subcommands: argument parsing, JSON output, output-path checks.

Every subcommand module has ``add_parser(sp)``, ``run(args) -> dict`` (calls the library and
builds the JSON-able result) and ``render(result) -> str`` (the text), and its
``cmd_<name>`` is :func:`finish`: the result printed as JSON (``--json``) or as text.  Keys of
a result that start with ``_`` are the text's context only (for example the angles as typed)
and are left out of the JSON.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from .._json import dumps_line
from ..errors import DataError, RangeError
from ..model import load

__all__ = [
    "parse_locks",
    "emit",
    "finish",
    "model_from_args",
    "check_writable",
    "check_out_dir",
    "visual_outputs",
    "render_visual",
    "add_visual_args",
    "add_clearance_args",
]


def parse_locks(items: list[str] | None) -> dict[str, float]:
    """Parse the ``--lock JOINT=DEG`` options.

    Args:
        items: strings ``"JOINT=DEG"`` (angles in degrees), or None.

    Returns:
        {joint name: angle [rad]}.

    Raises:
        RangeError: an item is not ``JOINT=DEG`` or its angle is not a number.
    """
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise RangeError(f"--lock {item!r}: expected JOINT=DEG, for example joint3=30")
        try:
            deg = float(value)
        except ValueError:
            raise RangeError(f"--lock {item!r}: {value!r} is not a number of degrees") from None
        out[name] = math.radians(deg)
    return out


def emit(result: dict, as_json: bool, text: str) -> None:
    """Write ``result`` as one line of JSON (its ``_`` keys left out) or ``text`` to stdout."""
    if as_json:
        sys.stdout.write(dumps_line({k: v for k, v in result.items() if not k.startswith("_")}))
    else:
        sys.stdout.write(text)


def finish(result: dict, args, render, code: int = 0) -> int:
    """Emit ``result`` (JSON with ``--json``, else ``render(result)``) and return ``code``."""
    emit(result, args.json, "" if args.json else render(result))
    return code


def model_from_args(args):
    """The approximate pendulum (--A, --alpha) or the subsystem MODEL --free --lock."""
    from ..approximate import ModulatedPendulum

    if args.A is not None or args.alpha is not None:
        if args.model is not None:
            raise RangeError(
                "give either MODEL or --A/--alpha (the approximate pendulum), not both"
            )
        if args.A is None or args.alpha is None:
            raise RangeError("the approximate pendulum needs both --A (s^-2) and --alpha (deg)")
        return ModulatedPendulum(A=args.A, alpha=math.radians(args.alpha), inertia=args.inertia)
    if args.model is None:
        raise RangeError("give an embedded model (fixed3, hexapod4), a URDF path, or --A/--alpha")
    arm = load(args.model)
    free = list(args.free) if args.free else [arm.passive_joints[0]]
    return arm.subsystem(free=free, locked=parse_locks(args.lock))


def _wingbox(args):
    from ..viz import WingBox

    return WingBox(
        rib_spacing=args.rib_spacing, spar_spacing=args.spar_spacing, height=args.box_height
    )


def _probe_folder(folder: Path, flag: str, named: Path) -> None:
    """Make ``folder`` and write a scratch file in it, before any work is done.

    Raises a one-line DataError naming the option and the path if it cannot.
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".pin-snake-write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        blocker = next((p for p in (folder, *folder.parents) if p.is_file()), None)
        why = f"{blocker} is a file, not a folder" if blocker else (exc.strerror or str(exc))
        raise DataError(f"{flag} {named}: cannot write there ({why})") from exc


def check_writable(path: Path, flag: str) -> None:
    """A one-line DataError if the file ``path`` cannot be written."""
    if path.is_dir():
        raise DataError(f"{flag} {path} is a folder; give a file name")
    _probe_folder(path.parent if str(path.parent) else Path("."), flag, path)


def check_out_dir(path: Path, flag: str = "--out") -> None:
    """A one-line DataError if the folder ``path`` cannot be written."""
    if path.exists() and not path.is_dir():
        raise DataError(f"{flag} {path} exists and is not a folder")
    _probe_folder(path, flag, path)


def add_clearance_args(p) -> None:
    """``--clearance`` and ``--fasteners`` of the page (:func:`pin_snake.viz.export_html`)."""
    p.add_argument(
        "--clearance",
        action="store_true",
        help="draw links in collision with the bay red and show the minimum clearance",
    )
    p.add_argument(
        "--fasteners", action="store_true", help="draw the bay's fasteners (by joint type)"
    )


def _export(args, html, arm, result, q, box):
    """The page of :func:`visual_outputs` (with ``--clearance``, ``--fasteners``)."""
    from ..viz import export_html

    clearance = getattr(args, "clearance", False)
    fasteners = True if getattr(args, "fasteners", False) else None
    bay = None
    if clearance or fasteners:  # the bay of the drawn wing-box's sizes
        from ..task import BaySpec

        bay = BaySpec(
            rib_spacing=args.rib_spacing, spar_spacing=args.spar_spacing, height=args.box_height
        )
    try:
        return export_html(
            html, arm, result, q, wingbox=box, fps=args.fps,
            clearance=clearance, fasteners=fasteners, bay=bay,
        )  # fmt: skip
    except OSError as exc:
        raise DataError(f"cannot write {html}: {exc.strerror or exc}") from exc


def visual_outputs(args, arm, result, q, default_html: str) -> dict:
    """Write the page, the snapshot and the live view that the visual options ask for.

    Args:
        args: the parsed options of :func:`add_visual_args` (``--html``, ``--png``, ``--at``
            [s], ``--open``, ``--fps``, the wing-box's sizes [m]) and ``--json``.
        arm: the arm shown.
        result: a simulation result to animate, or None for a static scene.
        q: the joint angles [rad] of a static scene.
        default_html: the page written when no output is named.

    Returns:
        What was written: ``model``, the page's report (``html``, ``bytes``, ...), ``png`` and
        its ``png_renderer``, the live view's ``url``.

    Raises:
        RangeError: ``--fps`` outside (0, 240] or ``--at`` outside the result's duration.
        DataError: an output cannot be written, or the default page exists.
    """
    import tempfile

    from ..viz import (
        configuration_at,
        find_browser,
        live,
        screenshot,
        snapshot_matplotlib,
    )

    out: dict = {"model": arm.name}
    box = _wingbox(args)
    if not (0 < args.fps <= 240):
        raise RangeError(f"--fps {args.fps:g} must be in (0, 240] frames per second")
    if args.at is not None:
        end = float(result.t[-1]) if result is not None else 60.0
        if not (math.isfinite(args.at) and 0.0 <= args.at <= end):
            raise RangeError(
                f"--at {args.at:g} s must be in [0, {end:g}] s "
                + ("(the result's duration)" if result is not None else "(a static scene)")
            )
    for flag in ("html", "png"):
        target = getattr(args, flag)
        if target is not None:
            check_writable(Path(target), f"--{flag}")
    scratch = None
    if args.html:
        html = args.html
    elif args.png:  # the snapshot's page is a scratch file: nothing is written unasked
        scratch = tempfile.TemporaryDirectory()
        html = str(Path(scratch.name) / "scene.html")
    elif args.open:
        html = None
    else:
        html = default_html
        if Path(html).exists():
            raise DataError(f"{html} exists; name the page with --html OUT.html to replace it")
    if html:
        rep = _export(args, html, arm, result, q, box)
        if scratch is None:
            out.update(rep.as_dict())
    if args.png:
        if html and find_browser():
            at = args.at if args.at is not None else (float(result.t[-1]) if result else 0.5)
            out["png"] = str(screenshot(html, args.png, at_s=at))
            out["png_renderer"] = "chromium"
        else:
            qq = q if result is None else configuration_at(arm, result, len(result.t) - 1)
            out["png"] = str(snapshot_matplotlib(args.png, arm, qq, box))
            out["png_renderer"] = "matplotlib"
    if scratch is not None:
        scratch.cleanup()
    if args.open:
        vis, rep = live(arm, result, q, wingbox=box, fps=args.fps)
        out["url"] = rep["url"]
        print(f"meshcat: {rep['url']} (Ctrl-C to stop)", file=sys.stderr)
        if not args.json:
            import time

            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
    return out


def render_visual(out: dict) -> str:
    """The text report of :func:`visual_outputs`' result ``out``, one line per output."""
    lines = [f"{out['model']}:"]
    if "html" in out:
        lines.append(
            f" wrote {out['html']} ({out['bytes'] / 1e6:.1f} MB, plays offline"
            + (f", {out['frames']} frames" if "frames" in out else "")
            + ")"
        )
    if "clearance_worst_m" in out:
        lines.append(
            f" min clearance {1e3 * out['clearance_worst_m']:.1f} mm "
            f"({' / '.join(out['clearance_pair'])}, t = {out['clearance_t_worst_s']:.2f} s)"
            + (f", in collision in {len(out['collision_s'])} frames" if out["collision_s"] else "")
        )
    if "png" in out:
        lines.append(f" snapshot {out['png']} ({out['png_renderer']})")
    if out.get("legs_out_of_stroke_s"):
        t = out["legs_out_of_stroke_s"]
        lines.append(
            f" hexapod legs out of their +-{1e3 * out['stroke_m']:.0f} mm stroke in "
            f"{len(t)} frames ({t[0]:.2f}-{t[-1]:.2f} s)"
        )
    return "\n".join(lines) + "\n"


def add_visual_args(p) -> None:
    """Add the visual options (--html, --png, --at, --open, --fps, wing-box sizes) to ``p``."""
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained HTML file")
    p.add_argument("--png", metavar="OUT.png", help="write a PNG snapshot")
    p.add_argument("--at", type=float, metavar="S", help="snapshot time (default: the end)")
    p.add_argument("--open", action="store_true", help="show it live on a meshcat server")
    p.add_argument("--fps", type=float, default=25.0, help="animation frames per second")
    p.add_argument("--rib-spacing", type=float, default=1.2, metavar="M")
    p.add_argument("--spar-spacing", type=float, default=1.5, metavar="M")
    p.add_argument("--box-height", type=float, default=0.5, metavar="M")
    p.add_argument("--json", action="store_true", help="print one JSON object")
