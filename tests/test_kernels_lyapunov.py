"""Kernel checks of the tilt law (5.1) / (5.15)-(5.16): ``LyapunovController.tilt``,
``sigmoid_reference``, ``dead_band`` and ``initial_tilt``.

The law is checked through what it does to the pendulum (3.9): with
sin(phi) = sin(psi) sin(theta) / k the closed loop is theta'' = (A / k) sin^2(theta) sin(psi),
psi = k1 (theta_ref - theta) + k2bar (theta_ref' - theta') (5.3): an acceleration towards the
reference, of the sign of psi, whatever the sign of g.  The reference (5.15) is checked by
its boundary values and by differentiating it numerically.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.control import LyapunovController, sigmoid_reference

D = math.radians
PEND = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297)


def _ctrl(model=PEND, **kw):
    thf = kw.pop("theta_f", D(50.0))
    base = dict(k=3.0, k1=1.2, k2bar=0.4, filter_omega=None, observer_omega=None)
    base.update(kw)
    return LyapunovController(model, thf, **base)


@pytest.mark.parametrize(
    "pend", [PEND, ps.ModulatedPendulum(A=12.0, alpha=0.3, axis_sign=-1, gamma=0.4)]
)
def test_closed_loop_acceleration_is_5_3_on_the_pendulum(pend):
    thf = D(70.0)
    c = LyapunovController(
        pend, thf, k=2.5, k1=1.1, k2bar=0.3, filter_omega=None, observer_omega=None
    )
    off = pend.alpha - pend.axis_sign * pend.gamma
    for th in (D(5.0), D(40.0), D(69.0), D(71.0), D(120.0), D(170.0)):
        for dth in (-0.6, 0.0, 0.25):
            phi, psi, active = c.tilt(0.0, th, dth)
            assert not active
            assert psi == pytest.approx(1.1 * (thf - th) + 0.3 * (0.0 - dth), abs=1e-15)
            acc = pend.acceleration(th, dth, phi)
            want = pend.A / 2.5 * math.sin(th + off) ** 2 * math.sin(psi)
            assert acc == pytest.approx(want, rel=1e-9, abs=1e-12)
            if abs(math.sin(th + off)) > 1e-3 and abs(psi) > 1e-6:
                assert acc * psi > 0  # towards the reference
    # at the target and at rest nothing is commanded
    assert c.tilt(1.0, thf, 0.0)[0] == 0.0


def test_tilt_follows_the_sigmoid_reference_5_16():
    c = _ctrl(theta_f=D(80.0), tf1=4.0, theta0=D(20.0))
    for t in (0.0, 1.0, 2.0, 3.7, 4.0, 9.0):
        r, dr, _ = sigmoid_reference(D(20.0), D(80.0), 4.0, t)
        th, dth = D(35.0), 0.1
        phi, psi, _ = c.tilt(t, th, dth)
        assert psi == pytest.approx(1.2 * (float(r) - th) + 0.4 * (float(dr) - dth), abs=1e-14)
        s = math.sin(psi) * math.sin(th + PEND.alpha) / 3.0
        assert math.sin(phi) == pytest.approx(s, abs=1e-14)


def test_reference_latches_the_first_measured_angle():
    c = _ctrl(theta_f=D(80.0), tf1=4.0)
    c.tilt(0.0, D(33.0), 0.0)
    _, psi, _ = c.tilt(0.0, D(40.0), 0.0)  # t = 0: the reference is still the latched start
    assert psi == pytest.approx(1.2 * (D(33.0) - D(40.0)), abs=1e-14)


def test_tilt_bound_clips_symmetrically():
    c = _ctrl(k=1.0, k1=3.0, max_tilt=D(1.0))
    for th, sign in ((D(10.0), 1.0), (D(140.0), -1.0)):
        phi, _, active = c.tilt(0.0, th, 0.0)
        assert active and phi == sign * D(1.0)
    # inside the bound: unclipped
    phi, _, active = c.tilt(0.0, D(49.9), 0.0)
    assert not active and 0 < phi < D(1.0)
    # exactly on the bound is not "active"
    raw = _ctrl(k=1.0, k1=3.0).tilt(0.0, D(45.0), 0.0)[0]
    phi, _, active = _ctrl(k=1.0, k1=3.0, max_tilt=raw).tilt(0.0, D(45.0), 0.0)
    assert phi == raw and not active


def test_tilt_reaches_ninety_degrees_at_k_one():
    """k = 1, psi = pi/2, sin(theta) = 1: sin(phi) = 1 exactly (the clip to [-1, 1] keeps
    round-off from making asin fail)."""
    pend = ps.ModulatedPendulum(A=5.0, alpha=0.0)
    c = LyapunovController(
        pend, math.pi / 2, k=1.0, k1=1.0, k2bar=1.0, filter_omega=None, observer_omega=None
    )
    phi, psi, _ = c.tilt(0.0, math.pi / 2, -math.pi / 2)
    assert psi == pytest.approx(math.pi / 2)
    assert phi == pytest.approx(math.pi / 2, abs=1e-7)


def test_tilt_refuses_non_finite_input():
    c = _ctrl()
    for args in ((math.nan, 0.1, 0.0), (0.0, math.inf, 0.0), (0.0, 0.1, -math.inf)):
        with pytest.raises(ps.RangeError, match="not finite"):
            c.tilt(*args)


def test_sigmoid_reference_boundary_values_and_derivatives():
    th0, thf, tf1 = D(10.0), D(70.0), 12.0
    r, dr, ddr = sigmoid_reference(th0, thf, tf1, np.array([0.0, tf1, 20.0]))
    np.testing.assert_allclose(r, [th0, thf, thf], atol=1e-15)
    np.testing.assert_allclose(dr, 0.0, atol=1e-15)
    np.testing.assert_allclose(ddr, 0.0, atol=1e-15)
    # the quintic's peak rate 15/8 (thf - th0) / tf1 at mid-time; its midpoint is halfway
    r5, dr5, ddr5 = sigmoid_reference(th0, thf, tf1, tf1 / 2)
    assert float(r5) == pytest.approx((th0 + thf) / 2)
    assert float(dr5) == pytest.approx(15 / 8 * (thf - th0) / tf1)
    assert float(ddr5) == pytest.approx(0.0, abs=1e-12)
    # dr and ddr are the time derivatives of r and dr
    t = np.linspace(0.3, tf1 - 0.3, 9)
    h = 1e-5
    rp, drp, _ = sigmoid_reference(th0, thf, tf1, t + h)
    rm, drm, _ = sigmoid_reference(th0, thf, tf1, t - h)
    _, dr, ddr = sigmoid_reference(th0, thf, tf1, t)
    np.testing.assert_allclose(dr, (rp - rm) / (2 * h), rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(ddr, (drp - drm) / (2 * h), rtol=1e-6, atol=1e-9)
    # downward moves too
    r, dr, _ = sigmoid_reference(thf, th0, tf1, np.array([0.0, tf1 / 2, tf1]))
    np.testing.assert_allclose(r, [thf, (th0 + thf) / 2, th0])
    assert dr[1] < 0
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ps.RangeError, match="tf1"):
            sigmoid_reference(th0, thf, bad, 0.0)


@pytest.mark.parametrize("k,k1", [(12.0, 1.2), (5.0, 0.8), (2.0, 3.0)])
def test_dead_band_edge_is_where_the_gravity_torque_equals_the_friction(k, k1):
    """At the band's edge e the law's gravity torque on the pendulum, M g r sin(theta_f) sin(phi)
    with sin(phi) = sin(k1 e) sin(theta_f) / k, equals the friction torque."""
    thf = D(60.0)
    c = _ctrl(theta_f=thf, k=k, k1=k1)
    mgr = PEND.A * PEND.inertia
    s = math.sin(thf + PEND.alpha)
    for torque in (1e-4, 0.003, 0.02):
        e = c.dead_band(torque)
        sin_phi = math.sin(k1 * e) * s / k
        assert mgr * s * sin_phi == pytest.approx(torque, rel=1e-9)
        # the law itself, a band-width below the target at rest, commands that tilt
        phi = c.tilt(0.0, thf - e, 0.0)[0]
        assert math.sin(phi) == pytest.approx(
            math.sin(k1 * e) * math.sin(thf - e + PEND.alpha) / k, rel=1e-12
        )
    assert c.dead_band(0.0) == 0.0
    # grows with k / k1
    assert _ctrl(theta_f=thf, k=2 * k, k1=k1).dead_band(0.003) > c.dead_band(0.003)
    # a friction above the largest torque the law can make (sin(k1 e) = 1): the whole band
    big = 1.01 * mgr * s * s / k
    assert c.dead_band(big) == pytest.approx(math.pi / (2 * k1))
    assert c.dead_band(mgr * s * s / k) == pytest.approx(math.pi / (2 * k1))


def test_dead_band_needs_the_inertia():
    with pytest.raises(ps.RangeError, match="inertia"):
        _ctrl(ps.ModulatedPendulum(A=3.0)).dead_band(0.01)


@pytest.mark.parametrize("th0", [D(5.0), D(35.0), D(100.0), D(160.0)])
def test_initial_tilt_5_14_is_the_law_at_rest(th0):
    pend = ps.ModulatedPendulum(A=20.0, alpha=D(30.0), axis_sign=-1, gamma=0.2)
    c = LyapunovController(
        pend, D(80.0), k=4.0, k1=1.5, k2bar=0.7, filter_omega=None, observer_omega=None
    )
    phi0 = c.initial_tilt(th0)
    assert phi0 == pytest.approx(c.tilt(0.0, th0, 0.0)[0], abs=1e-15)
    off = pend.alpha - pend.axis_sign * pend.gamma
    assert math.sin(phi0) == pytest.approx(
        math.sin(1.5 * (D(80.0) - th0)) * math.sin(th0 + off) / 4.0, abs=1e-15
    )
    # the free link starts towards theta_f
    acc = pend.acceleration(th0, 0.0, phi0)
    assert acc * (D(80.0) - th0) > 0 or abs(math.sin(th0 + off)) < 1e-9
