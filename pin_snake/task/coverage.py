"""Coverage (issue 15): which fasteners of a bay the arm reaches, collision-free, and why not.

For every fastener, :func:`coverage` runs :func:`~pin_snake.task.reach` with its
``tool_direction`` (the reverse of the fastener's ``approach``, :mod:`.fasteners`) and a
collision check from :class:`~pin_snake.task.Clearance` (:func:`collision_checker`: the arm,
the hexapod's legs and the bay's parts, the table translated as ``reach`` translates it), and
keeps the configuration (every joint of the model), the table's translation and the clearances.

**Tool heads (ours; the thesis gives no tool, 2.2-2.3: "a payload ... at the end-effector",
carried in the last link's open channel).**  The URDF's ``tool`` frame lies at the far end of
the last channel with its axis along the link, so the tool's axis lies in the links' plane,
tilted by the table at most 15 deg: a fastener on a skin (face normal vertical) can never be
met along its normal, and a tool point on the channel's end face touches the part it works on
(distance 0 < any margin).  :func:`coverage` therefore carries the tool on a head, one of
:func:`tool_heads`, each a fixed placement of the tool frame on the last link plus a nose (a
cylinder of ``NOSE_RADIUS`` from the link to ``margin + 2 mm`` short of the tip, added to the
collision geometry):

* ``"offset+"``, ``"offset-"``: the tool along the link, ``NOSE`` beyond the channel's end and
  ``OFFSET`` to the side in the links' plane (a crow's-foot nose): the rib-flange-to-spar-web
  rows lie 15 mm from the rib web, nearer than the last channel's half width (49 mm), so a
  tool on the link's axis can't reach them without the channel touching the rib;
* ``"straight"``: the tool along the link, ``NOSE`` beyond the channel's end, on its axis;
* ``"down"``, ``"up"`` (and ``"down+"``, ``"down-"``, ``"up+"``, ``"up-"``, ``OFFSET`` to the
  side for the same reason): a right-angle head, the tool along the links' plane normal,
  ``HEAD_DROP`` below (above) the plane, near the channel's end: the skin rows, met with the
  table level (the hexapod's translation, +-50 mm legs, makes up the rest of the height).

Each fastener tries the heads whose axis can meet it (the side heads then the straight one for
a horizontal approach; the down heads for a face looking up, the up heads for one looking
down) and
keeps the first that reaches it; a fastener reached by none keeps the reason of the head that
came closest ("collision" before "porthole" before "joint range" before "out of reach").

:func:`verify` checks a report independently of :mod:`.reach` and :mod:`.collision`.
"""

from __future__ import annotations

import math
import re
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from .._checks import number
from ..errors import DataError, RangeError
from ..kinematics import Hexapod
from ..model import Arm
from ..model.arm import _arm_from_urdf
from .bay import BaySpec
from .collision import LEG_RADIUS, Clearance, bay_for
from .coverage_plot import coverage_figure, save_coverage_png
from .fasteners import JOINT_TYPES, Fastener
from .fasteners import fasteners as _bay_fasteners
from .reach import REASONS, reach

__all__ = [
    "ToolHead",
    "FastenerReach",
    "CoverageReport",
    "VerifyReport",
    "tool_heads",
    "with_head",
    "collision_checker",
    "coverage",
    "verify",
    "coverage_figure",
    "save_coverage_png",
]

NOSE = 0.03  #: the tool's nose beyond the channel [m] (ours)
NOSE_RADIUS = 0.004  #: radius of the nose's collision cylinder [m] (ours)
OFFSET = 0.06  #: the side heads' offset from the link's axis [m] (ours)
HEAD_DROP = 0.11  #: the right-angle heads' tip from the links' plane [m] (ours)
TIP_GAP = 0.002  #: the nose's collision cylinder ends margin + this short of the tip [m]


@dataclass(frozen=True)
class ToolHead:
    """A tool head: the tool frame's placement on the last link and its nose.

    Attributes:
        name: ``"straight"``, ``"offset+"``, ``"offset-"``, ``"down"`` or ``"up"``.
        link: the last link's name (the frame the placement is in).
        xyz, rpy: the tool frame in ``link``'s frame [m], [rad] (URDF origin).
        nose: length [m] of the nose, from the link to the tip, along the tool's -z.
    """

    name: str
    link: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    nose: float

    def placement(self) -> pin.SE3:
        """The tool frame in ``link``'s frame."""
        return pin.SE3(pin.rpy.rpyToMatrix(*self.rpy), np.array(self.xyz, float))


