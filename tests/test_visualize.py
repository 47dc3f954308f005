"""3D playback: the wing-box scene, the hexapod's legs, the offline HTML, in a real browser."""

from __future__ import annotations

import base64
import itertools
import json
import math
import os
import re

import numpy as np
import pytest
import umsgpack

import pin_snake as ps
from pin_snake.cli import main
from pin_snake.sim import Effects
from pin_snake.viz import (
    Hexapod,
    WingBox,
    export_html,
    find_browser,
    scene_commands,
    screenshot,
    snapshot_matplotlib,
)

D = math.radians
ORANGE = np.array([242, 140, 25])  # the URDF's channel colour (0.95, 0.55, 0.1)


def link_vertices(arm, q) -> np.ndarray:
    """World points of the links' visual shapes at q (box corners, cylinder rims), N x 3, from
    Pinocchio's forward kinematics: the arm as the scene draws it."""
    import pinocchio as pin

    d, gd = arm.model.createData(), pin.GeometryData(arm.visual_model)
    pin.forwardKinematics(arm.model, d, np.asarray(q, float))
    pin.updateGeometryPlacements(arm.model, d, arm.visual_model, gd)
    out = []
    for k, go in enumerate(arm.visual_model.geometryObjects):
        if not go.name.startswith("link"):
            continue
        g = go.geometry
        if hasattr(g, "halfSide"):
            local = [np.array(s) * g.halfSide for s in itertools.product((-1, 1), repeat=3)]
        else:
            t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
            local = [
                np.array([g.radius * math.cos(a), g.radius * math.sin(a), z * g.halfLength])
                for a in t
                for z in (-1, 1)
            ]
        out += [gd.oMg[k].act(loc) for loc in local]
    return np.array(out)


def drawn_wingbox(arm):
    """The wing-box as recorded in the scene's meshcat commands, in the world (each part's
    transform composed with its parents'): for each part its extent along world (x, y, z) and
    its position; the lower skin's vertices and faces, and the porthole's rim (the skin's
    vertices nearer than 0.3 m to the pivot; the spars and ribs are further)."""
    cmds, _ = scene_commands(arm)
    frames, geos = {}, {}
    for c in cmds:
        path = c.get("path", "")
        if c["type"] == "set_transform":
            frames[path] = np.array(c["matrix"], float).reshape(4, 4).T  # column-major
        elif c["type"] == "set_object" and path.startswith("/meshcat/wingbox/"):
            geos[path] = c["object"]["geometries"][0]

    def world(path):
        t, parts = np.eye(4), path.strip("/").split("/")
        for k in range(1, len(parts) + 1):
            t = t @ frames.get("/" + "/".join(parts[:k]), np.eye(4))
        return t

    out = {}
    for path, geo in geos.items():
        t = world(path)
        part = out[path.rsplit("/", 1)[1]] = {"pos": t[:3, 3]}
        if geo["type"] == "BoxGeometry":
            size = np.array([geo["width"], geo["height"], geo["depth"]])
            part["size"] = np.abs(t[:3, :3]) @ size
        else:
            attr = geo["data"]
            v = np.frombuffer(attr["attributes"]["position"]["array"].data, "<f4")
            v = v.reshape(-1, 3).astype(float) @ t[:3, :3].T + t[:3, 3]
            part["verts"] = v
            part["faces"] = np.frombuffer(attr["index"]["array"].data, "<u4").reshape(-1, 3)
            part["rim"] = v[np.hypot(v[:, 0], v[:, 1]) < 0.3]
    return out


@pytest.fixture(scope="module")
def swing(tmp_path_factory, hexapod4):
    """A short swing of hexapod4's link 2 (30 -> 90 deg), saved as a result file.  The tilt
    axis is across the folded arm (gamma = 90 deg: tilt_y at azimuth 0); about the folded arm's
    own axis (gamma = 0, tilt_x) joint 2's singular angle is near 90 deg, where it would end."""
    sub = hexapod4.subsystem(free=["joint2"])
    plan = ps.plan_sigmoid(sub, D(30), D(90), 2.5, gamma=D(90))
    assert plan.success, plan.message
    res = ps.simulate(sub, plan, 2.5, theta0=D(30), effects=Effects.ideal())
    path = tmp_path_factory.mktemp("play") / "swing.npz"
    res.save(path)
    return path, res


