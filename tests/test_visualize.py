"""3D playback: the wing-box scene, the hexapod's legs, the offline HTML, in a real browser."""

from __future__ import annotations

import base64
import json
import math
import os
import re

import numpy as np
import pytest
import umsgpack

import pin_snake as ps
from pin_snake.cli import main
from pin_snake.simulate import Effects
from pin_snake.visualize import (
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


@pytest.fixture(scope="module")
def swing(tmp_path_factory, hexapod4):
    """A short swing of hexapod4's link 2 (30 -> 90 deg), saved as a result file."""
    sub = hexapod4.subsystem(free=["joint2"])
    plan = ps.plan_sigmoid(sub, D(30), D(90), 2.5)
    assert plan.success
    res = ps.simulate(sub, plan, 2.5, theta0=D(30), effects=Effects.ideal())
    path = tmp_path_factory.mktemp("play") / "swing.npz"
    res.save(path)
    return path, res


def test_wingbox_and_hexapod_geometry():
    with pytest.raises(ps.RangeError, match=r"rib_spacing = 2.0 m is outside \[0.9, 1.2\]"):
        WingBox(rib_spacing=2.0)
    with pytest.raises(ps.RangeError, match="height"):
        WingBox(height=0.1)
    hx = Hexapod()
    nominal = hx.nominal()
    assert np.allclose(nominal, nominal[0])  # symmetric legs at a level table
    import pinocchio as pin

    tilted = hx.leg_lengths(pin.exp3(np.array([D(2.0), 0.0, 0.0])))
    assert 0 < np.max(np.abs(tilted - nominal)) < hx.stroke  # 2 deg is well inside the stroke
    big = hx.leg_lengths(pin.exp3(np.array([D(15.0), 0.0, 0.0])))
    assert np.max(np.abs(big - nominal)) < hx.stroke  # the stroke covers the +-15 deg range
    assert np.max(np.abs(big - nominal)) > Hexapod(stroke=0.03).stroke  # a shorter one not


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
