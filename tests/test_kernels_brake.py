"""Kernel checks of the simulator's brakes, stops and stick/slip logic: ``_Run.impulsive_stop``,
``_Run.brake_action`` and the decisions of ``_Run.find_event`` / ``_Run.apply_event``.

Physics used as the reference:

* a plastic stop of joint j is an impulse along e_j: H (v+ - v-) = p e_j, v+_j = 0, and the
  kinetic energy lost is T(v-) - T(v+) (Pinocchio's kinetic energy);
* with the tilt held and only Coulomb friction F_c on a swinging link, the mechanical energy
  lost between two turning points is F_c |theta_b - theta_a| (the work of a constant friction
  torque); at a turning point the link sticks if its gravity torque is within the stiction,
  and turns back otherwise;
* a stuck link breaks away when its holding torque reaches the stiction (located in time),
  and slides against it; an end stop holds it on one side only.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from pin_snake.sim import BrakeEvent, Effects, Simulator, simulate
from pin_snake.sim.engine import _Run
from pin_snake.trajectory import RampHoldTilt, TiltTrajectory, smoothstep

IDEAL = Effects.ideal()
D = math.radians


class Tilt(TiltTrajectory):
    """phi(t): phi_a until t_a, a quintic to phi_b over [t_a, t_b], then phi_b."""

    duration = math.inf

    def __init__(self, phi_a, phi_b=None, t_a=math.inf, t_b=math.inf):
        self.a, self.b = phi_a, phi_a if phi_b is None else phi_b
        self.ta, self.tb = t_a, t_b

    def evaluate(self, t):
        if t <= self.ta:
            p, dp, ddp = 0.0, 0.0, 0.0
        else:
            T = self.tb - self.ta
            p, dp, ddp = (float(x) for x in smoothstep((t - self.ta) / T))
            dp, ddp = dp / T, ddp / T**2
        d = self.b - self.a
        return np.array([self.a + p * d]), np.array([dp * d]), np.array([ddp * d])


# --- the plastic stop ------------------------------------------------------------------
def _moving_run(arm, servo):
    sim = Simulator(arm, IDEAL, servo=servo)
    q = np.zeros(len(sim.names))
    q[sim.names.index("joint2")], q[sim.names.index("joint3")] = 1.1, 0.6
    q[0] = 0.03
    run = _Run(sim, q, [], 1.0, ("joint2", "joint3"), [], 1)
    run.stuck[:] = False
    run.v[:] = 0.0
    run.v[0] = 0.04
    run.v[sim.names.index("joint2")] = 0.7
    run.v[sim.names.index("joint3")] = -0.45
    run.direction[:] = np.sign(run.v[sim.passive_idx])
    run.phase = run.new_phase()
    return sim, run


def _kinetic(m, d, q, v):
    """Kinetic energy [J] of the bodies and of the tilt drive's rotor (armature)."""
    return pin.computeKineticEnergy(m, d, q, v) + 0.5 * float(m.armature @ (v * v))


@pytest.mark.parametrize("servo", ["digital", "ideal"])
@pytest.mark.parametrize("joint", ["joint2", "joint3"])
def test_plastic_stop_is_an_impulse_along_the_stopped_joint(fixed3, servo, joint):
    sim, run = _moving_run(fixed3, servo)
    ph = run.phase
    idx = ph.idx
    q, v0 = run.q[idx].copy(), run.v[idx].copy()
    k = sim.passive.index(joint)
    j = ph.moving.index(joint)
    lost = run.impulsive_stop(k)
    v1 = run.v[idx].copy()
    assert v1[j] == 0.0
    assert run.stuck[k] and run.direction[k] == 0.0
    m, d = ph.plant, ph.plant.createData()
    h = pin.crba(m, d, q)
    h = np.triu(h) + np.triu(h, 1).T
    nt = ph.nt
    if servo == "ideal":  # the tilt's motion is held: the impulse acts on the free joints
        assert np.all(v1[:nt] == v0[:nt])
        dp = h[nt:, nt:] @ (v1 - v0)[nt:]
        others = [i for i in range(nt, len(idx)) if i != j]
        np.testing.assert_allclose(dp[[i - nt for i in others]], 0.0, atol=1e-12)
        t0 = 0.5 * v0[nt:] @ h[nt:, nt:] @ v0[nt:]
        t1 = 0.5 * v1[nt:] @ h[nt:, nt:] @ v1[nt:]
    else:
        dp = h @ (v1 - v0)
        others = [i for i in range(len(idx)) if i != j]
        np.testing.assert_allclose(dp[others], 0.0, atol=1e-12)
        t0 = _kinetic(m, d, q, v0)
        t1 = _kinetic(m, d, q, v1)
    assert lost == pytest.approx(t0 - t1, rel=1e-10)
    assert lost > 0


