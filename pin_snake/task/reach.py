"""Reach (issue 15): configurations that put the tool at a fastener along its approach.

The arm's links are deployed by gravity and locked (2.4); the hexapod table then tilts and
translates to move the end-effector between fasteners (2.6, Fig. 2-8(b)), within the legs'
strokes and "limited by the size of the access porthole".  A reach configuration is
therefore every joint of the model (the table's tilts, the azimuth, the locked passive
joints) plus, on the hexapod, the table's translation.

Conventions:

* World frame: the models' base frame (z up, the tilt pivot at the origin with the table
  level and untranslated; the folded arm along +x; :class:`~pin_snake.viz.WingBox`'s frame).
* Tool: the ``tool`` frame of the URDF (:func:`pin_snake.models.tool_placement`), at the far
  end of the last channel on its axis, its z axis out of the channel along the link.
* Approach: a unit vector, the direction the tool moves along to reach the fastener; the
  tool's z axis must point along it (the tool advances along +z into the fastener).  A
  :class:`~pin_snake.task.Fastener`'s ``approach`` is the opposite (its face's normal into the
  bay): pass its ``tool_direction`` (``-approach``).
* Table translation ``t``: the displacement of the tilt pivot; a point of the arm is at
  ``t + oMf.act(p)`` with ``oMf`` Pinocchio's placement of the model at ``q``.
* Porthole (:class:`Porthole`): the ellipse in the lower skin the mast (the ``neck``
  cylinder on the azimuth axis, link 1's part in the skin) passes through.  Its clearance is
  the gap between the mast's section in the skin plane and the ellipse's edge (the section of
  a cylinder of radius r tilted by theta is bounded by the circle of radius r / cos(theta)).

The solver is a projected Levenberg-Marquardt (damped least squares) on the tool's position
and axis residuals with Pinocchio's frame Jacobian, joint limits from the URDF as bounds, and
hinge penalties (finite-difference Jacobians) for the porthole and the hexapod's leg strokes
(:class:`~pin_snake.kinematics.Hexapod`).  A failure is explained by relaxing the constraints
one by one: "porthole" (found once the porthole is ignored), "joint range" (found once the
joint limits and leg strokes are widened), "collision" (found, but every solution collides),
else "out of reach".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._checks import number
from ..errors import ModelError, RangeError
from ..kinematics import Hexapod
from ..model import Arm
from ..models.spec import PORTHOLE_AXES

__all__ = ["Porthole", "ReachResult", "reach", "reach_all"]

#: why a fastener is not reached
REASONS = ("out of reach", "collision", "porthole", "joint range")

_W_AXIS = 0.3  # weight of the axis residual [m/rad]: 1 mrad counts as 0.3 mm
_K_HINGE = 30.0  # weight of the porthole and leg penalties
_INNER = 5e-4  # the penalties aim for this much margin [m]; acceptance is at 0
_RELAXED_TILT = 0.5 * math.pi - 1e-3  # tilt bound [rad] with the joint limits relaxed
_K_CLEAR = 10.0  # weight of the collision hinge
_BAND = 0.004  # the collision hinge aims for this much beyond the clearance asked [m]
_POLISH = 8  # colliding solutions re-solved with the collision hinge, at most


@dataclass(frozen=True)
class Porthole:
    """The access porthole in the lower skin (2.1: 0.46 m x 0.25 m, roughly elliptical).

    Attributes:
        axes: full axes (along world x, along world y) [m].
        center: centre (x, y) in the world [m] (the tilt pivot's vertical by default).
        below_arm: depth of the lower skin below the arm's mid-plane with the table level [m]
            (:class:`~pin_snake.viz.WingBox`'s ``skin_below_arm``).

    Raises:
        RangeError: an axis not > 0, a centre or depth not finite, a depth < 0.
    """

    axes: tuple[float, float] = PORTHOLE_AXES
    center: tuple[float, float] = (0.0, 0.0)
    below_arm: float = 0.13

    def __post_init__(self) -> None:
        if len(self.axes) != 2 or len(self.center) != 2:
            raise RangeError(
                f"Porthole axes = {self.axes!r}, center = {self.center!r} must be pairs [m]"
            )
        for i, a in enumerate(self.axes):
            number(f"Porthole.axes[{i}]", a, "m", lo=0.0, lo_open=True)
        for i, c in enumerate(self.center):
            number(f"Porthole.center[{i}]", c, "m")
        number("Porthole.below_arm", self.below_arm, "m", lo=0.0)

    def edge_distance(self, xy) -> float:
        """Signed distance from a point to the ellipse's edge: > 0 inside, < 0 outside.

        Args:
            xy: the point (x, y) in the world [m].

        Returns:
            The distance [m] to the nearest point of the edge (sampled, then refined by
            Newton steps on the edge's parameter).
        """
        a, b = self.axes[0] / 2, self.axes[1] / 2
        p = np.asarray(xy, float) - self.center
        s = np.linspace(0.0, 2 * math.pi, 64, endpoint=False)
        d2 = (a * np.cos(s) - p[0]) ** 2 + (b * np.sin(s) - p[1]) ** 2
        u = float(s[int(np.argmin(d2))])
        for _ in range(6):
            e = np.array([a * math.cos(u), b * math.sin(u)])
            de = np.array([-a * math.sin(u), b * math.cos(u)])
            f = (e - p) @ de
            df = de @ de - (e - p) @ e
            if df <= 0:
                break
            u -= f / df
        e = np.array([a * math.cos(u), b * math.sin(u)])
        dist = float(np.linalg.norm(e - p))
        return dist if (p[0] / a) ** 2 + (p[1] / b) ** 2 < 1.0 else -dist


@dataclass(frozen=True)
class ReachResult:
    """The configuration that puts the tool at a fastener, or why none does.

    Attributes:
        reachable: a configuration meets every constraint (the tool within ``tol`` of the
            fastener and its axis within ``approach_tol`` of the approach, the joints and the
            legs within their ranges, the mast inside the porthole, and collision-free if a
            check was given).
        reason: None if reachable, else one of "out of reach", "collision", "porthole",
            "joint range".
        q: the configuration [rad], every joint of the model, shape (model.nq,): the best one
            found (for a failure, the one that came closest under the relaxed constraints).
        table_translation: the hexapod table's translation [m], shape (3,) (zeros on a
            fixed-axis arm or with ``translate=False``).
        position_error_m: distance of the tool point from the fastener [m].
        approach_error_rad: angle between the tool's z axis and the approach [rad].
        clearance_m: the collision check's clearance [m], None without a check (then nothing
            is claimed about collisions).
        porthole_clearance_m: gap between the mast and the porthole's edge [m] (< 0: outside).
        leg_margin_m: the least stroke left on any hexapod leg [m] (< 0: beyond its stroke),
            None on a fixed-axis arm.
        names: the model's joint names, in the order of ``q``.
    """

    reachable: bool
    reason: str | None
    q: np.ndarray = field(repr=False)
    table_translation: np.ndarray = field(repr=False)
    position_error_m: float
    approach_error_rad: float
    clearance_m: float | None
    porthole_clearance_m: float
    leg_margin_m: float | None
    names: tuple[str, ...] = field(repr=False, default=())


# --------------------------------------------------------------------------------------
# the problem: variables x = (q, t), residuals, margins
# --------------------------------------------------------------------------------------
class _Problem:
    """Scratch data of one reach problem (its own Pinocchio data: never shared)."""

    def __init__(self, arm, position, approach, porthole, hexapod, translate):
        m = arm.model
        if not m.existFrame("tool"):
            raise ModelError(
                f"model {arm.name!r} has no 'tool' frame: regenerate its URDF with "
                "pin_snake.models.build_urdf (it adds one at the last link's end)"
            )
        self.arm, self.model, self.data = arm, m, m.createData()
        self.fid = m.getFrameId("tool")
        self.target, self.approach = position, approach
        self.nq = m.nq
        self.hexapod = hexapod if len(arm.tilt_joints) == 2 else None
        self.translate = bool(translate) and self.hexapod is not None
        self.neck = m.getFrameId("neck")
        self.table = m.getFrameId("table")
        self.radius = _mast_radius(arm)
        pin.framesForwardKinematics(m, self.data, pin.neutral(m))
        self.skin_z = float(self.data.oMf[m.getFrameId("link1")].translation[2])
        self.skin_z -= porthole.below_arm
        self.porthole = porthole
        if self.hexapod is not None:
            self.legs0 = self.hexapod.nominal()
            self.anchors = self.hexapod.anchors()
        # the variables the margins depend on: tilts and translation
        self.tilt_idx = [m.joints[arm.joint_id(n)].idx_q for n in arm.tilt_joints]
        self.margin_idx = self.tilt_idx + ([self.nq, self.nq + 1, self.nq + 2] * self.translate)

    def bounds(self, relaxed: bool) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of x: the URDF's limits, or widened for the joint-range diagnosis."""
        lo = np.concatenate([self.model.lowerPositionLimit, np.zeros(3)])
        hi = np.concatenate([self.model.upperPositionLimit, np.zeros(3)])
        if self.translate:
            s = 2.0 * self.hexapod.stroke
            lo[self.nq :], hi[self.nq :] = -s, s
        if relaxed:
            for n in self.arm.passive_joints:
                i = self.model.joints[self.arm.joint_id(n)].idx_q
                lo[i], hi[i] = -math.pi, 2 * math.pi
            for i in self.tilt_idx:
                lo[i], hi[i] = -_RELAXED_TILT, _RELAXED_TILT
        return lo, hi

    def task(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Residual (position [m], weighted axis) shape (6,) and its Jacobian, shape (6, nq+3)."""
        q, t = x[: self.nq], x[self.nq :]
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        pin.updateFramePlacement(self.model, self.data, self.fid)
        oMf = self.data.oMf[self.fid]
        z = oMf.rotation[:, 2]
        r = np.concatenate([oMf.translation + t - self.target, _W_AXIS * (z - self.approach)])
        jac = np.zeros((6, self.nq + 3))
        jac[:3, : self.nq] = J[:3]
        jac[3:, : self.nq] = -_W_AXIS * pin.skew(z) @ J[3:]
        if self.translate:
            jac[:3, self.nq :] = np.eye(3)
        return r, jac

    def margins(self, x) -> np.ndarray:
        """(porthole clearance, the stroke left on each leg ...) [m]."""
        q, t = x[: self.nq], x[self.nq :]
        pin.framesForwardKinematics(self.model, self.data, q)
        neck = self.data.oMf[self.neck]
        axis = neck.rotation[:, 2]
        p0 = neck.translation + t
        c = p0 + (self.skin_z - p0[2]) / axis[2] * axis
        out = [self.porthole.edge_distance(c[:2]) - self.radius / abs(axis[2])]
        if self.hexapod is not None:
            b, a = self.anchors  # Hexapod.leg_lengths, the anchors computed once
            legs = np.linalg.norm(a @ self.data.oMf[self.table].rotation.T + t - b, axis=1)
            out.extend(self.hexapod.stroke - np.abs(legs - self.legs0))
        return np.array(out)


def _mast_radius(arm: Arm) -> float:
    """Radius [m] of the mast: the cylinder carried by the azimuth joint (0 if none)."""
    j = arm.joint_id(arm.azimuth)
    for go in arm.collision_model.geometryObjects:
        if go.parentJoint == j and hasattr(go.geometry, "radius"):
            return float(go.geometry.radius)
    return 0.0


# --------------------------------------------------------------------------------------
# the solver
# --------------------------------------------------------------------------------------
def _hinges(prob: _Problem, x, use: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hinge penalties K max(0, inner - margin) of the margins in ``use`` and their Jacobian."""
    g = prob.margins(x)
    active = use & (g < _INNER)
    r = _K_HINGE * np.where(active, _INNER - g, 0.0)
    jac = np.zeros((g.size, x.size))
    if active.any():
        h = 1e-7
        for i in prob.margin_idx:
            xp = x.copy()
            xp[i] += h
            jac[:, i] = -_K_HINGE * (prob.margins(xp) - g) / h
        jac[~active] = 0.0
    return r, jac


def _clear_hinge(prob: _Problem, x) -> tuple[np.ndarray, np.ndarray]:
    """Collision hinge K max(0, goal - d) of the pairs nearer than the goal, its Jacobian.

    ``d`` are the pair distances of ``collision_free.distances(q, t)``; the Jacobian by
    forward differences over every free variable (a handful: the joints and the table's
    translation).
    """
    q, t = x[: prob.nq], x[prob.nq :]
    d = np.asarray(prob.distances(q, t), float)
    active = np.flatnonzero(d < prob.clear_goal)
    r = _K_CLEAR * (prob.clear_goal - d[active])
    jac = np.zeros((active.size, x.size))
    if active.size:
        h = 1e-6
        for i in range(prob.nq + 3 * prob.translate):
            xp = x.copy()
            xp[i] += h
            dp = np.asarray(prob.distances(xp[: prob.nq], xp[prob.nq :]), float)
            jac[:, i] = -_K_CLEAR * (dp[active] - d[active]) / h
    return r, jac


def _solve(
    prob: _Problem, x0, lo, hi, use, goal: float, iters: int = 300, clear: bool = False
) -> np.ndarray:
    """Projected Levenberg-Marquardt from ``x0`` within [lo, hi] with the hinges in ``use``.

    A variable on a bound whose descent points outward is held there for the step (the
    active set); the run stops at ``cost <= goal``, when the cost stalls (less than 10 %
    gained in 40 steps), or when the damping grows past 1e8.
    """
    free = hi > lo
    x = np.clip(x0, lo, hi)

    def residual(x):
        parts = [prob.task(x), _hinges(prob, x, use)] + ([_clear_hinge(prob, x)] if clear else [])
        return np.concatenate([r for r, _ in parts]), np.vstack([j for _, j in parts])

    r, J = residual(x)
    cost, lam, history = r @ r, 1e-3, []
    for _ in range(iters):
        history.append(cost)
        if cost <= goal or (len(history) > 40 and cost > 0.9 * history[-41]):
            break
        grad = J.T @ r
        move = free & ~((x <= lo) & (grad > 0)) & ~((x >= hi) & (grad < 0))
        H, g = J[:, move].T @ J[:, move], grad[move]
        step = np.linalg.solve(H + lam * (np.diag(np.diag(H)) + 1e-9 * np.eye(H.shape[0])), -g)
        xn = x.copy()
        xn[move] = np.clip(x[move] + step, lo[move], hi[move])
        rn, Jn = residual(xn)
        cn = rn @ rn
        if cn < cost:
            x, r, J, cost, lam = xn, rn, Jn, cn, max(lam / 3, 1e-9)
        else:
            lam *= 4
            if lam > 1e8:
                break
    return x


def _seeds(prob: _Problem, seeds, rng) -> np.ndarray:
    """Starting points x, shape (k, nq + 3): given configurations, or ``seeds`` random ones.

    Random seeds: the table level and untranslated, the passive joints uniform in (0.1, pi -
    0.1), the azimuth pointing the folded arm at the fastener for the first half and uniform
    for the rest.
    """
    m, arm = prob.model, prob.arm
    if not isinstance(seeds, (int, np.integer)):
        qs = np.atleast_2d(np.asarray(seeds, float))
        if qs.shape[1] != m.nq or not np.all(np.isfinite(qs)):
            raise RangeError(f"seeds has shape {qs.shape}: give finite rows of ({m.nq},) [rad]")
        return np.hstack([qs, np.zeros((len(qs), 3))])
    n = int(number("seeds", seeds, lo=1, integer=True))
    pin.framesForwardKinematics(m, prob.data, pin.neutral(m))
    axis = prob.data.oMf[prob.neck].translation
    toward = math.atan2(prob.target[1] - axis[1], prob.target[0] - axis[0])
    ia = m.joints[arm.joint_id(arm.azimuth)].idx_q
    out = np.zeros((n, m.nq + 3))
    for k in range(n):
        for name in arm.passive_joints:
            out[k, m.joints[arm.joint_id(name)].idx_q] = rng.uniform(0.1, math.pi - 0.1)
        out[k, ia] = toward if k < (n + 1) // 2 else rng.uniform(-math.pi, math.pi)
    return out


def _errors(prob: _Problem, x) -> tuple[float, float]:
    """(position error [m], approach error [rad]) of the tool at x."""
    r, _ = prob.task(x)
    z = r[3:] / _W_AXIS + prob.approach
    ang = math.atan2(float(np.linalg.norm(np.cross(z, prob.approach))), float(z @ prob.approach))
    return float(np.linalg.norm(r[:3])), ang


def _reach_bound(prob: _Problem) -> float:
    """An upper bound [m] on the tool's distance from the pivot (the chain's lever arms)."""
    m = prob.model
    total = sum(float(np.linalg.norm(m.jointPlacements[j].translation)) for j in range(m.njoints))
    total += float(np.linalg.norm(m.frames[prob.fid].placement.translation))
    return total + (math.sqrt(3) * 2 * prob.hexapod.stroke if prob.translate else 0.0)


# --------------------------------------------------------------------------------------
# the API
# --------------------------------------------------------------------------------------
def _vector(name: str, value, unit: str) -> np.ndarray:
    v = np.asarray(value, dtype=float) if np.ndim(value) == 1 else None
    if v is None or v.shape != (3,) or not np.all(np.isfinite(v)):
        raise RangeError(f"{name} = {value!r} must be 3 finite numbers [{unit}]")
    return v


def _check_inputs(position, approach, tol, approach_tol, clearance):
    p = _vector("position", position, "m")
    a = _vector("approach", approach, "unit vector")
    norm = float(np.linalg.norm(a))
    if abs(norm - 1.0) > 1e-6:
        raise RangeError(f"approach = {approach!r} has norm {norm:.6g}: must be a unit vector")
    number("tol", tol, "m", lo=0.0, lo_open=True)
    number("approach_tol", approach_tol, "rad", lo=0.0, lo_open=True)
    c = 0.0 if clearance is None else number("clearance", clearance, "m", lo=0.0)
    return p, a / norm, c


def _result(prob: _Problem, x, reason, collision) -> ReachResult:
    pos, ang = _errors(prob, x)
    g = prob.margins(x)
    return ReachResult(
        reachable=reason is None,
        reason=reason,
        q=x[: prob.nq].copy(),
        table_translation=x[prob.nq :].copy(),
        position_error_m=pos,
        approach_error_rad=ang,
        clearance_m=None if collision is None else float(collision[1]),
        porthole_clearance_m=float(g[0]),
        leg_margin_m=None if prob.hexapod is None else float(g[1:].min()),
        names=prob.arm.joint_names,
    )


def _attempt(prob, starts, relaxed, use, tol, approach_tol, clearance):
    """Solutions from every start meeting the task and the margins in ``use``; the closest miss.

    Returns:
        (list of x that succeed, distinct, best margin first; the x of least task error).
    """
    lo, hi = prob.bounds(relaxed)
    found, best, best_err = [], None, math.inf
    need = np.zeros(use.size)
    need[0] = clearance  # the porthole's gap; the legs need only be within their stroke
    for x0 in starts:
        x = _solve(prob, x0, lo, hi, use, (1e-2 * tol) ** 2)
        pos, ang = _errors(prob, x)
        err = pos + _W_AXIS * ang
        if err < best_err:
            best, best_err = x, err
        g = prob.margins(x)
        if pos <= tol and ang <= approach_tol and np.all(g[use] >= need[use]):
            if all(np.max(np.abs(x - y)) > 1e-3 for y in found):
                found.append(x)
    found.sort(key=lambda x: -float(prob.margins(x)[use].min()) if use.any() else 0.0)
    return found, best


def reach_all(
    arm: Arm,
    position,
    approach,
    *,
    clearance: float | None = None,
    tol: float = 1e-4,
    approach_tol: float = 1e-3,
    seeds=16,
    porthole: Porthole | None = None,
    hexapod: Hexapod | None = None,
    translate: bool = True,
    collision_free=None,
    rng: int = 0,
) -> list[ReachResult]:
    """Every distinct configuration found that reaches the fastener, or the reason for none.

    Args:
        arm: the loaded arm (its URDF must have the ``tool`` frame).
        position: the fastener [m] in the world frame, shape (3,).
        approach: unit vector, shape (3,): the direction the tool moves along to reach the
            fastener (the tool's z axis must point along it).
        clearance: least gap [m] asked between the mast and the porthole's edge and of the
            collision check's clearance; None: 0.
        tol: largest distance of the tool point from the fastener [m].
        approach_tol: largest angle between the tool's axis and the approach [rad].
        seeds: the number of random starts (>= 1), or starting configurations, shape
            (k, model.nq) [rad].
        porthole: the porthole (default :class:`Porthole` ()).
        hexapod: the Stewart platform under a two-tilt table, whose legs bound its pose
            (default :class:`~pin_snake.kinematics.Hexapod` ()); ignored for a fixed-axis
            arm.
        translate: let the hexapod table translate (Fig. 2-8(b)); False keeps the pivot at the
            origin (always so on a fixed-axis arm).
        collision_free: optional ``f(q, table_translation) -> (ok, clearance_m)``; without it
            ``clearance_m`` is None and no solution is claimed collision-free.  If it has a
            ``distances(q, t)`` attribute (pair distances [m]), colliding solutions are
            re-solved with a hinge on every pair nearer than ``clearance`` + 4 mm.
        rng: seed of the random starts.

    Returns:
        The reachable :class:`ReachResult` s, largest porthole/leg margin first (the
        collision check's clearance first when there is one); or one unreachable result
        with its reason.

    Raises:
        RangeError: a position or approach that is not 3 finite numbers, an approach that is
            not a unit vector, a tolerance not > 0, a clearance < 0, bad seeds.
        ModelError: the model has no ``tool`` frame.
    """
    p, a, c = _check_inputs(position, approach, tol, approach_tol, clearance)
    prob = _Problem(arm, p, a, porthole or Porthole(), hexapod or Hexapod(), translate)
    starts = _seeds(prob, seeds, np.random.default_rng(rng))
    if np.linalg.norm(p) > _reach_bound(prob):
        return [_result(prob, starts[0], "out of reach", None)]
    n = prob.margins(starts[0]).size
    full, legs_only, port_only = np.ones(n, bool), np.arange(n) > 0, np.arange(n) == 0
    found, best = _attempt(prob, starts, False, full, tol, approach_tol, c)
    if found:
        out = _checked(prob, found, collision_free, c)
        if out[0].reason == "collision" and hasattr(collision_free, "distances"):
            prob.distances, prob.clear_goal = collision_free.distances, c + _BAND
            polished = _polish(prob, found, full, tol, approach_tol, c)
            out = _checked(prob, polished, collision_free, c) if polished else out
        return out
    for relaxed, use, reason in (
        (False, legs_only, "porthole"),
        (True, port_only, "joint range"),
        (True, np.zeros(n, bool), "joint range"),
    ):
        hits, _ = _attempt(prob, starts, relaxed, use, tol, approach_tol, c)
        if hits:
            return [_result(prob, hits[0], reason, None)]
    return [_result(prob, best, "out of reach", None)]


def _polish(prob, found, use, tol, approach_tol, c) -> list[np.ndarray]:
    """The colliding solutions re-solved with the collision hinge: those that still reach."""
    lo, hi = prob.bounds(False)
    need = np.zeros(use.size)
    need[0] = c
    out = []
    for x0 in found[:_POLISH]:
        x = _solve(prob, x0, lo, hi, use, (1e-2 * tol) ** 2, iters=150, clear=True)
        pos, ang = _errors(prob, x)
        if pos <= tol and ang <= approach_tol and np.all(prob.margins(x)[use] >= need[use]):
            out.append(x)
            if float(np.min(prob.distances(x[: prob.nq], x[prob.nq :]))) >= c:
                break  # one clear solution is enough
    return out


def _checked(prob, found, collision_free, c) -> list[ReachResult]:
    """The solutions with the collision check's verdict; "collision" if every one collides."""
    if collision_free is None:
        return [_result(prob, x, None, None) for x in found]
    verdicts = [collision_free(x[: prob.nq].copy(), x[prob.nq :].copy()) for x in found]
    ok = [(x, v) for x, v in zip(found, verdicts, strict=True) if v[0] and float(v[1]) >= c]
    if not ok:
        i = int(np.argmax([float(v[1]) for v in verdicts]))
        return [_result(prob, found[i], "collision", verdicts[i])]
    ok.sort(key=lambda xv: -float(xv[1][1]))
    return [_result(prob, x, None, v) for x, v in ok]


def reach(arm: Arm, position, approach, **kw) -> ReachResult:
    """The best configuration that puts the tool at the fastener along its approach.

    Arguments as :func:`reach_all`.

    Returns:
        The first of :func:`reach_all`: reachable with the largest margin, or the reason for
        none.
    """
    return reach_all(arm, position, approach, **kw)[0]
