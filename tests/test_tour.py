"""The tour of the bay (task.tour) and ``pin-snake task``: grouping, order, times, checks."""

from __future__ import annotations

import itertools
import json
import math
import sys
import types
from types import SimpleNamespace

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.kinematics import Hexapod
from pin_snake.task._tour_sim import ArmRun, segment
from pin_snake.task.tour import (
    azimuth_time,
    group_stops,
    order_cycle,
    plan_tour,
    report_rows,
    table_time,
)

D = math.radians
#: a working configuration clear of the default bay by 64 mm (link 3 to the inboard rib)
WORK = {"azimuth": 0.0, "joint2": D(60), "joint3": D(100), "joint4": D(40)}


@pytest.fixture(scope="module")
def arm():
    return ps.load("hexapod4")


def _row(i, cfg, translation=(0.0, 0.0, 0.0), reached=True, kind="rib_flange_to_spar_web"):
    full = {"tilt_x": 0.0, "tilt_y": 0.0, "azimuth": 0.0, "joint2": 0.0, "joint3": 0.0,
            "joint4": 0.0, **cfg}  # fmt: skip
    return {"id": f"f/{i:03d}", "type": kind, "position": (0.1 * i, 0.0, 0.35),
            "reached": reached, "reason": None if reached else "out of reach",
            "configuration": full, "table_translation": translation,
            "clearance_m": 0.05}  # fmt: skip


def _cost(c, order):
    cyc = [0, *order, 0]
    return sum(c[a, b] for a, b in itertools.pairwise(cyc))


def test_order_cycle_finds_the_shortest_cycle_of_points_on_a_circle():
    rng = np.random.default_rng(3)
    ang = rng.permutation(np.linspace(0, 2 * np.pi, 7, endpoint=False))
    pts = np.c_[np.cos(ang), np.sin(ang)]
    c = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    order = order_cycle(c)
    assert sorted(order) == list(range(1, 7))
    brute = min(_cost(c, p) for p in itertools.permutations(range(1, 7)))
    assert _cost(c, order) == pytest.approx(brute, rel=1e-12)
    # the circle's perimeter as a heptagon: 7 chords of 2 sin(pi / 7)
    assert brute == pytest.approx(14 * math.sin(math.pi / 7), rel=1e-12)


def test_grouping_by_working_configuration(arm):
    b = {**WORK, "joint4": D(70)}
    rows = [
        _row(0, WORK),
        _row(1, b),
        _row(2, {**WORK, "joint2": WORK["joint2"] + 5e-4, "tilt_x": 0.05}),  # within 1e-3 rad
        _row(3, WORK, reached=False),
        _row(4, {**b, "tilt_y": -0.02}),
        _row(5, {**WORK, "joint3": WORK["joint3"] + 0.01}),  # another group without a solver
    ]
    groups = group_stops(arm, rows, tol=1e-3)
    assert [[s.id for s in g.stops] for g in groups] == [
        ["f/000", "f/002"],
        ["f/001", "f/004"],
        ["f/005"],
    ]
    assert groups[1].working["joint4"] == pytest.approx(D(70))
    # a table solver that reaches f/005 with the first group's links locked
    seen = []

    def solver(working, seed, row):
        seen.append((seed["id"], row["id"]))
        if row["id"] != "f/005":
            return None
        return SimpleNamespace(id=row["id"], configuration={**row["configuration"], **working})

    groups = group_stops(arm, rows, tol=1e-3, solver=solver, radius=1.0)
    assert [[s.id for s in g.stops] for g in groups] == [
        ["f/000", "f/002", "f/005"],
        ["f/001", "f/004"],
    ]
    assert ("f/000", "f/005") in seen and groups[0].stops[2].configuration["joint3"] == WORK[
        "joint3"
    ]


def test_table_and_azimuth_times_by_hand(arm):
    hx = Hexapod()
    base, top = hx.anchors()
    t = np.array([0.02, -0.01, 0.005])
    c, s = math.cos(0.03), math.sin(0.03)
    rot = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])  # tilt_x = 0.03 rad about world x
    l0 = np.linalg.norm(top - base, axis=1)
    l1 = np.linalg.norm(top @ rot.T + t - base, axis=1)
    want = float(np.max(np.abs(l1 - l0)) / (3000 / 60 * 0.005))  # 0.25 m/s ball screw legs
    got = table_time(arm, ({}, (0, 0, 0)), ({"tilt_x": 0.03}, t))
    assert got == pytest.approx(want, rel=1e-9)
    assert table_time(arm, ({}, t), ({}, t + [0.025, 0, 0])) > 0.025 / 0.25 * 0.3
    assert azimuth_time(arm, 0.2, -0.5) == pytest.approx(0.7 / math.pi, rel=1e-9)  # 3000/100 rpm


def test_the_time_model_adds_up(arm):
    rows = [
        _row(0, {**WORK, "tilt_x": 0.01}, (0.01, 0.0, 0.0)),
        _row(1, {**WORK, "tilt_y": -0.02}, (0.0, 0.02, 0.0)),
        _row(2, WORK, reached=False),
    ]
    tour = plan_tour(arm, {"fasteners": rows}, dwell_s=7.0, simulate=False)
    assert len(tour.groups) == 1 and tour.visited == 2 and tour.reconfigurations == 0
    p = [({}, (0, 0, 0))] + [(r["configuration"], r["table_translation"]) for r in rows[:2]]
    legs = [table_time(arm, p[i], p[k]) for i, k in ((0, 1), (1, 2), (2, 0))]
    link_s = 5.0 + 2.5 + 0.5 + 0.2  # tf1, settle, ramp, 0.2 s: one link move's simulated time
    assert tour.times["table_s"] == pytest.approx(sum(legs), rel=1e-9)  # both orders: a triangle
    assert tour.times["dwell_s"] == 14.0
    assert tour.times["arm_s"] == pytest.approx(6 * link_s)  # deploy 3 links, fold 3
    total = 6 * link_s + sum(legs) + 14.0
    s = tour.summary()
    assert s["total_s"] == pytest.approx(total, rel=1e-12)
    assert s["fasteners_per_hour"] == pytest.approx(3600 * 2 / total, rel=1e-12)
    assert s["coverage"] == pytest.approx(2 / 3) and s["max_tilt_deg"] == pytest.approx(
        math.degrees(0.02)
    )
    # link 3 is 64.6 mm from the inboard rib at WORK; the table's 20 mm towards it leaves 44.6
    assert s["success"] and s["min_clearance_m"] == pytest.approx(0.0646 - 0.02, abs=1e-3)


