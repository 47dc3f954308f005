"""Trajectory primitives and the parameterized planners of 4.1.2 (issue: planners, part 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.planning import PlanningError, plan_sigmoid, plan_sinusoid
from pin_snake.sim import Effects
from pin_snake.trajectory import QuinticPatch, SigmoidTilt, SinusoidTilt, quintic_patch

PEND = ps.ModulatedPendulum(A=32.8, alpha=math.radians(86.78))


def _jumps(traj, t):
    """Largest one-sided differences of phi, phi', phi'' across t (C2 continuity)."""
    eps = 1e-9
    a, b = traj.evaluate(t - eps), traj.evaluate(t + eps)
    return [float(np.abs(x - y).max()) for x, y in zip(a, b, strict=True)]


def test_sigmoid_is_c2_with_the_stated_boundary_values():
    tr = SigmoidTilt(math.radians(1.1), math.radians(-1.51), 4.0, 0.33, 0.67)
    t1, t2 = tr.breakpoints
    for t in (t1, t2):
        assert max(_jumps(tr, t)) < 1e-6
    np.testing.assert_allclose(tr.evaluate(0.0), [[0.0]] * 3, atol=1e-15)
    np.testing.assert_allclose(tr.evaluate(4.0), [[0.0]] * 3, atol=1e-15)
    np.testing.assert_allclose(tr.evaluate(t1), [[math.radians(1.1)], [0.0], [0.0]], atol=1e-12)
    np.testing.assert_allclose(tr.evaluate(t2), [[math.radians(-1.51)], [0.0], [0.0]], atol=1e-12)
    # derivatives are the derivatives of phi
    t = np.linspace(0.01, 3.99, 397)
    p = np.array([tr.phi(x)[0] for x in t])
    dp = np.array([tr.dphi(x)[0] for x in t])
    np.testing.assert_allclose(np.gradient(p, t), dp, atol=2e-4)
    rev = tr.reversed()
    for x in t:
        np.testing.assert_allclose(rev.phi(x), tr.phi(4.0 - x), atol=1e-14)


def test_sinusoid_is_c2_and_vanishes_at_its_knots():
    tr = SinusoidTilt(0.02, -0.03, 1.5, 4.0)
    assert max(_jumps(tr, 1.5)) < 1e-6
    for t in (0.0, 1.5, 4.0):
        np.testing.assert_allclose(tr.evaluate(t), [[0.0]] * 3, atol=1e-12)
    np.testing.assert_allclose(tr.phi(0.75), [0.02], rtol=1e-12)


def test_quintic_patch_matches_both_ends():
    start, end = (0.01, -0.02, 0.3), (-0.015, 0.01, -0.1)
    p = QuinticPatch(start, end, 2.5)
    np.testing.assert_allclose([x[0] for x in p.evaluate(0.0)], start, atol=1e-14)
    np.testing.assert_allclose([x[0] for x in p.evaluate(2.5)], end, atol=1e-14)
    # (5.18)-(5.23) against a direct solve of the six conditions
    dt = 2.5
    m = np.array(
        [
            [1, 0, 0, 0, 0, 0],
            [0, 1, 0, 0, 0, 0],
            [0, 0, 2, 0, 0, 0],
            [1, 1, 1, 1, 1, 1],
            [0, 1, 2, 3, 4, 5],
            [0, 0, 2, 6, 12, 20],
        ],
        float,
    )
    rhs = np.array([start[0], start[1] * dt, start[2] * dt**2, end[0], end[1] * dt, end[2] * dt**2])
    np.testing.assert_allclose(quintic_patch(*start, *end, dt), np.linalg.solve(m, rhs), atol=1e-14)


@pytest.mark.parametrize(
    "bad,match",
    [
        (dict(tf=0.0), "tf = 0.0 s must be > 0"),
        (dict(eta=(0.6, 0.4)), "must satisfy 0 < eta1 < eta2 < 1"),
        (dict(thetaf=4.0), r"thetaf = 4.0 rad .* must be in \[0, pi\]"),
        (dict(max_tilt=-1.0), "max_tilt"),
    ],
)
def test_planner_bad_input(bad, match):
    args = dict(theta0=0.3, thetaf=0.9, tf=4.0, eta=(0.33, 0.67))
    args.update(bad)
    with pytest.raises(ps.RangeError, match=match):
        plan_sigmoid(
            PEND,
            args["theta0"],
            args["thetaf"],
            args["tf"],
            args["eta"],
            max_tilt=args.get("max_tilt"),
        )