def test_brake_action_engages_once_releases_and_is_refused_after_a_fault(fixed3):
    sim, run = _moving_run(fixed3, "digital")
    k = sim.passive.index("joint2")
    m, d = sim.plant_model, sim.plant_model.createData()  # locked joints have v = 0
    t0 = _kinetic(m, d, run.q, run.v)
    v0 = run.v.copy()
    run.brake_action("joint2", "engage", 0.25, "scheduled")
    ev = run.events[-1]
    assert ev["kind"] == "brake_engage" and ev["t"] == 0.25 and ev["cause"] == "scheduled"
    # applied at once (no delay in IDEAL) on a moving link: it slides against the rating
    assert run.brake[k] and not run.stuck[k] and np.all(run.v == v0)
    assert ev["t_applied"] == 0.25 and ev["travel"] is None and ev["locked"] is None
    assert "joint2" in run.phase.moving and run.direction[k] == 1.0
    i = run.phase.moving.index("joint2") - run.phase.nt
    assert run.phase.bias[i] == -sim.rating[k]  # the kinetic level is the rating
    # a stop at a located zero of the velocity (the lock of 4.1.4) is a plastic impulse
    run.brake_action("joint2", "release", 0.26, "scheduled")
    run.brake_action("joint2", "engage", 0.27, "zero_velocity")
    ev = run.events[-1]
    assert run.brake[k] and run.stuck[k] and run.v[sim.names.index("joint2")] == 0.0
    t1 = _kinetic(m, d, run.q, run.v)
    assert ev["energy_lost"] == pytest.approx(t0 - t1, rel=1e-9) and ev["energy_lost"] > 0
    assert ev["locked"] and ev["travel"] == 0.0 and ev["stop_duration_s"] == 0.0
    assert "joint2" not in run.phase.moving  # the new phase locks it
    assert run.at_stop[k] == 0.0  # not on a stop: the brake holds both ways
    assert run.capacity(k) == (-sim.rating[k], sim.rating[k])
    n = len(run.events)
    run.brake_action("joint2", "engage", 0.3, "scheduled")  # already engaged: nothing
    assert len(run.events) == n
    run.brake_action("joint2", "release", 0.4, "scheduled")
    assert not run.brake[k] and run.events[-1]["kind"] == "brake_release"
    assert "joint2" in run.phase.released
    assert "joint2" not in run.phase.commanded  # stuck: the servo's model locks it too
    # engaging a stuck joint loses nothing
    run.brake_action("joint2", "engage", 0.5, "scheduled")
    assert run.events[-1]["energy_lost"] == 0.0
    # after a fault a release is refused
    run.fault = (0.6, run.q[:1].copy())
    run.brake_action("joint2", "release", 0.7, "scheduled")
    assert run.brake[k] and run.events[-1]["kind"] == "brake_engage"


def test_brake_engaged_on_a_stop_keeps_the_stop_one_sided(fixed3):
    sim, run = _moving_run(fixed3, "digital")
    k = sim.passive.index("joint3")
    run.at_stop[k] = 1.0
    run.brake_action("joint3", "engage", 0.1, "scheduled")
    assert run.at_stop[k] == 1.0
    assert run.capacity(k) == (-math.inf, sim.rating[k])


# --- stick, reverse, breakaway, end stop -------------------------------------------------
FRICTION = replace(IDEAL, coulomb=0.06, stiction=0.12)


@pytest.fixture(scope="module")
def swing(fixed3):
    phi = D(10.0)
    res = simulate(
        fixed3,
        Tilt(phi),
        5.6,
        free=["joint2"],
        locked={"joint3": 0.5, "tilt": phi},
        theta0=0.9,
        effects=FRICTION,
        servo="ideal",
        dt=1e-2,
    )
    return res


def _at(res, arm, th):
    q = res.q[0].copy()
    q[res.names.index("joint2")] = th
    d = arm.model.createData()
    i = res.names.index("joint2")
    return pin.computePotentialEnergy(arm.model, d, q), pin.computeGeneralizedGravity(
        arm.model, d, q
    )[i]


