"""The tour's plan (issue 15): group the reached fasteners, order them, time the moves.

The arm is deployed and locked in a *working configuration* (the azimuth and the passive
joints, 2.4); the hexapod table then tilts and translates to carry the tool from fastener to
fastener (2.6, Fig. 2-8(b)), within the legs' strokes and the porthole; "it is best to
reconfigure the arm after a few successive translational motions of the hexapod table".

Grouping (:func:`group_stops`): greedy in the report's order.  A group starts at the first
fastener not yet grouped, whose working configuration it keeps; it takes every other fastener
whose reported working configuration equals it within ``tol`` (max |difference| [rad]), and,
with a table solver, every fastener the table alone reaches with that working configuration
locked (tilts and translation free, within the URDF's tilt limits, the legs' strokes and the
porthole, :mod:`pin_snake.task.reach`'s solver) at a configuration clear of the bay by
``margin``.

Ordering (:func:`order_cycle`): nearest neighbour from the start node, then 2-opt, on the
cycle that starts and ends there.  Within a group the nodes are the level, untranslated table
(the pose of every reconfiguration) and the stops, the costs the table's move times; the
groups' nodes are the folded arm and the working configurations, the costs the estimate of a
reconfiguration (links moved times one link move's duration, plus the azimuth's turn).

Time model (:func:`table_time`, :func:`azimuth_time`, :mod:`pin_snake.task._tour_run`):

* arm moves: the simulated durations on the actual system (``pin_snake.sim`` with its
  unmodelled effects) of each link move by the tilt law (5.16) and of its correction;
* azimuth turns: |delta a| / omega_az, omega_az the azimuth drive's speed limit (the URDF's,
  3000 rpm through 100:1, 3.14 rad/s), accelerations neglected;
* table moves: max over the six legs of |delta L_i| / v_leg, v_leg the leg drive's speed (0.25
  m/s, :class:`~pin_snake.sim.drives.LegDrive`, ours), the leg lengths from the table poses at
  the two ends (:meth:`~pin_snake.kinematics.Hexapod.leg_lengths`), accelerations neglected;
* dwell: a fixed time per fastener (default 10 s, ours: the thesis gives no drilling or
  fastening time).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import number
from ..kinematics import Hexapod
from ..model import Arm
from ..sim.drives import LegDrive

__all__ = [
    "Stop",
    "Group",
    "working_configuration",
    "group_stops",
    "order_cycle",
    "table_time",
    "azimuth_time",
    "table_solver",
    "report_rows",
]

#: default dwell per fastener [s] (ours: the thesis gives no fastening time)
DWELL_S = 10.0


@dataclass
class Stop:
    """One fastener visited.

    Attributes:
        id, type: the fastener's id and joint type.
        position: its position [m], world frame, shape (3,).
        configuration: every joint of the model {joint: rad} at the fastener.
        table_translation: the table's translation [m], shape (3,).
        clearance_m: the arm-bay clearance at the fastener [m] (None if not checked).
    """

    id: str
    type: str
    position: tuple[float, float, float]
    configuration: dict[str, float]
    table_translation: tuple[float, float, float]
    clearance_m: float | None = None


@dataclass
class Group:
    """Fasteners served from one working configuration, in visiting order.

    Attributes:
        working: the locked joints {azimuth and passive joint: rad}.
        stops: the fasteners, in the order visited.
    """

    working: dict[str, float]
    stops: list[Stop]


def _get(row, key, default=None):
    if isinstance(row, dict):
        return row.get(key, default)
    return getattr(row, key, default)


def report_rows(report) -> list[dict]:
    """A coverage report's fasteners as plain dicts.

    ``report`` is a :class:`~pin_snake.task.coverage.CoverageReport` (its ``results``), anything
    with a ``fasteners`` sequence, or a sequence itself, whose items
    (objects or dicts) have ``id``, ``type``, ``position``, ``reached``, ``reason``,
    ``configuration`` ({joint: rad}), ``table_translation`` (or ``translation``, [m]) and
    ``clearance_m``.
    """
    items = _get(report, "results", None)
    items = _get(report, "fasteners", None) if items is None else items
    items = report if items is None else items
    out = []
    for r in items:
        tr = _get(r, "table_translation", None)
        tr = _get(r, "translation", None) if tr is None else tr
        cfg = _get(r, "configuration", None) or {}
        out.append(
            {
                "id": str(_get(r, "id")),
                "type": str(_get(r, "type")),
                "position": tuple(float(v) for v in _get(r, "position")),
                "reached": bool(_get(r, "reached")),
                "reason": _get(r, "reason"),
                "configuration": {k: float(v) for k, v in dict(cfg).items()},
                "table_translation": tuple(float(v) for v in (tr if tr is not None else (0,) * 3)),
                "clearance_m": _get(r, "clearance_m"),
            }
        )
    return out


def working_configuration(arm: Arm, configuration: dict[str, float]) -> dict[str, float]:
    """The locked joints of a configuration: the azimuth and the passive joints [rad]."""
    names = [arm.azimuth] + list(arm.passive_joints) if arm.azimuth else list(arm.passive_joints)
    return {n: float(configuration.get(n, 0.0)) for n in names}


def _same(a: dict[str, float], b: dict[str, float], tol: float) -> bool:
    return max(abs(a[k] - b.get(k, 0.0)) for k in a) <= tol


def group_stops(
    arm: Arm,
    rows: Sequence[dict],
    *,
    tol: float = 1e-3,
    solver: Callable[[dict, dict, dict], Stop | None] | None = None,
    radius: float = 0.3,
) -> list[Group]:
    """Group the reached rows by working configuration (greedy, the module's docstring).

    Args:
        arm: the arm.
        rows: :func:`report_rows` (unreached rows are skipped).
        tol: working configurations within this max |difference| [rad] are the same.
        solver: ``solver(working, seed_row, row) -> Stop | None``, the table-only reach of
            ``row`` with ``working`` locked (None: direct matches only).
        radius: the solver is tried on rows within this distance [m] of the group's seed.

    Returns:
        The groups, stops in the report's order (see :func:`order_cycle` for the tour's).
    """
    tol = number("tol", tol, "rad", lo=0.0)
    left = [r for r in rows if r["reached"]]
    groups = []
    while left:
        seed, rest = left[0], left[1:]
        work = working_configuration(arm, seed["configuration"])
        stops, keep = [_stop(seed)], []
        p0 = np.asarray(seed["position"])
        near = sorted(rest, key=lambda r: float(np.linalg.norm(np.asarray(r["position"]) - p0)))
        for r in near:
            if _same(work, working_configuration(arm, r["configuration"]), tol):
                stops.append(_stop(r))
                continue
            far = float(np.linalg.norm(np.asarray(r["position"]) - p0)) > radius
            s = None if solver is None or far else solver(work, seed, r)
            if s is None:
                keep.append(r)
            else:
                stops.append(s)
        order = {r["id"]: k for k, r in enumerate(rows)}
        left = sorted(keep, key=lambda r: order[r["id"]])
        groups.append(Group(work, stops))
    return groups


def _stop(row: dict) -> Stop:
    return Stop(
        row["id"],
        row["type"],
        row["position"],
        dict(row["configuration"]),
        tuple(row["table_translation"]),
        None if row["clearance_m"] is None else float(row["clearance_m"]),
    )


# --------------------------------------------------------------------------------------
# ordering
# --------------------------------------------------------------------------------------
def _cycle_cost(cost: np.ndarray, path: list[int]) -> float:
    cyc = [0] + path + [0]
    return float(sum(cost[a, b] for a, b in zip(cyc[:-1], cyc[1:], strict=True)))


def order_cycle(cost) -> list[int]:
    """The visiting order of nodes 1..n-1 on a cycle from node 0 back to it.

    Nearest neighbour from node 0, then 2-opt (segment reversals while one shortens the
    cycle; for an asymmetric cost each candidate is evaluated in full).

    Args:
        cost: square matrix, cost[a, b] the cost of going from a to b.

    Returns:
        The nodes 1..n-1 in visiting order.
    """
    c = np.asarray(cost, float)
    n = c.shape[0]
    path, left = [], set(range(1, n))
    at = 0
    while left:
        at = min(left, key=lambda j: (c[at, j], j))
        path.append(at)
        left.remove(at)
    best = _cycle_cost(c, path)
    improved = True
    while improved:
        improved = False
        for i in range(len(path) - 1):
            for k in range(i + 1, len(path)):
                cand = path[:i] + path[i : k + 1][::-1] + path[k + 1 :]
                cc = _cycle_cost(c, cand)
                if cc < best - 1e-12:
                    path, best, improved = cand, cc, True
    return path


# --------------------------------------------------------------------------------------
# the time model
# --------------------------------------------------------------------------------------
def _table_rotation(arm: Arm, configuration: dict[str, float]) -> np.ndarray:
    """The table's orientation in the world at the configuration's tilts, shape (3, 3)."""
    m = arm.model
    d = m.createData()
    q = arm.configuration({n: configuration.get(n, 0.0) for n in arm.tilt_joints})
    pin.framesForwardKinematics(m, d, q)
    return d.oMf[m.getFrameId("table")].rotation.copy()


def table_time(
    arm: Arm,
    a: tuple[dict, Sequence[float]],
    b: tuple[dict, Sequence[float]],
    *,
    hexapod: Hexapod | None = None,
    leg_speed: float | None = None,
) -> float:
    """The table's move time between two poses [s]: max_i |L_i(b) - L_i(a)| / v_leg.

    Args:
        arm: a hexapod arm (two tilt joints).
        a: the first pose: (configuration {joint: rad} with the tilts, table translation
            [m] (3,)).
        b: the second pose, as ``a``.
        hexapod: the platform (default :class:`~pin_snake.kinematics.Hexapod` ()).
        leg_speed: the legs' speed [m/s] (default :class:`~pin_snake.sim.drives.LegDrive`'s).

    Returns:
        The time [s] (accelerations neglected).
    """
    hx = hexapod or Hexapod()
    v = LegDrive().speed_limit if leg_speed is None else number("leg_speed", leg_speed, "m/s")
    la = hx.leg_lengths(_table_rotation(arm, a[0]), np.asarray(a[1], float))
    lb = hx.leg_lengths(_table_rotation(arm, b[0]), np.asarray(b[1], float))
    return float(np.max(np.abs(lb - la)) / v)


def azimuth_time(arm: Arm, a: float, b: float) -> float:
    """The azimuth drive's turn time [s]: |b - a| / its URDF speed limit (no accelerations)."""
    m = arm.model
    w = float(m.velocityLimit[m.joints[arm.joint_id(arm.azimuth)].idx_v])
    return abs(float(b) - float(a)) / w


