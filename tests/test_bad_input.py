"""The CLI's bad inputs, table-driven and in-process (issue 12): each gets exit code 2 and one
line on stderr that names the value or the path, nothing on stdout, and nothing written."""

from __future__ import annotations

import numpy as np
import pytest

from pin_snake.cli import main


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    (d / "garbage.npz").write_text("garbage")
    (d / "truncated.npz").write_bytes(b"PK\x03\x04" + b"\x00" * 20)
    np.savez(d / "wrong.npz", a=np.zeros(3))
    (d / "adir").mkdir()
    (d / "binary.urdf").write_bytes(bytes(range(256)))
    (d / "notxml.urdf").write_text("not xml at all")
    (d / "broken.json").write_text("{")
    (d / "afile.txt").write_text("x")
    (d / "nomarkers.md").write_text("# no table here\n")
    # results of the wrong shape: the pendulum's arrays cut short, another arm's joints
    import math

    import pin_snake as ps
    from pin_snake.trajectory import RampHoldTilt

    pend = ps.ModulatedPendulum(A=32.8, alpha=math.radians(86.78), inertia=0.13)
    res = ps.simulate(pend, RampHoldTilt(0.01, ramp=0.2, hold=0.1), 0.5, theta0=0.5)
    res.t = res.t[:5]
    np.savez(
        d / "short.npz",
        **{k: getattr(res, k) for k in ("t", "q", "dq", "tau", "brake", "stuck")},
        side=np.array(
            '{"names": ["phi", "theta"], "tilt_joints": ["phi"], "passive_joints": ["theta"], '
            '"events": [], "phases": [], "meta": {"model": "fixed3"}}'
        ),
    )
    sub = ps.load("hexapod4").subsystem(free=["joint2"])
    ps.simulate(sub, RampHoldTilt(0.01, ramp=0.2, hold=0.1, n_tilt=2), 0.5).save(d / "hexa.npz")
    return d


CASES = [
    # (argv with {d} for the folder, text the one-line error must contain)
    ("play {d}/garbage.npz", "garbage.npz is not a pin_snake result"),
    ("play {d}/truncated.npz", "truncated.npz is not a pin_snake result"),
    ("play {d}/wrong.npz", "wrong.npz is not a pin_snake result"),
    ("play {d}/missing.npz", "cannot read the result"),
    ("play {d}/adir", "cannot read the result"),
    ("inspect {d}/binary.urdf", "binary.urdf is not a text file"),
    ("inspect {d}/notxml.urdf", "cannot parse URDF"),
    ("inspect {d}/adir", "Is a directory"),
    ("simulate fixed3 --tilt 400", "--tilt 400 deg is beyond the tilt joint's limit +-15 deg"),
    ("simulate fixed3 --tilt 1e308", "beyond the tilt joint's limit"),
    ("simulate fixed3 --tilt nan", "--tilt nan deg must be finite"),
    ("simulate fixed3 --tilt 1 --dt 10", "dt = 10.0 s: the control period must be in"),
    ("simulate fixed3 --tilt 1 --dt 1e-8", "the control period must be in"),
    ("simulate fixed3 --tilt 1 --t-final 1e12", "control periods; one run takes at most"),
    ("simulate fixed3 --tilt 1 --release-after -1", "--release-after -1.0 s must be >= 0"),
    ("show fixed3 --html {d}/adir", "is a folder; give a file name"),
    ("show fixed3 --png /proc/pin-snake-x.png", "cannot write there"),
    ("show fixed3 --fps 1e6 --html {d}/x.html", "--fps 1e+06 must be in (0, 240]"),
    ("demo --out /proc/pin-snake-demo", "cannot write there"),
    ("demo --out {d}/garbage.npz", "exists and is not a folder"),
    ("reproduce --out /proc/pin-snake-r", "cannot write there"),
    ("generate --spec {d}/broken.json --out {d}/gen", "is not JSON"),
    (
        "plan sigmoid fixed3 --free joint2 --theta0 0 --thetaf 60 --tf 4 --gamma 30",
        "fixed tilt axis",
    ),
    # the fresh census of ../shared/reviews/fuzz.md (scripts/bad_input_census.py)
    ("simulate fixed3 --tilt 1 --seed -1", "Effects.seed = -1 must be an integer >= 0"),
    ("simulate fixed3 --tilt 1 --lock-at-rest --lock-after nan", "lock_after = nan s must be"),
    ("simulate fixed3 --tilt 1 --out {d}/afile.txt/x.npz", "afile.txt is a file, not a folder"),
    ("simulate fixed3 --tilt 1 --out /proc/pin-snake-x.npz", "--out /proc/pin-snake-x.npz"),
    ("simulate fixed3 --tilt 1 --csv {d}/adir", "--csv {d}/adir is a folder"),
    ("simulate fixed3 --tilt 1 --csv /proc/pin-snake-x.csv", "cannot write there"),
    ("play {d}/short.npz --html {d}/s.html", "its q has shape (501, 2), not (5, 2)"),
    ("play {d}/hexa.npz --model fixed3 --html {d}/m.html", "are not those of fixed3"),
    ("play {d}/hexa.npz --html {d}/a.html --png {d}/a.png --at -1", "--at -1 s must be in [0,"),
    ("play {d}/hexa.npz --html {d}/a.html --png {d}/a.png --at nan", "--at nan s must be in"),
    ("play {d}/hexa.npz --html {d}/a.html --png {d}/a.png --at 1e9", "(the result's duration)"),
    ("show fixed3 --html {d}/s.html --png {d}/s.png --at -1", "(a static scene)"),
    ("inspect ", "the model name is empty"),
    ("reproduce --quick --out {d}/rep --readme {d}/nomarkers.md", "has no reproduce-table markers"),
]


