"""A brake stops a moving link at its rated torque after its engagement time, and the run's
energy balances (issue 13, Part 2).

References, computed here without the simulator's bookkeeping:

* a link coasting at v with the tilt level (no gravity torque on a passive joint, 3.9) and no
  friction, braked by a constant torque R after a dead time t_e, travels |v| t_e + H v^2 / (2 R)
  and stops after t_e + H |v| / R (H its inertia about the joint: Pinocchio's CRBA), while the
  brake dissipates 1/2 H v^2;
* with gravity the single-joint equation H theta'' = -g(theta) - R sign(theta') (g from
  Pinocchio) integrated by scipy's solve_ivp to its zero of the velocity;
* the mechanical energy E = T + V (Pinocchio's computeKineticEnergy, computePotentialEnergy),
  plus the hose spring's 1/2 k (theta - rest)^2, and the tilt drive's work sum tau_k
  (phi_k+1 - phi_k) from the record (the digital servo holds tau over each period).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from pin_snake.approximate import ModulatedPendulum
from pin_snake.errors import RangeError
from pin_snake.sim import BrakeEvent, Effects, simulate
from pin_snake.trajectory import RampHoldTilt, TiltTrajectory, smoothstep

from .conftest import Hold

IDEAL = Effects.ideal()
D = math.radians


class Bump(TiltTrajectory):
    """phi(t): a quintic from 0 up to ``a`` over [0, T], back to 0 over [T, 2T], then level."""

    duration = math.inf

    def __init__(self, a, T):
        self.a, self.T = a, T

    def evaluate(self, t):
        T = self.T
        if t <= 0 or t >= 2 * T:
            p = dp = ddp = 0.0
        elif t < T:
            p, dp, ddp = (float(x) for x in smoothstep(t / T))
            dp, ddp = dp / T, ddp / T**2
        else:
            p, dp, ddp = (float(x) for x in smoothstep((t - T) / T))
            p, dp, ddp = 1.0 - p, -dp / T, -ddp / T**2
        return np.array([self.a * p]), np.array([self.a * dp]), np.array([self.a * ddp])


def _rating(arm, joint):
    """The brake's rating from the URDF (the passive joint's effort limit) [N m]."""
    m = arm.model
    return float(m.effortLimit[m.joints[m.getJointId(joint)].idx_v])


def _engage(res):
    return [e for e in res.events if e["kind"] == "brake_engage"]


# --- the stop ----------------------------------------------------------------------------
@pytest.mark.parametrize("t_e", [0.0, 0.02])
def test_brake_stop_travel_is_v_te_plus_h_v2_over_2r(fixed3, t_e):
    """fixed3's 20 N m brake on link 2 (joint3 locked at 0.5 rad), the link coasting at 18.4
    deg/s on the level after a 2 deg bump of the tilt: it travels 0.0190 deg once the brake
    acts, and v t_e = 0.367 deg more during a 20 ms engagement."""
    t_cmd = 1.5
    res = simulate(
        fixed3,
        Bump(D(2.0), 0.5),
        2.0,
        free=["joint2"],
        locked={"joint3": 0.5},
        theta0=D(60.0),
        effects=replace(IDEAL, brake_engage_time=t_e),
        servo="ideal",
        brake_events=[BrakeEvent("joint2", "engage", at=t_cmd)],
    )
    i = res.names.index("joint2")
    k = int(np.searchsorted(res.t, t_cmd - 1e-9))  # the sample at the command
    v = res.dq[k - 1, i]
    np.testing.assert_allclose(
        res.dq[k - 400 : k, i], v, rtol=1e-12
    )  # coasting: level, no friction
    assert abs(math.degrees(v)) == pytest.approx(18.36, abs=0.01)
    q = res.q[k - 1].copy()
    h = pin.crba(fixed3.model, fixed3.model.createData(), q)[i, i]
    r = _rating(fixed3, "joint2")
    assert r == 20.0
    travel = abs(v) * t_e + h * v * v / (2 * r)
    duration = t_e + h * abs(v) / r
    q_cmd = res.q[k - 1, i] + v * (t_cmd - res.t[k - 1])
    assert abs(res.q[-1, i] - q_cmd) == pytest.approx(travel, rel=1e-9)
    assert np.all(res.dq[res.t > t_cmd + duration + 1e-9, i] == 0.0)
    (ev,) = _engage(res)
    assert ev["locked"] and ev["t_applied"] == pytest.approx(t_cmd + t_e, abs=1e-12)
    assert abs(ev["travel"]) == pytest.approx(travel, rel=1e-9)
    assert ev["stop_duration_s"] == pytest.approx(duration, rel=1e-9)
    assert ev["energy_lost"] == pytest.approx(0.5 * h * v * v, rel=1e-9)
    assert math.degrees(h * v * v / (2 * r)) == pytest.approx(0.0190, abs=1e-4)
    stop = res.summary()["brake_stops"][0]
    assert stop["travel_deg"] == pytest.approx(math.degrees(ev["travel"]))
    assert res.summary()["events"][-2]["travel_deg"] == stop["travel_deg"]


def test_brake_stop_against_gravity_matches_solve_ivp(fixed3):
    """Tilt held at 2 deg, link 2 swinging at 18.9 deg/s when the brake is commanded at
    0.7654321 s with a 20 ms engagement: the lock angle and time agree with solve_ivp of the
    single-joint equation (gravity included) started from the recorded state before the
    command."""
    phi = D(2.0)
    t_cmd, t_e = 0.7654321, 0.02
    res = simulate(
        fixed3,
        Hold(phi),
        1.2,
        free=["joint2"],
        locked={"joint3": 0.5, "tilt": phi},
        theta0=1.2,
        effects=replace(IDEAL, brake_engage_time=t_e),
        servo="ideal",
        brake_events=[BrakeEvent("joint2", "engage", at=t_cmd)],
    )
    i = res.names.index("joint2")
    assert np.all(res.phi == phi)
    k = int(np.searchsorted(res.t, t_cmd)) - 1
    model, data = fixed3.model, fixed3.model.createData()
    q = res.q[k].copy()
    r = _rating(fixed3, "joint2")

    def f(t, y):
        q[i] = y[0]
        h = pin.crba(model, data, q)[i, i]
        g = pin.computeGeneralizedGravity(model, data, q)[i]
        brake = -r * math.copysign(1.0, y[1]) if t >= t_cmd + t_e else 0.0
        return [y[1], (brake - g) / h]

    def rest(t, y):
        return y[1] if t > t_cmd + t_e else math.copysign(1.0, y[1])

    rest.terminal = True
    y0 = [res.q[k, i], res.dq[k, i]]
    sol = solve_ivp(f, (res.t[k], 1.2), y0, method="DOP853", rtol=1e-12, atol=1e-14, events=rest)
    t_lock, q_lock = sol.t_events[0][0], sol.y_events[0][0][0]
    (ev,) = _engage(res)
    assert ev["locked"]
    assert ev["t"] + ev["stop_duration_s"] == pytest.approx(t_lock, abs=1e-9)
    assert res.q[-1, i] == pytest.approx(q_lock, abs=1e-10)
    assert np.all(res.dq[res.t > t_lock + 1e-9, i] == 0.0)
    # the travel is mostly the engagement's (v t_e = 0.377 deg; the brake's 0.025 deg)
    assert math.degrees(abs(ev["travel"])) == pytest.approx(0.402, abs=1e-3)


def test_a_release_before_the_brake_acts_calls_the_engagement_off(fixed3):
    """Engaged at 1.5 s and released 10 ms later, inside the 20 ms engagement time: the
    brake never acts and the link coasts on."""
    res = simulate(
        fixed3,
        Bump(D(2.0), 0.5),
        1.7,
        free=["joint2"],
        locked={"joint3": 0.5},
        theta0=D(60.0),
        effects=replace(IDEAL, brake_engage_time=0.02),
        servo="ideal",
        brake_events=[
            BrakeEvent("joint2", "engage", at=1.5),
            BrakeEvent("joint2", "release", at=1.51),
        ],
    )
    i = res.names.index("joint2")
    assert [e["kind"] for e in res.events][-2:] == ["brake_engage", "brake_release"]
    (ev,) = _engage(res)
    assert ev["locked"] is False
    assert not res.brake[:, 0][res.t > 1.4].any()
    assert np.all(res.dq[res.t > 1.4, i] == res.dq[-1, i]) and res.dq[-1, i] != 0.0


def test_the_default_engagement_time_is_a_catalogue_value():
    assert Effects().brake_engage_time == 0.02
    assert Effects.ideal().brake_engage_time == 0.0
    for bad in (-0.01, 2.0, math.nan, True, "20 ms"):
        with pytest.raises(RangeError, match="brake_engage_time"):
            Effects(brake_engage_time=bad)
    # the pendulum runs on the arms' engine (issue 13): its lock applies 20 ms after the
    # command too, and the link moves on meanwhile (it swings back from its turning point at
    # 169 deg under a held 2 deg tilt: travel < 0)
    pend = ModulatedPendulum(A=32.8, alpha=D(86.78))
    for delay in (0.0, 0.02):
        fx = replace(IDEAL, brake_engage_time=delay)
        res = simulate(pend, Hold(D(2.0)), 5.0, theta0=0.3, effects=fx, lock_at_rest=True)
        eng = [e for e in res.events if e["kind"] == "brake_engage"]
        assert len(eng) == 1 and eng[0]["t_applied"] == pytest.approx(eng[0]["t"] + delay)
        assert (eng[0]["travel"] < -1e-5) if delay else (eng[0]["travel"] == 0.0)


# --- the energy balance ------------------------------------------------------------------
FRICTION = replace(
    IDEAL, viscous=0.05, coulomb=0.01, stiction=0.02, hose_stiffness=0.05, brake_engage_time=0.02
)


def _balance_run(arm, servo, substeps=1):
    """fixed3, links 2 and 3 free, a 4 deg tilt ramp, the brake of joint2 engaged at 0.45 s
    (the tilt moving), friction, a hose spring, and link 3 striking its fold stop."""
    return simulate(
        arm,
        RampHoldTilt(D(-4.0), 0.6, 0.5),
        1.5,
        free=["joint2", "joint3"],
        theta0=[0.3, 1.0],
        effects=FRICTION,
        servo=servo,
        substeps=substeps,
        brake_events=[BrakeEvent("joint2", "engage", at=0.45)],
    )


#: the tilt drive's reflected rotor inertia on fixed3 [kg m^2]: 100^2 x 0.14e-4 (sim/drives.py)
ROTOR = 100.0**2 * 0.14e-4


def _mechanical(arm, res, k, fx=FRICTION):
    """T + V + the tilt rotor's kinetic energy + the hose springs' potential (effects ``fx``)
    at sample k [J].  Pinocchio's kinetic energy leaves out the armature, so the rotor's
    1/2 J_r dphi^2 is added here."""
    m, d = arm.model, arm.model.createData()
    q, v = res.q[k], res.dq[k]
    th = res.theta[k]
    hose = 0.5 * fx.hose_stiffness * float(np.sum((th - fx.hose_rest) ** 2))
    rotor = 0.5 * ROTOR * float(v[res.names.index("tilt")] ** 2)
    return pin.computeKineticEnergy(m, d, q, v) + pin.computePotentialEnergy(m, d, q) + hose + rotor


def _check_events(res):
    kinds = [e["kind"] for e in res.events]
    assert "end_stop" in kinds and "brake_engage" in kinds
    (ev,) = _engage(res)
    assert ev["locked"] and ev["energy_lost"] > 1e-4


def test_energy_balances_with_the_digital_servo(fixed3):
    """E(0) + sum tau_k (phi_k+1 - phi_k) = E(end) + dissipated.  The servo torque is held
    over each period, so the drive's work is exact from the record; what is left is RK4's
    error and Simpson's rule on the friction, both O(h^4): 5e-12 J measured against the
    dissipated 0.067 J, asserted at 1e-10 J."""
    res = _balance_run(fixed3, "digital")
    _check_events(res)
    tau, phi = res.tau_tilt[:, 0], res.phi[:, 0]
    work = float(np.sum(tau[:-1] * np.diff(phi)))
    assert res.energy["tilt_work_J"] == pytest.approx(work, abs=1e-13)
    e0, e1 = _mechanical(fixed3, res, 0), _mechanical(fixed3, res, -1)
    d = res.energy["dissipated_J"]
    assert d > 3e-3
    assert e0 + work - e1 - d == pytest.approx(0.0, abs=1e-10)
    # the hose spring's work is minus the change of its potential
    th0, th1 = res.theta[0], res.theta[-1]
    dv = 0.5 * FRICTION.hose_stiffness * float(np.sum(th1**2 - th0**2))
    assert res.energy["hose_spring_work_J"] == pytest.approx(-dv, abs=1e-13)
    assert res.energy["tilt_impulse_work_J"] == 0.0
    # the stops' losses and the brake's work are part of it
    assert res.kinetic_energy_lost() < d


def test_energy_balances_with_the_ideal_servo(fixed3):
    """The ideal servo holds the tilt's motion, so its torque is the plant's RNEA along the
    motion and it does impulsive work when link 3 strikes its stop (a tilt torque spike that a
    1 ms record cannot integrate).  The run's tilt work (Simpson on the RNEA torque, plus the
    impulse's) balances Pinocchio's energies and the dissipation to RK4's O(h^4) error: 1.7e-8
    J with one RK4 step per 1 ms period, 7e-11 J with four (asserted at 1e-9 J)."""
    res = _balance_run(fixed3, "ideal", substeps=4)
    _check_events(res)
    en = res.energy
    e0, e1 = _mechanical(fixed3, res, 0), _mechanical(fixed3, res, -1)
    assert en["tilt_impulse_work_J"] != 0.0
    assert e0 + en["tilt_work_J"] - e1 - en["dissipated_J"] == pytest.approx(0.0, abs=1e-9)


def test_ideal_servo_tilt_work_agrees_with_the_record_where_the_torque_is_smooth(fixed3):
    """No brake, no stop: the run's tilt work equals the trapezoidal rule on the recorded
    tau_tilt dphi/dt to within the rule's error bound T dt^2 / 12 max|P''| (P'' from the
    record's second differences, doubled for the estimate)."""
    res = simulate(
        fixed3,
        RampHoldTilt(D(-4.0), 0.6, 0.5),
        1.0,
        free=["joint2"],
        locked={"joint3": 0.5},
        theta0=1.2,
        effects=IDEAL,
        servo="ideal",
    )
    assert not [e for e in res.events if e["kind"] in ("end_stop", "brake_engage")]
    p = res.tau_tilt[:, 0] * res.dq[:, 0]
    dt = res.t[1] - res.t[0]
    trap = float(np.trapezoid(p, res.t))
    bound = 2.0 * res.t[-1] * dt**2 / 12 * float(np.abs(np.diff(p, 2)).max() / dt**2)
    assert abs(res.energy["tilt_work_J"] - trap) < bound
    assert bound < 1e-3 * abs(trap)