def test_failed_plan_says_so_and_strict_raises():
    # from 0.22 deg below the singular angle (93.22 deg) gravity has almost no torque on the
    # link: two sigmoid parameters cannot take it to 150 deg
    p = plan_sigmoid(PEND, math.radians(93.0), math.radians(150), 4.0)
    assert not p.success and p.status == 1
    assert "did not converge" in p.message
    with pytest.raises(PlanningError, match="did not converge"):
        plan_sigmoid(PEND, math.radians(93.0), math.radians(150), 4.0, strict=True)
    ok = plan_sigmoid(PEND, math.radians(20), math.radians(50), 4.0, max_tilt=math.radians(0.5))
    assert not ok.success and ok.status == 2 and "exceeds the bound 0.5 deg" in ok.message


@pytest.mark.parametrize("th0,thf", [(0, 60), (20, 50), (35, 50), (60, 120), (140, 100)])
def test_pendulum_plan_meets_its_boundary_conditions(th0, thf):
    p = plan_sigmoid(PEND, math.radians(th0), math.radians(thf), 4.0)
    assert p.success, p.message
    assert p.max_tilt < math.radians(5)
    # an independent integration of (3.9) under the plan lands, and the plan's certificate
    # (its replay's landing error) is the one this integration sees
    sol = _replay_pendulum(p, th0, 4.0)
    err = (sol.y[0, -1] - math.radians(thf), sol.y[1, -1])
    assert abs(err[0]) < math.radians(0.01) and abs(err[1]) < math.radians(0.01)
    np.testing.assert_allclose(p.landing_error, err, atol=1e-8)


def _replay_pendulum(p, th0, tf):
    from scipy.integrate import solve_ivp

    return solve_ivp(
        lambda t, y: [y[1], PEND.acceleration(y[0], y[1], float(p.phi(t)[0]))],
        (0, tf),
        [math.radians(th0), 0.0],
        rtol=1e-11,
        atol=1e-12,
        max_step=0.01,
    )


def test_retraction_uses_swapped_parameters():
    """eta1 = 1 - eta2: the plan back is (phi_b, phi_a), no recomputation (4.1.2)."""
    fwd = plan_sigmoid(PEND, math.radians(30), math.radians(70), 4.0, (0.3, 0.7))
    back = plan_sigmoid(PEND, math.radians(70), math.radians(30), 4.0, (0.3, 0.7))
    assert fwd.success and back.success
    # exact for the continuous problem; RK4 is not time-symmetric, so up to its error
    assert back.params["phi_a"] == pytest.approx(fwd.params["phi_b"], abs=5e-7)
    assert back.params["phi_b"] == pytest.approx(fwd.params["phi_a"], abs=5e-7)
    fine = [
        plan_sigmoid(PEND, math.radians(a), math.radians(b), 4.0, (0.3, 0.7), n_steps=160)
        for a, b in ((30, 70), (70, 30))
    ]
    assert fine[1].params["phi_a"] == pytest.approx(fine[0].params["phi_b"], abs=1e-10)
    rev = fwd.trajectory.reversed()
    assert (rev.phi_a, rev.phi_b, rev.eta1, rev.eta2) == pytest.approx(
        (fwd.params["phi_b"], fwd.params["phi_a"], 0.3, 0.7)
    )


def test_sinusoid_plan():
    """(4.10)-(4.11): a sin^3 tilt of period 2 s over 4 s, replayed independently."""
    p = plan_sinusoid(PEND, math.radians(30), math.radians(60), 2.0, 4.0)
    assert p.success, p.message
    sol = _replay_pendulum(p, 30, 4.0)
    assert abs(sol.y[0, -1] - math.radians(60)) < math.radians(0.01)
    assert abs(sol.y[1, -1]) < math.radians(0.01)
    t = np.linspace(0.0, 4.0, 401)
    phi = np.array([float(p.phi(x)[0]) for x in t])
    assert abs(phi[0]) < 1e-12 and abs(phi[-1]) < 1e-12 and abs(phi[200]) < 1e-12  # knots