def test_wingbox_and_hexapod_geometry():
    with pytest.raises(ps.RangeError, match=r"rib_spacing = 2.0 m is outside \[0.9, 1.2\]"):
        WingBox(rib_spacing=2.0)
    with pytest.raises(ps.RangeError, match="height"):
        WingBox(height=0.1)
    with pytest.raises(ps.RangeError, match="front_spar_x"):
        WingBox(front_spar_x=-0.2)  # the front spar would cut the porthole (semi-axis 0.23)
    hx = Hexapod()
    nominal = hx.nominal()
    assert np.allclose(nominal, nominal[0])  # symmetric legs at a level table
    import pinocchio as pin

    tilted = hx.leg_lengths(pin.exp3(np.array([D(2.0), 0.0, 0.0])))
    assert 0 < np.max(np.abs(tilted - nominal)) < hx.stroke  # 2 deg is well inside the stroke
    big = hx.leg_lengths(pin.exp3(np.array([D(15.0), 0.0, 0.0])))
    assert np.max(np.abs(big - nominal)) < hx.stroke  # the stroke covers the +-15 deg range
    assert np.max(np.abs(big - nominal)) > Hexapod(stroke=0.03).stroke  # a shorter one not


def test_wingbox_is_drawn_in_the_arms_frame(hexapod4):
    """The bay as drawn, in the models' frame (folded arm along +x, links swinging out to +y):
    the porthole's major axis along x, the spars across x (front behind the mast, rear ahead
    of the folded arm), the ribs across y (inboard on +y)."""
    box = WingBox()
    assert box.chord == pytest.approx((-0.35, 1.15)) and box.span == pytest.approx((-0.6, 0.6))
    w = drawn_wingbox(hexapod4)
    for name, x in (("front_spar", -0.35), ("rear_spar", 1.15)):
        assert w[name]["pos"][:2] == pytest.approx([x, 0.0])
        assert w[name]["size"][:2] == pytest.approx([0.006, 1.2])  # thin in x, spanning y
    for name, y in (("rib_inboard", 0.6), ("rib_outboard", -0.6)):
        assert w[name]["pos"][:2] == pytest.approx([0.4, y])
        assert w[name]["size"][:2] == pytest.approx([1.5, 0.006])  # thin in y, spanning x
    assert w["upper_skin"]["size"][:2] == pytest.approx([1.5, 1.2])
    assert w["upper_skin"]["pos"][:2] == pytest.approx([0.4, 0.0])
    # the lower skin: the bay's rectangle minus the porthole, 0.46 m along x by 0.25 m along y
    skin = w["lower_skin"]
    v, rim = skin["verts"], skin["rim"]
    assert len(rim) >= 32
    assert np.allclose((rim[:, 0] / 0.23) ** 2 + (rim[:, 1] / 0.125) ** 2, 1.0, atol=1e-5)
    assert np.abs(rim[:, 0]).max() == pytest.approx(0.23, abs=1e-4)
    assert np.abs(rim[:, 1]).max() == pytest.approx(0.125, abs=1e-4)
    assert v[:, 0].min() == pytest.approx(-0.35) and v[:, 0].max() == pytest.approx(1.15)
    assert np.abs(v[:, 1]).max() == pytest.approx(0.6)
    tri = v[skin["faces"]]
    normal_z = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2]
    assert np.all(normal_z > 0)  # no face folded over another
    assert not box.in_porthole(tri.mean(axis=1)).any()  # nothing covers the porthole
    r = rim[np.argsort(np.arctan2(rim[:, 1], rim[:, 0]))]
    hole = 0.5 * abs(np.dot(r[:, 0], np.roll(r[:, 1], -1)) - np.dot(r[:, 1], np.roll(r[:, 0], -1)))
    assert normal_z.sum() / 2 == pytest.approx(1.5 * 1.2 - hole, rel=1e-5)  # corners filled