def tool_heads(arm: Arm) -> dict[str, ToolHead]:
    """The heads of the module's docstring for ``arm`` (from its URDF's ``tool_joint``)."""
    root = ET.fromstring(arm.urdf)
    joint = next((j for j in root.findall("joint") if j.get("name") == "tool_joint"), None)
    if joint is None:
        raise DataError(f"model {arm.name!r} has no tool_joint: regenerate its URDF")
    link = joint.find("parent").get("link")
    x_end = float(joint.find("origin").get("xyz").split()[0])
    d = 1.0 if x_end >= 0 else -1.0
    along = (0.0, d * math.pi / 2, 0.0)
    flange = _half_depth(root, link)
    out = {
        "offset+": ToolHead("offset+", link, (x_end + d * NOSE, OFFSET, 0.0), along, NOSE),
        "offset-": ToolHead("offset-", link, (x_end + d * NOSE, -OFFSET, 0.0), along, NOSE),
        "straight": ToolHead("straight", link, (x_end + d * NOSE, 0.0, 0.0), along, NOSE),
    }
    x = x_end - d * 0.02
    nose = HEAD_DROP - flange
    for side, y in (("", 0.0), ("+", OFFSET), ("-", -OFFSET)):
        down, up = f"down{side}", f"up{side}"
        out[down] = ToolHead(down, link, (x, y, -HEAD_DROP), (math.pi, 0.0, 0.0), nose)
        out[up] = ToolHead(up, link, (x, y, HEAD_DROP), (0.0, 0.0, 0.0), nose)
    return out


def _half_depth(root, link: str) -> float:
    """The largest |z| [m] of the link's collision boxes (its channel's half depth)."""
    out = 0.0
    for el in root.find(f"link[@name='{link}']").findall("collision"):
        box = el.find("geometry/box")
        if box is not None:
            z = float(el.find("origin").get("xyz").split()[2])
            out = max(out, abs(z) + float(box.get("size").split()[2]) / 2)
    return out


def with_head(arm: Arm, head: ToolHead, clear: float) -> Arm:
    """``arm`` with its ``tool`` frame on ``head`` and the nose in its collision geometry.

    Args:
        arm: the loaded arm (its URDF with a ``tool_joint``).
        head: one of :func:`tool_heads`.
        clear: the nose's collision cylinder ends this far short of the tip [m].
    """
    length = head.nose - clear
    if length <= 0:
        raise RangeError(f"clear = {clear} m must be < the nose, {head.nose} m")
    pat = r'(<joint name="tool_joint".*?<origin )xyz="[^"]*" rpy="[^"]*"'
    new = _origin(head.xyz, head.rpy)[8:-2]
    text, n = re.subn(pat, lambda m: m.group(1) + new, arm.urdf, count=1, flags=re.S)
    if n != 1 or '<link name="tool"/>' not in text:
        raise DataError(f"model {arm.name!r}: no tool_joint origin / tool link to replace")
    nose = (
        '<link name="tool">\n    <collision name="tool_nose">\n      '
        + _origin((0.0, 0.0, -(clear + length / 2)), (0.0, 0.0, 0.0))
        + f'\n      <geometry><cylinder radius="{NOSE_RADIUS}" length="{length:.12g}"/>'
        + "</geometry>\n    </collision>\n  </link>"
    )
    text = text.replace('<link name="tool"/>', nose)
    return _arm_from_urdf(text, f"{arm.source}#head={head.name}")


def _origin(xyz, rpy) -> str:
    f = " ".join
    return f'<origin xyz="{f(f"{v:.12g}" for v in xyz)}" rpy="{f(f"{v:.12g}" for v in rpy)}"/>'


def collision_checker(arm: Arm, bay: BaySpec | None = None, margin: float = 0.0):
    """A collision check for :func:`~pin_snake.task.reach`'s ``collision_free``.

    Args:
        arm: the arm (with the geometry to check, e.g. :func:`with_head`'s).
        bay: the bay (default :func:`bay_for` the arm).
        margin: the clearance asked [m] (>= 0).

    Returns:
        ``f(q, table_translation) -> (ok, clearance_m)``: the smallest signed distance of
        :class:`~pin_snake.task.Clearance` (arm and legs against the bay, and the self pairs)
        with the table translated, and whether it is >= ``margin``.
    """
    margin = number("margin", margin, "m", lo=0.0)
    cl = Clearance(arm, bay)

    def check(q, table_translation):
        d = float(cl.distances(q, table_translation=table_translation).min())
        return d >= margin, d

    check.clearance = cl
    check.distances = lambda q, t: cl.distances(q, table_translation=t)  # reach's hinge
    return check


