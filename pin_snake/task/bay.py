"""The wing-box bay of 2.1 (Fig. 2-1) as data: :class:`BaySpec` and its parts.

The bay is laid out in the models' world frame exactly as :class:`pin_snake.viz.WingBox` lays
it out (``WingBox.from_spec`` draws a spec): chordwise is world x (front spar at
``front_spar_x``, behind the mast; rear spar ``spar_spacing`` further along +x), spanwise is
world y (inboard rib at ``+rib_spacing / 2``, the side the links swing out to; outboard rib at
``-rib_spacing / 2``), the elliptical porthole in the lower skin is centred on the tilt pivot
(x = y = 0) with its major axis along x.  The lower skin's inner face lies ``skin_below_arm``
below the arm's plane, at world ``z = arm_plane_z - skin_below_arm``.

The bay's interior is the box ``chord x span x [z_lower, z_lower + height]``: every dimension
of 2.1 is an inner one (spar web to spar web, rib web to rib web, skin to skin), and every
part lies outside that box or against its walls (caps and flanges).

Geometry (:meth:`BaySpec.parts`): every part is a box except the lower skin, which is a set
of convex prisms around the porthole.  coal has no CSG and a triangle mesh (``BVHModel``)
gives no penetration depth (its distance stops at 0 once in contact), so the skin around the
hole is cut into ``porthole_segments`` convex wedges: sector k of the ellipse (between the rays
to its vertices k and k+1), beyond the chord joining them, inside the skin's rectangle.  The
wedges tile the skin minus the inscribed polygon exactly; the polygon lies inside the ellipse,
so the modelled hole is smaller than the real one by at most :meth:`BaySpec.porthole_sagitta`
(0.28 mm at 64 segments): clearances to the porthole's edge are conservative by that much.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import DataError, RangeError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10 reads JSON only
    tomllib = None

__all__ = ["BaySpec", "Part", "default_bay", "DEFAULT_BAY_PATH"]

#: the ranges of 2.1 [m]: rib spacing, span (spar to spar), height (skin to skin)
RANGES_2_1 = {"rib_spacing": (0.9, 1.2), "spar_spacing": (0.9, 3.0), "height": (0.2, 0.9)}


@dataclass(frozen=True)
class Part:
    """One rigid piece of the bay, in the world frame.

    Attributes:
        name: unique name (``"lower_skin/07"`` for the skin's wedges).
        body: the structural member it belongs to (``"lower_skin"``, ``"rib_inboard"``, ...):
            what a clearance report names.
        lo, hi: the box's corners [m], shape (3,) (a box part).
        vertices: the convex piece's vertices [m], shape (k, 3) (a convex part), else None.
    """

    name: str
    body: str
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    vertices: tuple | None = None

    @property
    def is_box(self) -> bool:
        """Whether the part is an axis-aligned box (else a convex prism)."""
        return self.vertices is None

    @property
    def center(self) -> np.ndarray:
        """Centre of the part's bounding box [m], shape (3,)."""
        return (np.asarray(self.lo) + np.asarray(self.hi)) / 2

    @property
    def size(self) -> np.ndarray:
        """Edge lengths of the part's bounding box [m], shape (3,)."""
        return np.asarray(self.hi) - np.asarray(self.lo)


@dataclass(frozen=True)
class BayLayout:
    """A bay's layout fields, their defaults (2.1), its chord and its span, lengths in metres.

    The first fields of :class:`BaySpec` and all of its drawing's,
    :class:`pin_snake.viz.WingBox`; each documents and checks them.
    """

    rib_spacing: float = 1.2
    spar_spacing: float = 1.5
    height: float = 0.5
    porthole: tuple[float, float] = (0.46, 0.25)
    front_spar_x: float = -0.35
    skin_below_arm: float = 0.13

    @property
    def chord(self) -> tuple[float, float]:
        """World x [m] of the front and the rear spar's inner faces."""
        return self.front_spar_x, self.front_spar_x + self.spar_spacing

    @property
    def span(self) -> tuple[float, float]:
        """World y [m] of the outboard and the inboard rib's inner faces."""
        return -self.rib_spacing / 2, self.rib_spacing / 2


@dataclass(frozen=True)
class BaySpec(BayLayout):
    """A wing-box bay (2.1, Fig. 2-1), lengths in metres, in the models' world frame.

    Attributes:
        rib_spacing: rib web to rib web, spanwise (y) [m] (0.9-1.2 m, 2.1).
        spar_spacing: spar web to spar web, chordwise (x) [m] (the span of 2.1, 0.9-3 m).
        height: lower skin to upper skin, inner faces (z) [m] (0.2-0.9 m, 2.1).
        porthole: full axes (along x, along y) [m] of the elliptical porthole, 0.46 x 0.25.
        front_spar_x: world x of the front spar's inner face [m] (the porthole is at x = 0).
        skin_below_arm: how far the lower skin's inner face lies below the arm's plane [m].
        arm_plane_z: world z of the arm's plane [m] (joint 2's height: 0.35 on hexapod4, 0.30 on
            fixed3; :func:`pin_snake.task.bay_for` places a spec for an arm).
        skin_thickness, spar_web_thickness, rib_web_thickness: plate thicknesses [m] (ours).
        spar_cap_width, spar_cap_thickness: the caps' flanges along the skins [m] (ours).
        rib_flange_width, rib_flange_thickness: the ribs' flanges along skins and spar webs
            [m] (ours).
        edge_distance: a fastener row's first and last fastener from the row's ends [m].
        porthole_segments: number of convex wedges of the lower skin (see the module).
    """

    # rib_spacing, spar_spacing, height, porthole, front_spar_x, skin_below_arm: BayLayout's
    arm_plane_z: float = 0.35
    skin_thickness: float = 0.004
    spar_web_thickness: float = 0.006
    rib_web_thickness: float = 0.006
    spar_cap_width: float = 0.04
    spar_cap_thickness: float = 0.005
    rib_flange_width: float = 0.03
    rib_flange_thickness: float = 0.004
    edge_distance: float = 0.02
    porthole_segments: int = 64

    def __post_init__(self) -> None:
        object.__setattr__(self, "porthole", tuple(float(v) for v in self.porthole))
        for name, (lo, hi) in RANGES_2_1.items():
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and lo <= v <= hi):
                raise RangeError(f"BaySpec.{name} = {v!r} m is outside [{lo}, {hi}] m (2.1)")
        for f in fields(self)[7:15]:
            v = getattr(self, f.name)
            if not (isinstance(v, (int, float)) and 0 < v < 0.1):
                raise RangeError(f"BaySpec.{f.name} = {v!r} m is outside (0, 0.1) m")
        if not (isinstance(self.porthole_segments, int) and self.porthole_segments >= 8):
            raise RangeError(f"BaySpec.porthole_segments = {self.porthole_segments!r} must be >= 8")
        if not (0 < self.skin_below_arm < self.height):
            raise RangeError(
                f"BaySpec.skin_below_arm = {self.skin_below_arm!r} m is outside (0, height = "
                f"{self.height}) m"
            )
        a, b = self.porthole
        (x0, x1), y1 = self.chord, self.span[1]
        if not (0 < b <= a):
            raise RangeError(f"BaySpec.porthole = {self.porthole!r} m: need 0 < width <= length")
        if not (-a / 2 > x0 + self.spar_cap_width and a / 2 < x1 - self.spar_cap_width):
            raise RangeError(
                f"BaySpec.front_spar_x = {self.front_spar_x!r} m: the porthole (x in +-{a / 2} m) "
                "must lie between the spar caps"
            )
        if not b / 2 < y1 - self.rib_flange_width:
            raise RangeError(
                f"BaySpec.porthole = {self.porthole!r} m does not fit between the rib flanges"
            )

    # ---------------------------------------------------------------- layout
    # chord, span: BayLayout's
    @property
    def skins_z(self) -> tuple[float, float]:
        """World z [m] of the lower and the upper skin's inner faces."""
        z0 = self.arm_plane_z - self.skin_below_arm
        return z0, z0 + self.height

    def porthole_sagitta(self) -> float:
        """Largest distance [m] from the ellipse to the inscribed polygon of the modelled hole."""
        a, b = self.porthole[0] / 2, self.porthole[1] / 2
        n, worst = self.porthole_segments, 0.0
        for k in range(n):
            t0, t1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
            p0 = np.array([a * math.cos(t0), b * math.sin(t0)])
            p1 = np.array([a * math.cos(t1), b * math.sin(t1)])
            s = np.linspace(t0, t1, 33)
            e = np.stack([a * np.cos(s), b * np.sin(s)], axis=1)
            d = p1 - p0
            nrm = np.array([d[1], -d[0]]) / np.linalg.norm(d)
            worst = max(worst, float(np.max(np.abs((e - p0) @ nrm))))
        return worst

    def parts(self) -> list[Part]:
        """The bay's parts: skins, spar webs and caps, rib webs and flanges (the module).

        Returns:
            The parts, each a box or (the lower skin's wedges) a convex prism, in the world.
        """
        (x0, x1), (y0, y1), (z0, z1) = self.chord, self.span, self.skins_z
        ts, tw, tr = self.skin_thickness, self.spar_web_thickness, self.rib_web_thickness
        cw, ct = self.spar_cap_width, self.spar_cap_thickness
        fw, ft = self.rib_flange_width, self.rib_flange_thickness
        X0, X1, Y0, Y1 = x0 - tw, x1 + tw, y0 - tr, y1 + tr  # the skins' outline
        out = [Part("upper_skin", "upper_skin", (X0, Y0, z1), (X1, Y1, z1 + ts))]
        out += _skin_wedges(self, (X0, X1), (Y0, Y1), (z0 - ts, z0))
        for spar, xa, xb, cx in (("front", x0 - tw, x0, x0), ("rear", x1, x1 + tw, x1 - cw)):
            body = f"{spar}_spar"
            out.append(Part(f"{body}/web", body, (xa, Y0, z0), (xb, Y1, z1)))
            out.append(Part(f"{body}/cap_lower", body, (cx, y0, z0), (cx + cw, y1, z0 + ct)))
            out.append(Part(f"{body}/cap_upper", body, (cx, y0, z1 - ct), (cx + cw, y1, z1)))
        for rib, ya, yb, fy in (("outboard", y0 - tr, y0, y0), ("inboard", y1, y1 + tr, y1 - fw)):
            body = f"rib_{rib}"
            out.append(Part(f"{body}/web", body, (x0, ya, z0), (x1, yb, z1)))
            xs = (x0 + cw, x1 - cw)
            out.append(
                Part(f"{body}/flange_lower", body, (xs[0], fy, z0), (xs[1], fy + fw, z0 + ft))
            )
            out.append(
                Part(f"{body}/flange_upper", body, (xs[0], fy, z1 - ft), (xs[1], fy + fw, z1))
            )
            zs = (z0 + ct, z1 - ct)
            out.append(
                Part(f"{body}/flange_front", body, (x0, fy, zs[0]), (x0 + ft, fy + fw, zs[1]))
            )
            out.append(
                Part(f"{body}/flange_rear", body, (x1 - ft, fy, zs[0]), (x1, fy + fw, zs[1]))
            )
        return out

    def part(self, name: str) -> Part:
        """The part named ``name`` (:meth:`parts`).

        Raises:
            DataError: no part has that name.
        """
        for p in self.parts():
            if p.name == name:
                return p
        raise DataError(f"the bay has no part {name!r}")

    # ---------------------------------------------------------------- files
    def to_dict(self) -> dict:
        """The spec as plain JSON/TOML values (the porthole as a list)."""
        d = asdict(self)
        d["porthole"] = list(self.porthole)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> BaySpec:
        """A spec from :meth:`to_dict`'s form; keys not given take their defaults.

        Raises:
            DataError: an unknown key.
            RangeError: a value outside its range (2.1).
        """
        known = {f.name for f in fields(cls)}
        extra = sorted(set(d) - known)
        if extra:
            raise DataError(f"unknown bay spec keys {extra}; known: {sorted(known)}")
        d = dict(d)
        if "porthole" in d:
            d["porthole"] = tuple(d["porthole"])
        return cls(**d)

    @classmethod
    def from_file(cls, path: str | Path) -> BaySpec:
        """Read a spec from a ``.json`` or ``.toml`` file (keys as :meth:`to_dict`).

        Raises:
            DataError: unreadable file, unknown suffix or key, malformed content.
            RangeError: a value outside its range (2.1).
        """
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise DataError(f"cannot read bay spec {path}: {exc}") from exc
        suffix = path.suffix.lower()
        if suffix not in (".json", ".toml"):
            raise DataError(f"bay spec {path}: suffix {suffix!r} must be .json or .toml")
        if suffix == ".toml" and tomllib is None:
            raise DataError(f"bay spec {path}: TOML needs Python >= 3.11 (tomllib)")
        try:
            d = json.loads(text) if suffix == ".json" else tomllib.loads(text)
        except ValueError as exc:  # JSONDecodeError and TOMLDecodeError are ValueErrors
            raise DataError(f"bay spec {path} is malformed: {exc}") from exc
        if not isinstance(d, dict):
            raise DataError(f"bay spec {path} must hold one object/table")
        return cls.from_dict(d)

    def write(self, path: str | Path) -> Path:
        """Write the spec as JSON (sorted keys, indented) to ``path``; returns the path."""
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n")
        return path


