"""The azimuth study of a fixed tilt axis (scripts/azimuth_fixed_axis.py): the physics it rests
on ((3.18) with gamma = -a at azimuth a) and its bookkeeping, on a few azimuths and moves."""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import pin_snake as ps

from .conftest import REPO

BOUND = math.radians(2.0)


@pytest.fixture(scope="module")
def study():
    path = REPO / "scripts" / "azimuth_fixed_axis.py"
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _sub(arm, azimuth_deg, joint3_deg=30.0):
    return arm.subsystem(
        free=["joint2"],
        locked={"joint3": math.radians(joint3_deg), "azimuth": math.radians(azimuth_deg)},
    )


def _gravity(sub, th):
    """Exact free-link acceleration at rest under a 1 deg tilt: the gravity term of (3.6)."""
    phi = math.radians(1.0)
    return float(sub.free_acceleration(np.array([phi, th]), np.zeros(2), [0.0])[0])


# --- (a) the fixed axis at azimuth a is (3.18) with gamma = -a ----------------------------
@pytest.mark.parametrize("a", [-40.0, 0.0, 40.0, 75.0])
def test_fixed_axis_at_azimuth_is_3_18_with_gamma_minus_a(fixed3, a):
    sub = _sub(fixed3, a)
    pend = sub.pendulum()
    assert pend.gamma == pytest.approx(-math.radians(a), abs=1e-12)
    assert pend.A == pytest.approx(32.8, rel=1e-6)
    assert math.degrees(pend.alpha) == pytest.approx(86.78, abs=1e-6)
    turned = ps.ModulatedPendulum(A=pend.A, alpha=pend.alpha)  # azimuth 0's, turned by gamma
    for th in np.radians(np.arange(0.0, 181.0, 15.0)):
        for phi in np.radians([-2.0, 0.5, 1.0, 3.0]):
            exact = float(sub.free_acceleration(np.array([phi, th]), np.zeros(2), [0.0])[0])
            # at rest the pendulum's gravity term is the exact one (no inertial/centrifugal)
            assert pend.acceleration(th, 0.0, phi) == pytest.approx(exact, rel=1e-9, abs=1e-12)
            assert turned.acceleration(th, 0.0, phi, gamma=-math.radians(a)) == pytest.approx(
                exact, rel=1e-9, abs=1e-12
            )


@pytest.mark.parametrize("a", [-40.0, 0.0, 40.0, 75.0])
def test_singular_angle_is_where_the_exact_gravity_term_vanishes(fixed3, study, a):
    """The root of the exact model's gravity term, found by brentq, is sub.singular_angles()
    and 180 deg - alpha - a (93.22 deg - a for alpha = 86.78 deg)."""
    sub = _sub(fixed3, a)
    grid = np.linspace(0.0, math.pi, 181)
    vals = [_gravity(sub, x) for x in grid]
    roots = [
        brentq(lambda x: _gravity(sub, x), grid[i], grid[i + 1], xtol=1e-14)
        for i in range(len(grid) - 1)
        if vals[i] * vals[i + 1] < 0
    ]
    np.testing.assert_allclose(np.degrees(roots), np.degrees(sub.singular_angles()), atol=1e-6)
    np.testing.assert_allclose(np.degrees(roots), [(180.0 - 86.78 - a) % 180.0], atol=1e-6)
    phys = study.physics(sub, math.radians(a))
    assert phys["singular_deg"] == pytest.approx([phys["singular_from_alpha_deg"]], abs=1e-6)
    assert phys["gravity_term_rel_error"] < 1e-9
    assert phys["turned_pendulum_rel_error"] < 1e-9
    # the inertial coefficient is -(h/g) times the gravity one, h the arm plane's height
    assert phys["inertial_over_gravity_h_m"] == pytest.approx(0.30, abs=1e-6)
    assert phys["h_spread_m"] < 1e-9