@pytest.mark.parametrize(
    "argv,expected", CASES, ids=[c[0].split()[0] + ": " + c[1][:30] for c in CASES]
)
def test_a_bad_input_gets_one_clear_line(files, capsys, argv, expected):
    before = sorted(p.name for p in files.iterdir())
    args = argv.format(d=files).split()
    rc = main(args + ([""] if argv.endswith(" ") else []))
    expected = expected.format(d=files)
    cap = capsys.readouterr()
    assert rc == 2, (rc, cap.err)
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], cap.err
    assert sorted(p.name for p in files.iterdir()) == before  # nothing written


def test_play_png_only_writes_only_the_png(tmp_path, capsys, monkeypatch):
    """`play RUN.npz --png X.png` used to replace RUN.html beside the result.  (The renderer
    does not matter here: the matplotlib sketch, so that no headless Chromium can hang.)"""
    monkeypatch.setattr("pin_snake.viz.find_browser", lambda: None)
    import math

    import pin_snake as ps
    from pin_snake.trajectory import RampHoldTilt

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    res = ps.simulate(
        sub, RampHoldTilt(0.01, 0.2, 0.2), 0.6, theta0=0.5, effects=ps.Effects.ideal()
    )
    npz = res.save(tmp_path / "run.npz")
    (tmp_path / "run.html").write_text("mine")
    assert main(["play", str(npz), "--png", str(tmp_path / "snap.png"), "--json"]) == 0
    capsys.readouterr()
    assert (tmp_path / "run.html").read_text() == "mine"
    assert (tmp_path / "snap.png").stat().st_size > 1000
    # with no output named, the default page beside the result is not overwritten either
    assert main(["play", str(npz)]) == 2
    assert "exists; name the page with --html" in capsys.readouterr().err


@pytest.mark.parametrize("model", ["fixed3", "nosuch"])
def test_a_refused_demo_makes_no_folder(tmp_path, capsys, monkeypatch, model):
    """`demo fixed3` (not a hexapod) and `demo nosuch` used to make out/demo in the working
    folder before refusing the model."""
    monkeypatch.chdir(tmp_path)
    assert main(["demo", model]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
