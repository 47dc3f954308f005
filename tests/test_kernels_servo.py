"""Kernel checks of the simulator's servo and friction data: ``_Run.servo`` (the computed
torque (3.7) with the feedback of (D.1)), ``_Run.hold_torques``, ``_Run.capacity`` and
``_Phase.set_friction``.

Each torque is checked by what it does on an independently built model: the servo's torque,
applied with Pinocchio's ABA to the arm with its engaged brakes locked and its released joints
free, must give the tilt exactly the acceleration (D.1) asks for; a holding torque must be the
one that keeps a locked joint at rest (crba / nonLinearEffects, not RNEA); a slipping joint
must feel -F_c sign(v) - b v - k (q - q_rest).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from pin_snake.sim import Effects, Measurement, Simulator
from pin_snake.sim.engine import _Run

IDEAL = Effects.ideal()
LAM = 100.0


def _run(arm, released=(), effects=IDEAL, servo="digital", q0=None):
    sim = Simulator(arm, effects, lam=LAM, servo=servo)
    q = np.zeros(len(sim.names)) if q0 is None else np.asarray(q0, float)
    if q0 is None:
        q[sim.names.index("joint2")] = 1.1
        if "joint3" in sim.names:
            q[sim.names.index("joint3")] = 0.5
        q[: sim.n_tilt] = 0.02
    run = _Run(sim, q, [], 1.0, released, [], 1)
    # the released joints are moving: the servo models the plant's contact state (a stuck
    # joint is locked in its model, tests/test_servo_contact.py)
    for n in released:
        run.stuck[sim.passive.index(n)] = False
    run.phase = run.new_phase()
    return sim, run


def _tilt_acc(sim, released, q, v, tau_t):
    """Tilt acceleration of the nominal arm with its tilt drive's inertia under tau_t:
    released joints free (no torque), every other passive joint and the azimuth locked.  The
    drive's inertia is set here on a copy of the URDF's model (tests/test_drives.py checks
    its value)."""
    full = pin.Model(sim.arm.model)
    for n, j in zip(sim.tilt, sim.drive.armature, strict=True):
        full.armature[full.joints[full.getJointId(n)].idx_v] = j
    keep = (*sim.tilt, *released)
    lock = [full.getJointId(n) for n in sim.names if n not in keep]
    red = pin.buildReducedModel(full, lock, q)
    idx = [sim.names.index(n) for n in keep]
    tau = np.zeros(len(keep))
    tau[: sim.n_tilt] = tau_t
    return pin.aba(red, red.createData(), q[idx], v[idx], tau)[: sim.n_tilt]


def _servo(sim, run, q, v, cmd):
    run.q[:] = q
    run.v[:] = v
    run.tau_i[:] = 0.0  # no integral yet: the torque is (3.7) with (D.1) alone
    meas = Measurement(0.0, q.copy(), v.copy(), sim.names, sim.tilt, run.phase.released)
    return np.array(run.servo(meas, cmd, 0.0), float).copy()


CASES = [
    ("fixed3", ()),
    ("fixed3", ("joint2",)),
    ("fixed3", ("joint2", "joint3")),
    ("hexapod4", ()),
    ("hexapod4", ("joint3",)),
    ("hexapod4", ("joint2", "joint3")),
]


@pytest.mark.parametrize("name,released", CASES)
def test_servo_torque_realises_the_d1_acceleration(request, name, released):
    arm = request.getfixturevalue(name)
    sim, run = _run(arm, released)
    nt = sim.n_tilt
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = run.q.copy()
        v = np.zeros(len(sim.names))
        v[:nt] = rng.uniform(-0.05, 0.05, nt)
        for n in released:
            v[sim.names.index(n)] = rng.uniform(-0.5, 0.5)
        phi_d = q[:nt] + rng.uniform(-1e-3, 1e-3, nt)
        dphi_d = rng.uniform(-0.05, 0.05, nt)
        ddphi_d = rng.uniform(-0.5, 0.5, nt)
        tau = _servo(sim, run, q, v, (phi_d, dphi_d, ddphi_d))
        want = ddphi_d - 2 * LAM * (v[:nt] - dphi_d) - LAM**2 * (q[:nt] - phi_d)
        got = _tilt_acc(sim, released, q, v, tau)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        assert not run.sat


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_servo_saturates_at_the_drive_rating_and_reports_it(request, name):
    arm = request.getfixturevalue(name)
    sim, run = _run(arm, ("joint2",))
    nt = sim.n_tilt
    q, v = run.q.copy(), np.zeros(len(sim.names))
    z = np.zeros(nt)
    far = q[:nt] + 0.2  # lam^2 * 0.2 rad = 2000 rad/s^2: far beyond 64 N m
    tau = _servo(sim, run, q, v, (far, z, z))
    np.testing.assert_allclose(np.abs(tau), sim.effort)
    assert np.all(np.sign(tau) > 0)
    assert run.sat and run.events[-1]["kind"] == "saturation_start"
    tau = _servo(sim, run, q, v, (-far + 2 * q[:nt], z, z))
    np.testing.assert_allclose(tau, -sim.effort)
    assert len(run.events) == 1  # still saturated: no second start
    # a command within the rating ends it
    tau = _servo(sim, run, q, v, (q[:nt].copy(), z, z))
    assert np.all(np.abs(tau) < sim.effort)
    assert not run.sat and run.events[-1]["kind"] == "saturation_end"
    np.testing.assert_allclose(_tilt_acc(sim, ("joint2",), q, v, tau), 0.0, atol=1e-9)


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_servo_does_not_accelerate_beyond_the_speed_limit(request, name):
    """At |phi_dot| >= v_max the servo drops an acceleration that would speed the tilt up (the
    torque then only holds the tilt's rate), and keeps one that slows it down."""
    arm = request.getfixturevalue(name)
    sim, run = _run(arm, ("joint2",))
    nt = sim.n_tilt
    q = run.q.copy()
    for sign in (1.0, -1.0):
        v = np.zeros(len(sim.names))
        v[:nt] = sign * (sim.vmax + 0.01)
        # dphi_d = v: the command asks for a further acceleration in the direction of motion
        # (a small one: a * v < 1, so that only the sign of a * v decides)
        dd = sign * np.full(nt, 0.2)
        run.sat = False
        tau = _servo(sim, run, q, v, (q[:nt].copy(), v[:nt].copy(), dd))
        np.testing.assert_allclose(_tilt_acc(sim, ("joint2",), q, v, tau), 0.0, atol=1e-9)
        assert run.sat and run.events[-1]["kind"] == "saturation_start"
        assert run.events[-1]["speed_rad_s"] == pytest.approx(float(sim.vmax[0]) + 0.01)
        run.sat = False
        tau = _servo(sim, run, q, v, (q[:nt].copy(), v[:nt].copy(), -dd))
        np.testing.assert_allclose(_tilt_acc(sim, ("joint2",), q, v, tau), -dd, atol=1e-9)
        assert not run.sat
    # below the limit: the acceleration is kept
    v = np.zeros(len(sim.names))
    v[:nt] = sim.vmax - 0.01
    tau = _servo(sim, run, q, v, (q[:nt].copy(), v[:nt].copy(), np.full(nt, 5.0)))
    np.testing.assert_allclose(_tilt_acc(sim, ("joint2",), q, v, tau), 5.0, atol=1e-9)


def test_saturation_event_records_the_peak_torque(fixed3):
    sim, run = _run(fixed3, ())
    q, v = run.q.copy(), np.zeros(len(sim.names))
    z = np.zeros(1)
    _servo(sim, run, q, v, (q[:1] + 0.2, z, z))
    ev = run.events[-1]
    # the unclipped computed torque: H_tt a + G_t with a = lam^2 * 0.2 (at rest)
    m = pin.buildReducedModel(fixed3.model, [fixed3.model.getJointId(n) for n in sim.names[1:]], q)
    d = m.createData()
    h = pin.crba(m, d, q[:1])[0, 0] + 100.0**2 * 0.14e-4  # and the drive's N^2 J_rotor
    g = pin.computeGeneralizedGravity(m, d, q[:1])[0]
    assert ev["torque_Nm"] == pytest.approx(h * LAM**2 * 0.2 + g, rel=1e-9)


# --- holding torques, capacity, friction ------------------------------------------------
FX = replace(IDEAL, hose_stiffness=0.03, hose_rest=0.4, coulomb=0.01, stiction=0.02)


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_holding_torque_keeps_a_locked_joint_at_rest(request, name):
    """tau_hold = H_i. a + n_i(q, v) + k_h (q_i - q_rest): what the brake must add to the hose
    so that the locked joint's acceleration is zero while the tilt moves."""
    arm = request.getfixturevalue(name)
    sim, run = _run(arm, (), effects=FX)
    ph = run.phase
    nt = sim.n_tilt
    rng = np.random.default_rng(7)
    qm = run.q[ph.idx] + rng.uniform(-0.01, 0.01, nt)
    vm = rng.uniform(-0.2, 0.2, nt)
    am = rng.uniform(-3.0, 3.0, nt)
    ht = run.hold_torques(ph, qm, vm, am)
    q = run.q.copy()
    q[:nt] = qm
    v = np.zeros(len(q))
    v[:nt] = vm
    a = np.zeros(len(q))
    a[:nt] = am
    model = sim.plant_model
    d = model.createData()
    h = pin.crba(model, d, q)
    h = np.triu(h) + np.triu(h, 1).T
    n = pin.nonLinearEffects(model, d, q, v)
    p = sim.passive_idx
    want = (h @ a + n)[p] + FX.hose_stiffness * (q[p] - FX.hose_rest)
    np.testing.assert_allclose(ht, want, rtol=1e-9, atol=1e-12)
    # at rest it is the gravity torque plus the hose's
    ht0 = run.hold_torques(ph, run.q[ph.idx], np.zeros(nt), np.zeros(nt))
    g = pin.computeGeneralizedGravity(model, d, run.q)[p]
    np.testing.assert_allclose(ht0, g + FX.hose_stiffness * (run.q[p] - FX.hose_rest), atol=1e-12)


def test_capacity_is_the_brake_or_the_stiction_and_one_sided_at_a_stop(fixed3):
    sim, run = _run(fixed3, ("joint2",), effects=FX)
    k2, k3 = sim.passive.index("joint2"), sim.passive.index("joint3")
    assert run.capacity(k2) == (-FX.stiction, FX.stiction)  # released: stiction
    assert run.capacity(k3) == (-sim.rating[k3], sim.rating[k3])  # braked: its rating
    run.at_stop[k2] = -1.0  # on the lower stop: the stop pushes up without limit
    assert run.capacity(k2) == (-FX.stiction, math.inf)
    run.at_stop[k2] = 1.0
    assert run.capacity(k2) == (-math.inf, FX.stiction)
    sim0, run0 = _run(fixed3, ("joint2",), effects=IDEAL)
    lo, hi = run0.capacity(k2)
    assert lo == -1e-9 and hi == 1e-9  # the round-off floor without stiction


@pytest.mark.parametrize("brake", [False, True])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_slipping_joint_feels_coulomb_viscous_and_hose(fixed3, brake, direction):
    fx = replace(FX, viscous=0.2, hose_damping=0.05)
    released = () if brake else ("joint2",)
    sim, run = _run(fixed3, released, effects=fx)
    k = sim.passive.index("joint2")
    run.stuck[k] = False
    run.direction[k] = direction
    run.phase = run.new_phase()
    ph = run.phase
    kin = sim.rating[k] if brake else fx.coulomb
    qm = run.q[ph.idx].copy()
    vm = np.array([0.01, 0.3 * direction])
    tau_p = (
        -kin * direction
        - (fx.viscous + fx.hose_damping) * vm[1]
        - fx.hose_stiffness * (qm[1] - fx.hose_rest)
    )
    want = pin.aba(ph.plant, ph.plant.createData(), qm, vm, np.array([0.0, tau_p]))
    ph.tau[:] = 0.0
    got = ph.rhs(qm, vm, 0, 0.0)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_two_slipping_joints_feel_their_own_friction(fixed3):
    fx = replace(FX, viscous=0.1)
    sim, run = _run(fixed3, ("joint2", "joint3"), effects=fx)
    dirs = {"joint2": 1.0, "joint3": -1.0}
    for n, s in dirs.items():
        k = sim.passive.index(n)
        run.stuck[k] = False
        run.direction[k] = s
    run.phase = run.new_phase()
    ph = run.phase
    qm = run.q[ph.idx].copy()
    vm = np.array([0.0, 0.2, -0.1])
    tau = np.zeros(3)
    for j, n in ((1, "joint2"), (2, "joint3")):
        tau[j] = (
            -fx.coulomb * dirs[n] - fx.viscous * vm[j] - fx.hose_stiffness * (qm[j] - fx.hose_rest)
        )
    want = pin.aba(ph.plant, ph.plant.createData(), qm, vm, tau)
    ph.tau[:] = 0.0
    np.testing.assert_allclose(ph.rhs(qm, vm, 0, 0.0), want, rtol=1e-12, atol=1e-12)


def test_servo_integral_is_kept_as_a_torque_and_stops_when_saturated(fixed3):
    """Each period adds -k_i dt m_eff e to the integral torque (k_i = lam^3 / 10, m_eff the
    tilt's effective inertia on the servo's model); the next torque carries it; a saturated
    period adds nothing."""
    sim, run = _run(fixed3, ())
    nt = sim.n_tilt
    q, v = run.q.copy(), np.zeros(len(sim.names))
    z = np.zeros(nt)
    e = 1e-5
    tau0 = _servo(sim, run, q, v, (q[:nt] - e, z, z))
    m_eff, _ = run.tilt_model(q[run.phase.cidx], v[run.phase.cidx])
    want = -0.1 * LAM**3 * sim.dt * m_eff * e
    np.testing.assert_allclose(run.tau_i, want, rtol=1e-12)
    meas = Measurement(0.0, q.copy(), v.copy(), sim.names, sim.tilt, run.phase.released)
    tau1 = run.servo(meas, (q[:nt] - e, z, z), 0.0)
    np.testing.assert_allclose(tau1 - tau0, want, rtol=1e-9)
    np.testing.assert_allclose(run.tau_i, 2 * want, rtol=1e-12)
    run.servo(meas, (q[:nt] + 0.2, z, z), 0.0)  # saturated
    np.testing.assert_allclose(run.tau_i, 2 * want, rtol=1e-12)