@pytest.mark.parametrize("model", ["fixed3", "hexapod4"])
def test_folded_arm_lies_along_the_porthole(model, hexapod4):
    """Folded, the arm lies over the porthole along its major axis: its links stay inside the
    porthole's width, and the porthole, slid along its axis onto the footprint, contains it
    (the arm passes through it lengthwise).  The mast (joint 2's pin) is in the porthole."""
    import pinocchio as pin

    arm = ps.load(model)
    rim = drawn_wingbox(hexapod4)["lower_skin"]["rim"]  # the porthole as drawn
    a, b = np.abs(rim[:, 0]).max(), np.abs(rim[:, 1]).max()  # its semi-axes along x and y

    q = pin.neutral(arm.model)
    pts = link_vertices(arm, q)
    assert np.all(np.abs(pts[:, 1]) < b)  # inside the porthole's width, all along
    c = (pts.max(axis=0) + pts.min(axis=0)) / 2
    assert np.max(((pts[:, 0] - c[0]) / a) ** 2 + ((pts[:, 1] - c[1]) / b) ** 2) < 1.0
    assert np.ptp(pts[:, 0]) > 3 * np.ptp(pts[:, 1])  # and it is long in x
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, q)
    pin2 = d.oMi[arm.joint_id(arm.passive_joints[0])].translation
    assert (pin2[0] / a) ** 2 + (pin2[1] / b) ** 2 < 1.0


def test_deployed_arm_reaches_inside_the_bay(hexapod4):
    """Deployed, the links swing out towards +y, the inboard rib: the demo's working
    configuration puts the end-effector at the inboard rib, the concurrent phase's second
    fastener keeps every link between the spars and the ribs."""
    from pin_snake.demo import SECOND, WORKING
    from pin_snake.kinematics import tip_position

    box = WingBox()
    w = drawn_wingbox(hexapod4)
    y_inboard = w["rib_inboard"]["pos"][1]
    x_front, x_rear = w["front_spar"]["pos"][0], w["rear_spar"]["pos"][0]
    work = hexapod4.configuration({k: D(v) for k, v in WORKING.items()})
    tip = tip_position(hexapod4, work)
    assert box.in_bay(tip[None])[0] and x_front < tip[0] < x_rear
    assert 0 < y_inboard - tip[1] < 0.05  # at the inboard rib's flange
    second = hexapod4.configuration({k: D(v) for k, v in {**WORKING, **SECOND}.items()})
    pts = link_vertices(hexapod4, second)
    assert box.in_bay(pts).all()
    assert pts[:, 1].max() > 0.5 and pts[:, 1].min() > -0.1  # swung out to +y only


def test_matplotlib_sketch_in_the_arms_frame(tmp_path, monkeypatch, hexapod4):
    """The browser-free sketch draws the same bay: the porthole's major axis along x, the
    folded arm along it, the outline between the spars (x) and the ribs (y)."""
    from matplotlib.figure import Figure

    figs = []
    with monkeypatch.context() as m:  # keep the figure to look at its lines
        m.setattr(Figure, "savefig", lambda self, *a, **k: figs.append(self))
        snapshot_matplotlib(tmp_path / "folded.png", hexapod4)
    lines = [np.array(ln.get_data_3d()) for ln in figs[0].axes[0].lines]
    porthole = next(xyz for xyz in lines if xyz.shape[1] == 60)
    assert np.ptp(porthole[0]) == pytest.approx(0.46, abs=1e-3)
    assert np.ptp(porthole[1]) == pytest.approx(0.25, abs=1e-3)
    outline = np.hstack([xyz for xyz in lines if xyz.shape[1] == 5])
    assert outline[0].min() == pytest.approx(-0.35) and outline[0].max() == pytest.approx(1.15)
    assert outline[1].min() == pytest.approx(-0.6) and outline[1].max() == pytest.approx(0.6)
    arm = next(ln for ln in figs[0].axes[0].lines if ln.get_marker() == "o")
    x, y, _ = np.array(arm.get_data_3d())
    assert np.ptp(x) > 0.3 and np.all(np.abs(y) < 0.125)


