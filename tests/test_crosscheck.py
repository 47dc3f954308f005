"""Independent cross-checks of the exact dynamics (DESIGN 'How to work', STYLE 6).

* Appendix A's closed forms (A.1)-(A.7), from DH parameters read by yourdfpy, against
  Pinocchio on fixed3 and on seeded perturbations of it that exercise every term.
* The approximate models' parameters, extracted from the model, against Pinocchio.
* The double pendulum (3.22) against example-robot-data's double_pendulum, a model nobody
  here wrote, placed in a modulated gravity field.
* Invariants: dH/dt - 2C skew-symmetric; energy conserved with the tilt held constant.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake import appendix_a
from pin_snake.model import double_pendulum_from_pinocchio
from pin_snake.reports import sigmoid_bounds, tilt_small_angle

from .conftest import REPO, perturbed_urdf

RTOL = 1e-9


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1e-300)


def _assert_appendix_a_matches(sub, p, rng, n=50):
    """(A.1)-(A.7) against Pinocchio at n seeded states to RTOL; returns the worst relative
    error of the printed (A.4) there."""
    worst_printed = 0.0
    for _ in range(n):
        q = np.r_[rng.uniform(-0.3, 0.3), rng.uniform(0, math.pi)]
        dq = rng.normal(size=2) * 2
        h, f, g = sub.terms(q, dq)
        ha, fa, ga = appendix_a.terms(p, q[0], q[1], dq[0], dq[1])
        assert _rel(ha, h) < RTOL
        assert _rel(fa, f) < RTOL
        assert _rel(ga, g) < RTOL
        _, fp, _ = appendix_a.terms(p, q[0], q[1], dq[0], dq[1], as_printed=True)
        worst_printed = max(worst_printed, _rel(fp, f))
    return worst_printed


@pytest.mark.parametrize("lock_deg", [0.0, 30.0, 120.0])
def test_appendix_a_against_pinocchio_on_fixed3(fixed3, lock_deg):
    lock = {"joint3": math.radians(lock_deg)}
    sub = fixed3.subsystem(free=["joint2"], locked=lock)
    p = appendix_a.dh_parameters(REPO / "pin_snake" / "models" / "data" / "fixed3.urdf", lock)
    rng = np.random.default_rng(int(lock_deg))
    _assert_appendix_a_matches(sub, p, rng)
    a, alpha = appendix_a.pendulum_parameters(p)
    pend = sub.pendulum()
    assert math.isclose(a, pend.A, rel_tol=1e-12)
    assert math.isclose(alpha, pend.alpha, abs_tol=1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_appendix_a_against_pinocchio_every_term(tmp_path, seed):
    """Perturbed inertials (z offsets, products of inertia) exercise zc2, Ixz2, Iyz2, Ixy2."""
    path = perturbed_urdf(
        REPO / "pin_snake" / "models" / "data" / "fixed3.urdf", seed, tmp_path / f"p{seed}.urdf"
    )
    arm = ps.load(path)
    lock = {"joint3": math.radians(45)}
    sub = arm.subsystem(free=["joint2"], locked=lock)
    p = appendix_a.dh_parameters(path, lock)
    assert abs(p.zc2) > 1e-3 and abs(p.Ixz2) > 1e-6 and abs(p.Iyz2) > 1e-6
    rng = np.random.default_rng(seed)
    worst_printed = _assert_appendix_a_matches(sub, p, rng)
    # the printed (A.4) is wrong (the sign of dH11/dtheta2's mass and inertia terms)
    assert worst_printed > 1e-2


def test_pendulum_gravity_term_is_exact_and_accel_error_is_bounded(sub_fixed3):
    pend = sub_fixed3.pendulum()
    rng = np.random.default_rng(11)
    for _ in range(50):
        q = np.r_[rng.uniform(-0.3, 0.3), rng.uniform(0, math.pi)]
        h, _, g = sub_fixed3.terms(q, np.zeros(2))
        # G2 = g2 g sin(phi) with g2 g / H22 = -A sin(theta_i + alpha) (3.4), (3.9)
        np.testing.assert_allclose(
            -g[1] / h[1, 1], pend.acceleration(q[1], 0.0, q[0]), rtol=1e-12, atol=1e-13
        )


def test_arbitrary_axis_form_3_18_on_hexapod4(hexapod4):
    """g_i = -A sin(theta_i - gamma + alpha) (3.18) with the exact (phi, gamma); and with the
    small-angle (4.17)-(4.18) the error is second order in the tilt."""
    rng = np.random.default_rng(5)
    for j in hexapod4.passive_joints:
        sub = hexapod4.subsystem(free=[j], locked={"joint3": 0.7} if j != "joint3" else {})
        pend = sub.pendulum()
        for _ in range(20):
            phi_xy = rng.uniform(-0.05, 0.05, 2)
            th = rng.uniform(0, math.pi)
            q = np.r_[phi_xy, th]
            h, _, g = sub.terms(q, np.zeros(3))
            phi, gamma = sub.tilt_state(q)
            exact = -g[2] / h[2, 2]
            assert abs(exact - pend.acceleration(th, 0.0, phi, gamma)) < 1e-12 * pend.A
            ps_, gs_ = tilt_small_angle(*phi_xy)
            small = pend.acceleration(th, 0.0, ps_, gs_)
            assert abs(exact - small) < 0.5 * pend.A * np.dot(phi_xy, phi_xy)


def test_double_pendulum_matches_hexapod4_free_block(hexapod4):
    sub = hexapod4.subsystem(free=["joint2", "joint3"], locked={"joint4": 0.9})
    dp = sub.double_pendulum()
    assert dp.s == -1  # the zigzag arm follows the thesis's (3.20) convention
    rng = np.random.default_rng(9)
    for _ in range(30):
        qf, dqf = rng.uniform(0, math.pi, 2), rng.normal(size=2)
        phi_xy = rng.uniform(-0.05, 0.05, 2)
        q, dq = np.r_[0, 0, qf], np.r_[0, 0, dqf]
        h, f, _ = sub.terms(q, dq)
        assert _rel(dp.mass_matrix(qf), h[2:, 2:]) < 1e-12
        assert _rel(dp.coriolis(qf, dqf), f[2:]) < 1e-12
        qt = np.r_[phi_xy, qf]
        phi, gamma = sub.tilt_state(qt)
        assert _rel(dp.gravity(qf, phi, gamma), sub.gravity(qt)[2:]) < 1e-12
        # gravity is the gradient of the potential (3.21)
        eps = 1e-6
        num = [
            (dp.potential(qf + eps * e, phi, gamma) - dp.potential(qf - eps * e, phi, gamma))
            / (2 * eps)
            for e in np.eye(2)
        ]
        np.testing.assert_allclose(num, dp.gravity(qf, phi, gamma), rtol=1e-7, atol=1e-9)


def test_printed_h23_lacks_izz3(hexapod4):
    """(3.22) prints H23 = m3 r3 (l2 cos(theta3 - alpha3) - r3); Pinocchio says -Izz3 more.

    The thesis measures alpha3 from link 2 (beta = 0); ours are measured from the uphill
    reference, normal to the folded links, so its alpha3 is ours minus beta."""
    sub = hexapod4.subsystem(free=["joint2", "joint3"])
    dp = sub.double_pendulum()
    assert math.isclose(dp.beta, -math.pi / 2, abs_tol=1e-12)
    qf = np.array([0.3, 1.2])
    h = sub.mass_matrix(np.r_[0, 0, qf])
    printed = dp.m3 * dp.r3 * (dp.l2 * math.cos(qf[1] - (dp.alpha3 - dp.beta)) - dp.r3)
    np.testing.assert_allclose(h[2, 3], printed - dp.I3, rtol=1e-12)
    assert abs(h[2, 3] - printed) > 0.1 * abs(h[2, 3])


@pytest.fixture(scope="module")
def erd_double_pendulum():
    import example_robot_data

    return example_robot_data.load("double_pendulum").model


def test_double_pendulum_against_example_robot_data(erd_double_pendulum):
    """(3.22) with parameters extracted from example-robot-data's double_pendulum, against
    Pinocchio's rnea on that model in a tilted gravity field."""
    model = erd_double_pendulum
    ref = np.array([0.0, 0.0, -1.0])  # the links hang along -z at q = 0
    dp = double_pendulum_from_pinocchio(model, 1, 2, reference=ref)
    assert dp.s == 1  # both joints turn about +x
    axis = np.array([1.0, 0.0, 0.0])
    e = ref
    f = np.cross(axis, e)
    rng = np.random.default_rng(21)
    data = model.createData()
    for _ in range(30):
        phi = rng.uniform(0.05, 1.5)
        gamma = rng.uniform(-math.pi, math.pi)
        up = math.cos(phi) * axis + math.sin(phi) * (math.cos(gamma) * e + math.sin(gamma) * f)
        model.gravity = pin.Motion(np.r_[-9.81 * up, 0.0, 0.0, 0.0])
        q = rng.uniform(-math.pi, math.pi, 2)
        dq, ddq = rng.normal(size=2), rng.normal(size=2)
        tau = pin.rnea(model, data, q, dq, ddq)
        mine = dp.mass_matrix(q) @ ddq + dp.coriolis(q, dq) + dp.gravity(q, phi, gamma)
        np.testing.assert_allclose(mine, tau, rtol=1e-10, atol=1e-12)
    model.gravity = pin.Motion(np.r_[0.0, 0.0, -9.81, 0.0, 0.0, 0.0])


