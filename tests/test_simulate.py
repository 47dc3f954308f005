"""The actual system: invariants, servo tracking, brakes, friction, and an independent
integration (issue: simulator)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.sim import (
    BrakeEvent,
    Effects,
    Move,
    SimulationResult,
    Simulator,
    contraction,
    simulate,
    simulate_sequence,
)
from pin_snake.trajectory import RampHoldTilt

from .conftest import Hold

IDEAL = Effects.ideal()


def _energy(arm: ps.Arm, res: SimulationResult, plant=None):
    model = plant or arm.model
    data = model.createData()
    return np.array(
        [
            pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q)
            for q, v in zip(res.q, res.dq, strict=True)
        ]
    )


def test_energy_conserved_with_tilt_held_and_lost_with_friction(hexapod4):
    """Tilt held constant, no friction: one free link conserves energy to 1e-6 over 10 s;
    with viscous friction the energy decreases monotonically.  hexapod4 tilted about its X
    axis (along the folded arm) puts the link's stable equilibrium near 95 deg, so its swing
    stays clear of the end stops."""
    phi = np.array([math.radians(-2.0), 0.0])
    locked = {"joint3": 0.5, "tilt_x": phi[0], "tilt_y": 0.0}
    res = simulate(
        hexapod4,
        Hold(phi),
        10.0,
        free=["joint2"],
        locked=locked,
        theta0=0.7,
        effects=IDEAL,
        servo="ideal",
    )
    assert not [e for e in res.events if e["kind"] == "end_stop"]
    e = _energy(hexapod4, res)
    data = hexapod4.model.createData()
    swing = np.ptp([pin.computePotentialEnergy(hexapod4.model, data, q) for q in res.q])
    assert np.ptp(res.joint("joint2")) > 1.0  # it swings
    assert np.abs(e - e[0]).max() < 1e-6 * swing
    assert np.all(res.phi == phi)  # the ideal servo holds the tilt exactly
    viscous = replace(IDEAL, viscous=0.2)
    res_f = simulate(
        hexapod4,
        Hold(phi),
        10.0,
        free=["joint2"],
        locked=locked,
        theta0=0.7,
        effects=viscous,
        servo="ideal",
    )
    ef = _energy(hexapod4, res_f)
    assert np.all(np.diff(ef) <= 1e-9 * swing)
    assert ef[0] - ef[-1] > 0.1 * swing


def test_servo_tracks_and_locked_joints_stay(hexapod4):
    # the table tilts about an axis that swings link 2 away from its stops (an end-stop impact
    # is an impulse the servo would feel)
    traj = RampHoldTilt(math.radians(1.5), 1.0, 1.0, gamma=-1.0, n_tilt=2)
    res = simulate(
        hexapod4.subsystem(free=["joint2"], locked={"joint3": 0.4, "joint4": 0.9}),
        traj,
        3.0,
        theta0=0.7,
        effects=IDEAL,
    )
    want = np.array([traj.phi(t) for t in res.t])
    assert np.abs(res.phi - want).max() < 1e-6
    assert np.all(res.joint("joint3") == 0.4)
    assert np.all(res.joint("joint4") == 0.9)
    assert np.all(res.joint("azimuth") == 0.0)
    assert np.ptp(res.joint("joint2")) > 1e-3
    assert not [e for e in res.events if e["kind"] == "end_stop"]


def _reference(sub: ps.Subsystem, traj, t_final, theta0, lam=100.0, dt=1e-3):
    """Independent integration: the same sampled servo law (feedforward: the period's mean
    acceleration; the integral of the tilt error k_i = lam^3 / 10 kept as a torque),
    solve_ivp (DOP853, 1e-12) on pinocchio.aba over each control period."""
    m = sub.model
    d = m.createData()
    x = np.r_[0.0, theta0, 0.0, 0.0]
    out = [x[:2].copy()]
    tau_i = 0.0
    for k in range(int(round(t_final / dt))):
        t = k * dt
        q, v = x[:2], x[2:]
        phi_d, dphi_d = float(traj.phi(t)[0]), float(traj.dphi(t)[0])
        ff = (float(traj.dphi(t + dt)[0]) - dphi_d) / dt
        a = ff - 2 * lam * (v[0] - dphi_d) - lam**2 * (q[0] - phi_d)
        h = pin.crba(m, d, q)
        h = np.triu(h) + np.triu(h, 1).T
        nle = pin.nonLinearEffects(m, d, q, v)
        aff = -(h[1, 0] * a + nle[1]) / h[1, 1]
        tau = np.array([h[0, 0] * a + h[0, 1] * aff + nle[0] + tau_i, 0.0])
        tau_i -= 0.1 * lam**3 * dt * (h[0, 0] - h[0, 1] ** 2 / h[1, 1]) * (q[0] - phi_d)

        def f(_t, y, tau=tau):
            return np.r_[y[2:], pin.aba(m, d, y[:2], y[2:], tau)]

        sol = solve_ivp(f, (t, t + dt), x, method="DOP853", rtol=1e-12, atol=1e-13)
        x = sol.y[:, -1]
        out.append(x[:2].copy())
    return np.array(out)


def test_agrees_with_independent_solve_ivp(fixed3):
    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    traj = RampHoldTilt(math.radians(1.5), 0.8, 0.4)
    res = simulate(sub, traj, 2.0, theta0=math.radians(60), effects=IDEAL)
    ref = _reference(sub, traj, 2.0, math.radians(60))
    assert np.ptp(ref[:, 1]) > 1e-2
    np.testing.assert_allclose(res.joint("joint2"), ref[:, 1], atol=1e-6)
    np.testing.assert_allclose(res.joint("tilt"), ref[:, 0], atol=1e-6)


def test_brake_locks_at_zero_velocity_located_in_time(hexapod4):
    """The lock of 4.1.4: the brake engages where the velocity crosses zero, located to 1e-6 s
    against an independent event search (solve_ivp on the free row of (3.14), tilt held)."""
    phi = np.array([math.radians(-1.5), 0.0])
    th0 = math.radians(60)
    locked = {"joint3": 0.5, "tilt_x": phi[0], "tilt_y": 0.0}
    res = simulate(
        hexapod4,
        Hold(phi),
        8.0,
        free=["joint2"],
        locked=locked,
        theta0=th0,
        effects=IDEAL,
        lock_at_rest=True,
        lock_after=0.1,
        servo="ideal",
    )
    ev = [e for e in res.events if e["kind"] == "brake_engage"]
    assert len(ev) == 1
    assert not [e for e in res.events if e["kind"] == "end_stop"]
    sub = hexapod4.subsystem(free=["joint2"], locked={"joint3": 0.5})
    m, d = sub.model, sub.model.createData()

    def f(_t, y):
        q = np.array([phi[0], phi[1], y[0]])
        v = np.array([0.0, 0.0, y[1]])
        h = pin.crba(m, d, q)
        nle = pin.nonLinearEffects(m, d, q, v)
        return [y[1], -nle[2] / h[2, 2]]

    def stop(_t, y):
        return y[1]

    stop.terminal = True
    stop.direction = -1.0  # the link swings up (positive velocity) and turns back
    sol = solve_ivp(
        f,
        (0, 8.0),
        [th0, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        events=stop,
        first_step=1e-4,
    )
    t_ref = sol.t_events[0][0]
    assert abs(ev[0]["t"] - t_ref) < 1e-6
    assert abs(ev[0]["angle"] - sol.y_events[0][0][0]) < 1e-6
    assert ev[0]["angle"] > th0 + 0.5  # it swung across the equilibrium
    after = res.t > ev[0]["t"]
    assert np.all(res.dq[after, res.names.index("joint2")] == 0.0)
    assert np.all(res.joint("joint2")[after] == res.joint("joint2")[-1])


def test_brake_on_a_moving_link_stops_it_and_energy_is_recorded(fixed3):
    t_brake = 0.7654321

    def run(servo):
        return simulate(
            fixed3,
            Hold(math.radians(2.0)),
            2.0,
            free=["joint2"],
            locked={"joint3": 0.5, "tilt": math.radians(2.0)},
            theta0=1.2,
            effects=IDEAL,
            brake_events=[BrakeEvent("joint2", "engage", at=t_brake)],
            servo=servo,
        )

    res = run("ideal")
    ev = [e for e in res.events if e["kind"] == "brake_engage"][0]
    assert ev["t"] == pytest.approx(t_brake, abs=1e-12)
    assert ev["energy_lost"] > 1e-4
    # the 20 N m brake stops the link within a few ms (no engagement delay in IDEAL)
    assert ev["locked"] and 0 < ev["stop_duration_s"] < 0.01
    t_lock = t_brake + ev["stop_duration_s"]
    k = int(np.searchsorted(res.t, t_brake))
    k_lock = int(np.searchsorted(res.t, t_lock))
    v_before = res.dq[k - 1, res.names.index("joint2")]
    assert abs(v_before) > 0.05
    assert np.all(res.dq[k_lock:, res.names.index("joint2")] == 0)
    # the brake's friction work is the drop of mechanical energy over the stop (tilt held
    # exactly, no other loss)
    e = _energy(fixed3, res)
    assert e[k - 1] - e[k_lock] == pytest.approx(ev["energy_lost"], rel=1e-6)
    # the digital servo's brake stop also jolts the tilt, which the servo then corrects
    res_d = run("digital")
    ev_d = [e for e in res_d.events if e["kind"] == "brake_engage"][0]
    assert ev_d["locked"] and ev_d["travel"] == pytest.approx(ev["travel"], rel=0.05)
    k_lock = int(np.searchsorted(res_d.t, t_brake + ev_d["stop_duration_s"]))
    assert np.all(res_d.dq[k_lock:, res_d.names.index("joint2")] == 0)


@pytest.fixture(scope="module")
def weak_brakes(tmp_path_factory):
    """hexapod4 with 0.3 N m brakes, to make them slip."""
    from pin_snake.model import model_path
    from pin_snake.models import ArmSpec, write_model

    spec = ArmSpec.from_json(model_path("hexapod4").with_suffix(".json").read_text())
    js = tuple(replace(j, brake_rating=0.3) for j in spec.joints)
    folder = tmp_path_factory.mktemp("weak")
    _, urdf = write_model(replace(spec, name="weak", joints=js), folder)
    return ps.load(urdf)


def test_brake_slips_above_its_rating(weak_brakes):
    traj = RampHoldTilt(math.radians(8.0), 1.0, 2.0, gamma=0.0, n_tilt=2)
    res = simulate(
        weak_brakes, traj, 3.0, free=[], locked={"joint2": 1.2, "joint3": 0.4}, effects=IDEAL
    )
    slips = [e for e in res.events if e["kind"] == "brake_slip"]
    assert slips, res.events
    first = slips[0]
    assert abs(first["holding_torque_Nm"]) > 0.3 - 1e-9
    assert first["limit_Nm"] == pytest.approx(0.3)
    assert abs(res.joint(first["joint"])[-1] - res.joint(first["joint"])[0]) > 1e-3
    # before the slip the brakes held: the holding torque was inside the rating
    k = int(np.searchsorted(res.t, first["t"])) - 1
    j = res.names.index(first["joint"])
    assert abs(res.tau[k, j]) <= 0.3 + 1e-9


def test_stiction_holds_a_link_below_breakaway(fixed3):
    """Gravity torque M g r |sin(theta)| sin(phi) < stiction: the released link does not move
    at all (at 10 deg, 83 deg from the singular angle, gravity acts almost in full)."""
    fx = replace(IDEAL, coulomb=0.04, stiction=0.05)
    traj = RampHoldTilt(math.radians(0.5), 1.0, 2.0)
    res = simulate(
        fixed3.subsystem(free=["joint2"], locked={"joint3": 0.5}),
        traj,
        4.0,
        theta0=math.radians(10),
        effects=fx,
    )
    pend = fixed3.subsystem(free=["joint2"], locked={"joint3": 0.5}).pendulum()
    lever = abs(math.sin(math.radians(10) + pend.alpha))
    torque = pend.mass * 9.81 * pend.radius * lever * math.sin(math.radians(0.5))
    assert torque < 0.05
    assert np.all(res.joint("joint2") == math.radians(10))
    assert not [e for e in res.events if e["kind"] == "slip"]
    # and above breakaway it moves
    res2 = simulate(
        fixed3.subsystem(free=["joint2"], locked={"joint3": 0.5}),
        RampHoldTilt(math.radians(2.0), 1.0, 2.0),
        4.0,
        theta0=math.radians(10),
        effects=fx,
    )
    assert [e for e in res2.events if e["kind"] == "slip"]
    assert np.ptp(res2.joint("joint2")) > 1e-2


def test_end_stop_is_a_plastic_impact(fixed3):
    res = simulate(
        fixed3,
        Hold(math.radians(-3.0)),
        3.0,
        free=["joint2"],
        locked={"joint3": 0.0, "tilt": math.radians(-3.0)},
        theta0=0.4,
        effects=IDEAL,
    )
    stops = [e for e in res.events if e["kind"] == "end_stop"]
    assert stops and stops[0]["angle"] == 0.0 and stops[0]["energy_lost"] > 0
    assert res.joint("joint2").min() >= 0.0


def test_saturation_is_reported(fixed3):
    traj = RampHoldTilt(math.radians(10.0), 0.05, 0.1)  # far too fast for 3.14 rad/s
    res = simulate(fixed3.subsystem(free=["joint2"]), traj, 0.3, theta0=0.5, effects=IDEAL)
    assert res.saturated
    assert any(e["kind"] == "saturation_start" for e in res.events)
    i = res.names.index("tilt")
    assert np.abs(res.tau[:, i]).max() <= 64.0 + 1e-9


def test_realistic_effects_miss_the_target(fixed3):
    """The same plan lands differently on the nominal and on the actual system (a 40 -> 60
    deg plan without friction: neither run ends on an end stop)."""
    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": 0.5})
    plan = ps.plan_sigmoid(sub, math.radians(40), math.radians(60), 4.0)
    kw = dict(theta0=math.radians(40), lock_at_rest=True, lock_after=3.0)
    a = simulate(sub, plan, 5.0, effects=IDEAL, **kw)
    b = simulate(sub, plan, 5.0, **kw)
    da = a.final_theta()["joint2"]
    db = b.final_theta()["joint2"]
    assert abs(da - math.radians(60)) < math.radians(0.1)
    assert math.radians(5) < db < math.radians(175)  # not on a stop
    assert abs(da - db) > math.radians(0.2)


PHI_AXIS = math.radians(1.0)


def _axis_move(sub, th0, thf, phi0=PHI_AXIS):
    """Constant tilt about the axis of (4.12) with the sign rule under (4.14): the link swings
    to the mirror image of th0 about the midpoint (a test helper, not the planner)."""
    p = sub.pendulum()
    mid = 0.5 * (th0 + thf)
    gamma = p.axis_sign * (mid + p.alpha)  # stable equilibrium at mid for phi < 0
    return RampHoldTilt(-phi0, 0.5, 6.0, gamma=gamma, n_tilt=2)


def test_sequence_deploys_and_contracts(hexapod4):
    s2 = hexapod4.subsystem(free=["joint2"])
    s3 = hexapod4.subsystem(free=["joint3"], locked={"joint2": math.radians(60)})
    moves = [
        Move(
            "joint2",
            _axis_move(s2, 0.0, math.radians(60)),
            duration=7.0,
            target=math.radians(60),
            lock="zero_velocity",
            lock_after=0.6,
            settle=0.5,
        ),
        Move(
            "joint3",
            _axis_move(s3, 0.0, math.radians(40)),
            duration=7.0,
            target=math.radians(40),
            lock="zero_velocity",
            lock_after=0.6,
            settle=0.5,
        ),
    ]
    res = simulate_sequence(hexapod4, moves, effects=IDEAL, names=["deploy 2", "deploy 3"])
    assert [p["name"] for p in res.phases] == ["deploy 2", "deploy 3"]
    # the constant-tilt rule neglects the ramps' inertial coupling: 0.37 and 1.04 deg here
    errs = [abs(p["error"][0]) for p in res.phases]
    assert errs[0] < math.radians(0.6) and errs[1] < math.radians(1.5), np.degrees(errs)
    kinds = [e["kind"] for e in res.events if e["kind"].startswith("brake")]
    assert kinds.count("brake_release") == 2 and kinds.count("brake_engage") == 2
    p1 = res.t <= res.phases[0]["t_end"]
    assert np.all(res.joint("joint3")[p1] == 0.0)  # joint3 braked during move 1
    p2 = res.t >= res.phases[1]["t_start"] + 1e-9
    assert np.ptp(res.joint("joint2")[p2]) == 0.0  # joint2 braked during move 2
    # contraction: the reverse order, trajectories run backwards, targets back to folded
    back = contraction(moves)
    assert [m.joint for m in back] == ["joint3", "joint2"]
    assert back[0].target == 0.0
    q_dep = res.final_theta()
    res_c = simulate_sequence(hexapod4, back, q0=q_dep, effects=IDEAL)
    # it ends on the fold's stop, so the error alone proves nothing: the time-reversed swing
    # must also arrive there softly, losing little of the kinetic energy the move had
    data = hexapod4.model.createData()
    peak = max(
        pin.computeKineticEnergy(hexapod4.model, data, q, v)
        for q, v in zip(res.q, res.dq, strict=True)
    )
    stops = [e for e in res_c.events if e["kind"] == "end_stop"]
    assert [e["joint"] for e in stops] == ["joint3", "joint2"]
    assert all(e["energy_lost"] < 0.1 * peak for e in stops), (peak, stops)
    for p in res_c.phases:
        assert abs(p["error"][0]) < math.radians(0.01), p


def test_result_files_round_trip(tmp_path, fixed3):
    res = simulate(
        fixed3.subsystem(free=["joint2"]),
        RampHoldTilt(0.02, 0.3, 0.3),
        1.0,
        theta0=0.5,
        lock_at_rest=True,
        lock_after=0.2,
    )
    p = res.save(tmp_path / "r.npz")
    back = SimulationResult.load(p)
    for k in ("t", "q", "dq", "tau", "brake", "stuck"):
        np.testing.assert_array_equal(getattr(back, k), getattr(res, k))
    assert back.names == res.names and back.events == [dict(e) for e in res.events]
    csv = res.to_csv(tmp_path / "r.csv").read_text().splitlines()
    assert csv[0].startswith("t_s,tilt_rad")
    assert len(csv) == len(res.t) + 1
    with pytest.raises(ps.RangeError, match=r"end in \.npz"):
        res.save(tmp_path / "r.txt")


def test_pendulum_model_simulates(fixed3):
    pend = fixed3.subsystem(free=["joint2"], locked={"joint3": math.radians(30)}).pendulum()
    traj = RampHoldTilt(math.radians(1.0), 0.5, 1.0)
    res = simulate(pend, traj, 2.0, theta0=1.0)
    assert res.theta.shape == (len(res.t), 1)
    # against a plain integration of (3.9)
    sol = solve_ivp(
        lambda t, y: [y[1], pend.acceleration(y[0], y[1], float(traj.phi(t)[0]))],
        (0, 2.0),
        [1.0, 0.0],
        t_eval=res.t,
        rtol=1e-11,
        atol=1e-12,
        max_step=0.01,
    )
    np.testing.assert_allclose(res.theta[:, 0], sol.y[0], atol=1e-7)


def test_bad_input(fixed3):
    with pytest.raises(ps.RangeError, match=r"t_final = -1"):
        simulate(fixed3.subsystem(free=["joint2"]), Hold(0.0), -1.0)
    with pytest.raises(ps.JointNameError, match="not a passive joint"):
        simulate(fixed3, Hold(0.0), 1.0, brake_events=[BrakeEvent("tilt", "engage", at=0.1)])
    with pytest.raises(ps.RangeError, match="exactly one of at="):
        BrakeEvent("joint2", "engage")
    with pytest.raises(ps.RangeError, match="driver returned shape"):
        simulate(fixed3.subsystem(free=["joint2"]), lambda t, m: np.zeros(2), 0.01)
    with pytest.raises(ps.RangeError, match=r"Move.target = .* outside \[0, pi\]"):
        Move("joint2", Hold(0.0), 1.0, target=4.0)
    with pytest.raises(ps.RangeError, match="stiction = 0.01 N m must be >= coulomb"):
        Effects(coulomb=0.02, stiction=0.01)
    with pytest.raises(ps.RangeError, match="lam = 0"):
        Simulator(fixed3, lam=0)


def test_controller_sees_quantized_measurements(fixed3):
    seen = []

    def ctrl(t, meas):
        seen.append(meas.angle("joint2"))
        return 0.0

    simulate(fixed3.subsystem(free=["joint2"]), ctrl, 0.05, theta0=0.5)
    res = 2 * math.pi / 4000  # 1000 pulses/rev in quadrature
    assert all(abs(x / res - round(x / res)) < 1e-9 for x in seen)
