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


# ---------------------------------------------------------------------- clearance (issue 15)
def _joint2_run(arm, peak, T=2.0, n=81, hold=False):
    """A constructed run of hexapod4: joint 2 swung 0 -> peak -> 0 over T s (or held at peak);
    at pi link 2 (and link 3 folded on it) is 30 mm into the front spar (test_collision)."""
    from pin_snake.sim import SimulationResult

    t = np.linspace(0.0, T, n)
    q, dq = np.zeros((n, len(arm.joint_names))), np.zeros((n, len(arm.joint_names)))
    k = list(arm.joint_names).index("joint2")
    if hold:
        q[:, k] = peak
    else:
        q[:, k] = peak * np.sin(np.pi * t / T) ** 2
        dq[:, k] = peak * np.pi / T * np.sin(2 * np.pi * t / T)
    brake = np.ones((n, len(arm.passive_joints)), bool)
    brake[:, 0] = False
    return SimulationResult(
        t=t, q=q, dq=dq, tau=np.zeros_like(q), brake=brake, stuck=~brake,
        names=tuple(arm.joint_names), tilt_joints=tuple(arm.tilt_joints),
        passive_joints=tuple(arm.passive_joints),
    )  # fmt: skip


def _page(path):
    html = path.read_text()
    blobs = json.loads(re.search(r"var commands = (\[.*?\]);", html, re.S).group(1))
    return html, [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _red_frames(cmds) -> dict[str, list[int]]:
    """{visual path: the frames whose material colour track is the collision red}."""
    from pin_snake.viz.clearance import COLLISION, _rgb

    anim = next(c for c in cmds if c["type"] == "set_animation")
    out = {}
    for a in anim["animations"]:
        for tr in a["clip"]["tracks"]:
            if tr["name"] == ".material.color":
                assert tr["interpolation"] == 2300  # discrete: red exactly in its frames
                red = [k["time"] for k in tr["keys"] if np.allclose(k["value"], _rgb(COLLISION))]
                out[a["path"].removesuffix("/<object>")] = red
    return out


@pytest.fixture(scope="module")
def hit(tmp_path_factory, hexapod4):
    res = _joint2_run(hexapod4, math.pi)
    path = tmp_path_factory.mktemp("clear") / "hit.html"
    out = export_html(path, hexapod4, res, fps=10, clearance=True, tol=5e-3)
    return res, path, out


def test_collision_frames_are_red(hexapod4, hit):
    """Each link's visuals are red in exactly the frames where Clearance.at finds that link in
    collision (each body's own distance, from the public per-pair distances), no others."""
    from pin_snake.task import Clearance
    from pin_snake.viz import configuration_at

    res, path, out = hit
    _, cmds = _page(path)
    red = _red_frames(cmds)
    cl = Clearance(hexapod4)
    samples = [int(np.argmin(np.abs(res.t - 0.1 * k))) for k in range(21)]  # frames at k/10 s
    want: dict[str, list[int]] = {}
    for k, i in enumerate(samples):
        q = configuration_at(hexapod4, res, i)
        d = cl.distances(q)
        for body in ("link1", "link2", "link3", "link4"):
            mine = [j for j, (a, b) in enumerate(cl.pairs) if body in (cl.body[a], cl.body[b])]
            if d[mine].min() < 0:
                want.setdefault(body, []).append(k)
        if k in want.get("link2", []):  # the spar is what it hits, 30 mm deep at the peak
            assert cl.at(q).bay_pair[1] == "front_spar"
    assert want["link2"] == [8, 9, 10, 11, 12] and "link1" not in want  # t = 0.8 ... 1.2 s
    for go in hexapod4.visual_model.geometryObjects:
        body = hexapod4.model.frames[go.parentFrame].name
        got = red.get(f"/meshcat/arm/visuals/{go.name}", [])
        assert got == want.get(body, []), (go.name, got)
    assert out["collision_s"] == pytest.approx([0.8, 0.9, 1.0, 1.1, 1.2])


def test_clearance_panel_has_the_worst(hexapod4, hit):
    res, path, out = hit
    html, _ = _page(path)
    # the 30 mm of test_collision (0.35 - 0.38 m), found along the run
    assert out["clearance_worst_m"] == pytest.approx(-0.03, abs=5e-4)
    assert out["clearance_pair"] == ["link2", "front_spar"]
    assert 0.8 < out["clearance_t_worst_s"] < 1.2
    worst = float(re.search(r"data-worst-mm='([-0-9.]+)'", html).group(1))
    assert worst == pytest.approx(1e3 * out["clearance_worst_m"], abs=1e-3)
    assert "worst -30.3 mm" in html and "link2 / front_spar" in html
    assert "id='pin-snake-clearance-plot'" in html and "viewer.animator.time" in html
    assert html.count("stroke='#d62728' stroke-width='2.5'") > 5  # the collision, in red


def test_clear_run_has_no_red(tmp_path, hexapod4, swing):
    _, res = swing  # link 2 from 30 to 90 deg: well inside the bay
    out = export_html(tmp_path / "clear.html", hexapod4, res, fps=10, clearance=True)
    html, cmds = _page(tmp_path / "clear.html")
    assert _red_frames(cmds) == {}  # no colour track at all
    assert out["collision_s"] == [] and out["clearance_worst_m"] > 0
    assert "in collision" not in html and "stroke-width='2.5'" not in html
    # a given trace is used as it is; a margin above the run's clearance draws amber only
    from pin_snake.task import Clearance

    tr = Clearance(hexapod4).along(res, margin=0.005)
    out2 = export_html(tmp_path / "c2.html", hexapod4, res, fps=10, clearance=tr, margin=1.0)
    assert out2["clearance_worst_m"] == tr.worst_m
    assert _red_frames(_page(tmp_path / "c2.html")[1]) != {}  # amber tracks exist ...
    assert all(v == [] for v in _red_frames(_page(tmp_path / "c2.html")[1]).values())  # no red
    with pytest.raises(ps.RangeError, match="clearance = 'yes'"):
        export_html(tmp_path / "x.html", hexapod4, res, clearance="yes")
    with pytest.raises(ps.RangeError, match="needs the run"):
        export_html(tmp_path / "x.html", hexapod4, None, clearance=tr)


def test_static_clearance_and_fasteners(tmp_path, hexapod4):
    from pin_snake.task import bay_for, fasteners
    from pin_snake.viz.clearance import FASTENER_COLOURS, REACHED, UNREACHED

    q = hexapod4.configuration(joint2=math.pi)
    out = export_html(tmp_path / "s.html", hexapod4, None, q, clearance=True, fasteners=True)
    html, cmds = _page(tmp_path / "s.html")
    assert out["clearance_worst_m"] == pytest.approx(-0.03, abs=1e-6)
    colours = {c["path"]: c["value"] for c in cmds if c.get("property") == "color"}
    assert colours["/meshcat/arm/visuals/link2_0"][:3] == pytest.approx(
        [214 / 255, 39 / 255, 40 / 255]
    )
    assert "/meshcat/arm/visuals/link1_0" not in colours
    # the fasteners: every one drawn at its place, by type
    want = fasteners(bay_for(hexapod4))
    assert out["fasteners"] == len(want) == 480
    objs = {c["path"]: c["object"] for c in cmds if c["type"] == "set_object"}
    for kind, colour in FASTENER_COLOURS.items():
        o = objs[f"/meshcat/fasteners/{kind}/points"]
        assert o["materials"][0]["color"] == colour
        v = np.frombuffer(o["geometries"][0]["data"]["attributes"]["position"]["array"].data, "<f4")
        centres = v.reshape(-1, 6, 3).mean(axis=1)
        mine = np.array([f.position for f in want if f.type == kind])
        assert np.allclose(centres, mine, atol=1e-6)
    # a coverage mapping: reached green, unreached red, the rest grey
    ids = [f.id for f in want]
    export_html(
        tmp_path / "r.html", hexapod4, fasteners=want[:10], reached={ids[0]: True, ids[1]: False}
    )
    objs = {
        c["path"]: c["object"] for c in _page(tmp_path / "r.html")[1] if c["type"] == "set_object"
    }
    assert objs["/meshcat/fasteners/reached/points"]["materials"][0]["color"] == REACHED
    assert objs["/meshcat/fasteners/unreachable/points"]["materials"][0]["color"] == UNREACHED
    assert "/meshcat/fasteners/unchecked/points" in objs


def test_cli_play_clearance(tmp_path, swing, capsys):
    path, _ = swing
    html = tmp_path / "p.html"
    args = ["play", str(path), "--html", str(html), "--fps", "5", "--clearance", "--fasteners"]
    assert main([*args, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["clearance_worst_m"] > 0 and d["collision_s"] == [] and d["fasteners"] == 480
    assert "pin-snake-clearance" in html.read_text()
    assert main(args) == 0
    assert "min clearance" in capsys.readouterr().out


@pytest.mark.browser
def test_collision_renders_red_in_chromium(tmp_path, hexapod4):
    """A run held in the spar: the page with clearance shows far more of the collision red
    than the same page without (where only the locked brakes' markers are red)."""
    if find_browser() is None:
        if os.environ.get("PIN_SNAKE_REQUIRE_BROWSER"):
            pytest.fail("Chromium is required here (apt-get install chromium)")
        pytest.skip("no Chromium on this machine (Debian: apt-get install chromium)")
    from PIL import Image

    res = _joint2_run(hexapod4, math.pi, T=1.0, n=11, hold=True)
    count = []
    for flag in (False, True):
        page = tmp_path / f"h{flag}.html"
        export_html(page, hexapod4, res, fps=10, clearance=flag, tol=5e-3)
        img = np.asarray(Image.open(screenshot(page, tmp_path / f"h{flag}.png", at_s=0.5)))
        r, g, b = (img[..., c].astype(int) for c in range(3))
        red = (r > 110) & (g < 100) & (b < 110) & (r - g > 60)  # red, seen through the spar
        red[:220, :380] = False  # not the panel
        count.append(int(red.sum()))
    assert count[1] > 3 * count[0] + 500, count  # measured: 544 and 3148 pixels
