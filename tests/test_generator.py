"""The generator: committed models equal its output, the arm fits, mass properties are exact."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from pin_snake.errors import GeometryError
from pin_snake.model import model_path
from pin_snake.models import (
    ArmSpec,
    Primitive,
    build_urdf,
    combine,
    deployed_reach,
    link_primitives,
    porthole_margin,
)

from .conftest import REPO


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_committed_files_equal_generator_output(name):
    spec = ArmSpec.from_json((REPO / "pin_snake" / "models" / "data" / f"{name}.json").read_text())
    assert (REPO / "pin_snake" / "models" / "data" / f"{name}.urdf").read_text() == build_urdf(spec)
    # and the spec round-trips through JSON unchanged
    assert ArmSpec.from_json(spec.to_json()) == spec
    # the installed package data is the same file
    assert model_path(name).read_text() == build_urdf(spec)


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_folded_arm_passes_porthole_and_deployed_arm_reaches_a_rib(name):
    spec = ArmSpec.from_json((REPO / "pin_snake" / "models" / "data" / f"{name}.json").read_text())
    assert porthole_margin(spec) <= 1.0  # inside the 0.46 m x 0.25 m ellipse
    assert deployed_reach(spec) >= 0.6  # half of a 1.2 m bay: reaches either rib


def _grid_mass_properties(prim: Primitive, n: int = 40):
    """Brute-force mass properties of a box by a midpoint grid of point masses."""
    a, b, c = prim.size
    xs = (np.arange(n) + 0.5) / n - 0.5
    x, y, z = np.meshgrid(xs * a, xs * b, xs * c, indexing="ij")
    pts = np.stack([x.ravel(), y.ravel(), z.ravel()], 1) + prim.origin
    w = prim.mass / pts.shape[0]
    return w, pts


def test_composite_inertia_matches_brute_force_integration():
    spec = ArmSpec.from_json((REPO / "pin_snake" / "models" / "data" / "fixed3.json").read_text())
    boxes = [p for p in link_primitives(spec)["link2"] if p.kind == "box"]
    mp = combine(boxes)
    ws, pts = zip(*[_grid_mass_properties(p) for p in boxes], strict=True)
    pts_all = np.concatenate(pts)
    w_all = np.concatenate([np.full(p.shape[0], w) for w, p in zip(ws, pts, strict=True)])
    m = w_all.sum()
    com = (w_all[:, None] * pts_all).sum(0) / m
    d = pts_all - com
    inertia = np.einsum("i,ij,ik->jk", w_all, d, d)
    inertia = np.trace(inertia) * np.eye(3) - inertia
    np.testing.assert_allclose(mp.mass, m, rtol=1e-12)
    np.testing.assert_allclose(mp.com, com, atol=1e-12)
    # midpoint rule on a 40^3 grid: relative error O(1/n^2) ~ 1e-3 on the thin directions
    np.testing.assert_allclose(mp.inertia, inertia, rtol=2e-3, atol=1e-6 * np.abs(inertia).max())


def test_cylinder_inertia_closed_form():
    p = Primitive("c", "cylinder", (0.1, 0.4), (0, 0, 0), 2.0, "x")
    np.testing.assert_allclose(
        np.diag(p.inertia()), [2 * (3 * 0.01 + 0.16) / 12] * 2 + [0.01], rtol=1e-14
    )


def test_channels_that_do_not_nest_are_rejected():
    spec = ArmSpec.from_json((REPO / "pin_snake" / "models" / "data" / "hexapod4.json").read_text())
    with pytest.raises(GeometryError, match=r"link3 web 0\.2 m does not nest in link2: at most"):
        spec.with_channel(3, web=0.2)
    with pytest.raises(GeometryError, match="link3 leg"):
        spec.with_channel(3, leg=0.09)
    with pytest.raises(GeometryError, match="hits the joint2 pin"):
        spec.with_channel(3, length=0.36)
    with pytest.raises(GeometryError, match="must be positive"):
        spec.with_channel(2, wall=-0.001)
    with pytest.raises(GeometryError, match="tilt must be"):
        replace(spec, tilt="gimbal")


def test_generator_builds_a_new_arm_that_loads(tmp_path):
    """A 5-link arm made from hexapod4's parameters: loads, has joint2..joint5, and the
    zigzag axes alternate."""
    import pin_snake as ps
    from pin_snake.models import Channel, JointHardware, write_model

    base = ArmSpec.from_json((REPO / "pin_snake" / "models" / "data" / "hexapod4.json").read_text())
    ch = (*base.channels, Channel(length=0.21, web=0.065, leg=0.06, wall=0.003))
    js = (*base.joints, JointHardware(0.3, 0.05, 0.05, radius=0.02, brake_rating=8.0))
    spec = replace(base, name="arm5", channels=ch, joints=js, payload=None)
    _, urdf = write_model(spec, tmp_path)
    arm = ps.load(urdf)
    assert arm.passive_joints == ("joint2", "joint3", "joint4", "joint5")
    assert math.isclose(arm.model.effortLimit[arm.model.joints[arm.joint_id("joint5")].idx_v], 8.0)
    signs = []
    for j in arm.passive_joints:
        sub = arm.subsystem(free=[j])
        signs.append(sub.pendulum().axis_sign)
    assert signs == [1, -1, 1, -1]