def test_a_lock_at_rest_that_turns_back_during_the_engagement_is_braked_against_its_motion(
    fixed3,
):
    """The lock of 4.1.4 with a 20 ms engagement: link 2 turns back at its turning point (146.6
    deg, gravity beyond the stiction there), falls back 0.008 deg in 20 ms, and the brake
    stops it at once, against its motion.  (The turn is at the conditional event itself, so
    it must set the link's friction direction: a stale one had the 20 N m brake drive the
    link 96 deg into its stop and gain 33 J.)"""
    fx = replace(IDEAL, coulomb=0.001, stiction=0.002, brake_engage_time=0.02)
    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": 0.5})
    res = simulate(
        sub,
        RampHoldTilt(D(1.5), 0.5, 6.0),
        5.0,
        theta0=D(40),
        effects=fx,
        servo="digital",
        lock_at_rest=True,
        lock_after=0.6,
    )
    (ev,) = _engage(res)
    assert ev["cause"] == "zero_velocity" and ev["locked"]
    i = res.names.index("joint2")
    model, data = fixed3.model, fixed3.model.createData()
    q = res.q[-1].copy()
    q[i] = ev["angle"]
    h = pin.crba(model, data, q)[i, i]
    g = pin.computeGeneralizedGravity(model, data, q)[i]
    assert abs(g) > fx.stiction  # it cannot stick where it turns
    a = -(g - math.copysign(fx.coulomb, g)) / h  # falling back against the Coulomb friction
    fall = 0.5 * a * fx.brake_engage_time**2
    assert math.copysign(1.0, ev["travel"]) == math.copysign(1.0, fall)
    assert ev["travel"] == pytest.approx(fall, rel=0.01)  # the tilt moves a little: 0.2 %
    # the brake dissipates the link's kinetic energy; over its 0.1 ms stop the servo torque is
    # held, so the tilt gives way: the inertia is that of the tilt (with its drive's rotor)
    # and link 2 together
    sel = [0, i]
    h2 = pin.crba(model, data, q)[np.ix_(sel, sel)].copy()
    h2[0, 0] += ROTOR
    m_eff = 1.0 / np.linalg.inv(h2)[1, 1]
    v = a * fx.brake_engage_time
    assert ev["energy_lost"] == pytest.approx(0.5 * m_eff * v * v, rel=0.02)
    assert ev["stop_duration_s"] == pytest.approx(fx.brake_engage_time, abs=1e-3)
    assert res.q[-1, i] == pytest.approx(ev["angle"] + ev["travel"], abs=1e-12)
    e0, e1 = _mechanical(fixed3, res, 0, fx), _mechanical(fixed3, res, -1, fx)
    work = float(np.sum(res.tau_tilt[:-1, 0] * np.diff(res.phi[:, 0])))
    assert e0 + work - e1 - res.energy["dissipated_J"] == pytest.approx(0.0, abs=1e-10)


def test_a_brake_engaged_at_t0_is_the_initial_state(fixed3):
    """Engaged at t = 0 (before the run: the CLI's --release-after holds a released link so),
    the brake is on from the start despite the 20 ms engagement time: the link stays until
    the release at 0.5 s, though the tilt ramps from t = 0."""
    res = simulate(
        fixed3,
        RampHoldTilt(D(2.0), 0.3, 1.0),
        0.8,
        free=["joint2"],
        locked={"joint3": 0.5},
        theta0=D(60.0),
        effects=replace(IDEAL, brake_engage_time=0.02),
        brake_events=[
            BrakeEvent("joint2", "engage", at=0.0),
            BrakeEvent("joint2", "release", at=0.5),
        ],
    )
    i = res.names.index("joint2")
    (ev,) = _engage(res)
    assert ev["t_applied"] == 0.0 and ev["locked"] and ev["travel"] == 0.0
    held = res.t < 0.5
    assert np.all(res.brake[held, 0]) and np.all(res.q[held, i] == D(60.0))
    assert abs(res.q[-1, i] - D(60.0)) > 1e-3