@pytest.fixture(scope="module")
def sub30():
    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})


@pytest.mark.parametrize("th0,thf", [(20, 50), (60, 120)])
def test_exact_plan_replayed_on_the_simulator_lands(sub30, th0, thf):
    """A plan made on the exact model, replayed open loop on the same nominal model without
    friction, lands within 0.1 deg with |theta_dot| under 0.1 deg/s."""
    p = plan_sigmoid(sub30, math.radians(th0), math.radians(thf), 4.0)
    assert p.success, p.message
    res = ps.simulate(sub30, p, 4.0, theta0=math.radians(th0), effects=Effects.ideal())
    assert abs(res.joint("joint2")[-1] - math.radians(thf)) < math.radians(0.1)
    assert abs(res.dq[-1, res.names.index("joint2")]) < math.radians(0.1)


def test_pendulum_plan_on_the_exact_model_misses_by_the_approximation(sub30):
    pend = sub30.pendulum()
    p = plan_sigmoid(pend, math.radians(20), math.radians(50), 4.0)
    res = ps.simulate(sub30, p, 4.0, theta0=math.radians(20), effects=Effects.ideal())
    miss = res.joint("joint2")[-1] - math.radians(50)
    # measured: +0.865 deg (the pendulum drops the inertial coupling and the centrifugal terms)
    assert math.radians(0.80) < miss < math.radians(0.93)


def test_friction_in_the_planning_model(sub30):
    """6.1.1's setup: b_v = 0.2 N m s in the planning model."""
    p = plan_sigmoid(sub30, math.radians(20), math.radians(50), 4.0, friction=0.2)
    assert p.success, p.message
    res = ps.simulate(
        sub30,
        p,
        4.0,
        theta0=math.radians(20),
        effects=Effects(**{**Effects.ideal().__dict__, "viscous": 0.2}),
    )
    assert abs(res.joint("joint2")[-1] - math.radians(50)) < math.radians(0.1)


# --- arbitrary tilt axis (4.1.4) --------------------------------------------------------------
def test_axis_plan_puts_the_equilibrium_at_the_midpoint(hexapod4):
    from pin_snake.planning import plan_axis

    sub = hexapod4.subsystem(free=["joint3"], locked={"joint2": math.radians(70)})
    p = plan_axis(sub, math.radians(20), math.radians(100))
    pend = sub.pendulum()
    mid = math.radians(60)
    # the pendulum torque vanishes at the midpoint and is restoring there
    phi, gamma = sub.tilt_state(np.r_[p.phi_xy, mid])
    assert abs(pend.acceleration(mid, 0.0, -phi, gamma)) < 1e-9 * pend.A
    q = np.r_[p.phi_xy, mid + 0.01]
    acc = sub.free_acceleration(q, np.zeros(3), [0.0, 0.0])[0]
    assert acc * 0.01 < 0
    # the exact inversion realises |phi0| and the axis exactly; (4.17)-(4.18) to second order
    assert phi == pytest.approx(abs(p.phi0), abs=1e-12)
    assert math.cos(gamma - (p.gamma + math.pi)) == pytest.approx(1.0, abs=1e-12)
    small = plan_axis(sub, math.radians(20), math.radians(100), exact=False)
    assert np.abs(small.phi_xy - p.phi_xy).max() < abs(p.phi0) ** 2


def test_axis_move_lands_on_the_nominal_arm_6_2_1(hexapod4):
    """The setup of 6.2.1 (0 -> 90 deg), nominal arm: the move lands within 0.1 deg; the
    error left is what (4.14) neglects (and the digital servo)."""
    from pin_snake.deploy import deploy_axis

    d = deploy_axis(hexapod4, "joint2", math.radians(90), effects=Effects.ideal(), max_moves=1)
    assert d.success, d.message
    assert abs(d.final_error) < math.radians(0.1)
    res = d.results[0]
    assert [e["kind"] for e in res.events if e["kind"].startswith("brake")] == [
        "brake_release",
        "brake_engage",
    ]
    assert res.max_tilt == pytest.approx(math.radians(1.0), abs=1e-6)
    # the tilt went back to zero after the lock
    assert np.abs(res.phi[-1]).max() < 1e-6