def test_dhdt_minus_2c_is_skew_symmetric(hexapod4):
    sub = hexapod4.subsystem(free=["joint2", "joint3", "joint4"])
    rng = np.random.default_rng(4)
    data = sub.new_data()
    for _ in range(10):
        q = np.r_[rng.uniform(-0.05, 0.05, 2), rng.uniform(0, math.pi, 3)]
        dq = rng.normal(size=5)
        c = pin.computeCoriolisMatrix(sub.model, data, q, dq).copy()
        eps = 1e-6
        hdot = (sub.mass_matrix(q + eps * dq) - sub.mass_matrix(q - eps * dq)) / (2 * eps)
        n = hdot - 2 * c
        assert np.abs(n + n.T).max() < 1e-7 * np.abs(hdot).max()
        # C dq is the F of (3.1)
        np.testing.assert_allclose(c @ dq, sub.terms(q, dq)[1], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize(
    "model_name,free,phi",
    [
        ("fixed3", ["joint2"], [0.03]),
        ("hexapod4", ["joint2", "joint3"], [0.02, -0.015]),
    ],
)
def test_energy_conserved_with_tilt_held(model_name, free, phi):
    """Tilt held constant, no friction: the free links' energy is conserved (to 1e-9)."""
    arm = ps.load(model_name)
    sub = arm.subsystem(free=free)
    nt = sub.n_tilt
    data = sub.new_data()

    def rhs(_t, y):
        qf, dqf = np.split(y, 2)
        q = np.r_[phi, qf]
        dq = np.r_[np.zeros(nt), dqf]
        return np.r_[dqf, sub.free_acceleration(q, dq, np.zeros(nt))]

    def energy(y):
        qf, dqf = np.split(y, 2)
        q, dq = np.r_[phi, qf], np.r_[np.zeros(nt), dqf]
        return pin.computeKineticEnergy(sub.model, data, q, dq) + pin.computePotentialEnergy(
            sub.model, data, q
        )

    y0 = np.r_[np.full(len(free), 1.0), np.full(len(free), 0.5)]
    sol = solve_ivp(rhs, (0, 10), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=False)
    assert sol.success
    e = np.array([energy(y) for y in sol.y.T])
    swing = np.ptp(
        [pin.computePotentialEnergy(sub.model, data, np.r_[phi, qf]) for qf in sol.y[: len(free)].T]
    )
    assert swing > 1e-3  # the links really swing
    assert np.abs(e - e[0]).max() < 1e-9 * max(swing, abs(e[0]))


def test_sigmoid_bounds():
    b = sigmoid_bounds(0.02, 2.0)
    t = np.linspace(0, 1, 100001)
    s = 0.02 * (10 * t**3 - 15 * t**4 + 6 * t**5)
    v = np.gradient(s, t * 2.0)
    a = np.gradient(v, t * 2.0)
    np.testing.assert_allclose([np.abs(v).max(), np.abs(a).max()], [b.dphi, b.ddphi], rtol=1e-3)
