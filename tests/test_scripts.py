"""Every script in pin_snake/studies/ and scripts/ runs (short mode), so none rots (STYLE 8)."""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys

import pytest

from .conftest import REPO


def _load(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up while it loads
    spec.loader.exec_module(mod)
    return mod


def test_fig3_2(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "fig3_2_modulating_coefficients.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    assert (tmp_path / "fig3-2.png").stat().st_size > 10_000
    r = res["joint3_30deg"]
    assert r["ordering_holds"]
    assert r["accel_gravity_max"] > 5 * r["accel_inertial_max"] > 5 * r["accel_centrifugal_max"]


def test_controllability_script(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "controllability_3_3.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    assert (tmp_path / "controllability-3-3.png").exists()
    assert res["fixed3_rank_at_theta2_star"] == 2 and res["larc"]
    assert res["hexapod4_max_abs_det_on_set"] < 1e-9 * res["hexapod4_median_abs_det"]


def test_approximations_script():
    res = _load(REPO / "pin_snake" / "studies" / "approximations_ch3.py").main(["--quick"])
    assert res["pendulum"]["gravity_term_rel_error"] < 1e-12
    assert 0 < res["pendulum"]["accel_max_rel_error"] < 0.2
    assert res["double_pendulum"]["mass_matrix_rel_error"] < 1e-12
    assert all(math.isfinite(v) for v in res["double_pendulum"]["params"].values())


def test_generate_models_check():
    """The committed models are what the generator (with the calibration) produces."""
    r = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "generate_models.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "alpha = 86.780000 deg" in r.stdout


@pytest.mark.parametrize("name", ["bench_dynamics.py", "bench_simulate.py", "bench_planning.py"])
def test_benchmarks_run_quick(name):
    r = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / name), "--quick"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "ratio" in r.stdout


def test_readme_model_table_is_generated():
    """The README's parameter table is the output of scripts/model_table.py."""
    r = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "model_table.py")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() in (REPO / "README.md").read_text()


def test_generate_any_arm_from_a_parameter_file(tmp_path):
    import json

    import pin_snake as ps

    d = json.loads((REPO / "pin_snake" / "models" / "data" / "hexapod4.json").read_text())
    d["name"] = "mine"
    d["payload"] = None
    (tmp_path / "mine.json").write_text(json.dumps(d))
    out = tmp_path / "models"
    r = subprocess.run(
        [
            sys.executable,
            str(REPO / "scripts" / "generate_models.py"),
            "--spec",
            str(tmp_path / "mine.json"),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    arm = ps.load(out / "mine.urdf")
    assert arm.name == "mine" and len(arm.passive_joints) == 3


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    """Every ```python block of the README runs, in order, in one namespace."""
    import re

    text = (REPO / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 3
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    for b in blocks:
        exec(compile(b, "README.md", "exec"), ns)  # noqa: S102
    assert (tmp_path / "out" / "run.npz").exists()


def test_convergence_map_script(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "convergence_map.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    assert (tmp_path / "convergence-map.png").exists()
    # moves on one side of the singular angle (93.22 deg) converge; the two-parameter plans of
    # moves that start or end next to it, or cross it far, do not
    assert 0.3 < res["exact_solved_fraction"] < 1.0
    assert 0.3 < res["pendulum_solved_fraction"] < 1.0
    assert 0.3 < res["sinusoid_exact_solved_fraction"] < 1.0
    assert 0.0 < res["optimal_exact_solved_fraction"] <= 1.0  # J0 dips below the fold stops


def test_planners_ch4_script(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "planners_ch4.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    assert (tmp_path / "planners-ch4.png").exists()
    assert res["fig4-1"]["ddphi"]["success"]
    assert abs(res["6.2.1"]["error_deg"]) < 0.1
    assert res["fig4-4"]["optimal_max_tilt_deg"] < res["fig4-4"]["sigmoid_max_tilt_deg"]


def test_lyapunov_ch5_script(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "lyapunov_ch5.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    for f in ("fig5-1.png", "fig5-2.png", "fig5-3.png"):
        assert (tmp_path / f).stat().st_size > 10_000
    assert res["V_closed_form_vs_quadrature_max"] < 1e-10
    assert res["appendix_c"]["largest_vdot"] <= 1e-15
    f52 = res["fig5-2"]
    assert all(
        v == 1.0 for k, v in f52["estimate_points_that_converge"].items() if k != "numerical_omega"
    )
    assert f52["areas"]["appendix_e"] < f52["areas"]["hamiltonian"] <= f52["areas"]["numerical"]
    # 6.1.2 in the figures' frame (pendulum angles 121.78 -> 136.78 deg): the first gain set
    # starts inside the direct estimate; every start converges on (5.3), V-dot <= 0 on Omega
    starts = res["6.1.2_start_inside"]
    assert starts["k=12,k1=1.2,k2bar=0.2"]["inside_direct"]
    assert all(v["start_converges"] for v in starts.values())
    assert all(v["largest_vdot_on_omega"] <= 1e-15 for v in starts.values())


def test_feedback_ch5_script(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "feedback_ch5.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    for f in ("fig5-4.png", "fig5-5.png", "fig6-3.png", "fig6-4.png"):
        assert (tmp_path / f).exists()
    for v in res["fig5-4"].values():
        if isinstance(v, dict):
            assert abs(v["final_error_deg"]) < 0.2 and v["max_tilt_deg"] < 1.3
    ovc = res["open_vs_closed"]["seed 0"]
    assert abs(ovc["35->50 feedback (5.1) error_deg"]) < abs(
        ovc["35->50 open-loop sigmoid error_deg"]
    )
    f64 = res["fig6-4"]["k=12, k1=1.2, k2=0.2 s"]["rms"]
    assert f64["gravity"] > f64["centrifugal"]


def test_intermittent_script(tmp_path):
    res = _load(REPO / "pin_snake" / "studies" / "intermittent_5_2.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    for fig in ("fig5-8", "fig5-9"):
        assert (tmp_path / f"{fig}.png").exists()
        m = res[fig]["model"]
        assert m["update_success"] and max(abs(x) for x in m["landing_error_deg"]) < 1e-3
    sim = res["fig5-8"]["simulated_hexapod4"]
    assert max(map(abs, sim["single_update_6s"]["error_deg"])) < max(
        map(abs, sim["open_loop"]["error_deg"])
    )


def test_plan_landing_share_study_runs():
    """scripts/plan_landing_share.py, two random moves per planner and model: every success
    lands in the study's own replay (the full study: 680 moves, README)."""
    mod = _load(REPO / "scripts" / "plan_landing_share.py")
    out = mod.run(0.005, seed=3)
    assert len(out["rows"]) == 7 and all(r["tried"] == 2 for r in out["rows"])
    assert out["landed"] == out["successes"]
    assert "| planner | model |" in mod.markdown(out)


def test_bad_input_census_runs(tmp_path):
    """scripts/bad_input_census.py (the fuzz review's 432 rows re-run; full run about 12 min,
    README): its URDF section here, every row a clear error or a correct load."""
    mod = _load(REPO / "scripts" / "bad_input_census.py")
    out = mod.main(["--section", "urdf", "--out", str(tmp_path / "c.md")])
    assert out["rows"] == 54 and out["counts"]["OK"] == 54, out
    assert "| **total** |" in (tmp_path / "c.md").read_text()


def test_concurrent_6_2_2_plans_with_the_plants_per_joint_friction(tmp_path):
    """Fig. 6-9 open loop on the simulated hexapod4 under Effects().  Out of phase, planned
    with its per-joint viscous friction (0.657, 0.266 N m s), it lands (1.22, -2.64) deg off;
    planned with one b_v = 0.2 it missed by (-36.3, -16.4) deg.  In phase no plan has the
    per-joint friction (the path leaves the joint range), so the study plans with 0.2 and
    says so.  Deterministic; 0.05 deg is under one encoder count (0.09 deg)."""
    res = _load(REPO / "pin_snake" / "studies" / "concurrent_6_2_2.py").main(
        ["--quick", "--out", str(tmp_path)]
    )
    out = res["fig6-9 out-of-phase"]
    assert out["plan_success"] and set(out["plan_friction"]) == {"joint2", "joint3"}
    assert out["error_deg"] == pytest.approx([1.2194, -2.6398], abs=0.05)
    inp = res["fig6-9 in-phase"]
    assert inp["plan_success"] and inp["plan_friction"] == 0.2
    assert "did not converge" in inp["per_joint_plan_message"]