def test_axis_corrections_approach_from_one_side_on_the_actual_system(hexapod4):
    from pin_snake.deploy import deploy_axis

    d = deploy_axis(
        hexapod4, "joint2", math.radians(90), effects=Effects(), max_moves=3, fine="none"
    )
    errs = [abs(e) for e in d.errors]
    assert errs[1] < 0.05 * errs[0]  # aiming beyond by the last share: 32.7 -> 0.5 deg
    assert all(e <= 0 for e in d.errors)  # friction only ever leaves it short
    assert d.stages == ["axis"] * 3


def test_axis_deployment_with_the_feedback_stage_reaches_0_1_deg(hexapod4):
    """6.2.1 (0 -> 90 deg) on the actual system: moves bring link 2 within half a degree, where
    stiction and the hose outweigh a small swing's gravity torque; the tilt law (5.1) finishes
    within 0.1 deg with a tilt of a fraction of a degree, and the tilt returns to zero."""
    from pin_snake.deploy import deploy_axis

    d = deploy_axis(hexapod4, "joint2", math.radians(90), effects=Effects(), max_moves=3)
    assert d.stages[-1] == "feedback" and d.success, d.message
    assert abs(d.final_error) < math.radians(0.1)
    last = d.results[-1]
    assert last.max_tilt < math.radians(1.0)
    assert np.abs(last.phi[-1]).max() < 1e-4
    with pytest.raises(ps.RangeError, match="fine"):
        deploy_axis(hexapod4, "joint2", 1.0, fine="later")


def test_axis_plan_bad_input(fixed3, hexapod4):
    from pin_snake.planning import plan_axis

    with pytest.raises(ps.RangeError, match="two tilt joints"):
        plan_axis(fixed3.subsystem(free=["joint2"]), 0.1, 1.0)
    with pytest.raises(ps.RangeError, match=r"thetaf = 4.0 rad .* must be in \[0, pi\]"):
        plan_axis(hexapod4.subsystem(free=["joint2"]), 0.1, 4.0)


# --- concurrent deployment (4.2) ----------------------------------------------------------
@pytest.fixture(scope="module")
def hexa23():
    return ps.load("hexapod4").subsystem(free=["joint2", "joint3"])


@pytest.mark.parametrize(
    "q0,qf,held",
    [((0.0, 80.0), (60.0, 25.0), ("joint2",)), ((0.0, 0.0), (80.0, 90.0), ("joint3", "joint2"))],
)
def test_concurrent_exact_plans_of_fig_4_8_and_4_9_rest_on_the_fold_stop(hexa23, q0, qf, held):
    """Fig. 4-8 (0 -> 60, 80 -> 25 deg) and 4-9 (0 -> 80, 0 -> 90 deg), 8 s, on the exact
    hexapod: at the fold the tilt's inertial coupling first presses the folded links into their
    stops (planned without the stops, the paths dipped 0.0035 and 0.021 deg below the fold and
    a replay with stops missed by 0.6 and 1.2 deg).  The planner holds them there as the arm
    does; the plan is certified, and the simulator, whose stops are its own code on a 1 ms
    grid, lands it too."""
    from pin_snake.planning import plan_concurrent

    q0, qf = np.radians(q0), np.radians(qf)
    p = plan_concurrent(hexa23, q0, qf, 8.0)
    assert p.success, p.message
    for j in held:
        assert f"{j} rests on its stop at 0 deg for 0.4" in p.message
    assert np.all(np.abs(p.landing_error[:2]) < math.radians(0.01))
    assert p.theta.min() >= 0.0  # held on the stop, never below it
    res = ps.simulate(hexa23, p, 8.0, theta0=q0, effects=Effects.ideal())
    for j, target in zip(("joint2", "joint3"), qf, strict=True):
        assert abs(res.joint(j)[-1] - target) < math.radians(0.05)
    releases = [e["t"] for e in res.events if e["kind"] == "slip" and e["t"] > 0.1]
    assert releases and all(0.39 < t < 0.42 for t in releases[: len(held)])


