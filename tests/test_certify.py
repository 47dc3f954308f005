"""`success` means certified (DESIGN section 6, issue 12): every planner's success has passed an
independent, error-controlled replay on its planning model, inside the joint range and every
tilt bound.  The replays in this file are the tests' own (scipy DOP853 on the model's
acceleration, or the simulator), not the planners'."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.planning import plan_optimal, plan_sigmoid, plan_sinusoid

D = math.radians
PEND = ps.ModulatedPendulum(A=32.8, alpha=D(86.78))


@pytest.fixture(scope="module")
def sub30():
    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})


def _pendulum_landing(plan, th0, thf):
    sol = solve_ivp(
        lambda t, y: [y[1], PEND.acceleration(y[0], y[1], float(plan.phi(t)[0]))],
        (0.0, plan.duration),
        [th0, 0.0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
    )
    return sol.y[0, -1] - thf, sol.y[1, -1]


angles = st.floats(min_value=5.0, max_value=175.0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(angles, angles, st.floats(min_value=1.0, max_value=8.0), st.booleans())
def test_random_pendulum_successes_land(a, b, tf, sinusoid):
    """Random moves through the sigmoid and sinusoid planners on the identified pendulum: each
    success lands within its tolerance in the test's own replay (the old 20-step grid missed
    by up to 16.6 deg on such moves)."""
    th0, thf = D(a), D(b)
    if sinusoid:
        p = plan_sinusoid(PEND, th0, thf, tf / 2, tf)
    else:
        p = plan_sigmoid(PEND, th0, thf, tf)
    assert p.status in (0, 1, 2, 3), p.message
    if p.success:
        e, v = _pendulum_landing(p, th0, thf)
        # the plan's tolerance, plus the two replays' own error
        assert abs(e) <= p.tolerance[0] + 1e-7 and abs(v) <= p.tolerance[1] + 1e-7, p.message
        assert p.landing_error is not None and "certified" in p.message
    else:
        assert p.status != 0 and p.message


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(angles, angles)
def test_random_exact_successes_land_in_the_simulator(sub30, a, b):
    """Random moves on the exact fixed3: a success lands in the simulator (nominal arm, ideal
    servo, its own event-located integration) within the plan's tolerance plus the simulator's
    RK4 error at 1 kHz."""
    th0, thf = D(a), D(b)
    p = plan_sigmoid(sub30, th0, thf, 4.0)
    if not p.success:
        assert p.status in (1, 2, 3) and p.message
        return
    res = ps.simulate(sub30, p, 4.0, theta0=th0, effects=ps.Effects.ideal(), servo="ideal")
    assert abs(res.joint("joint2")[-1] - thf) < p.tolerance[0] + D(1e-3), p.message


def test_a_miss_in_the_replay_fails_with_both_numbers(sub30):
    """A tolerance no replay can meet: the plan converges on its grid, refines twice, and
    fails with status 3 and a message that gives the landing error and velocity."""
    p = plan_sigmoid(PEND, D(20), D(50), 4.0, landing_tol=(1e-14, 1e-14))
    assert not p.success and p.status == 3
    assert "lands" in p.message and "deg/s off" in p.message and "tolerance" in p.message
    assert p.landing_error is not None and np.all(np.isfinite(p.landing_error))
    with pytest.raises(ps.RangeError, match="landing_tol angle"):
        plan_sigmoid(PEND, D(20), D(50), 4.0, landing_tol=(0.0, 1e-3))
    with pytest.raises(ps.RangeError, match="landing_tol"):
        plan_sigmoid(PEND, D(20), D(50), 4.0, landing_tol=5)


def test_coarse_grid_is_refined_until_the_replay_lands(sub30):
    """The default 20 RK4 steps are too few for this move (next to the singular angle): the
    planner solves again on a finer grid from its solution and succeeds only once the replay
    lands."""
    th0, thf = D(136.8), D(94.5)
    coarse = plan_sigmoid(PEND, th0, thf, 2.04, _certify=False)
    e0, _ = _pendulum_landing(coarse, th0, thf)
    assert abs(e0) > coarse.tolerance[0]  # the 20-step solution misses
    p = plan_sigmoid(PEND, th0, thf, 2.04)
    assert p.success and "on 80 RK4 steps" in p.message, p.message
    e, v = _pendulum_landing(p, th0, thf)
    assert abs(e) <= p.tolerance[0] + 1e-7 and abs(v) <= p.tolerance[1] + 1e-7


def test_the_tilt_joints_limit_is_a_bound(sub30):
    """A move that needs more than the URDF's +-15 deg of tilt fails and says which bound,
    by how much and when; the pendulum has no joint limit, only max_tilt."""
    p = plan_sigmoid(sub30, D(42.8), D(84.7), 1.91)
    assert not p.success and p.status == 2, p.message
    assert "exceeds the tilt joint's limit 15 deg by" in p.message and "at t =" in p.message
    q = plan_sigmoid(PEND, D(20), D(50), 4.0, max_tilt=D(0.5))
    assert q.status == 2 and "exceeds the bound 0.5 deg by" in q.message


def test_optimal_control_checks_the_joint_range(sub30):
    """From the fold the J0 path dips below the stop (the BVP does not model it): it fails
    and says where, instead of succeeding with theta2 < 0."""
    p = plan_optimal(sub30, 0.0, D(60), 4.0)
    assert not p.success and p.status == 2
    assert "leaves the joint range" in p.message


def test_a_move_at_the_singular_angle_names_it():
    p = plan_sigmoid(PEND, D(93.22), D(150), 4.0)
    assert not p.success
    assert "from the singular angle 93.22 deg" in p.message and "\n" not in p.message


def _j0(plan, n=4001):
    t = np.linspace(0.0, plan.duration, n)
    dd = np.array([float(np.linalg.norm(np.atleast_1d(plan.ddphi(x)))) for x in t])
    return float(np.trapezoid(dd * dd, t))


@pytest.mark.parametrize("model", ["pendulum", "exact"])
def test_the_optimal_control_beats_the_sigmoid_on_its_own_cost(sub30, model):
    """J0 = int phi''^2 of the optimal plan is below that of the certified sigmoid plan for the
    same move, and a landing-preserving perturbation of the sigmoid's parameters does not
    find a lower J0 than the optimum (a costate equation with a term dropped fails this)."""
    m = PEND if model == "pendulum" else sub30
    opt = plan_optimal(m, D(20), D(50), 4.0)
    sig = plan_sigmoid(m, D(20), D(50), 4.0)
    assert opt.success and sig.success, (opt.message, sig.message)
    j_opt, j_sig = _j0(opt), _j0(sig)
    assert j_opt < 0.9 * j_sig, (j_opt, j_sig)
    for eta in ((0.25, 0.6), (0.4, 0.75), (0.3, 0.5)):
        other = plan_sigmoid(m, D(20), D(50), 4.0, eta)
        if other.success:
            assert j_opt < _j0(other), eta


def test_planner_arguments_are_checked(sub30):
    with pytest.raises(ps.RangeError, match="friction = -0.2 N m s must be >= 0"):
        plan_sigmoid(sub30, D(20), D(50), 4.0, friction=-0.2)
    with pytest.raises(ps.RangeError, match="tol = "):
        plan_sigmoid(PEND, D(20), D(50), 4.0, tol=math.nan)
    with pytest.raises(ps.RangeError, match="n_steps"):
        plan_sigmoid(PEND, D(20), D(50), 4.0, n_steps=math.nan)
    with pytest.raises(ps.RangeError, match="gamma"):
        plan_sigmoid(sub30, D(20), D(50), 4.0, gamma=math.nan)
    from pin_snake.deploy import deploy_axis

    with pytest.raises(ps.RangeError, match=r"thetaf = 4.0 rad .* must be in \[0, pi\]"):
        deploy_axis(ps.load("hexapod4"), "joint2", 4.0)


def test_a_replay_that_strikes_a_stop_is_not_certified(sub30):
    """On a coarse grid the planner saw 0.06 deg/s before the link reached the fold's stop;
    the replay (its stop located by an event) sees the strike at 5.4 deg/s and refuses it."""
    p = plan_sigmoid(
        sub30,
        0.007266493207118656,
        0.0,
        6.609590603455106,
        x0=(-0.06913929484177428, -0.0174492791847098),
        n_steps=8,
    )
    assert not p.success, p.message
    assert "strikes" in p.message


def test_strict_concurrent_plans_raise_on_every_failure(sub30):
    from pin_snake.planning import PlanningError, plan_concurrent

    dp = ps.load("hexapod4").subsystem(free=["joint2", "joint3"]).double_pendulum()
    with pytest.raises(PlanningError, match="exceeds the bound"):
        plan_concurrent(
            dp, np.radians([60, 60]), np.radians([100, 90]), 4.0, strict=True, max_tilt=D(0.01)
        )
    with pytest.raises(PlanningError, match="but its replay"):
        plan_concurrent(
            dp,
            np.radians([60, 60]),
            np.radians([100, 90]),
            4.0,
            strict=True,
            landing_tol=(1e-14, 1e-14),
        )


def test_held_link_dynamics_match_the_inverse_dynamics():
    """On the exact hexapod with one link held on its stop, the other link's acceleration makes
    its own joint torque vanish and the held link's stop force is the torque its joint must
    carry: both from Pinocchio's RNEA with the full acceleration, not from M and r."""
    import pinocchio as pin

    from pin_snake.planning.certify import held_dynamics, stop_impulse
    from pin_snake.plants import ExactTwoLinkPlant

    sub = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    plant = ExactTwoLinkPlant(sub)
    data = sub.model.createData()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q2, q3 = rng.uniform(0.0, math.pi, 2)
        d2, d3 = rng.uniform(-2.0, 2.0, 2)
        tl = rng.uniform(-0.2, 0.2, 6)
        for k in (0, 1):
            o = 1 - k
            y = [q2, q3, d2, d3]
            y[2 + k] = 0.0  # a held link is at rest
            (a2, a3), lam = held_dynamics(plant, {k: -1.0}, *y, *tl)
            acc = np.r_[tl[4], tl[5], a2, a3]
            assert (a2, a3)[k] == 0.0
            tau = pin.rnea(sub.model, data, np.r_[tl[:2], y[:2]], np.r_[tl[2:4], y[2:]], acc)
            assert abs(tau[2 + o]) < 1e-10
            assert lam[k] == pytest.approx(tau[2 + k], abs=1e-10)
            # a plastic impulse on link k: it stops, the other link's generalized momentum
            # (M v)_o is kept, and kinetic energy is lost
            v_minus = np.array([d2, d3])
            v_plus = np.array(stop_impulse(plant, k, q2, q3, d2, d3, tl))
            m = pin.crba(sub.model, data, np.r_[tl[:2], q2, q3])[2:, 2:]
            assert v_plus[k] == 0.0
            assert (m @ (v_plus - v_minus))[o] == pytest.approx(0.0, abs=1e-12)
            assert v_plus @ m @ v_plus <= v_minus @ m @ v_minus + 1e-15