def test_coulomb_swing_loses_friction_times_path_and_sticks_inside_the_stiction(fixed3, swing):
    res = swing
    kinds = [e["kind"] for e in res.events]
    assert kinds[0] == "slip" and kinds[-1] == "stick"
    assert kinds.count("reverse") >= 2
    first = res.events[0]
    # breakaway at once: gravity (0.49 N m) beyond the stiction; it slides against the
    # holding torque
    assert first["t"] == 0.0
    assert abs(first["holding_torque_Nm"]) > FRICTION.stiction
    assert first["limit_Nm"] == FRICTION.stiction
    i = res.names.index("joint2")
    k = int(np.argmax(np.abs(res.dq[:, i]) > 0))
    assert np.sign(res.dq[k, i]) == -np.sign(first["holding_torque_Nm"])
    turns = res.events
    for a, b in zip(turns, turns[1:], strict=False):
        va, ga = _at(res, fixed3, a["angle"])
        vb, gb = _at(res, fixed3, b["angle"])
        # energy lost between two turning points: the Coulomb work F_c |dtheta|
        assert va - vb == pytest.approx(FRICTION.coulomb * abs(b["angle"] - a["angle"]), rel=1e-6)
        if b["kind"] == "reverse":
            assert abs(gb) > FRICTION.stiction
        else:
            assert b["kind"] == "stick" and abs(gb) <= FRICTION.stiction
        # a turning point is located inside a step, not on the control grid
        assert abs(b["t"] / 1e-2 - round(b["t"] / 1e-2)) > 1e-6
    # after sticking it stays
    after = res.t > turns[-1]["t"]
    assert np.all(res.dq[after, i] == 0.0)
    assert np.all(res.q[after, i] == turns[-1]["angle"])
    assert res.stuck[-1, 0]


def test_breakaway_is_located_where_the_holding_torque_reaches_the_stiction(fixed3):
    fx = replace(IDEAL, coulomb=0.04, stiction=0.05)
    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": 0.5})
    res = simulate(
        sub, RampHoldTilt(D(2.0), 1.0, 1.0), 1.2, theta0=D(10), effects=fx, servo="ideal", dt=1e-2
    )
    slips = [e for e in res.events if e["kind"] == "slip"]
    assert len(slips) == 1
    ev = slips[0]
    assert 0.05 < ev["t"] < 1.0
    # located by brentq on the step's Hermite interpolant (dt = 10 ms): to 1e-4 N m
    assert abs(ev["holding_torque_Nm"]) == pytest.approx(0.05, abs=1e-4)
    assert ev["limit_Nm"] == 0.05
    i = res.names.index("joint2")
    before = res.t < ev["t"]
    assert np.all(res.q[before, i] == D(10))
    assert abs(res.q[-1, i] - D(10)) > 1e-5
    # it slides the way gravity pulls it: against the holding torque
    assert np.sign(res.q[-1, i] - D(10)) == -np.sign(ev["holding_torque_Nm"])
    # no breakaway at all below the stiction
    res2 = simulate(
        sub,
        RampHoldTilt(D(2.0), 1.0, 1.0),
        1.2,
        theta0=D(10),
        effects=replace(fx, stiction=0.2, coulomb=0.1),
        servo="ideal",
        dt=1e-2,
    )
    assert not [e for e in res2.events if e["kind"] == "slip"]
    assert np.all(res2.q[:, i] == D(10))


def test_end_stop_holds_one_way_and_lets_go_the_other(fixed3):
    """Tilted to -3 deg the link falls onto its 0 stop and stays there (the stop pushes back
    without limit: no slip, no chatter); tilted to +3 deg it leaves the stop."""
    fx = replace(IDEAL, coulomb=0.001, stiction=0.002)
    res = simulate(
        fixed3,
        Tilt(D(-3.0), D(3.0), 2.0, 2.5),
        4.0,
        free=["joint2"],
        locked={"joint3": 0.0, "tilt": D(-3.0)},
        theta0=0.4,
        effects=fx,
        servo="ideal",
        dt=1e-2,
    )
    i = res.names.index("joint2")
    stops = [e for e in res.events if e["kind"] == "end_stop"]
    assert len(stops) == 1 and stops[0]["angle"] == 0.0 and stops[0]["energy_lost"] > 0
    t_stop = stops[0]["t"]
    assert t_stop < 2.0
    slips = [e for e in res.events if e["kind"] == "slip" and e["t"] > t_stop]
    assert len(slips) == 1
    assert slips[0]["t"] > 2.0  # only once the tilt has turned
    on = (res.t > t_stop) & (res.t < slips[0]["t"])
    assert np.all(res.q[on, i] == 0.0) and np.all(res.dq[on, i] == 0.0)
    assert res.q[-1, i] > 0.01
    assert res.joint("joint2").min() >= 0.0