def test_concurrent_replay_reports_a_strike_with_the_joint_and_the_time(hexa23):
    """A plan that drives a link into its stop is stopped there in the replay: a strike,
    named with its joint, stop and time, and never certified."""
    from pin_snake.planning.certify import replay_double, verdict
    from pin_snake.plants import ExactTwoLinkPlant

    class Constant:  # a constant tilt that swings joint 2 back onto its fold stop
        duration = 3.0

        def evaluate(self, t):
            return np.array([0.05, 0.0]), np.zeros(2), np.zeros(2)

    plant = ExactTwoLinkPlant(hexa23)
    q0 = np.radians([20.0, 60.0])
    free = replay_double(plant, Constant(), q0, (0.0, 0.0), 3.0, q0)
    plant.stops = None  # the same replay without stops goes through the fold
    through = replay_double(plant, Constant(), q0, (0.0, 0.0), 3.0, q0)
    assert through.low.min() < -0.05 and free.low.min() >= 0.0
    reach = [c for c in free.contacts if c["kind"] == "reach"]
    assert reach and reach[0]["speed"] > 0.1 and reach[0]["stop"] == 0.0
    # up to the strike both replays are the same motion: without the stop the link crosses
    # the fold when the stopped one reaches it
    j = reach[0]["joint"]
    k = int(np.flatnonzero(through.q[:, j] < 0.0)[0])
    t_cross = np.interp(0.0, through.q[[k, k - 1], j], through.t[[k, k - 1]])
    assert abs(t_cross - reach[0]["t"]) < 2e-3
    ok, text = verdict(free, (1e-4, 1e-4), names=list(hexa23.free_joints))
    assert not ok and "strikes an end stop" in text
    assert f"{hexa23.free_joints[reach[0]['joint']]} reaches its stop at 0 deg at t = " in text


def test_concurrent_plan_lands_on_the_nominal_arm(hexa23):
    from pin_snake.planning import plan_concurrent

    q0, qf = np.radians([30.0, 60.0]), np.radians([90.0, 100.0])
    exact = plan_concurrent(hexa23, q0, qf, 8.0)
    approx = plan_concurrent(hexa23.double_pendulum(), q0, qf, 8.0)
    assert exact.success and approx.success, (exact.message, approx.message)
    # small tilts: the small-angle assumption holds a posteriori
    assert exact.max_tilt < math.radians(1.0)
    assert exact.params["small_angle_error"] < math.radians(1e-3)
    # replayed open loop on the nominal arm, the exact plan lands within 0.1 deg
    res = ps.simulate(hexa23, exact, 8.0, theta0=q0, effects=Effects.ideal())
    for j, target in zip(("joint2", "joint3"), qf, strict=True):
        assert abs(res.joint(j)[-1] - target) < math.radians(0.1)
        assert abs(res.dq[-1, res.names.index(j)]) < math.radians(0.1)
    # the double pendulum's plan, replayed on the exact arm, misses by its approximation
    res2 = ps.simulate(hexa23, approx, 8.0, theta0=q0, effects=Effects.ideal())
    miss = [res2.joint(j)[-1] - t for j, t in zip(("joint2", "joint3"), qf, strict=True)]
    # measured: -0.175, -0.325 deg ((3.22) drops the tilt's inertial terms)
    np.testing.assert_allclose(np.degrees(miss), [-0.175, -0.325], atol=0.03)


def test_concurrent_plan_reports_failure(hexa23):
    from pin_snake.planning import plan_concurrent

    with pytest.raises(ps.RangeError, match="two angles"):
        plan_concurrent(hexa23, [0.0], [1.0, 1.0], 8.0)
    with pytest.raises(ps.RangeError, match="two free joints"):
        plan_concurrent(ps.load("hexapod4").subsystem(free=["joint2"]), [0, 0], [1, 1], 8.0)


# --- optimal control (4.1.1) ----------------------------------------------------------------
@pytest.fixture(scope="module")
def oc_plans(sub30):
    from pin_snake.planning import plan_optimal

    th0, thf = math.radians(20), math.radians(50)
    return {c: plan_optimal(sub30, th0, thf, 4.0, cost=c) for c in ("ddphi", "torque")}


