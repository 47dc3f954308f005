"""The ``tool`` frame and reach (issue 15): checked by an independent Pinocchio model."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.errors import RangeError
from pin_snake.kinematics import Hexapod
from pin_snake.model.arm import model_path
from pin_snake.task.reach import Porthole, reach, reach_all


def _fresh(name):
    """An independent Pinocchio model straight from the embedded URDF file."""
    return pin.buildModelFromUrdf(str(model_path(name)))


def _tool(model, q, t=(0.0, 0.0, 0.0)):
    d = model.createData()
    pin.framesForwardKinematics(model, d, np.asarray(q))
    m = d.oMf[model.getFrameId("tool")]
    return m.translation + np.asarray(t), m.rotation[:, 2]


def _target(arm, angles, q=None):
    q = arm.configuration(angles) if q is None else q
    return _tool(_fresh(arm.name), q)


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_tool_frame_leaves_the_dynamics_unchanged(name):
    text = model_path(name).read_text()
    bare = re.sub(
        r'  <joint name="tool_joint".*?</joint>\n  <link name="tool"/>\n', "", text, flags=re.S
    )
    assert bare != text and "tool" not in bare
    old = pin.buildModelFromXML(bare)
    new = ps.load(name).model
    assert new.nframes == old.nframes + 2  # the fixed joint and the tool link
    rng = np.random.default_rng(3)
    d0, d1 = old.createData(), new.createData()
    for _ in range(5):
        q, v, a = rng.uniform(-1, 1, (3, old.nq))
        np.testing.assert_allclose(pin.crba(new, d1, q), pin.crba(old, d0, q), atol=1e-12)
        np.testing.assert_allclose(
            pin.rnea(new, d1, q, v, a), pin.rnea(old, d0, q, v, a), atol=1e-12
        )
        g0 = pin.computeGeneralizedGravity(old, d0, q)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(new, d1, q), g0, atol=1e-12)


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_tool_frame_is_at_the_far_end_of_the_last_channel(name):
    spec = json.loads(model_path(name).with_suffix(".json").read_text())
    n = len(spec["channels"])
    arm = ps.load(name)
    m, d = arm.model, arm.model.createData()
    q = arm.configuration({f"joint{i}": 0.7 + 0.3 * i for i in range(2, n + 1)}, azimuth=0.4)
    pin.framesForwardKinematics(m, d, q)
    link = d.oMf[m.getFrameId(f"link{n}")]
    sign = 1.0 if n % 2 == 0 else -1.0  # the last channel's direction from its proximal pin
    far = sign * (spec["channels"][-1]["length"] + spec["end_margin"])
    p, z = _tool(m, q)
    np.testing.assert_allclose(p, link.act(np.array([far, 0.0, 0.0])), atol=1e-12)
    np.testing.assert_allclose(z, sign * link.rotation[:, 0], atol=1e-10)


CASES = [
    ("fixed3", {"tilt": 0.1, "azimuth": 0.3, "joint2": 1.2, "joint3": 2.0}),
    ("fixed3", {"tilt": -0.05, "azimuth": -2.0, "joint2": 2.5, "joint3": 0.6}),
    (
        "hexapod4",
        {
            "tilt_x": 0.1,
            "tilt_y": -0.08,
            "azimuth": 0.5,
            "joint2": 1.0,
            "joint3": 2.0,
            "joint4": 1.5,
        },
    ),
    ("hexapod4", {"tilt_x": -0.05, "azimuth": 2.6, "joint2": 2.2, "joint3": 0.4, "joint4": 2.8}),
]


@pytest.mark.parametrize(("name", "angles"), CASES)
def test_reach_puts_the_tool_on_a_reachable_target(name, angles):
    arm = ps.load(name)
    p, a = _target(arm, angles)
    r = reach(arm, p, a)
    assert r.reachable and r.reason is None, r
    assert r.clearance_m is None  # no collision check given: nothing claimed
    # independent check: a fresh Pinocchio model of the URDF file, plus the table's translation
    model = _fresh(name)
    tp, tz = _tool(model, r.q, r.table_translation)
    assert np.linalg.norm(tp - p) < 1e-3
    assert math.acos(min(1.0, float(tz @ a))) < 1e-3  # the tool's axis along the approach
    assert np.all(r.q >= model.lowerPositionLimit - 1e-12)
    assert np.all(r.q <= model.upperPositionLimit + 1e-12)
    assert r.porthole_clearance_m >= 0
    if name == "hexapod4":
        d = model.createData()
        pin.framesForwardKinematics(model, d, r.q)
        hx = Hexapod()
        legs = hx.leg_lengths(d.oMf[model.getFrameId("table")].rotation, r.table_translation)
        assert np.all(np.abs(legs - hx.nominal()) <= hx.stroke + 1e-9)
    else:
        assert np.all(r.table_translation == 0)


def test_reach_all_gives_distinct_valid_solutions():
    arm = ps.load("fixed3")
    p, a = _target(arm, CASES[0][1])
    sols = reach_all(arm, p, a, seeds=12)
    assert all(s.reachable for s in sols) and len(sols) >= 1
    model = _fresh("fixed3")
    for i, s in enumerate(sols):
        assert np.linalg.norm(_tool(model, s.q)[0] - p) < 1e-3
        for t in sols[:i]:
            assert np.max(np.abs(s.q - t.q)) > 1e-3


def test_out_of_reach():
    arm = ps.load("hexapod4")
    r = reach(arm, [2.0, 0.5, 0.35], [1.0, 0.0, 0.0], seeds=4)
    assert not r.reachable and r.reason == "out of reach"
    # within the bound of the chain's lengths, but beyond the extended arm: also out of reach
    r = reach(ps.load("fixed3"), [0.0, 0.9, 0.3], [0.0, 1.0, 0.0], seeds=4)
    assert r.reason == "out of reach" and r.position_error_m > 0.1


def test_a_target_that_needs_a_tilt_beyond_its_limit_says_joint_range():
    arm = ps.load("hexapod4")
    q = arm.configuration(azimuth=0.3, joint2=1.2, joint3=2.0, joint4=1.0)
    q[arm.model.joints[arm.joint_id("tilt_x")].idx_q] = 0.5  # 28.6 deg > the 15 deg limit
    p, a = _target(arm, None, q)
    r = reach(arm, p, a, seeds=6, translate=False)
    assert not r.reachable and r.reason == "joint range"


def test_a_target_that_needs_the_mast_outside_the_porthole_says_porthole():
    arm = ps.load("fixed3")  # mast r = 20 mm on an axis 40 mm off the pivot; skin 0.17 m up
    th = 0.22
    p, a = _target(arm, {"tilt": th, "azimuth": 0.3, "joint2": 1.2, "joint3": 2.0})
    small = Porthole(axes=(0.2, 0.1), center=(0.0, -0.04))
    assert reach(arm, p, a, seeds=6).reachable  # the 0.46 x 0.25 m porthole lets it through
    r = reach(arm, p, a, seeds=6, porthole=small)
    assert not r.reachable and r.reason == "porthole"
    # independent: where the tilted mast's axis meets the skin plane z = 0.17 m, and the
    # mast's section (radius r / cos th) against the minor half axis 0.05 m
    z = (0.17 - 0.04 * math.sin(th)) / math.cos(th)
    off = -0.04 * math.cos(th) + z * math.sin(th) + 0.04
    np.testing.assert_allclose(r.porthole_clearance_m, 0.05 - off - 0.02 / math.cos(th), atol=1e-6)
    level = reach(
        arm, *_target(arm, {"azimuth": 0.3, "joint2": 1.2, "joint3": 2.0}), porthole=small
    )
    assert level.reachable
    np.testing.assert_allclose(level.porthole_clearance_m, 0.05 - 0.02, atol=1e-6)


def test_collision_check_is_asked_and_obeyed():
    arm = ps.load("fixed3")
    p, a = _target(arm, CASES[0][1])
    seen = []

    def ok(q, t):
        seen.append((np.shape(q), np.shape(t)))
        return True, 0.05

    r = reach(arm, p, a, seeds=4, collision_free=ok)
    assert r.reachable and r.clearance_m == 0.05 and seen[0] == ((arm.model.nq,), (3,))
    r = reach(arm, p, a, seeds=4, collision_free=lambda q, t: (False, -0.01))
    assert not r.reachable and r.reason == "collision" and r.clearance_m == -0.01
    near = lambda q, t: (True, 0.005)  # noqa: E731
    r = reach(arm, p, a, seeds=4, collision_free=near, clearance=0.01)  # 5 mm < the 10 asked
    assert r.reason == "collision" and r.porthole_clearance_m > 0.01


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"approach": [1.0, 1.0, 0.0]}, "must be a unit vector"),
        ({"position": [0.1, float("nan"), 0.3]}, "position = "),
        ({"position": [0.1, 0.2]}, "must be 3 finite numbers"),
        ({"tol": 0.0}, "tol = 0.0 m must be > 0"),
        ({"clearance": -1.0}, "clearance = -1.0 m must be >= 0"),
        ({"seeds": 0}, "seeds = 0 must be an integer >= 1"),
    ],
)
def test_bad_input_gets_one_line(kw, message):
    args = {"position": [0.3, 0.3, 0.3], "approach": [1.0, 0.0, 0.0], **kw}
    with pytest.raises(RangeError, match=re.escape(message)) as err:
        reach(ps.load("fixed3"), **args)
    assert "\n" not in str(err.value)


def test_porthole_edge_distance_against_the_axes():
    ph = Porthole(axes=(0.46, 0.25))
    assert ph.edge_distance([0.0, 0.0]) == pytest.approx(0.125, abs=1e-9)
    s = np.linspace(0, 2 * np.pi, 400001)
    edge = np.stack([0.23 * np.cos(s), 0.125 * np.sin(s)], axis=1)
    for pt in ([0.1, 0.0], [0.15, -0.05], [-0.2, 0.03]):  # brute force on a dense edge
        assert ph.edge_distance(pt) == pytest.approx(
            np.min(np.linalg.norm(edge - pt, axis=1)), abs=1e-7
        )
    assert ph.edge_distance([0.0, 0.2]) == pytest.approx(-0.075, abs=1e-9)
    with pytest.raises(RangeError, match="Porthole.axes"):
        Porthole(axes=(0.0, 0.2))
