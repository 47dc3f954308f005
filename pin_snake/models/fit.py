"""Fit checks: the folded arm through the porthole, and the deployed reach."""

from __future__ import annotations

import numpy as np

from .geometry import (
    _distal_pin_x,
    link_primitives,
)
from .spec import PORTHOLE_AXES, ArmSpec


# --------------------------------------------------------------------------------------
# fit checks: porthole and reach
# --------------------------------------------------------------------------------------
def _link_frames_folded(spec: ArmSpec) -> dict[str, np.ndarray]:
    """Origins of the link frames in the table frame at the folded configuration."""
    o = {"neck": np.array([0.0, -spec.mast_offset, spec.mast_bottom])}
    o["link1"] = np.array([0.0, -spec.mast_offset, spec.arm_height])
    for i in range(2, spec.n_links + 1):
        o[f"link{i}"] = o[f"link{i - 1}"] + [_distal_pin_x(spec, i - 1), 0.0, 0.0]
    return o


def folded_footprint(spec: ArmSpec) -> np.ndarray:
    """Horizontal outline of everything that passes the porthole, at the folded configuration.

    Args:
        spec: the arm description.

    Returns:
        Outline points (x, y) [m] in the table frame, shape (k, 2): the vertices of every
        primitive of the neck and the links.
    """
    prims = link_primitives(spec)
    origins = _link_frames_folded(spec)
    pts = []
    for name, o in origins.items():
        for p in prims[name]:
            pts.append(p.vertices() + o)
    return np.concatenate(pts)[:, :2]


def porthole_margin(spec: ArmSpec, axes: tuple[float, float] = PORTHOLE_AXES) -> float:
    """Largest value of (x/a)^2 + (y/b)^2 over the folded footprint centred in the porthole.

    The porthole's major axis is along the folded links (x). A value <= 1 means the folded
    arm passes; the footprint is centred on its bounding box.

    Args:
        spec: the arm description.
        axes: full axes (major along x, minor along y) of the elliptical porthole [m] (2.1).

    Returns:
        max (x/a)^2 + (y/b)^2 over :func:`folded_footprint` (dimensionless), with a, b the
        half axes.
    """
    pts = folded_footprint(spec)
    c = (pts.max(axis=0) + pts.min(axis=0)) / 2
    a, b = axes[0] / 2, axes[1] / 2
    d = pts - c
    return float(np.max((d[:, 0] / a) ** 2 + (d[:, 1] / b) ** 2))


def deployed_reach(spec: ArmSpec) -> float:
    """Horizontal distance from the azimuth axis to the tip of the last link, all links extended.

    All links extended means theta_i = pi: the radius the arm sweeps with the azimuth.

    Args:
        spec: the arm description.

    Returns:
        The reach [m]: the lengths of channels 2 .. n plus ``end_margin``.
    """
    m = spec.end_margin
    return sum(c.length for c in spec.channels[1:]) + m