def reconfiguration_estimate(arm: Arm, a: dict, b: dict, link_s: float, tol: float) -> float:
    """The ordering's estimate [s]: links whose angle changes times ``link_s``, plus the turn."""
    n = sum(abs(a[j] - b[j]) > tol for j in arm.passive_joints)
    az = azimuth_time(arm, a.get(arm.azimuth, 0.0), b.get(arm.azimuth, 0.0)) if arm.azimuth else 0
    return n * link_s + az


HOME = ({}, (0.0, 0.0, 0.0))  # the level, untranslated table


def order_group(arm: Arm, group: Group) -> float:
    """Order a group's stops in place (:func:`order_cycle` on table times).

    Returns:
        The group's table time [s]: from the level table through its stops back to level.
    """
    poses = [HOME] + [(s.configuration, s.table_translation) for s in group.stops]
    n = len(poses)
    cost = np.zeros((n, n))
    for i in range(n):
        for k in range(i + 1, n):
            cost[i, k] = cost[k, i] = table_time(arm, poses[i], poses[k])
    order = order_cycle(cost)
    group.stops = [group.stops[k - 1] for k in order]
    return _cycle_cost(cost, order)


def order_groups(arm: Arm, groups: list[Group], link_s: float, tol: float) -> list[Group]:
    """The groups in visiting order from the folded arm back to it (estimated costs)."""
    fold = {n: 0.0 for n in working_configuration(arm, {})}
    nodes = [fold] + [g.working for g in groups]
    n = len(nodes)
    cost = np.array(
        [[reconfiguration_estimate(arm, nodes[i], nodes[k], link_s, tol) for k in range(n)]
         for i in range(n)]
    )  # fmt: skip
    return [groups[k - 1] for k in order_cycle(cost)]


