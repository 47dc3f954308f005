"""The tour of the bay (issue 15): visit the reached fasteners, timed and checked on the simulator.

:func:`plan_tour` takes a coverage report (per fastener: id, type, position, reached, reason,
configuration {joint: rad}, table translation, clearance), groups the reached fasteners by
working configuration and orders them (:mod:`pin_snake.task._tour_plan`: greedy grouping with
a table-only reach, nearest neighbour + 2-opt), then runs the tour: deploy from the fold to
the first group, the table's moves and a dwell at each fastener, a reconfiguration between
groups, the fold at the end.  The arm's moves run on the actual system and are checked for
clearance along their swept motion (:mod:`pin_snake.task._tour_sim`); after each
reconfiguration the table's poses are solved again with the link angles the simulation
reached (the measured angles), so the tool meets the fastener despite the links' errors.

Time model (the module :mod:`~pin_snake.task._tour_plan`): arm moves from the simulator,
azimuth turns from its drive's speed, table moves max_i |delta L_i| / v_leg, a dwell per
fastener.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from .._checks import number
from ..errors import RangeError
from ..model import Arm
from ..sim import Effects, SimulationResult
from ._tour_plan import (
    DWELL_S,
    HOME,
    Group,
    Stop,
    azimuth_time,
    group_stops,
    order_cycle,
    order_group,
    order_groups,
    report_rows,
    table_solver,
    table_time,
    tilt_of,
    working_configuration,
)
from ._tour_sim import ArmMove, ArmRun, concat, segment, table_path_clearance
from .collision import Clearance, bay_for

__all__ = [
    "Tour",
    "plan_tour",
    "Stop",
    "Group",
    "ArmMove",
    "group_stops",
    "order_cycle",
    "table_time",
    "azimuth_time",
    "working_configuration",
    "report_rows",
    "DWELL_S",
]


@dataclass
class Tour:
    """The planned and simulated tour.

    Attributes:
        groups: the groups in visiting order, each with its stops in order.
        moves: every arm move simulated, in order (:class:`ArmMove`).
        rows: the report's fasteners (:func:`report_rows`), a visited one's configuration the
            one the tour used.
        times: ``arm_s`` (simulated arm moves), ``azimuth_s``, ``table_s``, ``dwell_s``,
            ``total_s`` [s].
        dwell_s: the dwell per fastener [s].
        margin: the arm-bay clearance asked [m].
        min_clearance_m: the least arm-bay distance over the arm moves, the table's moves and
            the stops [m]; ``min_clearance_pair`` its bodies and ``min_clearance_at`` where.
        min_self_clearance_m: the least self distance over the arm moves [m].
        max_tilt_rad: the largest tilt of the tour (arm moves and the table's poses) [rad].
        failures: one line per move or stop below the margin, or a fastener the table could not
            reach again after a reconfiguration.
        result: the whole tour as one run (None unless simulated).
    """

    groups: list[Group]
    moves: list[ArmMove]
    rows: list[dict]
    times: dict[str, float]
    dwell_s: float
    margin: float
    min_clearance_m: float
    min_clearance_pair: tuple[str, str] | None
    min_clearance_at: str
    min_self_clearance_m: float | None
    max_tilt_rad: float
    failures: list[str] = field(default_factory=list)
    result: SimulationResult | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        """No failure."""
        return not self.failures

    @property
    def visited(self) -> int:
        """Fasteners visited."""
        return sum(len(g.stops) for g in self.groups)

    @property
    def reconfigurations(self) -> int:
        """Arm reconfigurations between groups (the deployment and the fold not counted)."""
        return max(0, len(self.groups) - 1)

    @property
    def fasteners_per_hour(self) -> float:
        """Fasteners visited per hour of the tour's total time."""
        t = self.times["total_s"]
        return 3600.0 * self.visited / t if t > 0 else 0.0

    def summary(self) -> dict:
        """The tour's numbers (coverage per type, times [s], clearance [m], tilt [deg])."""
        per_type: dict[str, dict] = {}
        for r in self.rows:
            d = per_type.setdefault(r["type"], {"total": 0, "reached": 0})
            d["total"] += 1
            d["reached"] += int(r["reached"])
        for d in per_type.values():
            d["share"] = d["reached"] / d["total"] if d["total"] else 0.0
        n = len(self.rows)
        return {
            "fasteners": n,
            "reached": sum(int(r["reached"]) for r in self.rows),
            "coverage": sum(int(r["reached"]) for r in self.rows) / n if n else 0.0,
            "coverage_per_type": per_type,
            "visited": self.visited,
            "groups": len(self.groups),
            "reconfigurations": self.reconfigurations,
            **{k: float(v) for k, v in self.times.items()},
            "dwell_per_fastener_s": self.dwell_s,
            "fasteners_per_hour": self.fasteners_per_hour,
            "margin_m": self.margin,
            "min_clearance_m": self.min_clearance_m
            if math.isfinite(self.min_clearance_m)
            else None,
            "min_clearance_pair": None
            if self.min_clearance_pair is None
            else list(self.min_clearance_pair),
            "min_clearance_at": self.min_clearance_at,
            "min_self_clearance_m": self.min_self_clearance_m,
            "max_tilt_deg": math.degrees(self.max_tilt_rad),
            "arm_moves": len(self.moves),
            "success": self.success,
            "failures": list(self.failures),
        }


def plan_tour(
    arm: Arm,
    coverage_report,
    *,
    dwell_s: float = DWELL_S,
    margin: float = 0.01,
    tol: float = 1e-3,
    fasteners=None,
    bay=None,
    simulate: bool = True,
    effects: Effects | None = None,
    tf1: float = 5.0,
    settle: float = 2.5,
    progress: Callable[[str], None] | None = None,
) -> Tour:
    """Group, order, run and check the tour of the reached fasteners of ``coverage_report``.

    Args:
        arm: the hexapod arm the report was computed for (two tilt joints).
        coverage_report: the coverage report (the forms :func:`report_rows` reads).
        dwell_s: the dwell per fastener [s] (>= 0).
        margin: the arm-bay clearance asked of every move and stop [m] (>= 0).
        tol: working configurations within this max |difference| [rad] are one group.
        fasteners: the :class:`~pin_snake.task.Fastener` s of the report (their approach
            normals let the table alone reach more of a group); None: direct grouping only.
        bay: the :class:`~pin_snake.task.BaySpec` (default :func:`bay_for` the arm).
        simulate: run the arm's moves on the simulator (else the arm time is the ordering's
            estimate and nothing is checked along the arm's moves).
        effects: the simulator's unmodelled effects (default ``Effects()``).
        tf1: the link move's reference duration [s] (5.16).
        settle: the time after it before the brake engages [s].
        progress: a callable taking one line per stage, or None.

    Returns:
        The :class:`Tour`.

    Raises:
        RangeError: an arm that is not a hexapod, a negative dwell or margin.
    """
    if len(arm.tilt_joints) != 2:
        raise RangeError(f"the tour moves a hexapod table; {arm.name} has tilts {arm.tilt_joints}")
    dwell_s = number("dwell_s", dwell_s, "s", lo=0.0)
    margin = number("margin", margin, "m", lo=0.0)
    say = progress or (lambda s: None)
    spec = bay if bay is not None else bay_for(arm)
    full = Clearance(arm, spec)
    rows = report_rows(coverage_report)
    by_id = {f.id: f for f in fasteners} if fasteners is not None else {}
    solver = table_solver(arm, full, by_id, margin=margin) if by_id else None
    groups = group_stops(arm, rows, tol=tol, solver=solver)
    run = ArmRun(arm, Clearance(arm, spec, self_collision=False), full, margin, effects,
                 tf1=tf1, settle=settle)  # fmt: skip
    groups = order_groups(arm, groups, run.link_s, tol)
    say(f"{sum(len(g.stops) for g in groups)} fasteners in {len(groups)} group(s)")
    state = _State(arm, full, margin, dwell_s)
    for k, g in enumerate(groups):
        stage = "deploy" if k == 0 else f"reconfigure {k}"
        _arm_stage(run, state, stage, g.working, simulate)
        if simulate:
            _resolve(arm, g, run.q, solver, rows, state)
        order_group(arm, g)
        _visit(run, state, g)
        say(f"  group {k + 1}: {len(g.stops)} fastener(s), {stage}")
    fold = {n: 0.0 for n in working_configuration(arm, {})}
    _arm_stage(run, state, "fold", fold, simulate)
    _use_tour_configurations(rows, groups)
    return state.tour(groups, run, rows, simulate)


class _State:
    """The tour's running totals: times, the least clearance, the largest tilt, failures."""

    def __init__(self, arm, clearance, margin, dwell_s):
        self.arm, self.cl, self.margin, self.dwell = arm, clearance, margin, dwell_s
        self.times = {"arm_s": 0.0, "azimuth_s": 0.0, "table_s": 0.0, "dwell_s": 0.0}
        self.best = (math.inf, None, "")
        self.tilt = 0.0
        self.failures: list[str] = []

    def clear(self, d: float, pair, where: str) -> None:
        if d < self.best[0]:
            self.best = (float(d), tuple(pair), where)
        if d < self.margin - 1e-4:
            self.failures.append(f"{where}: clearance {d * 1e3:.1f} mm < {self.margin * 1e3:g} mm")

    def tour(self, groups, run, rows, simulate) -> Tour:
        self.times["total_s"] = sum(self.times.values())
        selfs = [m.self_clearance_m for m in run.moves if m.self_clearance_m is not None]
        tilt = max([self.tilt] + [m.max_tilt_rad for m in run.moves])
        result = concat(run.parts) if simulate and run.parts else None
        return Tour(groups, run.moves, rows, dict(self.times), self.dwell, self.margin,
                    self.best[0], self.best[1], self.best[2], min(selfs) if selfs else None,
                    tilt, self.failures, result)  # fmt: skip


def _arm_stage(run: ArmRun, st: _State, stage: str, target: dict, simulate: bool) -> None:
    """Reconfigure the arm to ``target``; its time from the simulator (or the estimate)."""
    arm = run.arm
    az = azimuth_time(arm, run.q.get(arm.azimuth, 0.0), target.get(arm.azimuth, 0.0))
    if not simulate:
        n = sum(abs(target[j] - run.q[j]) > run.tol for j in arm.passive_joints)
        st.times["arm_s"] += n * run.link_s
        st.times["azimuth_s"] += az
        run.q.update(target)
        return
    k0 = len(run.moves)
    run.reconfigure(stage, target, az)
    for m in run.moves[k0:]:
        st.times["azimuth_s" if m.kind == "azimuth" else "arm_s"] += m.duration_s
        where = f"{stage}: {m.kind} {m.joint}"
        st.clear(m.bay_clearance_m, m.bay_pair, where)
        if m.self_clearance_m is not None and m.self_clearance_m < 0:
            st.failures.append(f"{where}: self collision {m.self_clearance_m * 1e3:.1f} mm")


def _resolve(arm, group: Group, q: dict, solver, rows, st: _State) -> None:
    """The table's poses again, with the link angles the simulation reached.

    Without a solver (no fasteners given) the stops keep their poses.
    """
    reached = working_configuration(arm, q)
    if solver is None:
        return
    # the links' errors turn the tool about the vertical, which the tilts cannot undo: the
    # azimuth's servo trims it (the links stay locked at the reached angles)
    links = {j: reached[j] for j in arm.passive_joints}
    by_id = {r["id"]: r for r in rows}
    keep = []
    for s in group.stops:
        row = {**by_id[s.id], "configuration": {**s.configuration, **reached},
               "table_translation": s.table_translation}  # fmt: skip
        new = solver(links, row, row)
        if new is None:
            st.failures.append(f"{s.id}: the table does not reach it with the reached link angles")
            continue
        keep.append(new)
    group.stops = keep
    group.working = reached


def _visit(run: ArmRun, st: _State, group: Group) -> None:
    """The table from level through the group's stops back to level; a dwell at each stop."""
    arm = run.arm
    poses = [HOME] + [(s.configuration, s.table_translation) for s in group.stops] + [HOME]
    for k in range(len(poses) - 1):
        a, b = poses[k], poses[k + 1]
        trim = azimuth_time(arm, _pose(arm, a[0], run.q)[arm.azimuth],
                            _pose(arm, b[0], run.q)[arm.azimuth])  # fmt: skip
        dt = max(table_time(arm, a, b), trim)  # the azimuth's trim runs with the table
        st.times["table_s"] += dt
        d, pair, _lb = table_path_clearance(st.cl, arm, a, b)
        name = group.stops[k].id if k < len(group.stops) else "back to level"
        st.clear(d, pair, f"table move to {name}")
        qa, qb = _pose(arm, a[0], run.q), _pose(arm, b[0], run.q)
        run.parts.append(segment(arm, qa, qb, max(dt, 1e-2)))
        if k < len(group.stops):
            s = group.stops[k]
            st.tilt = max(st.tilt, tilt_of(s.configuration, arm))
            st.times["dwell_s"] += st.dwell
            if st.dwell > 0:
                run.parts.append(segment(arm, qb, qb, st.dwell, dt=0.5))


def _pose(arm: Arm, cfg: dict, q: dict) -> dict:
    """The arm's angles ``q`` with the table's tilts and the azimuth of a stop's ``cfg``."""
    keys = list(arm.tilt_joints) + [arm.azimuth]
    return {**q, **{n: cfg.get(n, 0.0 if n in arm.tilt_joints else q[n]) for n in keys}}


def _use_tour_configurations(rows: list[dict], groups: list[Group]) -> None:
    """A visited row's configuration, translation and clearance: the tour's."""
    stops = {s.id: s for g in groups for s in g.stops}
    for r in rows:
        s = stops.get(r["id"])
        if s is not None:
            r["configuration"] = dict(s.configuration)
            r["table_translation"] = tuple(s.table_translation)
            r["clearance_m"] = s.clearance_m
        elif r["reached"]:
            r["reached"], r["reason"] = False, "not visited (see the tour's failures)"