def _skin_wedges(spec: BaySpec, xs, ys, zs) -> list[Part]:
    """The lower skin around the porthole as convex prisms (the module's docstring)."""
    a, b = spec.porthole[0] / 2, spec.porthole[1] / 2
    n = spec.porthole_segments
    rect = [(xs[0], ys[0]), (xs[1], ys[0]), (xs[1], ys[1]), (xs[0], ys[1])]
    out = []
    for k in range(n):
        t0, t1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        p0 = (a * math.cos(t0), b * math.sin(t0))
        p1 = (a * math.cos(t1), b * math.sin(t1))
        poly = [p0, _ray_to_rect(p0, xs, ys)]
        poly += [c for c in rect if _cross(p0, c) > 1e-12 and _cross(c, p1) > 1e-12]
        poly += [_ray_to_rect(p1, xs, ys), p1]
        verts = tuple((x, y, z) for x, y in poly for z in zs)
        v = np.array(verts)
        out.append(
            Part(
                f"lower_skin/{k:02d}",
                "lower_skin",
                tuple(v.min(axis=0)),
                tuple(v.max(axis=0)),
                vertices=verts,
            )
        )
    return out


def _cross(p, c) -> float:
    return p[0] * c[1] - p[1] * c[0]


def _ray_to_rect(p, xs, ys) -> tuple[float, float]:
    """Where the ray from the origin through p leaves the rectangle xs x ys."""
    s = math.inf
    for d, (lo, hi) in ((p[0], xs), (p[1], ys)):
        if abs(d) > 1e-12:
            s = min(s, (hi if d > 0 else lo) / d)
    return (p[0] * s, p[1] * s)


#: the default bay's spec file (package data)
DEFAULT_BAY_PATH = Path(str(resources.files("pin_snake.task").joinpath("data", "default_bay.json")))


def default_bay() -> BaySpec:
    """The default bay, ``pin_snake/task/data/default_bay.json``.

    The defaults of :class:`BaySpec`, consistent with :class:`pin_snake.viz.WingBox`'s.
    """
    return BaySpec.from_file(DEFAULT_BAY_PATH)