def test_the_two_link_replay_at_zero_stop_force_and_with_two_contacts():
    """From the review of the stop model: (a) at zero tilt every passive torque is zero, and a
    null move from the fold used to release and re-catch the link until the replay gave up
    (1000 switches); it rests.  (b) When a second link lands while the first is held, the
    first is let go if its stop would have to pull (it stayed stuck).  (c) A link that starts
    moving into its stop is stopped by the same impulse as later on (and it is a strike)."""
    from pin_snake.planning import plan_concurrent
    from pin_snake.planning.certify import replay_double

    h23 = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    p = plan_concurrent(h23, np.radians([0.0, 80.0]), np.radians([0.0, 80.0]), 8.0)
    assert p.success, p.message

    class Plant:  # M = [[1, -0.5], [-0.5, 1]], constant r: the review's two-contact case
        stops = ((0.0, 3.0), (0.0, 3.0))

        def mass_bias(self, q2, q3, d2, d3, *tilt):
            return (1.0, -0.5, 1.0), (-1.0, 0.3)

        def accel(self, q2, q3, d2, d3, *tilt):
            (a, b, d), (r0, r1) = self.mass_bias(q2, q3, d2, d3)
            det = a * d - b * b
            return (d * r0 - b * r1) / det, (a * r1 - b * r0) / det

    class Level:
        def evaluate(self, t):
            return np.zeros(2), np.zeros(2), np.zeros(2)

    # joint3 starts on its stop and is pressed (a3 free = (0.3 - 0.5) / 0.75 < 0); joint2
    # falls onto its stop at 0.3 s, after which joint3's stop would pull: it is let go,
    # and its acceleration is then a3 = r3 / M33 = 0.3
    rep = replay_double(Plant(), Level(), (0.05, 0.0), (-0.1, 0.0), 3.0, (0.0, 0.0))
    kinds = [(c["joint"], c["kind"]) for c in rep.contacts]
    assert (1, "hold") in kinds and (0, "reach") in kinds and (1, "release") in kinds
    t_rel = next(c["t"] for c in rep.contacts if c == {**c, "joint": 1, "kind": "release"})
    assert rep.q[-1, 1] == pytest.approx(0.5 * 0.3 * (3.0 - t_rel) ** 2, rel=1e-6)
    # (c) moving into the stop at t = 0: the impulse moves the other link, and it is a strike
    rep = replay_double(Plant(), Level(), (0.0, 1.0), (-0.5, 0.3), 1e-3, (0.0, 1.0))
    assert rep.strike == pytest.approx(0.5)
    assert rep.contacts[0]["kind"] == "reach" and rep.contacts[0]["joint"] == 0