# --------------------------------------------------------------------------------------
# the table-only reach
# --------------------------------------------------------------------------------------
def table_solver(
    arm: Arm,
    clearance,
    fasteners: dict,
    *,
    margin: float = 0.01,
    tol: float = 1e-4,
    approach_tol: float = 1e-3,
    porthole=None,
) -> Callable[[dict, dict, dict], Stop | None]:
    """``solver(working, seed_row, row)`` for :func:`group_stops`: the table alone reaches row.

    The working configuration is locked (lower = upper bound in the reach solver of
    :mod:`pin_snake.task.reach`); the tilts and the translation move, from the seed's pose.
    The approach is the fastener's face normal with the sign the seed's tool axis has against
    its own fastener's normal.  Accepted when the tool is within ``tol`` [m] and
    ``approach_tol`` [rad], the legs within their strokes, the mast ``margin`` inside the
    porthole's edge, and the arm-bay clearance (``clearance``, a
    :class:`~pin_snake.task.Clearance`, its bay pairs) at least ``margin``; self pairs at
    least 0.

    Args:
        arm: a hexapod arm with a ``tool`` frame.
        clearance: the :class:`~pin_snake.task.Clearance` of the arm and the bay.
        fasteners: {id: :class:`~pin_snake.task.Fastener`} (their approach normals).
        margin: the clearance asked [m].
        tol: the tool point's tolerance [m].
        approach_tol: the tool axis's tolerance [rad].
        porthole: the :class:`~pin_snake.task.Porthole` (default ()).
    """
    from .reach import Porthole, _errors, _Problem, _solve

    m = arm.model
    fid = m.getFrameId("tool")
    data = m.createData()
    hole = porthole or Porthole()

    def solve(working: dict, seed: dict, row: dict) -> Stop | None:
        f, f0 = fasteners.get(row["id"]), fasteners.get(seed["id"])
        if f is None or f0 is None:
            return None
        q0 = arm.configuration(seed["configuration"])
        pin.framesForwardKinematics(m, data, q0)
        sign = 1.0 if float(data.oMf[fid].rotation[:, 2] @ np.asarray(f0.approach)) > 0 else -1.0
        prob = _Problem(arm, np.asarray(row["position"]), sign * np.asarray(f.approach),
                        hole, Hexapod(), True)  # fmt: skip
        lo, hi = prob.bounds(False)
        for name, v in working.items():
            lo[m.joints[arm.joint_id(name)].idx_q] = hi[m.joints[arm.joint_id(name)].idx_q] = v
        x0 = np.concatenate([q0, seed["table_translation"]])
        x = _solve(prob, x0, lo, hi, np.ones(prob.margins(x0).size, bool), (1e-2 * tol) ** 2)
        pos, ang = _errors(prob, x)
        g = prob.margins(x)
        if pos > tol or ang > approach_tol or g[0] < margin or np.any(g[1:] < 0):
            return None
        d = clearance.distances(x[: m.nq], base=x[m.nq :])
        nb = clearance.n_bay_pairs
        if d[:nb].min() < margin or (len(d) > nb and d[nb:].min() < 0):
            return None
        cfg = dict(zip(arm.joint_names, (float(v) for v in _by_joint(arm, x[: m.nq])), strict=True))
        return Stop(row["id"], row["type"], row["position"], cfg,
                    tuple(float(v) for v in x[m.nq :]), float(d[:nb].min()))  # fmt: skip

    return solve


def _by_joint(arm: Arm, q: np.ndarray) -> list[float]:
    """The configuration q [rad] (model order) as one value per ``arm.joint_names`` entry."""
    m = arm.model
    return [float(q[m.joints[arm.joint_id(n)].idx_q]) for n in arm.joint_names]


def tilt_of(configuration: dict[str, float], arm: Arm) -> float:
    """The tilt magnitude sqrt(phi_x^2 + phi_y^2) [rad] of a configuration."""
    return math.sqrt(sum(configuration.get(n, 0.0) ** 2 for n in arm.tilt_joints))
