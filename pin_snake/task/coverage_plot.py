"""The coverage picture (issue 15): the bay from above, fasteners coloured by outcome."""

from __future__ import annotations

from pathlib import Path

from .fasteners import JOINT_TYPES

__all__ = ["coverage_figure", "save_coverage_png", "COLOURS"]

# ----------------------------------------------------------------------------- picture
#: colour of each outcome in the picture
COLOURS = {
    None: "tab:green",
    "out of reach": "0.6",
    "collision": "tab:red",
    "porthole": "tab:orange",
    "joint range": "tab:purple",
}


def coverage_figure(report):
    """The bay from above, each fastener coloured by reached / why not (a Figure, no pyplot).

    Lower-skin rows are circles, upper-skin rows triangles (drawn 8 mm inboard of the lower
    ones they lie above), the rib-flange-to-spar-web columns fanned along x by their height
    (10 mm per 0.1 m up from the lower skin) so the vertical rows show.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Ellipse, Rectangle

    bay = report.bay
    (x0, x1), (y0, y1) = bay.chord, bay.span
    fig = Figure(figsize=(8, 6.5))
    ax = fig.subplots()
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.5, color="k"))
    cw, fw = bay.spar_cap_width, bay.rib_flange_width
    for x in (x0, x1 - cw):
        ax.add_patch(Rectangle((x, y0), cw, y1 - y0, color="0.9", zorder=0))
    for y in (y0, y1 - fw):
        ax.add_patch(Rectangle((x0, y), x1 - x0, fw, color="0.9", zorder=0))
    a, b = bay.porthole
    ax.add_patch(Ellipse((0, 0), a, b, fill=False, ls="--", color="k"))
    for reason, colour in COLOURS.items():
        for level, marker in (("lower", "o"), ("upper", "^"), ("web", "s")):
            pts = [_plan_point(r, level, bay) for r in report.results if r.reason == reason]
            pts = [p for p in pts if p is not None]
            if pts:
                n = sum(1 for r in report.results if r.reason == reason)
                label = f"{reason or 'reached'} ({n})" if level == "lower" else None
                xs, ys = zip(*pts, strict=True)
                ax.scatter(xs, ys, s=14, marker=marker, color=colour, label=label)
    share = ", ".join(f"{k}: {v:.0%}" for k, v in report.share_reached.items() if v is not None)
    mm = report.margin * 1e3
    ax.set_title(f"{report.model}: fasteners reached (margin {mm:.0f} mm)\n{share}")
    ax.set_xlabel("x, chordwise [m]")
    ax.set_ylabel("y, spanwise [m]")
    ax.set_aspect("equal")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=8)
    fig.tight_layout()
    return fig


def _plan_point(r, level: str, bay):
    x, y, z = r.position
    z0, z1 = bay.skins_z
    if r.type == JOINT_TYPES[0]:
        if level != "web":
            return None
        sign = 1.0 if x < sum(bay.chord) / 2 else -1.0
        return x + sign * 0.1 * (z - z0), y
    lower = z < (z0 + z1) / 2
    if (level == "lower") != lower or level == "web":
        return None
    return (x, y) if lower else (x, y + (0.008 if y < 0 else -0.008))


def save_coverage_png(report, path) -> Path:
    """Write :func:`coverage_figure` to ``path`` (PNG); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    coverage_figure(report).savefig(path, dpi=120)
    return path
