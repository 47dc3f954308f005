"""Coverage of the bay's fasteners (issue 15), checked by the independent :func:`verify`."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.model.arm import model_path
from pin_snake.task import bay_for, fasteners, reach
from pin_snake.task.coverage import (
    collision_checker,
    coverage,
    save_coverage_png,
    tool_heads,
    verify,
    with_head,
)
from pin_snake.task.design import check_design


@pytest.fixture(scope="module")
def setup():
    arm = ps.load("hexapod4")
    bay = bay_for(arm)
    fs = fasteners(bay)
    # one of each type (the spar-web one reached, the skin ones not, see the README), an
    # outsider far beyond the arm
    pick = [fs[5], fs[100], fs[330]]
    far = replace(fs[5], id="far/000", position=(3.0, 0.0, 0.35))
    rep = coverage(arm, bay, pick + [far], seeds=6)
    return arm, bay, rep


def test_the_tool_direction_is_the_reverse_of_the_fastener_normal():
    arm = ps.load("hexapod4")
    f = fasteners(bay_for(arm))[5]
    assert f.tool_direction == tuple(-v for v in f.approach)
    a = with_head(arm, tool_heads(arm)["offset+"], 0.012)
    r = reach(a, f.position, f.tool_direction, seeds=6)
    assert r.reachable
    d = a.model.createData()
    pin.framesForwardKinematics(a.model, d, r.q)
    z = d.oMf[a.model.getFrameId("tool")].rotation[:, 2]
    # the tool moves into the face: against its normal into the bay
    assert float(z @ np.asarray(f.approach)) < -0.999


def test_reached_fasteners_pass_the_independent_check(setup):
    arm, bay, rep = setup
    assert [r.id for r in rep.results][-1] == "far/000"
    reached = [r for r in rep.results if r.reached]
    assert reached, rep.results
    v = verify(arm, bay, rep)
    assert v.passed, v.failures
    assert v.checked == len(reached)
    assert v.max_position_error_m < 1e-3 and v.min_distance_m >= rep.margin - 1e-6
    for r in reached:
        assert r.clearance_m >= rep.margin
        assert set(r.configuration) == set(arm.model.names[1:])  # every joint, table's too
        assert r.porthole_clearance_m >= 0


def test_verify_catches_a_false_claim(setup):
    arm, bay, rep = setup
    r = next(r for r in rep.results if r.reached)
    cfg = dict(r.configuration, joint2=r.configuration["joint2"] + 0.05)
    bad = replace(rep, results=(replace(r, configuration=cfg),))
    v = verify(arm, bay, bad)
    assert not v.passed and "mm from the fastener" in v.failures[0][1]
    moved = replace(r, table_translation=(r.table_translation[0], 0.6, 0.0))
    v = verify(arm, bay, replace(rep, results=(moved,)))
    assert not v.passed


def test_a_fastener_beyond_the_arm_is_out_of_reach(setup):
    _, _, rep = setup
    far = rep.results[-1]
    assert not far.reached and far.reason == "out of reach"


def test_the_checker_translates_the_table_and_keeps_the_leg_bases(setup):
    arm, bay, _ = setup
    check = collision_checker(arm, bay, margin=0.0)
    cl = check.clearance
    q = pin.neutral(arm.model)
    ok, d = check(q, np.zeros(3))
    assert ok and d == pytest.approx(float(cl.distances(q).min()), abs=1e-6)  # GJK warm starts
    cl.distances(q)
    before = [cl.gdata.oMg[g].translation.copy() for g in range(cl.n_arm)]
    t = np.array([0.01, -0.02, -0.04])
    cl.distances(q, table_translation=t)
    after = [cl.gdata.oMg[g].translation for g in range(cl.n_arm)]
    for g in range(cl.n_arm):  # the arm moves by t, a leg's middle by t / 2 (base fixed)
        want = t / 2 if g in cl.legs else t
        np.testing.assert_allclose(after[g] - before[g], want, atol=1e-12)


def test_the_picture_is_written_and_design_takes_the_report(setup, tmp_path):
    _, _, rep = setup
    path = save_coverage_png(rep, tmp_path / "sub" / "coverage.png")
    assert path.exists() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    d = check_design("hexapod4", 0.0, coverage=rep)
    assert d.coverage == pytest.approx(rep.fraction)
    assert check_design("hexapod4", 0.0, coverage=lambda spec: 0.25).coverage == 0.25
    assert check_design("hexapod4", 0.0).coverage is None
    assert model_path("hexapod4").exists()


def test_one_fastener_of_each_type_is_reached_and_verified():
    # issue 15's done-condition on hexapod4 in the default bay; the seeds (count, rng) found
    # good for each (README "Reaching the fasteners"): the collision hinge moves the links out
    # of the webs
    arm = ps.load("hexapod4")
    bay = bay_for(arm)
    by = {f.id: f for f in fasteners(bay)}
    picks = [
        ("rib_outboard/flange_front/005", 6, 0),  # rib flange to spar web
        ("rib_outboard/flange_lower/024", 10, 0),  # rib flange to (lower) skin
        ("front_spar/cap_lower/008", 8, 2),  # spar cap to (lower) skin
    ]
    results = []
    for fid, n, rng in picks:
        rep = coverage(arm, bay, [by[fid]], seeds=n, rng=rng)
        (r,) = rep.results
        assert r.reached, (fid, r.reason, r.clearance_m)
        v = verify(arm, bay, rep)
        assert v.passed and v.checked == 1, v.failures
        assert v.min_distance_m >= rep.margin - 1e-6 and v.max_position_error_m < 1e-3
        results.append(r)
    assert {r.type for r in results} == {
        "rib_flange_to_spar_web",
        "rib_flange_to_skin",
        "spar_cap_to_skin",
    }
    for r in results[1:]:  # the skin rows on a right-angle head, below the links' plane
        assert r.head.startswith("down")