def test_optimal_control_converges_and_lands(sub30, oc_plans):
    """Fig. 4-1's setup (20 -> 50 deg): both costs converge and are certified; the residual is
    the independent replay's landing error (solve_bvp's own solution meets the boundary
    conditions by construction), within the plan's tolerance; the simulator agrees."""
    for cost, p in oc_plans.items():
        assert p.success, (cost, p.message)
        assert "certified" in p.message
        np.testing.assert_array_equal(p.residual, p.landing_error)
        assert abs(p.residual[0]) <= p.tolerance[0] and abs(p.residual[1]) <= p.tolerance[1]
        assert 0 < np.max(np.abs(p.residual))  # a replay, not the collocation's own end
        res = ps.simulate(
            sub30, p, 4.0, theta0=math.radians(20), effects=Effects.ideal(), servo="ideal"
        )
        assert abs(res.joint("joint2")[-1] - math.radians(50)) < math.radians(0.01)


def test_optimal_control_cost_comparison_of_fig_4_1(oc_plans):
    """The thesis's comparisons: J0' = int tau^2 gives a larger tilt, a larger overshoot of
    the free link, a higher peak torque and a lower mean torque than J0 = int phiddot^2."""
    j0, j1 = oc_plans["ddphi"].params, oc_plans["torque"].params
    assert oc_plans["torque"].max_tilt > 3 * oc_plans["ddphi"].max_tilt
    assert j1["theta_overshoot"] > 3 * j0["theta_overshoot"]
    assert j1["peak_torque_Nm"] > j0["peak_torque_Nm"]
    assert j1["mean_abs_torque_Nm"] < j0["mean_abs_torque_Nm"]


def test_optimal_control_bad_input(hexapod4, sub30):
    from pin_snake.planning import plan_optimal

    with pytest.raises(ps.RangeError, match="one free joint"):
        plan_optimal(hexapod4.subsystem(free=["joint2", "joint3"]), 0.3, 0.9, 4.0)
    with pytest.raises(ps.RangeError, match="fixed tilt axis cannot be turned"):
        plan_optimal(sub30, 0.3, 0.9, 4.0, gamma=0.5)
    with pytest.raises(ps.RangeError, match="cost = 'energy'"):
        plan_optimal(sub30, 0.3, 0.9, 4.0, cost="energy")


def test_tilt_keeps_its_sign_across_the_sign_change_of_g2(sub30):
    """4.1.3 / Fig. 4-5 on fixed3: g2/H22 changes sign at 93.22 deg ("near 90 deg"); where it
    changes sign during the motion the tilt does not; where it does not, the tilt changes sign
    once."""
    sub = sub30
    star = sub.singular_angles()[0]
    assert star == pytest.approx(math.radians(93.22), abs=1e-9)
    across = plan_sigmoid(sub, math.radians(60), math.radians(130), 4.0)
    within = plan_sigmoid(sub, math.radians(40), math.radians(80), 4.0)
    assert across.success and within.success
    assert across.params["phi_a"] * across.params["phi_b"] > 0
    assert within.params["phi_a"] * within.params["phi_b"] < 0
    res = ps.simulate(sub, across, 4.0, theta0=math.radians(60), effects=Effects.ideal())
    assert abs(res.joint("joint2")[-1] - math.radians(130)) < math.radians(0.1)