def _replays(model, traj, th0, tf, thf):
    from pin_snake.planning.certify import replay_single
    from pin_snake.plants import plant_of

    plant = plant_of(model, 0.0, None, n_free=1, user="the test")
    return [replay_single(plant, traj, th0, tf, thf, method=m) for m in ("compiled", "scipy")]


@pytest.mark.parametrize(
    "exact, a, b, tf, sinusoid",
    [
        (True, 0.0, 60.0, 5.0, False),  # starts held on the fold's stop, released by the tilt
        (True, 0.0, 30.0, 4.0, False),
        (True, 90.0, 0.0, 6.0, False),  # into the stop (reached at a few mdeg/s)
        (True, 45.0, 0.0, 5.0, False),
        (True, 20.0, 120.0, 4.0, False),  # does not converge: strikes the high stop
        (True, 150.0, 30.0, 3.0, True),
        (False, 0.0, 90.0, 4.0, False),
        (False, 150.0, 30.0, 3.0, True),
        (False, 10.0, 170.0, 2.0, False),
    ],
)
def test_the_compiled_replay_agrees_with_scipy_on_pinocchio(sub30, exact, a, b, tf, sinusoid):
    """The certificate's compiled Dormand-Prince 5(4) on the tabulated link (or the pendulum)
    against scipy's DOP853 on Pinocchio's RNEA/CRBA (or the pendulum's own acceleration), plan by
    plan: the landing errors agree to 2e-9 rad (rad/s; both at rtol 1e-10), the strikes to
    1e-7 rad/s, the path's range to 2e-3 rad (scipy's is that of its samples: 7e-4 rad low on
    one), and so do the verdicts."""
    from pin_snake.planning.certify import LANDING_TOL, verdict

    model = sub30 if exact else PEND
    th0, thf = D(a), D(b)
    p = (
        plan_sinusoid(model, th0, thf, tf / 2, tf)
        if sinusoid
        else plan_sigmoid(model, th0, thf, tf)
    )
    fast, ref = _replays(model, p.trajectory, th0, tf, thf)
    assert fast.method.startswith("DP5(4)") and ref.method == "DOP853"
    assert abs(fast.error[0] - ref.error[0]) < 2e-9, (fast.error, ref.error)
    assert abs(fast.velocity[0] - ref.velocity[0]) < 2e-9, (fast.velocity, ref.velocity)
    assert abs(fast.strike - ref.strike) < 1e-7, (fast.strike, ref.strike)
    # the compiled range includes the extrema between its steps; scipy's is its samples' range
    assert ref.low[0] - 2e-3 <= fast.low[0] <= ref.low[0] + 1e-9
    assert ref.high[0] - 1e-9 <= fast.high[0] <= ref.high[0] + 2e-3
    assert fast.low[0] <= fast.q.min() and fast.high[0] >= fast.q.max()
    assert verdict(fast, LANDING_TOL)[0] == verdict(ref, LANDING_TOL)[0]
    if p.landing_error is not None:  # the plan's certificate is the compiled replay
        np.testing.assert_array_equal(p.landing_error, np.r_[fast.error, fast.velocity])