@pytest.mark.parametrize(
    ("a", "move"), [(-40.0, (30, 60)), (0.0, (30, 60)), (-40.0, (60, 90)), (40.0, (90, 150))]
)
def test_exact_plans_follow_the_turned_pendulum(fixed3, a, move):
    """A plan on the exact subsystem at azimuth a is close to the plan on (3.9) with
    gamma = -a (within 10 %: the pendulum drops the -(h/g) phi'' coupling and centrifugal
    terms), and far from the unturned pendulum's (gamma = 0) unless a = 0."""
    sub = _sub(fixed3, a)
    th0, thf = (math.radians(x) for x in move)
    exact = ps.plan_sigmoid(sub, th0, thf, 4.0)
    pend = sub.pendulum()
    turned = ps.plan_sigmoid(
        ps.ModulatedPendulum(A=pend.A, alpha=pend.alpha), th0, thf, 4.0, gamma=-math.radians(a)
    )
    own = ps.plan_sigmoid(pend, th0, thf, 4.0)  # the pendulum's own axis is gamma = -a
    assert exact.success and turned.success and own.success
    assert own.params["gamma"] == pytest.approx(-math.radians(a))
    assert own.params["phi_a"] == pytest.approx(turned.params["phi_a"], rel=1e-12)
    assert exact.params["gamma"] == pytest.approx(-math.radians(a))
    for k in ("phi_a", "phi_b"):
        assert exact.params[k] == pytest.approx(turned.params[k], rel=0.10)
    if a:
        zero = ps.plan_sigmoid(ps.ModulatedPendulum(A=pend.A, alpha=pend.alpha), th0, thf, 4.0)
        assert not (
            zero.success and zero.params["phi_a"] == pytest.approx(exact.params["phi_a"], rel=0.10)
        )


def test_azimuth_a_and_a_plus_180_flip_the_tilt(fixed3):
    """a + 180 deg is the same axis with the tilt's sign flipped: gravity and inertial terms
    flip exactly; the centrifugal term (phi_dot^2) does not, since the azimuth axis passes
    0.04 m beside the tilt axis, but it is negligible at deployment rates."""
    s1, s2 = _sub(fixed3, -90.0), _sub(fixed3, 90.0)
    for th in (0.3, 1.2, 2.0):
        for phi, ddphi in ((0.02, 0.0), (0.0, 0.1), (0.02, -0.1)):
            x = s1.free_acceleration(np.array([-phi, th]), np.array([0.0, 0.2]), [-ddphi])[0]
            y = s2.free_acceleration(np.array([phi, th]), np.array([0.0, 0.2]), [ddphi])[0]
            assert x == pytest.approx(y, rel=1e-12, abs=1e-14)
    p1 = ps.plan_sigmoid(s1, math.radians(30), math.radians(60), 4.0)
    p2 = ps.plan_sigmoid(s2, math.radians(30), math.radians(60), 4.0)
    assert p1.success and p2.success
    assert math.degrees(p1.params["phi_a"] + p2.params["phi_a"]) == pytest.approx(0, abs=0.01)
    assert math.degrees(p1.params["phi_b"] + p2.params["phi_b"]) == pytest.approx(0, abs=0.01)


# --- (b) from the fold at azimuth 0 -------------------------------------------------------
def test_fold_move_at_azimuth_0_needs_a_small_tilt(fixed3, study):
    planner = study.Planner(_sub(fixed3, 0.0))
    out = study.study_move(planner, (0, 60), BOUND)
    assert out["reason"] == "ok" and out["seed"] == "linear_guess"
    assert 0.5 < out["max_tilt_deg"] < 2.0  # Fig. 4-3: about 1.1 / -1.5 deg
    # both replays (DOP853 with the fold stop, the simulator) land on the target
    assert out["ivp_err_deg"] < study.LAND_TOL_DEG and out["sim_err_deg"] < study.LAND_TOL_DEG
    # the tilt's inertial push holds the link on its fold stop for a while (segment a's third)
    assert 0.1 < out["hold_s"] < 0.33 * 4.0
    # the shortest tf within 2 deg is shorter than 4 s and its plan is within the bound
    assert 2.0 < out["tmin_s"] < 4.0 and out["tmin_tilt_deg"] <= 2.0
    assert out["tmin_sim_err_deg"] < study.LAND_TOL_DEG
    # the way back is the way out reversed: same tilt, same time
    back = study.study_move(planner, (60, 0), BOUND, search=False)
    assert back["reason"] == "ok"
    assert back["max_tilt_deg"] == pytest.approx(out["max_tilt_deg"], abs=1e-6)
    assert back["phi_a_deg"] == pytest.approx(out["phi_b_deg"], abs=1e-6)


def test_fold_replay_models_the_stop(fixed3, study):
    """The DOP853 replay holds the link on its fold stop while the tilt presses it in, then
    releases it: no strike, and it lands where the planner's own stop model says."""
    sub = _sub(fixed3, 0.0)
    plan = ps.plan_sigmoid(sub, 0.0, math.radians(60), 4.0)
    assert plan.success
    rep = study.replay_ivp(sub, plan, 0.0)
    assert rep["hold"] > 0.1 and rep["strike"] == 0.0
    assert abs(math.degrees(rep["theta"]) - 60.0) < 1e-3
    assert plan.theta.min() >= 0.0


