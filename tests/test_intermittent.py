"""5.2: the patched replan (5.17)-(5.23) and the intermittent feedback for concurrent moves."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.control import IntermittentController
from pin_snake.sim import Effects
from pin_snake.trajectory import PatchedSigmoidTilt

D = math.radians


@pytest.fixture(scope="module")
def two_free(hexapod4):
    return hexapod4.subsystem(free=["joint2", "joint3"])


def test_patched_sigmoid_is_c2_and_meets_its_boundary_values():
    start = (D(0.4), D(0.3), D(-0.8))
    p = PatchedSigmoidTilt(start, D(-0.5), D(0.7), 6.0, 1 / 3, 2 / 3)
    np.testing.assert_allclose([x[0] for x in p.evaluate(0.0)], start, atol=1e-15)
    for tk in (2.0, 4.0):  # C2 at the segment joints
        a, b = p.evaluate(tk - 1e-7), p.evaluate(tk + 1e-7)
        for u, v in zip(a, b, strict=True):
            assert abs(u[0] - v[0]) < 1e-6
    np.testing.assert_allclose(p.evaluate(2.0)[0], [D(-0.5)], atol=1e-12)  # reaches phi_a
    np.testing.assert_allclose([x[0] for x in p.evaluate(6.0)], [0, 0, 0], atol=1e-12)
    # phi' and phi'' are the derivatives of phi and phi' (central differences, h = 1e-6 s)
    h = 1e-6
    for x in np.linspace(0.013, 5.99, 97):
        e0, e1 = p.evaluate(x - h), p.evaluate(x + h)
        mid = p.evaluate(x)
        assert (e1[0][0] - e0[0][0]) / (2 * h) == pytest.approx(mid[1][0], abs=1e-8)
        assert (e1[1][0] - e0[1][0]) / (2 * h) == pytest.approx(mid[2][0], abs=1e-7)
    with pytest.raises(NotImplementedError):
        p.reversed()
    with pytest.raises(ps.RangeError, match="start"):
        PatchedSigmoidTilt((0.0, 1.0), 0.0, 0.0, 1.0)


def _replay(dp, traj, duration, y0):
    """(3.22) through the model's own public dynamics (checked against example-robot-data in
    test_crosscheck.py), not the planner's plant."""

    def f(t, y):
        (px, py), _, _ = traj.evaluate(t)
        a = dp.acceleration_xy(y[:2], y[2:], px, py)
        return [y[2], y[3], a[0], a[1]]

    return solve_ivp(f, (0.0, duration), y0, rtol=1e-10, atol=1e-12, max_step=0.01).y[:, -1]


@pytest.mark.parametrize("q0, qf", [((0, 0), (100, 120)), ((90, 60), (10, 120))])
def test_fig_5_8_5_9_replan_from_a_measured_state_lands(two_free, q0, qf):
    """Fig. 5-8 / 5-9 on the model (3.22): at tc = 4.77 s the state is off by (10, -30) deg; the
    replan over 6 s from it, patched onto the running tilt, lands (independent solve_ivp)."""
    dp = two_free.double_pendulum()
    p0 = ps.plan_concurrent(dp, np.radians(q0), np.radians(qf), 8.0)
    assert p0.success
    y = _replay(dp, p0.trajectory, 4.77, [*np.radians(q0), 0.0, 0.0])
    y[:2] += np.radians([10.0, -30.0])
    st = p0.trajectory.evaluate(4.77)
    start = tuple((st[0][i], st[1][i], st[2][i]) for i in range(2))
    p1 = ps.plan_concurrent(dp, y[:2], np.radians(qf), 6.0, dq0=y[2:], start=start)
    assert p1.success and p1.params["patched"]
    for a, b in zip(p1.trajectory.evaluate(0.0), st, strict=True):  # C2 join at tc
        np.testing.assert_allclose(a, b, atol=1e-14)
    yf = _replay(dp, p1.trajectory, 6.0, y)
    assert np.max(np.abs(np.degrees(yf[:2]) - qf)) < 1e-3
    assert np.max(np.abs(np.degrees(yf[2:]))) < 1e-3
    assert p1.trajectory.max_abs() < D(2.0)


def _error_at(res, t, qf):
    k = min(int(np.searchsorted(res.t, t - 1e-9)), len(res.t) - 1)
    return np.degrees([res.joint("joint2")[k] - qf[0], res.joint("joint3")[k] - qf[1]])


