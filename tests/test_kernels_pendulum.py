"""Kernel checks of the modulated pendulum (3.6)/(3.9)/(3.18): ``ModulatedPendulum.g``,
``acceleration`` and ``singular_theta``.

The pendulum of a single free link is exact when the tilt is held (phi' = phi'' = 0): one
rigid body turning about a fixed axis normal to the tilted plane feels the in-plane gravity
g sin(phi) only, so H_ii theta'' = -G_i(q) - b theta'.  The tests compare with Pinocchio's
dynamics of the subsystem, which knows nothing of A, alpha or (3.18).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pin_snake as ps

D = math.radians


@pytest.mark.parametrize("locked3", [0.0, D(30.0), D(75.0)])
def test_pendulum_acceleration_is_the_exact_free_link_with_the_tilt_held(fixed3, locked3):
    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": locked3})
    pend = sub.pendulum()
    b = 0.2
    for th in (0.0, D(17.0), D(64.0), D(93.0), D(151.0)):
        for phi in (D(-2.5), D(0.7), D(6.0)):
            for dth in (0.0, -0.35):
                q, dq = np.array([phi, th]), np.array([0.0, dth])
                exact = sub.free_acceleration(q, dq, np.zeros(1), tau_free=[-b * dth])[0]
                approx = pend.acceleration(th, dth, phi, friction=b)
                assert approx == pytest.approx(exact, rel=1e-9, abs=1e-12)
                # g is the gravity coefficient of (3.18): acceleration = -g sin(phi) (no friction)
                assert -pend.g(th) * math.sin(phi) == pytest.approx(
                    sub.free_acceleration(q, np.zeros(2), np.zeros(1))[0], rel=1e-9, abs=1e-12
                )


def test_pendulum_gravity_torque_is_minus_the_gradient_of_its_potential():
    """V(theta_i) = M g r sin(phi) cos(theta_i + alpha - s gamma): the centre of mass at planar
    angle psi = theta_i + alpha is raised by r sin(phi) cos(psi - gamma) (module docstring of
    pin_snake.approximate); H theta'' = -dV/dtheta, i.e. theta'' = -g sin(phi)."""
    for s in (1, -1):
        pend = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.13, axis_sign=s, gamma=0.3)
        mgr = pend.A * pend.inertia
        phi = D(3.0)
        for th in np.linspace(0.0, math.pi, 7):
            for gamma in (None, -0.8):
                gm = pend.gamma if gamma is None else gamma

                def v(x, gm=gm, mgr=mgr, phi=phi, pend=pend, s=s):
                    return mgr * math.sin(phi) * math.cos(x + pend.alpha - s * gm)

                h = 1e-6
                dv = (v(th + h) - v(th - h)) / (2 * h)
                assert pend.acceleration(th, 0.0, phi, gamma=gamma) * pend.inertia == (
                    pytest.approx(-dv, rel=1e-7, abs=1e-9)
                )


def test_pendulum_friction_is_viscous_on_the_joint_rate():
    pend = ps.ModulatedPendulum(A=10.0, alpha=0.2, inertia=0.5)
    base = pend.acceleration(1.0, 0.0, D(2.0))
    assert pend.acceleration(1.0, 0.0, D(2.0), friction=0.7) == pytest.approx(base)
    assert pend.acceleration(1.0, 0.4, D(2.0), friction=0.7) == pytest.approx(
        base - 0.7 / 0.5 * 0.4
    )
    assert pend.acceleration(1.0, 0.4, D(2.0)) == pytest.approx(base)  # no friction given
    with pytest.raises(ps.RangeError, match="inertia"):
        ps.ModulatedPendulum(A=10.0).acceleration(1.0, 0.4, 0.1, friction=0.7)
    np.testing.assert_allclose(
        pend.acceleration(np.array([0.3, 1.0]), np.array([0.1, 0.2]), 0.05, friction=0.3),
        [
            pend.acceleration(0.3, 0.1, 0.05, friction=0.3),
            pend.acceleration(1.0, 0.2, 0.05, friction=0.3),
        ],
    )


def _zeros_of_g(pend, gamma):
    """Sign changes of g on a fine grid of [0, pi], refined by bisection."""
    x = np.linspace(0.0, math.pi, 20001)
    y = pend.g(x, gamma)
    out = [e for e in (0.0, math.pi) if abs(float(pend.g(e, gamma))) < 1e-9]
    for k in np.nonzero(y[:-1] * y[1:] < 0)[0]:
        a, b = x[k], x[k + 1]
        for _ in range(60):
            m = 0.5 * (a + b)
            if pend.g(a, gamma) * pend.g(m, gamma) <= 0:
                b = m
            else:
                a = m
        out.append(0.5 * (a + b))
    return sorted(out)


@pytest.mark.parametrize("alpha", [D(86.78), D(-40.0), D(200.0), 0.0])
@pytest.mark.parametrize("s", [1, -1])
@pytest.mark.parametrize("gamma", [0.0, 0.6, -2.1])
def test_singular_theta_are_the_zeros_of_g_in_0_pi(alpha, s, gamma):
    pend = ps.ModulatedPendulum(A=5.0, alpha=alpha, axis_sign=s)
    got = np.asarray(pend.singular_theta(gamma))
    assert np.all(got >= 0.0) and np.all(got <= math.pi + 1e-12)
    for x in got:
        assert abs(float(pend.g(x, gamma))) < 1e-9
    ref = _zeros_of_g(pend, gamma)
    assert sorted(got.tolist()) == pytest.approx(ref, abs=1e-7)


def test_singular_theta_of_the_thesis_and_the_wrap_at_two_pi():
    # fixed3, joint 3 at 30 deg: g2/H22 changes sign at 93.22 deg (4.1.3)
    pend = ps.ModulatedPendulum(A=1.0, alpha=-D(93.22))
    assert pend.singular_theta() == pytest.approx([D(93.22)], abs=1e-12)
    # both ends are zeros when the offset is a multiple of pi
    np.testing.assert_allclose(ps.ModulatedPendulum(A=1.0).singular_theta(), [0.0, math.pi])
    np.testing.assert_allclose(
        ps.ModulatedPendulum(A=1.0, alpha=math.pi).singular_theta(), [0.0, math.pi], atol=1e-12
    )
    # an offset a hair below 0 mod 2 pi wraps to the joint reading 0, not to 2 pi
    got = ps.ModulatedPendulum(A=1.0, alpha=1e-13).singular_theta()
    assert sorted(got.tolist()) == pytest.approx([0.0, math.pi - 1e-13], abs=1e-12)
    # the joint's axis sign turns the tilt axis
    p = ps.ModulatedPendulum(A=1.0, alpha=0.0, axis_sign=-1)
    assert p.singular_theta(-0.5) == pytest.approx([0.5], abs=1e-12)
    assert ps.ModulatedPendulum(A=1.0, alpha=0.0, gamma=0.5).singular_theta() == pytest.approx(
        [0.5], abs=1e-12
    )


def test_singular_angles_come_back_sorted_across_the_wrap():
    """An angle within 1e-12 rad below 2 pi wraps to 0: sorted after the wrap, it comes first
    (it came back as [pi, 0] when the sort ran before the wrap; found by mutation testing)."""
    p = ps.ModulatedPendulum(A=1.0, alpha=1e-13)
    s = p.singular_theta()
    assert list(s) == sorted(s) and s[0] == 0.0


def test_a_sigmoid_reference_shorter_than_a_second():
    """(5.15) with tf1 = 0.5 s: it reaches theta_f at tf1 (a bound tf1 > 1 would refuse it)."""
    from pin_snake.control import sigmoid_reference

    r, dr, _ = sigmoid_reference(0.2, 0.9, 0.5, [0.0, 0.25, 0.5])
    assert r[0] == pytest.approx(0.2) and r[2] == pytest.approx(0.9) and dr[2] == 0.0
    assert r[1] == pytest.approx(0.55)
