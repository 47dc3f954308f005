"""The pin-snake console script, as a user runs it."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pin_snake.cli import main

EXE = shutil.which("pin-snake")


def _run(args: list[str]) -> subprocess.CompletedProcess:
    cmd = [EXE, *args] if EXE else [sys.executable, "-m", "pin_snake.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_inspect_example_from_the_issue():
    r = _run(["inspect", "fixed3", "--free", "joint2", "--lock", "joint3=30", "--json"])
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)  # one JSON object and nothing else on stdout
    assert abs(out["A"] / 32.8 - 1) < 0.005
    assert abs(out["alpha_deg"] - 86.78) < 0.05
    assert out["H22"] > 0
    assert out["moving_mass_kg"] > 0
    assert out["singular_theta_deg"] == pytest.approx([93.22], abs=1e-6)
    assert set(out["modulating_max"]) >= {
        "inertial_H12_over_H22",
        "centrifugal_f2_over_H22",
        "gravity_g2_over_H22_per_m",
    }


def test_models_lists_both(capsys):
    assert main(["models", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [m["name"] for m in out["models"]] == ["fixed3", "hexapod4"]
    assert main(["models"]) == 0
    assert "hexapod4" in capsys.readouterr().out


def test_inspect_two_free_links(capsys):
    assert main(["inspect", "hexapod4", "--free", "joint2", "joint3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["A"]) == 2
    assert out["double_pendulum"]["s"] == -1
    assert out["concurrent_singular_theta3_deg"] == pytest.approx([7.9936], abs=1e-3)


def test_inspect_text(capsys):
    assert main(["inspect", "fixed3", "--lock", "joint3=30"]) == 0
    text = capsys.readouterr().out
    assert "A = 32.8000 s^-2" in text and "alpha = 86.7800 deg" in text


@pytest.mark.parametrize(
    "args,message",
    [
        (["inspect", "fixed3", "--free", "joint9"], "has no joint 'joint9'"),
        (["inspect", "fixed3", "--lock", "joint3=200"], r"200\.0 deg\) is outside its range"),
        (["inspect", "fixed3", "--lock", "joint3"], "expected JOINT=DEG"),
        (["inspect", "fixed3", "--lock", "joint3=abc"], "is not a number of degrees"),
        (["inspect", "nosuch"], "unknown model 'nosuch'"),
    ],
)
def test_bad_input_exits_2_naming_the_value(args, message, capsys):
    import re

    assert main(args) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err


def test_lock_angle_reaches_the_model(capsys):
    main(["inspect", "fixed3", "--lock", "joint3=0", "--json"])
    a0 = json.loads(capsys.readouterr().out)["alpha_deg"]
    main(["inspect", "fixed3", "--lock", "joint3=30", "--json"])
    a30 = json.loads(capsys.readouterr().out)["alpha_deg"]
    assert not math.isclose(a0, a30)


def test_simulate_both_models_and_the_pendulum(tmp_path):
    out = tmp_path / "r.npz"
    r = _run(
        [
            "simulate",
            "fixed3",
            "--free",
            "joint2",
            "--lock",
            "joint3=30",
            "--theta0",
            "130",
            "--tilt",
            "1.5",
            "--lock-at-rest",
            "--viscous",
            "0.05",
            "--json",
            "--out",
            str(out),
        ]
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) >= {"final_theta_deg", "max_tilt_deg", "settle_time_s", "events"}
    assert d["max_tilt_deg"] == pytest.approx(1.5, abs=0.01)
    assert any(e["kind"] == "brake_engage" for e in d["events"])
    # a positive tilt's stable equilibrium is the singular angle 93.22 deg: the link swings
    # across it and the brake locks it at rest on the other side
    assert 0 <= d["final_theta_deg"]["joint2"] < 93.22
    from pin_snake.sim import SimulationResult

    assert SimulationResult.load(out).passive_joints == ("joint2", "joint3")
    r = _run(
        [
            "simulate",
            "hexapod4",
            "--free",
            "joint2",
            "--theta0",
            "0",
            "--tilt",
            "-1",
            "--gamma",
            "-65.28",
            "--lock-at-rest",
            "--hold",
            "6",
            "--json",
            "--ideal",
        ]
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["final_theta_deg"]["joint2"] == pytest.approx(60, abs=5)
    r = _run(
        [
            "simulate",
            "--A",
            "32.8",
            "--alpha",
            "86.78",
            "--theta0",
            "20",
            "--tilt",
            "-1",
            "--lock-at-rest",
            "--json",
        ]
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert 0 <= d["final_theta_deg"]["theta"] <= 180


def test_simulate_bad_input(capsys):
    assert main(["simulate", "fixed3", "--tilt", "1", "--gamma", "30"]) == 2
    assert "fixed tilt axis needs gamma = 0 or pi" in capsys.readouterr().err
    assert main(["simulate", "--A", "32.8", "--tilt", "1"]) == 2
    assert "needs both --A" in capsys.readouterr().err
    assert main(["simulate", "fixed3", "--tilt", "1", "--ramp", "0"]) == 2
    assert "ramp = 0.0 s must be > 0" in capsys.readouterr().err


def test_plan_example_from_the_issue():
    r = _run(
        [
            "plan",
            "sigmoid",
            "--A",
            "32.8",
            "--alpha",
            "86.78",
            "--theta0",
            "20",
            "--thetaf",
            "50",
            "--tf",
            "4",
            "--eta",
            "0.33",
            "0.67",
            "--json",
        ]
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["success"] is True
    assert set(d) >= {"phi_a_deg", "phi_b_deg", "max_tilt_deg", "success", "solve_ms"}
    assert 0 < d["phi_a_deg"] < 3 and -3 < d["phi_b_deg"] < 0


@pytest.mark.parametrize(
    "args,key",
    [
        (
            [
                "plan",
                "axis",
                "hexapod4",
                "--free",
                "joint2",
                "--theta0",
                "0",
                "--thetaf",
                "90",
                "--replay",
            ],
            "replay_error_deg",
        ),
        (
            [
                "plan",
                "concurrent",
                "hexapod4",
                "--free",
                "joint2",
                "joint3",
                "--theta0",
                "30",
                "60",
                "--thetaf",
                "90",
                "100",
                "--tf",
                "8",
            ],
            "phi_xa_deg",
        ),
        (
            [
                "plan",
                "optimal",
                "fixed3",
                "--free",
                "joint2",
                "--lock",
                "joint3=30",
                "--theta0",
                "20",
                "--thetaf",
                "50",
                "--tf",
                "4",
                "--replay",
            ],
            "replay_error_deg",
        ),
    ],
)
def test_plan_kinds(args, key, capsys):
    assert main([*args, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert key in d
    if key == "replay_error_deg":
        assert abs(d[key]) < 0.1


def test_plan_failure_exits_1(capsys):
    assert (
        main(
            [
                "plan",
                "sigmoid",
                "--A",
                "32.8",
                "--alpha",
                "86.78",
                "--theta0",
                "93",
                "--thetaf",
                "150",
                "--tf",
                "4",
                "--json",
            ]
        )
        == 1
    )
    d = json.loads(capsys.readouterr().out)
    assert d["success"] is False and "did not converge" in d["message"]


def test_simulate_lyapunov_example_from_the_issue():
    args = "simulate --A 32.8 --alpha 86.78 --controller lyapunov --theta0 10 --thetaf 70 "
    args += "--k 5 --k1 1 --k2 0.2 --tf1 12 --t-final 40 --json"
    r = _run(args.split())
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # lightly damped at 70 deg (the pendulum angle 156.78 deg): within 0.2 deg after 40 s
    assert abs(d["final_error_deg"][0]) < 0.2
    assert d["theta_at_tf1_deg"] == pytest.approx(70, abs=3.0)
    assert 0 < d["max_tilt_deg"] < 2.0
    assert d["controller"]["law"].startswith("(5.16)")


def test_simulate_lyapunov_on_fixed3_with_a_tilt_bound(capsys):
    args = "simulate fixed3 --lock joint3=30 --controller lyapunov --theta0 35 --thetaf 50 "
    args += "--k 12 --k1 1.2 --k2 0.2 --t-final 12 --max-tilt 0.7 --json"
    assert main(args.split()) == 0
    d = json.loads(capsys.readouterr().out)
    # the bound holds on the command; the measured tilt adds the servo's tracking error
    assert d["max_tilt_deg"] <= 0.7 + 0.01
    assert d["controller"]["tilt_bound"]["active_s"] > 0
    assert abs(d["final_error_deg"][0]) < 1.0
    assert d["controller"]["filter_omega_rad_s"] == 40.0


@pytest.mark.parametrize(
    "extra, message",
    [
        ("--controller lyapunov --k 5 --k1 1 --thetaf 50", "needs --k2"),
        ("--controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 --tilt 1", "--tilt sets"),
        ("--tilt 1 --k 5", "--k needs --controller"),
        ("", "give --tilt DEG"),
        ("--controller lyapunov --k 0.5 --k1 1 --k2 0.2 --thetaf 50", "k = 0.5 must be >= 1"),
    ],
)
def test_simulate_controller_bad_input(extra, message):
    r = _run(f"simulate --A 32.8 --alpha 86.78 --theta0 10 {extra}".split())
    assert r.returncode == 2
    assert message in r.stderr


def test_fixed_axis_at_any_azimuth(capsys):
    """A fixed tilt axis with the arm turned by the azimuth a is (3.18) with gamma = -a:
    `inspect` reports it, and the planner and the controller use that axis by default."""
    base = ["fixed3", "--free", "joint2", "--lock", "joint3=30", "azimuth=40"]
    assert main(["inspect", *base, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["alpha_deg"] == pytest.approx(86.78, abs=1e-6)
    assert d["gamma_deg"] == pytest.approx(-40.0, abs=1e-9)
    assert d["singular_theta_deg"] == pytest.approx([53.22], abs=1e-6)
    plan = ["plan", "sigmoid", *base, "--theta0", "60", "--thetaf", "120", "--tf", "4"]
    assert main([*plan, "--replay", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] and d["gamma_deg"] == pytest.approx(-40.0)
    assert abs(d["replay_error_deg"]) < 0.1
    # an axis the fixed tilt cannot reach is refused with the one it can
    assert main([*plan, "--gamma", "0", "--json"]) == 2
    assert "tilts about gamma = -40 deg" in capsys.readouterr().err


def test_simulate_release_after_tilts_with_the_brake_on(capsys):
    """4.1.4: tilt with the brake on, release, lock at rest: the axis of `plan axis` lands the
    nominal arm's link at the target (at the fold the ramp's inertial coupling would otherwise
    throw the released link against its stop)."""
    args = (
        "simulate hexapod4 --free joint2 --theta0 0 --tilt -1 --gamma -65.28 --release-after 0.5 "
        "--lock-at-rest --target 60 --ideal --json"
    )
    assert main(args.split()) == 0
    d = json.loads(capsys.readouterr().out)
    kinds = [e["kind"] for e in d["events"]]
    assert kinds[:2] == ["brake_engage", "brake_release"] and "end_stop" not in kinds
    assert abs(d["final_error_deg"][0]) < 0.05
    # the pendulum runs on the same engine: its link has a brake too (issue 13)
    argv = ["simulate", "--A", "32.8", "--alpha", "86.78", "--tilt", "1", "--theta0", "30"]
    assert main([*argv, "--release-after", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    kinds = [e["kind"] for e in d["events"]]
    assert kinds[:2] == ["brake_engage", "brake_release"]
    assert [e["t"] for e in d["events"][:2]] == [0.0, 1.0]


def test_generate_writes_a_valid_arm_and_refuses_bad_specs(tmp_path, capsys):
    spec = json.loads(
        (
            Path(__file__).resolve().parents[1] / "pin_snake" / "models" / "data" / "hexapod4.json"
        ).read_text()
    )
    spec["name"] = "my_arm"
    good = tmp_path / "my_arm.json"
    good.write_text(json.dumps(spec))
    out = tmp_path / "out"
    assert main(["generate", "--spec", str(good), "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["porthole_fit"] <= 1 and d["reach_m"] > 0.5
    import pin_snake as ps

    assert ps.load(out / "my_arm.urdf").name == "my_arm"
    # nothing is overwritten unasked
    assert main(["generate", "--spec", str(good), "--out", str(out)]) == 2
    assert "--force replaces them" in capsys.readouterr().err
    bad = dict(spec, name="../../evil")
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    cases = {
        str(tmp_path / "bad.json"): "must be a plain identifier",
        str(tmp_path / "missing.json"): "cannot read the spec",
        str(tmp_path / "broken.json"): "is not JSON",
        str(tmp_path / "partial.json"): "lacks the field 'channels'",
    }
    (tmp_path / "broken.json").write_text("{")
    (tmp_path / "partial.json").write_text('{"name": "x"}')
    for path, expected in cases.items():
        assert main(["generate", "--spec", path, "--out", str(tmp_path / "o2")]) == 2
        err = capsys.readouterr().err
        assert expected in err and err.count("\n") == 1, err
    assert not (tmp_path / "o2").exists() and not list(tmp_path.parent.glob("evil*"))


def test_simulate_the_pendulum_with_viscous_friction(capsys):
    """``--viscous`` on the pendulum gives it viscous friction only (it has no brake, stiction
    or plant error): it was refused for the default brake engagement time (review)."""
    argv = "simulate --A 32.8 --alpha 86.78 --inertia 0.13 --tilt 1 --theta0 30 --viscous 0.2"
    assert main([*argv.split(), "--t-final", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["final_theta_deg"]["theta"] > 30.0