def test_a_stop_below_the_margin_is_a_failure(arm):
    # the table lowered by 80 mm puts link 1 (72 mm above the lower skin) into the skin
    rows = [_row(0, WORK, (0.0, 0.0, -0.08))]
    tour = plan_tour(arm, {"fasteners": rows}, simulate=False)
    assert not tour.success and tour.min_clearance_m < 0
    assert any("clearance" in f and "f/000" in f for f in tour.failures)


def test_a_move_below_the_margin_is_flagged(arm):
    close = SimpleNamespace(worst_m=0.006, pair=("link4", "rib_inboard"), lower_bound_m=0.0059,
                            tol=1e-4)  # fmt: skip
    bay = SimpleNamespace(along=lambda res, margin, tol=1e-4: close)
    run = ArmRun(arm, bay, None, 0.01)
    res = segment(arm, {}, {"joint2": 0.3}, 1.0)
    run.record("deploy", "move", "joint2", 0.3, res)
    m = run.moves[-1]
    assert not m.ok and m.bay_clearance_m == 0.006 and m.bay_pair == ("link4", "rib_inboard")
    assert run.q["joint2"] == pytest.approx(0.3)
    clear = SimpleNamespace(worst_m=0.02, pair=("link4", "rib_inboard"), lower_bound_m=0.019,
                            tol=1e-4)  # fmt: skip
    run.bay = SimpleNamespace(along=lambda res, margin, tol=1e-4: clear)
    run.record("deploy", "move", "joint2", 0.3, res)
    assert run.moves[-1].ok


def test_report_rows_reads_objects_and_dicts():
    obj = SimpleNamespace(id="a", type="t", position=[1, 2, 3], reached=True, reason=None,
                          configuration={"joint2": 1.0}, translation=[0.1, 0, 0],
                          clearance_m=0.02)  # fmt: skip
    rows = report_rows(SimpleNamespace(fasteners=[obj, _row(1, {})]))
    assert rows[0]["table_translation"] == (0.1, 0.0, 0.0) and rows[0]["position"] == (1, 2, 3)
    assert rows[1]["id"] == "f/001"


def _fake_coverage(monkeypatch, arm, reach_cfg):
    """A stand-in for task.coverage: the first fastener reached at ``reach_cfg``."""
    mod = types.ModuleType("pin_snake.task.coverage")

    def coverage(arm_, bay=None, fasteners=None, *, margin=0.01):
        out = []
        for k, f in enumerate(fasteners):
            r = _row(k, reach_cfg, reached=k == 0, kind=f.type)
            out.append({**r, "id": f.id, "position": f.position})
        return SimpleNamespace(fasteners=out)

    def save_coverage_png(report, path):
        path.write_bytes(b"\x89PNG fake")

    mod.coverage, mod.save_coverage_png = coverage, save_coverage_png
    monkeypatch.setitem(sys.modules, "pin_snake.task.coverage", mod)
    import pin_snake.task

    monkeypatch.setattr(pin_snake.task, "coverage", mod, raising=False)


def test_cli_task_json(monkeypatch, tmp_path, capsys, arm):
    from pin_snake.cli import main

    _fake_coverage(monkeypatch, arm, {"joint2": D(40)})  # one link out: a short run
    code = main(["task", "--fasteners", "3", "--out", str(tmp_path), "--json", "--dwell", "5"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    doc = json.loads((tmp_path / "task.json").read_text())
    assert (tmp_path / "coverage.png").exists() and (tmp_path / "playback.html").exists()
    assert len(doc["fasteners"]) == 3 == len(out["fasteners"])
    f = doc["fasteners"][0]
    assert set(f) >= {"id", "type", "position", "reached", "reason", "configuration",
                      "clearance_m"}  # fmt: skip
    assert set(f["configuration"]) == set(arm.joint_names)
    s = doc["summary"]
    # the stand-in's configuration does not put the tool at the real fastener: after the
    # deployment the table cannot reach it, which is reported, not hidden
    assert s["visited"] == 0 and s["reconfigurations"] == 0 and s["dwell_s"] == 0.0
    assert any("does not reach" in x for x in s["failures"]) and not s["success"]
    assert not f["reached"] and f["reason"].startswith("not visited")
    assert s["arm_s"] > 10  # deploy joint2 and fold it: two simulated moves of 8.2 s or more
    assert s["total_s"] == pytest.approx(s["arm_s"] + s["azimuth_s"] + s["table_s"])
    assert s["min_clearance_m"] >= 0.01 and s["coverage_per_type"]
    kinds = [m["stage"] for m in doc["moves"]]
    assert kinds[0] == "deploy" and kinds[-1] == "fold"


def test_cli_task_bad_input(capsys):
    from pin_snake.cli import main

    assert main(["task", "--fasteners", "none"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--fasteners 'none'" in err and "\n" not in err
    assert main(["task", "--dwell", "-1"]) == 2
