"""The wing-box of 2.1 (Fig. 2-1) and its meshcat drawing.

* :class:`WingBox`: the parametric wing-box of 2.1 (Fig. 2-1): lower skin with the elliptical
  access porthole (0.46 m x 0.25 m), upper skin, front and rear spars, two ribs; the skins are
  semi-transparent.  It is laid out in the models' world frame (the thesis's figure frame):
  the folded arm lies along +x from the mast, the links swing out towards +y.  Chordwise is
  world x (front spar behind the mast, rear spar ahead of the folded arm; the porthole's major
  axis runs along the folded arm), spanwise is world y (the inboard rib on +y, where the links
  swing out to, the outboard rib on -y).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np

from ..errors import RangeError
from ..task.bay import RANGES_2_1, BayLayout

RED, GREEN, GREY = 0xD62728, 0x2CA02C, 0x9AA5B1


def _mat(color: int, opacity: float = 1.0) -> mg.MeshLambertMaterial:
    return mg.MeshLambertMaterial(
        color=color, opacity=opacity, transparent=opacity < 1.0, reflectivity=0.3
    )


@dataclass(frozen=True)
class WingBox(BayLayout):
    """A wing-box bay around the arm (2.1), in the world frame of the arm models, lengths in metres.

    The models' frame is the thesis's figure frame: folded, the arm lies along +x (the tilt
    axis) from the mast, and its links swing out towards +y.  The bay is laid out around it.
    The porthole is centred on the tilt pivot (x = y = 0) with its major axis along x, the
    folded arm's direction (the folded links, about 0.4 m long from the mast, overhang its far
    end by some 0.16 m; centred on them it would contain them, see
    :func:`pin_snake.models.porthole_margin`).  Chordwise is world x: the front spar at
    ``x = front_spar_x`` (behind the mast), the rear spar ``spar_spacing`` further along +x.
    Spanwise is world y: the inboard rib at ``y = +rib_spacing / 2`` (the side the links swing
    out to; the demo's fasteners are on its flange), the outboard rib at
    ``y = -rib_spacing / 2``.

    Attributes:
        rib_spacing: distance between the two ribs [m] (0.9-1.2 m), spanwise (y).
        spar_spacing: distance between front and rear spar [m] (0.9-3 m), chordwise (x).
        height: skin to skin [m] (0.2-0.9 m).
        porthole: (length along x, width along y) [m] of the elliptical access hole, 0.46 x 0.25.
        front_spar_x: chordwise position of the front spar [m] (the porthole is at x = 0).  This
            was ``front_spar_y`` when the arm was laid out along y.
        skin_below_arm: how far the lower skin lies below the arm's plane [m].

    Raises:
        RangeError: a dimension outside the ranges of 2.1, a porthole that does not fit the
            bay, or a front spar that leaves no room for the porthole.
    """

    # the fields and their defaults, chord and span: BayLayout's (those of BaySpec)

    def __post_init__(self) -> None:
        for name, (lo, hi) in RANGES_2_1.items():
            v = getattr(self, name)
            if not (lo <= v <= hi):
                raise RangeError(f"WingBox.{name} = {v!r} m is outside [{lo}, {hi}] m (2.1)")
        a, b = self.porthole
        if not (0 < b <= a < self.spar_spacing and b < self.rib_spacing):
            raise RangeError(f"WingBox.porthole = {self.porthole!r} m does not fit the bay")
        if not (-self.spar_spacing < self.front_spar_x < -a / 2):
            raise RangeError(
                f"WingBox.front_spar_x = {self.front_spar_x!r} m must leave room for the porthole"
            )

    @classmethod
    def from_spec(cls, spec) -> WingBox:
        """The drawing of a :class:`pin_snake.task.BaySpec`.

        Its layout fields; the plate thicknesses, caps and flanges are the spec's, not drawn.
        """
        return cls(
            rib_spacing=spec.rib_spacing,
            spar_spacing=spec.spar_spacing,
            height=spec.height,
            porthole=tuple(spec.porthole),
            front_spar_x=spec.front_spar_x,
            skin_below_arm=spec.skin_below_arm,
        )

    def in_porthole(self, points) -> np.ndarray:
        """Whether each point's (x, y) lies strictly inside the porthole's ellipse.

        Args:
            points: points [m] in the world frame, shape (N, 2) or (N, 3), or one point.

        Returns:
            Booleans, shape (N,).
        """
        x, y = _xy(points)
        a, b = self.porthole[0] / 2, self.porthole[1] / 2
        return (x / a) ** 2 + (y / b) ** 2 < 1.0

    def in_bay(self, points) -> np.ndarray:
        """Whether each point's (x, y) lies strictly between the spars and between the ribs.

        Arguments and result as :meth:`in_porthole`.
        """
        x, y = _xy(points)
        (x0, x1), (y0, y1) = self.chord, self.span
        return (x0 < x) & (x < x1) & (y0 < y) & (y < y1)


def _xy(points) -> tuple[np.ndarray, np.ndarray]:
    """World x and y [m], each shape (N,), of points of shape (N, 2) or (N, 3), or of one."""
    p = np.atleast_2d(np.asarray(points, float))
    return p[:, 0], p[:, 1]


def _skin_with_hole(box: WingBox, z: float, n: int = 64) -> mg.TriangularMeshGeometry:
    """The lower skin: the bay's rectangle with the elliptical porthole (major axis along x).

    Triangulated ray by ray from the porthole's centre; counter-clockwise seen from above, so
    every face's normal is +z.
    """
    a, b = box.porthole[0] / 2, box.porthole[1] / 2  # semi-axes along x and y
    (x0, x1), (y0, y1) = box.chord, box.span
    verts, faces = [], []
    for k in range(n):
        t = 2 * math.pi * k / n
        d = np.array([math.cos(t), math.sin(t)])  # (x, y) direction, counter-clockwise
        inner = d / math.hypot(d[0] / a, d[1] / b)  # where the ray leaves the porthole
        # ... and where it meets the rectangle
        s = min(
            (x1 if d[0] > 0 else x0) / d[0] if abs(d[0]) > 1e-12 else math.inf,
            (y1 if d[1] > 0 else y0) / d[1] if abs(d[1]) > 1e-12 else math.inf,
        )
        outer = d * s
        verts += [[inner[0], inner[1], z], [outer[0], outer[1], z]]
    for k in range(n):
        i0, o0, i1, o1 = 2 * k, 2 * k + 1, (2 * k + 2) % (2 * n), (2 * k + 3) % (2 * n)
        faces += [[i0, o0, o1], [i0, o1, i1]]
    corners = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    base = len(verts)
    verts += [[c[0], c[1], z] for c in corners]
    # a rectangle's corner strictly between two consecutive rays fills the wedge they leave
    for k in range(n):
        o0, o1 = 2 * k + 1, (2 * k + 3) % (2 * n)
        p0, p1 = np.array(verts[o0][:2]), np.array(verts[o1][:2])
        for ci, c in enumerate(corners):
            c = np.array(c)
            if p0[0] * c[1] - p0[1] * c[0] > 1e-12 and c[0] * p1[1] - c[1] * p1[0] > 1e-12:
                faces.append([o0, base + ci, o1])
    return mg.TriangularMeshGeometry(np.array(verts), np.array(faces))


def _wingbox(vis, box: WingBox, z_arm: float) -> None:
    """The bay in world coordinates: spars across x (chordwise), ribs across y (spanwise)."""
    z0 = z_arm - box.skin_below_arm
    z1 = z0 + box.height
    zm = (z0 + z1) / 2
    (x0, x1), (y0, y1) = box.chord, box.span
    xc, yc = (x0 + x1) / 2, (y0 + y1) / 2
    chord, span = box.spar_spacing, box.rib_spacing
    w = vis["wingbox"]
    w["lower_skin"].set_object(_skin_with_hole(box, z0), _mat(GREY, 0.35))
    w["upper_skin"].set_object(mg.Box([chord, span, 0.004]), _mat(GREY, 0.15))
    w["upper_skin"].set_transform(mtf.translation_matrix([xc, yc, z1]))
    for name, x in (("front_spar", x0), ("rear_spar", x1)):
        w[name].set_object(mg.Box([0.006, span, box.height]), _mat(0x6C7A89, 0.35))
        w[name].set_transform(mtf.translation_matrix([x, yc, zm]))
    for name, y in (("rib_inboard", y1), ("rib_outboard", y0)):
        w[name].set_object(mg.Box([chord, 0.006, box.height]), _mat(0x8E9AAF, 0.3))
        w[name].set_transform(mtf.translation_matrix([xc, y, zm]))
