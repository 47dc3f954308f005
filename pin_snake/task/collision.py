"""Collision and clearance between the arm and the wing-box bay, with coal through Pinocchio.

One ``pin.GeometryModel`` holds the arm's collision geometry (the URDF's ``<collision>``
elements: the table, the neck's mast through the porthole, every link's C-channel and joint
units, the payload), the hexapod's six legs (capsules between the base anchors and the
table's, placed at every configuration from :class:`pin_snake.kinematics.Hexapod`), and the
bay's parts (:meth:`BaySpec.parts`) as fixed objects on the universe joint.  Distances are
coal's signed distances (GJK, EPA inside: negative = penetration depth).

Pairs checked: every arm object against every bay part, and, with ``self_collision``, every
pair of arm objects on non-adjacent bodies (a body and its parent share a joint axis and
their joint units overlap the neighbouring channel by design, so adjacent pairs are skipped;
nested channels two apart are kept: folded, they are nested with a few millimetres between
them, and a link swinging out must not cut through its grandparent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import coal
import numpy as np
import pinocchio as pin

from .._checks import number
from ..errors import RangeError
from ..kinematics import Hexapod
from ..model import Arm
from ._sampling import _refine_path, _trace
from .bay import BaySpec, default_bay

__all__ = ["Clearance", "ClearanceReport", "ClearanceTrace", "PortholePass", "bay_for"]

#: radius of a hexapod leg's capsule [m] (ours)
LEG_RADIUS = 0.02
#: a self pair this near or nearer at the fold [m] is in contact by design (allowed)
ALLOWED_AT_FOLD = 1e-6


def arm_plane_z(arm: Arm) -> float:
    """World z [m] of the arm's plane: joint 2's height at the neutral configuration."""
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, pin.neutral(arm.model))
    return float(d.oMi[arm.joint_id(arm.passive_joints[0])].translation[2])


def bay_for(arm: Arm, spec: BaySpec | None = None) -> BaySpec:
    """``spec`` (default :func:`default_bay`) placed for ``arm``.

    Its ``arm_plane_z`` is set to the arm's plane, as the viewer places its wing-box.
    """
    return replace(spec or default_bay(), arm_plane_z=arm_plane_z(arm))


@dataclass(frozen=True)
class ClearanceReport:
    """The clearance at one configuration.

    Attributes:
        min_distance_m: the smallest signed distance [m] over the pairs checked (negative:
            penetration depth).
        pair: the two bodies that set it, ``("link4", "rib_inboard")`` (arm body first).
        in_collision: ``min_distance_m < 0``.
        objects: the two geometry objects that set it (``"payload_0"``, ``"rib_inboard/web"``).
        bay_distance_m, bay_pair: the same over the arm-bay pairs only.
        self_distance_m, self_pair: the same over the self pairs only (None without them).
    """

    min_distance_m: float
    pair: tuple[str, str]
    in_collision: bool
    objects: tuple[str, str]
    bay_distance_m: float
    bay_pair: tuple[str, str]
    self_distance_m: float | None = None
    self_pair: tuple[str, str] | None = None


@dataclass(frozen=True)
class ClearanceTrace:
    """The clearance along a run (:meth:`Clearance.along`).

    Attributes:
        t: the times evaluated [s], shape (K,), sorted (the run's samples checked and the
            refinement's points between them).
        min_distance_m: the smallest distance at each, shape (K,) [m].
        worst_m: the smallest of them [m]; ``t_worst`` [s] its time, ``pair`` its bodies.
        lower_bound_m: a certified lower bound [m] of the distance over the whole run (within
            the motion model of :meth:`Clearance.along`).
        certified: every interval was either proved clear of ``margin`` or resolved to within
            ``tol`` (no interval was left at the refinement's depth limit).
        in_collision: ``worst_m < 0``.
        margin, tol: the arguments [m].
        guarantee: what the numbers guarantee, in words.
    """

    t: np.ndarray
    min_distance_m: np.ndarray
    worst_m: float
    t_worst: float
    pair: tuple[str, str]
    lower_bound_m: float
    certified: bool
    in_collision: bool
    margin: float
    tol: float
    guarantee: str = field(repr=False)


@dataclass(frozen=True)
class PortholePass:
    """The folded arm through the porthole (:meth:`Clearance.porthole_pass`).

    Attributes:
        offset: the horizontal offset (x, y) [m] of the arm while it rises through the hole.
        lift_m: how far below its working height the pass starts [m].
        min_distance_m: the smallest arm-bay distance over the pass [m] (certified to
            ``tol``); ``pair`` its bodies, ``at`` where ("rise" at height dz [m] or "slide" at
            fraction s of the move back to the working position).
        lower_bound_m: certified lower bound [m] over the pass.
        mast_distance_m: link 1's mast (the neck) to the lower skin, over the pass [m].
        folded_distance_m: the folded links (link 2 ... n, and link 1's channel) to the lower
            skin over the pass [m].
        in_collision: ``lower_bound_m < 0``.
    """

    offset: tuple[float, float]
    lift_m: float
    min_distance_m: float
    pair: tuple[str, str]
    at: tuple[str, float]
    lower_bound_m: float
    mast_distance_m: float
    folded_distance_m: float
    in_collision: bool


class Clearance:
    """The arm's and a bay's collision geometry, and the clearance between them.

    Args:
        arm: the loaded arm.
        bay: the bay (default: :func:`bay_for` the arm, the default bay at the arm's plane).
        self_collision: also check non-adjacent arm bodies against each other (the module).
        legs: add the hexapod's legs (an arm with two tilt joints only).
    """

    def __init__(
        self, arm: Arm, bay: BaySpec | None = None, *, self_collision: bool = True, legs=True
    ):
        self.arm = arm
        self.bay = bay if bay is not None else bay_for(arm)
        model = arm.model
        gm = pin.buildGeomFromUrdfString(model, arm.urdf, pin.GeometryType.COLLISION)
        self.body = [model.frames[g.parentFrame].name for g in gm.geometryObjects]
        n_urdf = gm.ngeoms
        self.hexapod = Hexapod() if legs and len(arm.tilt_joints) == 2 else None
        self.legs = []
        if self.hexapod is not None:
            for k in range(6):
                go = pin.GeometryObject(
                    f"leg{k}", 0, 0, pin.SE3.Identity(), coal.Capsule(LEG_RADIUS, 0.4)
                )
                self.legs.append(gm.addGeometryObject(go))
                self.body.append(f"leg{k}")
        self.n_arm = gm.ngeoms
        for part in self.bay.parts():
            gm.addGeometryObject(_bay_object(part))
            self.body.append(part.body)
        self.names = _urdf_names(arm.urdf, gm) + [g.name for g in gm.geometryObjects[n_urdf:]]
        bay_pairs = [(a, b) for a in range(self.n_arm) for b in range(self.n_arm, gm.ngeoms)]
        self_pairs = _self_pairs(model, gm, self.n_arm, self.legs) if self_collision else []
        self.allowed: dict[tuple[str, str], float] = {}
        if self_pairs:  # pairs in contact at the fold are in contact by design: allowed
            d_fold = _pair_distances(model, gm, self_pairs, self.legs, self.hexapod)
            self.allowed = {
                (self.names[a], self.names[b]): float(d)
                for (a, b), d in zip(self_pairs, d_fold, strict=True)
                if d <= ALLOWED_AT_FOLD
            }
            self_pairs = [p for p, d in zip(self_pairs, d_fold, strict=True) if d > ALLOWED_AT_FOLD]
        for a, b in bay_pairs + self_pairs:
            gm.addCollisionPair(pin.CollisionPair(a, b))
        self.n_bay_pairs = len(bay_pairs)
        self.pairs = np.array(bay_pairs + self_pairs, dtype=int).reshape(-1, 2)
        self.geom = gm
        self.gdata = pin.GeometryData(gm)
        self.data = model.createData()
        self.lever = _lever_arms(model, gm, self.n_arm, self.legs, arm, self.hexapod)
        self.pair_lever = (
            self.lever[self.pairs[:, 0]]
            + np.vstack([self.lever, np.zeros((gm.ngeoms - self.n_arm, model.nv))])[
                self.pairs[:, 1]
            ]
        )

    # ------------------------------------------------------------------ distances
    def distances(self, q, base: np.ndarray | None = None, table_translation=None) -> np.ndarray:
        """Signed distance [m] of every pair (``self.pairs`` order) at configuration ``q``.

        Args:
            q: the arm's full configuration [rad], shape (model.nq,).
            base: a translation [m], shape (3,), applied to the whole arm, legs included (the
                porthole pass).
            table_translation: the hexapod table's translation [m], shape (3,), as
                :func:`~pin_snake.task.reach` reports it: every arm object at ``t + oMg``, the
                legs between their fixed base anchors and the translated table's.
        """
        q = np.asarray(q, float)
        if q.shape != (self.arm.model.nq,):
            raise RangeError(f"q has shape {q.shape}, expected ({self.arm.model.nq},)")
        pin.updateGeometryPlacements(self.arm.model, self.data, self.geom, self.gdata, q)
        if table_translation is not None:
            shift = pin.SE3(np.eye(3), np.asarray(table_translation, float))
            for i in range(self.n_arm):
                if i not in self.legs:
                    self.gdata.oMg[i] = shift * self.gdata.oMg[i]
        if self.legs:
            t = np.zeros(3) if table_translation is None else np.asarray(table_translation, float)
            self._place_legs(t)
        if base is not None:
            shift = pin.SE3(np.eye(3), np.asarray(base, float))
            for i in range(self.n_arm):
                self.gdata.oMg[i] = shift * self.gdata.oMg[i]
        pin.computeDistances(self.geom, self.gdata)
        return np.array([r.min_distance for r in self.gdata.distanceResults])

    def _place_legs(self, t) -> None:
        table = self.arm.model.getFrameId("table")
        pin.updateFramePlacement(self.arm.model, self.data, table)
        rot = self.data.oMf[table].rotation
        tr = self.data.oMf[table].translation + t
        base, top = self.hexapod.anchors()
        for k, gid in enumerate(self.legs):
            a, b = base[k], rot @ top[k] + tr
            axis = b - a
            length = float(np.linalg.norm(axis))
            self.geom.geometryObjects[gid].geometry.halfLength = length / 2
            self.gdata.oMg[gid] = pin.SE3(_z_to(axis / length), (a + b) / 2)

    def _report(self, d: np.ndarray) -> ClearanceReport:
        k = int(np.argmin(d))
        nb = self.n_bay_pairs
        kb = int(np.argmin(d[:nb]))
        ks = nb + int(np.argmin(d[nb:])) if len(d) > nb else None
        return ClearanceReport(
            min_distance_m=float(d[k]),
            pair=self._bodies(k),
            in_collision=bool(d[k] < 0),
            objects=tuple(self.names[i] for i in self.pairs[k]),
            bay_distance_m=float(d[kb]),
            bay_pair=self._bodies(kb),
            self_distance_m=None if ks is None else float(d[ks]),
            self_pair=None if ks is None else self._bodies(ks),
        )

    def _bodies(self, k: int) -> tuple[str, str]:
        a, b = self.pairs[k]
        return self.body[a], self.body[b]

    def at(self, q, table_translation=None) -> ClearanceReport:
        """The clearance at configuration ``q`` [rad], shape (model.nq,).

        ``table_translation`` [m], shape (3,): the hexapod table's, as in :meth:`distances`.
        """
        return self._report(self.distances(q, table_translation=table_translation))

    # ------------------------------------------------------------------ along a run
    def along(self, result, margin: float = 0.005, tol: float = 1e-4, stride: int = 16):
        """The clearance along a simulated run, with no contact missed between samples.

        The motion between two recorded samples is the cubic Hermite interpolant of the
        recorded (q, dq) at them (the integrator's dense output).  On an interval [ta, tb] of
        length h, every point of an arm object g moves no faster than
        V_g = sum_i R_gi max|dq_i|, with R_gi a configuration-independent lever arm (the
        lengths of the joint-to-joint offsets from joint i out to g's body plus g's bounding
        radius about its joint) and max|dq_i| the exact maximum of the interpolant's
        derivative over the interval (for an interval of several samples, the largest over
        its pieces).  The bay is fixed, so a pair's distance d is V-Lipschitz (V_a + V_b for a
        self pair) and on the interval d >= (d(ta) + d(tb) - V h) / 2.  An interval whose bound
        is >= ``margin`` is clear; one whose bound is within ``tol`` of its smaller end value
        is resolved (the minimum there is known to ``tol``); any other is bisected (at a
        recorded sample while it spans several, at the interpolant's midpoint inside one).
        Hence the run's true minimum lies in [``lower_bound_m``, ``worst_m``]; it is below
        ``margin`` only where the trace says so, to within ``tol``.

        Args:
            result: a :class:`~pin_snake.sim.SimulationResult` of this arm (``t``, ``q``,
                ``dq``, ``names``).
            margin: the clearance to prove [m] (>= 0).
            tol: the resolution of a minimum below ``margin`` [m] (> 0).
            stride: recorded samples per first interval (>= 1).

        Returns:
            The :class:`ClearanceTrace`.
        """
        margin = number("margin", margin, "m", lo=0.0)
        tol = number("tol", tol, "m", lo=0.0, lo_open=True)
        stride = int(number("stride", stride, lo=1, integer=True))
        t, q, dq = _run_states(self.arm, result)
        return ClearanceTrace(**_trace(self, t, q, dq, margin, tol, stride))

    # ------------------------------------------------------------------ porthole
    def porthole_pass(self, q=None, offset=None, tol: float = 1e-4, step: float = 0.01):
        """The folded arm raised through the porthole, then slid to its working position.

        The deployment's entry (2.1): the arm, folded at ``q`` (default every joint at 0), is
        raised vertically from below the lower skin (its top ``0.01`` m below the skin's
        outer face) to its working height, offset horizontally by ``offset`` (default: the
        centre of the bounding box of the neck and the links' objects moved onto the
        porthole's centre, as :func:`pin_snake.models.porthole_margin` centres the folded
        footprint); then slid at working height back to offset 0 (the mast stays in the
        hole).  The path is a pure translation, so every distance is 1-Lipschitz in the path
        length: samples every ``step`` m, bisected where (d_a + d_b - h) / 2 < 0 and not
        resolved to ``tol``, certify the minimum to ``tol``.

        Returns:
            The :class:`PortholePass`.
        """
        q = pin.neutral(self.arm.model) if q is None else np.asarray(q, float)
        if offset is None:
            offset = -self._folded_centre(q)
        off = np.array([offset[0], offset[1], 0.0])
        top = self._arm_top(q)
        lift = top - (self.bay.skins_z[0] - self.bay.skin_thickness) + 0.01
        nb = self.n_bay_pairs

        def rise(s):  # s in [0, lift]: height below working height is lift - s
            return self.distances(q, off + [0, 0, s - lift])[:nb]

        def slide(s):  # s in [0, |off|]
            n = float(np.linalg.norm(off))
            return self.distances(q, off * (1 - s / n) if n > 0 else off)[:nb]

        legs = [("rise", rise, lift), ("slide", slide, float(np.linalg.norm(off)))]
        best = (math.inf, None, None)
        lb_all, mast, folded = math.inf, math.inf, math.inf
        is_mast = np.array([self.body[a] == "neck" for a, _ in self.pairs[:nb]])
        is_link = np.array([self.body[a].startswith("link") for a, _ in self.pairs[:nb]])
        skin = np.array([self.body[b] == "lower_skin" for _, b in self.pairs[:nb]])
        for name, f, length in legs:
            ss, ds, lb = _refine_path(f, length, step, tol)
            lb_all = min(lb_all, lb)
            k = int(np.argmin(ds.min(axis=1)))
            kk = int(np.argmin(ds[k]))
            if ds[k, kk] < best[0]:
                best = (float(ds[k, kk]), self._bodies(kk), (name, float(ss[k])))
            mast = min(mast, float(ds[:, is_mast & skin].min()))
            folded = min(folded, float(ds[:, is_link & skin].min()))
        return PortholePass(
            offset=(float(off[0]), float(off[1])),
            lift_m=float(lift),
            min_distance_m=best[0],
            pair=best[1],
            at=best[2],
            lower_bound_m=float(lb_all),
            mast_distance_m=mast,
            folded_distance_m=folded,
            in_collision=bool(lb_all < 0),
        )

    def _boxes(self, q, keep) -> np.ndarray:
        """World AABB corners of the arm objects whose body passes ``keep``, shape (2, 3)."""
        self.distances(q)
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for i in range(self.n_arm):
            if not keep(self.body[i]):
                continue
            g = self.geom.geometryObjects[i].geometry
            g.computeLocalAABB()
            box = g.aabb_local
            corners = np.array(
                [[box.min_[0] if a else box.max_[0], box.min_[1] if b else box.max_[1],
                  box.min_[2] if c else box.max_[2]]
                 for a in (0, 1) for b in (0, 1) for c in (0, 1)]
            )  # fmt: skip
            w = np.array([self.gdata.oMg[i].act(c) for c in corners])
            lo, hi = np.minimum(lo, w.min(axis=0)), np.maximum(hi, w.max(axis=0))
        return np.array([lo, hi])

    def _folded_centre(self, q) -> np.ndarray:
        box = self._boxes(q, lambda b: b == "neck" or b.startswith("link"))
        return (box[0, :2] + box[1, :2]) / 2

    def _arm_top(self, q) -> float:
        return float(self._boxes(q, lambda b: True)[1, 2])


# ---------------------------------------------------------------------- helpers
def _urdf_names(urdf: str, gm) -> list[str]:
    """``"<link>/<collision name>"`` of the URDF's collision objects, in Pinocchio's order."""
    import xml.etree.ElementTree as ET

    per_link = {
        link.get("name"): [c.get("name") for c in link.findall("collision")]
        for link in ET.fromstring(urdf).findall("link")
    }
    out = []
    for g in gm.geometryObjects:
        link, _, k = g.name.rpartition("_")
        names = per_link.get(link, [])
        ok = k.isdigit() and int(k) < len(names) and names[int(k)]
        out.append(f"{link}/{names[int(k)]}" if ok else g.name)
    return out


def _pair_distances(model, gm, pairs, legs, hexapod) -> np.ndarray:
    """Distances [m] of ``pairs`` of arm objects at the folded configuration (legs ignored)."""
    data, gd = model.createData(), pin.GeometryData(gm)
    pin.updateGeometryPlacements(model, data, gm, gd, pin.neutral(model))
    out = []
    for a, b in pairs:
        if a in legs or b in legs:
            out.append(math.inf)
            continue
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        ga, gb = gm.geometryObjects[a].geometry, gm.geometryObjects[b].geometry
        ta, tb = (coal.Transform3s(gd.oMg[i].rotation, gd.oMg[i].translation) for i in (a, b))
        out.append(coal.distance(ga, ta, gb, tb, req, res))
    return np.array(out)


def _bay_object(part) -> pin.GeometryObject:
    """A bay part as a geometry object on the universe joint."""
    if part.is_box:
        geom = coal.Box(*[float(v) for v in part.size])
        placement = pin.SE3(np.eye(3), part.center)
    else:
        c = part.center
        geom = coal.Convex.convexHull([np.asarray(v) - c for v in part.vertices], False, None)
        placement = pin.SE3(np.eye(3), c)
    return pin.GeometryObject(part.name, 0, 0, placement, geom)


def _z_to(u: np.ndarray) -> np.ndarray:
    """A rotation taking +z onto the unit vector u."""
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(z, u), float(z @ u)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def _ancestors(model: pin.Model, j: int) -> list[int]:
    out = []
    while j > 0:
        out.append(j)
        j = model.parents[j]
    return out


def _self_pairs(model, gm, n_arm, legs) -> list[tuple[int, int]]:
    """Arm object pairs on non-adjacent bodies (neither joint is the other's or its parent)."""
    table = model.parents[model.getJointId("azimuth")]  # the joint that moves the table
    out = []
    for a in range(n_arm):
        for b in range(a + 1, n_arm):
            if a in legs or b in legs:
                other = b if a in legs else a
                if b in legs and a in legs:
                    continue
                if gm.geometryObjects[other].parentJoint == table:
                    continue
                out.append((a, b))
                continue
            ja, jb = gm.geometryObjects[a].parentJoint, gm.geometryObjects[b].parentJoint
            if ja == jb or model.parents[ja] == jb or model.parents[jb] == ja:
                continue
            out.append((a, b))
    return out


def _lever_arms(model, gm, n_arm, legs, arm, hexapod) -> np.ndarray:
    """Lever arms R [m], shape (n_arm, nv).

    R[g, i] bounds the distance of any point of object g from joint i's axis in every
    configuration (zero where joint i does not move g).
    """
    r = np.zeros((n_arm, model.nv))
    tilt = [model.joints[arm.joint_id(n)].idx_v for n in arm.tilt_joints]
    for g in range(n_arm):
        if g in legs:
            base, top = hexapod.anchors()
            lmin = float(np.min(np.linalg.norm(top - base, axis=1))) - hexapod.stroke
            r[g, tilt] = float(np.max(np.linalg.norm(top, axis=1))) * (1 + LEG_RADIUS / lmin)
            continue
        go = gm.geometryObjects[g]
        go.geometry.computeLocalAABB()
        reach = np.linalg.norm(go.placement.act(go.geometry.aabb_center)) + go.geometry.aabb_radius
        chain = 0.0
        for j in _ancestors(model, go.parentJoint):
            r[g, model.joints[j].idx_v] = chain + reach
            chain += float(np.linalg.norm(model.jointPlacements[j].translation))
    return r


def _run_states(arm: Arm, result):
    """(t, q, dq) of a run in the arm's configuration order, shapes (N,), (N, nq), (N, nv)."""
    names = list(result.names)
    cols = []
    for j in range(1, arm.model.njoints):
        n = arm.model.names[j]
        if n not in names:
            raise RangeError(f"the run has no joint {n!r}; its joints are {names}")
        cols.append(names.index(n))
    t = np.asarray(result.t, float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
        raise RangeError(f"the run's times must be increasing, at least 2 (got {t.shape})")
    return t, np.asarray(result.q, float)[:, cols], np.asarray(result.dq, float)[:, cols]