def test_export_is_self_contained_and_ordered(tmp_path, hexapod4, swing):
    _, res = swing
    out = export_html(tmp_path / "swing.html", hexapod4, res, fps=10)
    html = (tmp_path / "swing.html").read_text()
    assert out["frames"] == 26 and out["legs_out_of_stroke_s"] == []
    # nothing to fetch: no src/href to anything but data, no stylesheet or script links
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']+)""", html)
    assert all(r.startswith(("data:", "#")) for r in refs), refs
    assert "<link" not in html
    blobs = json.loads(re.search(r"var commands = (\[.*?\]);", html, re.S).group(1))
    cmds = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    kinds = [c["type"] for c in cmds]
    assert kinds[-1] == "set_animation" and kinds.count("set_animation") == 1
    paths = {c["path"] for c in cmds}
    assert any("/arm/visuals/link2" in p for p in paths)
    assert {"/meshcat/wingbox/lower_skin", "/meshcat/markers/trace"} <= paths
    assert not any("/collisions/" in p for p in paths)


def test_brake_markers_follow_the_result(hexapod4, swing):
    _, res = swing
    cmds, _ = scene_commands(hexapod4, res, fps=5)
    anim = next(c for c in cmds if c["type"] == "set_animation")
    tracks = {a["path"]: a for a in anim["animations"]}
    assert "/meshcat/markers/brakes/joint2/released" in tracks
    assert "/meshcat/markers/legs/0" in tracks


def test_cli_play_and_show(tmp_path, swing, capsys):
    path, _ = swing
    html = tmp_path / "p.html"
    assert main(["play", str(path), "--html", str(html), "--fps", "10", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["frames"] == 26 and html.stat().st_size > 500_000
    assert (
        main(
            ["show", "fixed3", "--lock", "joint2=90", "--html", str(tmp_path / "s.html"), "--json"]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["model"] == "fixed3"
    png = snapshot_matplotlib(tmp_path / "m.png", ps.load("fixed3"))
    assert png.stat().st_size > 10_000


@pytest.mark.browser
def test_exported_playback_renders_and_moves_in_chromium(tmp_path, hexapod4, swing):
    """Headless Chromium, network cut off: the arm's orange is drawn where the arm is, and the
    animation advances (two screenshots at different times differ)."""
    if find_browser() is None:
        # CI (.ci/run) installs Chromium and sets PIN_SNAKE_REQUIRE_BROWSER, so it never skips
        if os.environ.get("PIN_SNAKE_REQUIRE_BROWSER"):
            pytest.fail("Chromium is required here (apt-get install chromium)")
        pytest.skip("no Chromium on this machine (Debian: apt-get install chromium)")
    _, res = swing
    html = tmp_path / "swing.html"
    export_html(html, hexapod4, res, fps=20)
    shots = [screenshot(html, tmp_path / f"t{k}.png", at_s=t) for k, t in enumerate((0.3, 2.4))]
    from PIL import Image

    imgs = [np.asarray(Image.open(s).convert("RGB")).astype(int) for s in shots]
    h, w, _ = imgs[0].shape
    for img in imgs:
        orange = np.all(np.abs(img - ORANGE) < 60, axis=2)
        ys, xs = np.nonzero(orange)
        assert orange.sum() > 500  # the arm is drawn ...
        assert 0.2 * w < xs.mean() < 0.8 * w and 0.15 * h < ys.mean() < 0.75 * h  # ... centred
    moved = np.any(np.abs(imgs[0] - imgs[1]) > 30, axis=2).mean()
    assert moved > 0.002  # the link swung between the two instants