# --- (c) across the singular angle: infeasible or a large tilt, never a small number ------
@pytest.mark.parametrize(
    ("a", "move", "a_easy"),
    [(40.0, (30, 60), -40.0), (0.0, (90, 150), 40.0), (40.0, (0, 60), -40.0)],
)
def test_crossing_the_singular_angle_is_not_a_small_tilt(fixed3, study, a, move, a_easy):
    sub = _sub(fixed3, a)
    out = study.study_move(study.Planner(sub), move, BOUND, search=False)
    assert out["crosses_singular"]
    tilt = out["max_tilt_deg"]
    assert math.isnan(tilt) or tilt > 2.0, out
    if math.isnan(tilt):
        assert out["reason"] != "ok"
    # and the same move at an azimuth whose singular angle it does not cross is easy
    easy = study.study_move(study.Planner(_sub(fixed3, a_easy)), move, BOUND, search=False)
    assert not easy["crosses_singular"] and easy["reason"] == "ok"
    assert easy["max_tilt_deg"] < 2.5


def test_a_plan_beyond_the_tilt_range_does_not_count(fixed3, study):
    """90 -> 150 deg at azimuth -50: seeded from the reversed move, the planner converges to a
    tilt of about 800 deg (sin is periodic), beyond the tilt joint's +-15 deg; it is reported
    infeasible, not as a number."""
    out = study.study_move(study.Planner(_sub(fixed3, -50.0)), (90, 150), BOUND, search=False)
    assert out["reason"] != "ok" and math.isnan(out["max_tilt_deg"])
    assert out["converged_tilt_deg"] > 15.0 or math.isnan(out["converged_tilt_deg"])


def test_summary_counts_infeasible_moves_and_never_as_zero(study):
    def cell(tilt, tmin):
        return {"move": "x", "max_tilt_deg": tilt, "tmin_s": tmin}

    rows = [
        {
            "azimuth_deg": 0.0,
            "singular_deg": [93.2],
            "moves": [cell(1.0, 3.0), cell(math.nan, math.nan), cell(4.0, 5.0)],
        },
        {
            "azimuth_deg": 30.0,
            "singular_deg": [63.2],
            "moves": [cell(1.5, 3.5), cell(1.2, 3.0), cell(2.0, 4.0)],
        },
    ]
    s0, s30 = study.summarise(rows)
    assert s0["n_infeasible_4s"] == 1 and s0["n_infeasible_time"] == 1
    assert s0["worst_tilt_deg"] == 4.0 and s0["mean_tilt_deg"] == pytest.approx(2.5)
    assert s0["total_time_s"] == pytest.approx(8.0)
    # fewer infeasible moves wins over a shorter total
    assert s30["rank"] == 1 and s0["rank"] == 2
    assert json.loads(json.dumps(study._json([math.nan, np.float64(1.5)]))) == [None, 1.5]


# --- (d) the script end to end, on a small set --------------------------------------------
def test_main_writes_the_png_and_the_summary(study, tmp_path):
    res = study.main(
        [
            "--quick",
            "--out",
            str(tmp_path),
            "--azimuths",
            "0,40",
            "--moves",
            "0-60,30-60",
            "--jobs",
            "1",
        ]
    )
    assert (tmp_path / "azimuth-fixed-axis.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "azimuth-fixed-axis.json").read_text())["png"] == res["png"]
    json.dumps(res, allow_nan=False)
    r = res["joint3_30deg"]
    for s in r["summary"]:
        for k in (
            "azimuth_deg",
            "worst_tilt_deg",
            "mean_tilt_deg",
            "n_infeasible_4s",
            "total_time_s",
            "n_infeasible_time",
            "rank",
            "singular_deg",
        ):
            assert k in s
    assert r["azimuth0"]["azimuth_deg"] == 0.0
    assert r["best"]["azimuth_deg"] in (0.0, 40.0)
    # at 40 deg the singular angle (53.22) lies inside 0 -> 60 and 30 -> 60: both fail;
    # at 0 both succeed, so azimuth 0 is best here
    s0, s40 = r["summary"]
    assert s0["n_infeasible_time"] == 0 and s40["n_infeasible_time"] >= 1
    assert r["best"]["azimuth_deg"] == 0.0
    assert r["best_by"]["azimuths_with_every_move_feasible"] == [0.0]
    cells40 = r["cells"][1]["moves"]
    assert all(c["max_tilt_deg"] is None or c["max_tilt_deg"] > 2.0 for c in cells40)
    assert r["singular_vs_alpha_max_error_deg"] < 1e-6