def test_intermittent_update_on_the_actual_system(two_free):
    """Fig. 5-8's move on hexapod4 whose masses and centres of mass are off by up to 20 %:
    the discrepancy at tc is of the thesis's size; one update cuts the final error, and the
    tilt stays C2 across it."""
    dp = two_free.double_pendulum()
    q0, qf = np.radians([0.0, 0.0]), np.radians([100.0, 120.0])
    p0 = ps.plan_concurrent(dp, q0, qf, 8.0, friction=0.2)
    # the plan's b_v = 0.2 at both joints: the discrepancy here is the plant's mass error
    fx = replace(Effects(), viscous=0.2, mass_error=0.2, com_error=0.2, seed=2)
    opened = ps.simulate(two_free, p0, 8.5, theta0=q0, effects=fx)
    e_open = _error_at(opened, 8.0, qf)
    c = IntermittentController(dp, p0, check_times=[4.77], delta_tf=6.0)
    res = ps.simulate(two_free, c, 11.5, theta0=q0, effects=fx)
    ev = c.events[0]
    assert ev["replanned"] and c.end_time == pytest.approx(ev["t"] + 6.0)
    assert max(abs(x) for x in np.degrees(ev["discrepancy"])) > 10.0
    e_int = _error_at(res, c.end_time, qf)
    assert np.max(np.abs(e_int)) < 0.5 * np.max(np.abs(e_open))
    tc = ev["t"]
    for a, b in zip(c.tilt(tc - 1e-9), c.tilt(tc + 1e-9), strict=True):
        assert np.max(np.abs(a - b)) < 1e-6
    assert c.report()["replans"] == 1


def test_intermittent_skips_small_discrepancies_and_checks_input(two_free):
    dp = two_free.double_pendulum()
    q0, qf = np.radians([90.0, 60.0]), np.radians([10.0, 120.0])
    p0 = ps.plan_concurrent(dp, q0, qf, 8.0)
    c = IntermittentController(dp, p0, threshold=D(30), rate_threshold=10.0)
    ps.simulate(two_free, c, 8.0, theta0=q0, effects=Effects.ideal())
    assert c.events and not c.events[0]["replanned"]
    assert c.events[0]["reason"] == "within the threshold"
    with pytest.raises(ps.RangeError, match="horizon"):
        IntermittentController(dp, p0, horizon="forever")
    with pytest.raises(ps.RangeError, match="delta_tf"):
        IntermittentController(dp, p0, delta_tf=-1.0)
    with pytest.raises(ps.RangeError, match="two free joints"):
        IntermittentController(two_free.arm.subsystem(free=["joint2"]), p0)
    with pytest.raises(ps.RangeError, match="dq0"):
        ps.plan_concurrent(dp, q0, qf, 8.0, dq0=[0.0])


def test_intermittent_replans_with_the_plants_per_joint_friction(two_free):
    """Fig. 5-9's move planned with hexapod4's per-joint viscous friction (0.657, 0.266
    N m s, the simulator's defaults): the controller replans with the plan's (b2, b3), and on
    the plant with only that friction (no Coulomb, hose, sensors) it lands within 0.6 deg
    (computed: 0.16, 0.49), where the same scheme planned with one b_v = 0.2 misses by more
    than 10 deg (22.0, 12.1, README)."""
    from pin_snake.model.friction import default_viscous

    dp = two_free.double_pendulum()
    q0, qf = np.radians([90.0, 60.0]), np.radians([10.0, 120.0])
    b = default_viscous(two_free)
    fx = replace(Effects.ideal(), viscous=None)  # the simulator's per-joint defaults
    errors = {}
    for name, friction in (("per joint", b), ("one b_v", 0.2)):
        p0 = ps.plan_concurrent(dp, q0, qf, 8.0, friction=friction)
        c = IntermittentController(dp, p0, check_times=[4.77])
        if name == "per joint":
            assert p0.params["friction"] == b
            assert c.friction == (b["joint2"], b["joint3"])
            assert IntermittentController(two_free, p0, friction="actual").friction == c.friction
        res = ps.simulate(two_free, c, 13.0, theta0=q0, effects=fx)
        errors[name] = np.max(np.abs(_error_at(res, c.end_time, qf)))
        for _, p in c.segments[1:]:  # every replan planned with the same friction
            assert p.params["friction"] == p0.params["friction"]
    assert errors["per joint"] < 0.6 and errors["one b_v"] > 10.0
    with pytest.raises(ps.RangeError, match="'actual' needs the arm"):
        IntermittentController(dp, p0, friction="actual")