def test_optimal_control_across_the_sign_change_keeps_one_sign(hexapod4):
    """Fig. 4-5's comparison for the optimal control: hexapod4 tilted about gamma = 0 (the
    table's X axis, along the folded arm) has joint 2's singular angle at 95.3 deg; the J0 tilt
    for 60 -> 130 deg keeps one sign, the one for 40 -> 80 deg changes sign; both land on the
    nominal arm, the table along the axis."""
    from pin_snake.planning import plan_optimal

    sub = hexapod4.subsystem(free=["joint2"])
    assert sub.singular_angles(0.0)[0] == pytest.approx(math.radians(95.28), abs=1e-3)
    t = np.linspace(0.0, 4.0, 201)
    signs = {}
    for a, b in ((60, 130), (40, 80)):
        o = plan_optimal(sub, math.radians(a), math.radians(b), 4.0, gamma=0.0)
        assert o.success, o.message
        ph = np.array([o.phi(x) for x in t])
        assert np.max(np.abs(ph[:, 1])) < 1e-12  # phi_y = 0: the axis is the table's X
        py = ph[:, 0][np.abs(ph[:, 0]) > 1e-6]
        signs[(a, b)] = int(np.sum(np.diff(np.sign(py)) != 0))
        res = ps.simulate(
            sub, o, 4.0, theta0=math.radians(a), effects=Effects.ideal(), target=math.radians(b)
        )
        assert abs(res.phases[0]["error"][0]) < math.radians(0.01)
    assert signs[(60, 130)] == 0 and signs[(40, 80)] >= 1
    with pytest.raises(ps.RangeError, match="needs the exact model"):
        plan_optimal(PEND, 0.3, 0.6, 4.0, cost="torque")


def test_optimal_control_and_axis_plan_on_the_pendulum(sub30, hexapod4):
    """Both planners also take the approximate model; the optimal control made on it is
    replayed on the exact arm, and its landing error there is the approximation's cost."""
    from pin_snake.planning import plan_axis, plan_optimal

    th0, thf = math.radians(20), math.radians(50)
    o = plan_optimal(sub30.pendulum(), th0, thf, 4.0)
    assert o.success, o.message
    on_pend = ps.simulate(sub30.pendulum(), o, 4.0, theta0=th0, target=thf)
    assert abs(on_pend.phases[0]["error"][0]) < math.radians(0.01)
    exact = plan_optimal(sub30, th0, thf, 4.0)
    assert o.max_tilt == pytest.approx(exact.max_tilt, rel=0.05)
    on_arm = ps.simulate(sub30, o, 4.0, theta0=th0, target=thf, effects=Effects.ideal())
    assert 0.1 < math.degrees(abs(on_arm.phases[0]["error"][0])) < 3.0  # the model's cost
    h = hexapod4.subsystem(free=["joint2"])
    a, b = plan_axis(h, 0.0, math.radians(90)), plan_axis(h.pendulum(), 0.0, math.radians(90))
    assert a.gamma == pytest.approx(b.gamma) and not b.exact
    np.testing.assert_allclose(a.phi_xy, b.phi_xy, atol=1e-5)  # (4.17)-(4.18) vs exact


