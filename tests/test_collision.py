"""Collision and clearance with coal (issue 15): against hand computations, the run sampler's
guarantee, the folded arms at rest and through the porthole."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from pin_snake.integrate import hermite
from pin_snake.task import BaySpec, Clearance, bay_for


@pytest.fixture(scope="module")
def c4(hexapod4):
    return Clearance(hexapod4)


@pytest.fixture(scope="module")
def c3(fixed3):
    return Clearance(fixed3)


def test_bay_placed_at_the_arms_plane(fixed3, hexapod4):
    assert bay_for(hexapod4).arm_plane_z == pytest.approx(0.06 + 0.29)
    assert bay_for(fixed3).arm_plane_z == pytest.approx(0.05 + 0.25)


def test_plane_distance_by_hand(c4, hexapod4):
    """Folded hexapod4: link 1's lower flange (URDF: centre z -0.055, 5 mm thick, in link 1's
    frame at the arm's plane) above the lower skin's inner face, skin_below_arm under it."""
    r = c4.at(hexapod4.configuration())
    want = 0.13 - (0.055 + 0.0025)
    assert r.bay_pair == ("link1", "lower_skin")
    assert r.bay_distance_m == pytest.approx(want, abs=1e-9)
    # raise the skin by 2 cm: the clearance shrinks by 2 cm
    cl = Clearance(hexapod4, BaySpec(skin_below_arm=0.11), self_collision=False)
    assert cl.at(hexapod4.configuration()).min_distance_m == pytest.approx(want - 0.02, abs=1e-9)


def _segment_distance(p, a, b):
    ab = b - a
    s = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + s * ab)))


def test_mast_to_porthole_edge_by_hand(c3, fixed3):
    """fixed3's mast (radius 0.02 m, at (0, -0.04) m) in the porthole: its distance to the
    modelled hole's edge, the inscribed 64-gon, computed in 2-D."""
    spec = c3.bay
    a, b, n = spec.porthole[0] / 2, spec.porthole[1] / 2, spec.porthole_segments
    t = 2 * np.pi * np.arange(n + 1) / n
    poly = np.stack([a * np.cos(t), b * np.sin(t)], axis=1)
    centre = np.array([0.0, -0.04])
    want = min(_segment_distance(centre, poly[k], poly[k + 1]) for k in range(n)) - 0.02
    d = c3.distances(fixed3.configuration())
    mast = [k for k, (i, j) in enumerate(c3.pairs) if c3.body[i] == "neck"]
    mast = [k for k in mast if c3.body[c3.pairs[k][1]] == "lower_skin"]
    assert min(d[mast]) == pytest.approx(want, abs=1e-7)
    assert want == pytest.approx(0.065, abs=1e-3)  # 0.125 - 0.04 - 0.02, minus the sagitta


def test_folded_arms_at_rest_are_clear_of_the_bay(c3, c4, fixed3, hexapod4):
    for cl, arm in ((c3, fixed3), (c4, hexapod4)):
        r = cl.at(arm.configuration())
        assert not r.in_collision and r.bay_distance_m > 0.06
        assert r.self_distance_m > 0.003  # nested channels: a few mm apart
    # a modelling finding, kept visible: folded hexapod4's joint 4 unit overlaps joint 2's by
    # 2 mm (0.05 m apart, radii 0.03 + 0.022), allowed as "in contact by design"
    assert c4.allowed[("link1/joint2_unit", "link3/joint4_unit")] == pytest.approx(-0.002, abs=1e-6)
    assert c3.allowed == {}


def test_extended_link2_hits_the_front_spar(c4, hexapod4):
    """joint2 at pi points link 2 along -x from the mast: its web (URDF: centre 0.18 m, 0.4 m
    long) ends 0.38 m out, 0.03 m past the front spar's inner face at 0.35 m; the penetration
    depth (the shortest way out) is those 0.03 m."""
    r = c4.at(hexapod4.configuration(joint2=math.pi))
    assert r.in_collision and r.bay_pair == ("link2", "front_spar")
    assert r.bay_distance_m == pytest.approx(0.35 - (0.18 + 0.2), abs=1e-7)


def _hump(arm, w, n=2, joint="joint2"):
    """A run of n samples over 1 s, every sample folded, joint2 swinging out and back between
    them: dq = +w at the even samples, -w at the odd (the Hermite hump peaks at w h / 4)."""
    t = np.linspace(0.0, 1.0, n)
    q = np.zeros((n, arm.model.nq))
    dq = np.zeros_like(q)
    k = arm.model.joints[arm.joint_id(joint)].idx_q
    dq[:, k] = w * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    return SimpleNamespace(t=t, q=q, dq=dq, names=arm.joint_names)


def _dense_min(cl, run, m=801):
    """The minimum distance along the run's Hermite interpolant, densely sampled."""
    out = math.inf
    for i in range(len(run.t) - 1):
        for s in np.linspace(run.t[i], run.t[i + 1], m):
            q = hermite(run.t[i], run.t[i + 1], run.q[i], run.q[i + 1], run.dq[i], run.dq[i + 1], s)
            out = min(out, float(cl.distances(q).min()))
    return out


def test_sampler_catches_a_contact_between_samples(hexapod4):
    """Every recorded sample is folded and clear; between them joint 2 swings to 3 rad, where
    link 2 is in the front spar.  Checking the samples misses it; along() does not."""
    cl = Clearance(hexapod4, self_collision=False)
    run = _hump(hexapod4, w=12.0)  # peak 3 rad at t = 0.5
    assert min(cl.at(q).min_distance_m for q in run.q) > 0.05  # the samples: all clear
    tr = cl.along(run, margin=0.005, tol=1e-4)
    assert tr.in_collision and tr.pair == ("link2", "front_spar")
    assert 0.3 < tr.t_worst < 0.7
    dense = _dense_min(cl, run)
    assert dense < 0
    assert tr.lower_bound_m <= dense + 1e-9  # the bound is a bound ...
    assert tr.worst_m <= dense + 1e-3  # ... and the minimum is found (to the dense grid)


def test_sampler_proves_a_clear_run(hexapod4):
    cl = Clearance(hexapod4, self_collision=False)
    run = _hump(hexapod4, w=4.0, n=5)  # 1 rad humps: link 2 stays well inside the bay
    tr = cl.along(run, margin=0.005)
    assert tr.certified and not tr.in_collision
    assert tr.lower_bound_m >= 0.005
    assert tr.lower_bound_m <= _dense_min(cl, run, m=101) + 1e-9


def test_porthole_pass(c3, c4):
    for cl in (c3, c4):
        p = cl.porthole_pass()
        assert not p.in_collision and p.lower_bound_m > 0
        assert p.min_distance_m == pytest.approx(min(p.mast_distance_m, p.folded_distance_m))
        assert 0 < p.min_distance_m < 0.02  # a tight fit: millimetres, not centimetres
    # without the offset the folded links overhang the hole: they go through the skin
    assert c4.porthole_pass(offset=(0.0, 0.0)).in_collision


def test_along_refusals(c4, hexapod4):
    run = _hump(hexapod4, 1.0)
    with pytest.raises(Exception, match="margin"):
        c4.along(run, margin=-1.0)
    bad = SimpleNamespace(t=run.t, q=run.q[:, :2], dq=run.dq[:, :2], names=("tilt_x", "tilt_y"))
    with pytest.raises(Exception, match="no joint"):
        c4.along(bad)