def test_conditional_brake_locks_only_inside_its_window(fixed3):
    """A zero-velocity lock armed in [after, until]: the swing's turning points are at 1.353 s
    and 2.690 s.  Armed from 2 s it lets the first pass and locks at the second; armed until
    1.2 s it never fires."""
    phi = D(10.0)
    kw = dict(
        free=["joint2"],
        locked={"joint3": 0.5, "tilt": phi},
        theta0=0.9,
        effects=FRICTION,
        servo="ideal",
        dt=1e-2,
    )
    be = BrakeEvent("joint2", "engage", when="zero_velocity", after=2.0, until=3.0)
    res = simulate(fixed3, Tilt(phi), 2.8, brake_events=[be], **kw)
    eng = [e for e in res.events if e["kind"] == "brake_engage"]
    assert len(eng) == 1
    assert eng[0]["t"] == pytest.approx(2.68958, abs=1e-4)
    assert eng[0]["cause"] == "zero_velocity"
    assert [e["kind"] for e in res.events].count("reverse") == 1
    i = res.names.index("joint2")
    assert np.all(res.dq[res.t > eng[0]["t"], i] == 0.0)
    early = BrakeEvent("joint2", "engage", when="zero_velocity", after=0.0, until=1.2)
    res = simulate(fixed3, Tilt(phi), 1.5, brake_events=[early], **kw)
    assert not [e for e in res.events if e["kind"] == "brake_engage"]
    assert [e["kind"] for e in res.events] == ["slip", "reverse"]


def test_the_upper_end_stop_at_pi_holds_one_way_too(fixed3):
    """The open stop at 180 deg, the mirror of the fold's (a gap the mutation run found): tilted
    to -3 deg from 170 deg the link swings onto pi and stays there; at +3 deg it leaves."""
    fx = replace(IDEAL, coulomb=0.001, stiction=0.002)
    res = simulate(
        fixed3,
        Tilt(D(-3.0), D(3.0), 2.0, 2.5),
        4.0,
        free=["joint2"],
        locked={"joint3": 0.0, "tilt": D(-3.0)},
        theta0=D(170.0),
        effects=fx,
        servo="ideal",
        dt=1e-2,
    )
    i = res.names.index("joint2")
    stops = [e for e in res.events if e["kind"] == "end_stop"]
    assert len(stops) == 1 and stops[0]["angle"] == pytest.approx(math.pi)
    assert stops[0]["energy_lost"] > 0 and stops[0]["t"] < 2.0
    slips = [e for e in res.events if e["kind"] == "slip" and e["t"] > stops[0]["t"]]
    assert len(slips) == 1 and slips[0]["t"] > 2.0
    on = (res.t > stops[0]["t"]) & (res.t < slips[0]["t"])
    assert np.all(res.q[on, i] == fixed3.limits("joint2")[1]) and np.all(res.dq[on, i] == 0.0)
    top = fixed3.limits("joint2")[1]  # the URDF's 3.14159265359
    assert res.joint("joint2").max() <= top and res.q[-1, i] < top - 0.01


def test_a_conditional_brake_on_one_of_two_moving_links_locks_only_that_one(fixed3):
    """Links 2 and 3 swing together (4 deg tilt, from 114.6 and 45.8 deg); a zero-velocity lock
    on joint2 alone engages at joint2's turning point (1.31 s) and leaves joint3 swinging on
    towards its stop (a gap the mutation run found: the event loop over several moving
    joints)."""
    phi = D(4.0)
    be = BrakeEvent("joint2", "engage", when="zero_velocity", after=0.2)
    res = simulate(
        fixed3,
        Tilt(phi),
        2.0,
        free=["joint2", "joint3"],
        locked={"tilt": phi},
        theta0=[2.0, 0.8],
        effects=IDEAL,
        servo="ideal",
        brake_events=[be],
        dt=1e-2,
    )
    eng = [e for e in res.events if e["kind"] == "brake_engage"]
    assert len(eng) == 1 and eng[0]["joint"] == "joint2" and eng[0]["cause"] == "zero_velocity"
    assert eng[0]["t"] == pytest.approx(1.31, abs=0.01)
    i2, i3 = res.names.index("joint2"), res.names.index("joint3")
    after = res.t > eng[0]["t"] + 1e-9
    assert np.all(res.dq[after, i2] == 0.0)
    soon = after & (res.t < eng[0]["t"] + 0.1)
    assert np.min(np.abs(res.dq[soon, i3])) > 0.05  # joint3 still swings