def test_concurrent_out_of_phase_fig_4_9_by_continuation(hexa23):
    """Fig. 4-9 (0 -> 80, 0 -> 90 deg, 8 s) starts at the fold, next to the singular set
    theta3 = 7.99 deg; the direct solve fails, the start-point continuation finds the plan."""
    from pin_snake.planning import plan_concurrent

    dp = hexa23.double_pendulum()
    q0, qf = np.radians([0.0, 0.0]), np.radians([80.0, 90.0])
    direct = plan_concurrent(dp, q0, qf, 8.0, continuation=False)
    assert direct.status == 1 and not direct.success
    p = plan_concurrent(dp, q0, qf, 8.0)
    assert p.success and p.params["continuation_from"] in (0.25, 0.5)
    assert "continuation" in p.message
    # replayed on (3.22) through the model's own dynamics (not the planner's plant)
    from scipy.integrate import solve_ivp

    def f(t, y):
        (px, py), _, _ = p.trajectory.evaluate(t)
        return [y[2], y[3], *dp.acceleration_xy(y[:2], y[2:], px, py)]

    sol = solve_ivp(f, (0, 8.0), [*q0, 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(sol.y[:2, -1] - qf)) < math.radians(0.01)
    assert np.max(np.abs(sol.y[2:, -1])) < math.radians(0.01)


@pytest.mark.parametrize(
    "eta,expected",
    [((0.33, 0.67), (1.100, -1.561)), ((0.20, 0.50), (1.518, -1.316))],
)
def test_fig4_3_from_the_fold_in_the_frame_of_the_figures(sub30, eta, expected):
    """Fig. 4-3 (0 -> 60 deg in 4 s) on the identified pendulum in the figures' frame
    (A = 32.8 s^-2, alpha = 86.78 deg): phi_a, phi_b = 1.100, -1.561 deg and 1.518, -1.316 deg
    (thesis 1.1, -1.51 and 1.51, -1.26); on the exact fixed3 it converges too, with tilts of
    the same size and sign.  There the tilt's inertial coupling first presses the link into
    its fold stop; the plan holds it there until gravity pulls it out, and an independent
    replay (the release located by brentq, then DOP853) and the simulator land within
    0.001 deg."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    p = plan_sigmoid(PEND, 0.0, math.radians(60), 4.0, eta)
    assert p.success, p.message
    got = (math.degrees(p.params["phi_a"]), math.degrees(p.params["phi_b"]))
    np.testing.assert_allclose(got, expected, atol=5e-4)
    e = plan_sigmoid(sub30, 0.0, math.radians(60), 4.0, eta)
    assert e.success, e.message
    ge = np.degrees([e.params["phi_a"], e.params["phi_b"]])
    assert ge[0] > 0 > ge[1] and np.all(np.abs(ge - got) < 0.5)
    assert e.theta.min() == 0.0  # held on the stop, never below it

    def acc(t, th, dth):
        q, dq = np.r_[e.phi(t)[0], th], np.r_[e.dphi(t)[0], dth]
        return sub30.free_acceleration(q, dq, e.ddphi(t))[0]

    ts = np.linspace(0.0, 2.0, 401)
    held = np.array([acc(t, 0.0, 0.0) for t in ts])
    assert held[1] < 0  # pressed into the stop at first
    k = int(np.argmax(held[1:] > 0)) + 1
    t_release = brentq(lambda t: acc(t, 0.0, 0.0), ts[k - 1], ts[k], xtol=1e-13)
    sol = solve_ivp(
        lambda t, y: [y[1], acc(t, y[0], y[1])],
        (t_release, 4.0),
        [0.0, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
    )
    assert abs(sol.y[0, -1] - math.radians(60)) < math.radians(1e-3)
    assert abs(sol.y[1, -1]) < math.radians(1e-3)
    res = ps.simulate(sub30, e, 4.0, theta0=0.0, effects=Effects.ideal(), servo="ideal")
    assert abs(res.joint("joint2")[-1] - math.radians(60)) < math.radians(1e-3)


def test_move_into_the_fold_is_the_way_out_reversed(sub30):
    """4.1.2's retraction: into the fold stop the linear guess only finds plans that strike it
    (the residuals vanish on the stop), so the planner seeds with the reversed way out; without
    friction it is exactly phi'(t) = phi(tf - t), and the link lands on its stop softly."""
    out = plan_sigmoid(sub30, 0.0, math.radians(60), 4.0)
    back = plan_sigmoid(sub30, math.radians(60), 0.0, 4.0)
    assert out.success and back.success, back.message
    np.testing.assert_allclose(
        [back.params["phi_a"], back.params["phi_b"]],
        [out.params["phi_b"], out.params["phi_a"]],
        atol=1e-9,
    )
    res = ps.simulate(
        sub30, back, 4.0, theta0=math.radians(60), effects=Effects.ideal(), servo="ideal"
    )
    assert abs(res.joint("joint2")[-1]) < math.radians(1e-3)
    assert all(e["energy_lost"] < 1e-6 for e in res.events if e["kind"] == "end_stop")


def test_axis_plans_are_certified_like_every_plan(hexapod4):
    """4.1.4's plan succeeds only when a replay of the swing (DOP853 under the constant tilt,
    locked at the first zero of the velocity) lands: the exact rotation inversion within 1e-8
    deg; (4.17)-(4.18) misses by about phi0^2 and fails at 5 deg (0.043 deg off)."""
    from pin_snake.planning import plan_axis

    sub = hexapod4.subsystem(free=["joint3"], locked={"joint2": math.radians(70)})
    p = plan_axis(sub, math.radians(20), math.radians(100))
    assert p.success and p.status == 0 and "certified" in p.message
    assert abs(p.landing_error[0]) < math.radians(1e-8)
    approx = plan_axis(sub, math.radians(20), math.radians(100), math.radians(5.0), exact=False)
    assert not approx.success and approx.status == 3 and "misses" in approx.message
    assert math.radians(0.03) < abs(approx.landing_error[0]) < math.radians(0.06)