def test_a_plan_that_misses_fails_under_both_replays():
    """A deliberately wrong tilt (phi_a off by 0.1 %) and a grid too short for the move (8 RK4
    steps: converged on it, 0.011 deg and 0.056 deg/s off in truth) fail the certificate under
    the compiled replay as under scipy's; the planner then refines the grid until the compiled
    replay certifies it."""
    from pin_snake.planning.certify import LANDING_TOL, verdict
    from pin_snake.trajectory import SigmoidTilt

    th0, thf, tf = D(30), D(150), 3.0
    good = plan_sigmoid(PEND, th0, thf, tf)
    assert good.success
    pa, pb = good.params["phi_a"], good.params["phi_b"]
    wrong = SigmoidTilt(pa * 1.001, pb, tf, good.params["eta1"], good.params["eta2"])
    coarse = plan_sigmoid(PEND, th0, thf, tf, n_steps=8, _certify=False)
    assert coarse.status == 4  # converged on its 8-step grid
    for traj in (wrong, coarse.trajectory):
        fast, ref = _replays(PEND, traj, th0, tf, thf)
        assert not verdict(fast, LANDING_TOL)[0] and not verdict(ref, LANDING_TOL)[0]
        assert abs(fast.error[0] - ref.error[0]) < 2e-9
    refined = plan_sigmoid(PEND, th0, thf, tf, n_steps=8)
    assert refined.success and "on 32 RK4 steps; certified: replay (DP5(4)" in refined.message


def test_replay_methods_are_checked(sub30):
    """An unknown method is refused; "compiled" refuses what it does not cover (a ramp-hold
    tilt, a hexapod) while "auto" replays those by scipy."""
    from pin_snake.planning.certify import replay_single
    from pin_snake.plants import plant_of
    from pin_snake.trajectory import RampHoldTilt

    plant = plant_of(sub30, 0.0, None, n_free=1, user="the test")
    ramp = RampHoldTilt(D(5), 1.0, 1.0)
    with pytest.raises(ps.RangeError, match="method = 'rk4' must be one of"):
        replay_single(plant, ramp, D(40), 3.0, D(50), method="rk4")
    with pytest.raises(ps.RangeError, match="does not cover this plan"):
        replay_single(plant, ramp, D(40), 3.0, D(50), method="compiled")
    assert replay_single(plant, ramp, D(40), 3.0, D(50)).method == "DOP853"
    hexa = ps.load("hexapod4").subsystem(free=["joint2"], locked={"joint3": D(30)})
    p = plan_sigmoid(hexa, D(40), D(80), 4.0)
    assert p.landing_error is not None and "replay (DOP853" in p.message, p.message