@dataclass(frozen=True)
class FastenerReach:
    """One fastener's result.

    Attributes:
        id, type, position: the fastener's (:class:`~pin_snake.task.Fastener`).
        reached: a configuration puts the tool at it, collision-free with the margin.
        reason: None if reached, else one of "out of reach", "collision", "porthole",
            "joint range".
        head: the tool head used (reached) or that came closest.
        configuration: joint name -> angle [rad], every joint of the model (the table's
            tilts, the azimuth, the locked passive joints).
        table_translation: the hexapod table's translation [m] (x, y, z).
        clearance_m: the collision check's clearance [m] (None where no solution was checked).
        porthole_clearance_m: the mast's gap to the porthole's edge [m].
        position_error_m: the tool's distance from the fastener [m].
    """

    id: str
    type: str
    position: tuple[float, float, float]
    reached: bool
    reason: str | None
    head: str
    configuration: dict[str, float]
    table_translation: tuple[float, float, float]
    clearance_m: float | None
    porthole_clearance_m: float
    position_error_m: float

    def to_dict(self) -> dict:
        """Plain values."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["position"], d["table_translation"] = list(self.position), list(self.table_translation)
        return d


@dataclass(frozen=True)
class CoverageReport:
    """The fasteners of a bay, reached or not (:func:`coverage`).

    Attributes:
        model: the arm's name.
        bay: the bay.
        margin: the clearance asked [m].
        results: one per fastener, in the fasteners' order.
        heads: the tool heads used, by name.
        seconds: wall time [s].
    """

    model: str
    bay: BaySpec
    margin: float
    results: tuple[FastenerReach, ...]
    heads: dict[str, ToolHead] = field(repr=False)
    seconds: float = 0.0

    @property
    def share_reached(self) -> dict[str, float | None]:
        """Fraction reached per joint type (None for a type with no fastener)."""
        out = {}
        for t in JOINT_TYPES:
            rs = [r for r in self.results if r.type == t]
            out[t] = sum(r.reached for r in rs) / len(rs) if rs else None
        return out

    @property
    def fraction(self) -> float:
        """Fraction of every fastener reached."""
        return sum(r.reached for r in self.results) / max(len(self.results), 1)

    @property
    def reasons(self) -> dict[str, int]:
        """How many fasteners each reason leaves unreached."""
        return {k: sum(r.reason == k for r in self.results) for k in REASONS}

    @property
    def min_clearance_m(self) -> float | None:
        """The smallest clearance [m] over the reached fasteners (None if none)."""
        cs = [r.clearance_m for r in self.results if r.reached]
        return min(cs) if cs else None

    def to_dict(self) -> dict:
        """JSON-able summary and results."""
        return {
            "model": self.model,
            "margin_m": self.margin,
            "count": len(self.results),
            "fraction": self.fraction,
            "share_reached": self.share_reached,
            "reasons": self.reasons,
            "min_clearance_m": self.min_clearance_m,
            "seconds": self.seconds,
            "results": [r.to_dict() for r in self.results],
        }


def _candidates(f: Fastener) -> tuple[str, ...]:
    nz = f.approach[2]
    if abs(nz) < 0.5:
        return ("offset+", "offset-", "straight")
    return ("down+", "down-", "down") if nz > 0 else ("up+", "up-", "up")


def coverage(
    arm: Arm,
    bay: BaySpec | None = None,
    fasteners: list[Fastener] | None = None,
    *,
    margin: float = 0.01,
    seeds: int = 6,
    rng: int = 0,
) -> CoverageReport:
    """Reach every fastener with the collision check (the module's docstring).

    Args:
        arm: the loaded arm (its URDF must have the ``tool`` frame).
        bay: the bay (default :func:`bay_for` the arm).
        fasteners: the fasteners (default: the bay's at 25 mm).
        margin: the clearance asked of the collision check and the porthole [m] (>= 0).
        seeds: random starts of each reach (>= 1).
        rng: seed of the random starts.

    Returns:
        The :class:`CoverageReport`.
    """
    t0 = time.perf_counter()
    margin = number("margin", margin, "m", lo=0.0)
    bay = bay if bay is not None else bay_for(arm)
    items = _fasteners_of(bay) if fasteners is None else list(fasteners)
    heads = tool_heads(arm)
    arms, checks = {}, {}
    out = []
    for f in items:
        best = None
        for name in _candidates(f):
            if name not in arms:
                arms[name] = with_head(arm, heads[name], margin + TIP_GAP)
                checks[name] = collision_checker(arms[name], bay, margin)
            r = reach(
                arms[name],
                f.position,
                f.tool_direction,
                clearance=margin,
                collision_free=checks[name],
                seeds=seeds,
                rng=rng,
            )
            if best is None or _rank(r) < _rank(best[1]):
                best = (name, r)
            if r.reachable:
                break
        out.append(_fastener_reach(arm, f, *best))
    return CoverageReport(
        arm.name, bay, margin, tuple(out), heads, seconds=time.perf_counter() - t0
    )


def _fasteners_of(bay: BaySpec) -> list[Fastener]:
    return _bay_fasteners(bay)


def _rank(r) -> int:
    order = (None, "collision", "porthole", "joint range", "out of reach")
    return order.index(r.reason)


def _fastener_reach(arm: Arm, f: Fastener, head: str, r) -> FastenerReach:
    m = arm.model
    config = {m.names[j]: float(r.q[m.joints[j].idx_q]) for j in range(1, m.njoints)}
    return FastenerReach(
        id=f.id,
        type=f.type,
        position=tuple(float(v) for v in f.position),
        reached=bool(r.reachable),
        reason=r.reason,
        head=head,
        configuration=config,
        table_translation=tuple(float(v) for v in r.table_translation),
        clearance_m=r.clearance_m,
        porthole_clearance_m=float(r.porthole_clearance_m),
        position_error_m=float(r.position_error_m),
    )


# ----------------------------------------------------------------------------- verify
@dataclass(frozen=True)
class VerifyReport:
    """The independent check of a coverage report (:func:`verify`).

    Attributes:
        checked: the reached fasteners checked.
        failures: (fastener id, what failed) for each that failed.
        max_position_error_m: the largest tool-to-fastener distance found [m].
        min_distance_m: the smallest arm/leg-to-bay distance found [m].
    """

    checked: int
    failures: tuple[tuple[str, str], ...]
    max_position_error_m: float
    min_distance_m: float

    @property
    def passed(self) -> bool:
        """Every reached fastener passed."""
        return not self.failures


def verify(arm: Arm, bay: BaySpec, report: CoverageReport, tol: float = 1e-3) -> VerifyReport:
    """Check every reached fastener of ``report`` without :mod:`.reach` or :class:`Clearance`.

    A fresh ``pin.buildModelFromUrdf`` of the arm's URDF (``buildModelFromXML`` of its text if
    it has no file) puts the tool, the report's head on the last link, with the table
    translation added, within ``tol`` of the fastener, along its ``tool_direction`` (1 mrad),
    the joints within the URDF's limits; coal objects built here from the URDF's
    ``<collision>`` elements, the head's nose, the hexapod's legs and the bay's parts find no
    contact (``coal.collide``) and every arm/leg-to-bay distance (``coal.distance``) >= the
    report's margin.  Self contact is not re-checked here.
    """
    src = Path(arm.source.split("#")[0])
    model = pin.buildModelFromUrdf(str(src)) if src.is_file() else pin.buildModelFromXML(arm.urdf)
    data = model.createData()
    arm_geoms = _urdf_geoms(arm.urdf, model)
    parts = [_part_geom(p) for p in bay.parts()]
    dirs = {f.id: f.tool_direction for f in _fasteners_of(bay)}
    hexapod = Hexapod() if len(arm.tilt_joints) == 2 else None
    failures, worst_pos, worst_d, checked = [], 0.0, math.inf, 0
    for r in report.results:
        if not r.reached:
            continue
        checked += 1
        q = np.array([r.configuration[model.names[j]] for j in range(1, model.njoints)])
        t = np.asarray(r.table_translation)
        pin.framesForwardKinematics(model, data, q)
        head = report.heads[r.head]
        tip = data.oMf[model.getFrameId(head.link)] * head.placement()
        err = float(np.linalg.norm(tip.translation + t - np.asarray(r.position)))
        worst_pos = max(worst_pos, err)
        why = []
        if err > tol:
            why.append(f"tool {err * 1e3:.3f} mm from the fastener")
        if r.id in dirs and float(tip.rotation[:, 2] @ np.asarray(dirs[r.id])) < math.cos(1e-3):
            why.append("tool axis off the approach")
        lo, hi = model.lowerPositionLimit - 1e-9, model.upperPositionLimit + 1e-9
        if np.any(q < lo) or np.any(q > hi):
            why.append("a joint beyond its limit")
        objs = _placed(model, data, arm_geoms, t) + [_nose(head, tip, t, report.margin)]
        if hexapod is not None:
            objs += _legs(model, data, hexapod, t)
        d = _min_distance(objs, parts)
        worst_d = min(worst_d, d)
        if _any_contact(objs, parts):
            why.append("contact with the bay")
        if d < report.margin - 1e-6:
            why.append(f"clearance {d * 1e3:.2f} mm < the margin")
        if why:
            failures.append((r.id, "; ".join(why)))
    return VerifyReport(checked, tuple(failures), worst_pos, worst_d)


def _floats(s: str | None, n: int = 3) -> np.ndarray:
    return np.array([float(v) for v in s.split()]) if s else np.zeros(n)


def _urdf_geoms(urdf: str, model) -> list[tuple[int, pin.SE3, object]]:
    """(frame id, placement in the link, coal shape) of every ``<collision>`` of the URDF."""
    out = []
    for link in ET.fromstring(urdf).findall("link"):
        for el in link.findall("collision"):
            o = el.find("origin")
            xyz = _floats(None if o is None else o.get("xyz"))
            rpy = _floats(None if o is None else o.get("rpy"))
            g = el.find("geometry")[0]
            if g.tag == "box":
                shape = coal.Box(*_floats(g.get("size")))
            elif g.tag == "cylinder":
                shape = coal.Cylinder(float(g.get("radius")), float(g.get("length")))
            elif g.tag == "sphere":
                shape = coal.Sphere(float(g.get("radius")))
            else:
                raise DataError(f"verify: unsupported collision geometry {g.tag!r}")
            fid = model.getFrameId(link.get("name"))
            out.append((fid, pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz), shape))
    return out


def _tf(m: pin.SE3, t) -> coal.Transform3s:
    return coal.Transform3s(m.rotation, m.translation + np.asarray(t))


def _placed(model, data, geoms, t) -> list:
    return [(shape, _tf(data.oMf[fid] * local, t)) for fid, local, shape in geoms]


def _nose(head: ToolHead, tip: pin.SE3, t, margin: float):
    length = head.nose - (margin + TIP_GAP)
    local = pin.SE3(np.eye(3), np.array([0.0, 0.0, -(margin + TIP_GAP + length / 2)]))
    return coal.Cylinder(NOSE_RADIUS, length), _tf(tip * local, t)


def _legs(model, data, hexapod: Hexapod, t) -> list:
    table = data.oMf[model.getFrameId("table")]
    base, top = hexapod.anchors()
    out = []
    for a, b in zip(base, top @ table.rotation.T + table.translation + t, strict=True):
        axis = b - a
        length = float(np.linalg.norm(axis))
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        rot = np.column_stack([x, np.cross(z, x), z])
        out.append((coal.Capsule(LEG_RADIUS, length), coal.Transform3s(rot, (a + b) / 2)))
    return out


def _part_geom(p):
    if p.is_box:
        return coal.Box(*p.size), coal.Transform3s(np.eye(3), p.center)
    pts = [np.asarray(v) - p.center for v in p.vertices]
    return coal.Convex.convexHull(pts, False, None), coal.Transform3s(np.eye(3), p.center)


def _min_distance(objs, parts) -> float:
    best = math.inf
    for ga, ta in objs:
        for gb, tb in parts:
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            best = min(best, coal.distance(ga, ta, gb, tb, req, res))
    return best


def _any_contact(objs, parts) -> bool:
    for ga, ta in objs:
        for gb, tb in parts:
            req, res = coal.CollisionRequest(), coal.CollisionResult()
            if coal.collide(ga, ta, gb, tb, req, res):
                return True
    return False
