"""Ch. 5: the Lyapunov function of the tilt law (5.1), Appendix C and E, regions of attraction,
and the controller on the approximate and the exact model."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.analysis import (
    ClosedLoop,
    appendix_c,
    appendix_e_level,
    region_of_attraction,
    simulate_closed_loop,
    verify_vdot,
)
from pin_snake.control import LyapunovController, sigmoid_reference
from pin_snake.sim import Effects

D = math.radians
PEND = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297)
GAINS_612 = [(12, 1.2, 0.2), (12, 1.0, 0.4), (12, 0.8, 0.4)]


def _omega_points(loop, n, seed):
    rng = np.random.default_rng(seed)
    th = rng.uniform(-3.0, 3.0, n)
    psi = rng.uniform(-math.pi / 2, math.pi / 2, n)
    return th, (loop.k1 * (loop.theta_f - th) - psi) / loop.k2


@pytest.mark.parametrize("k1", [0.8, 1.2, 2.0, 3.5])
def test_closed_form_V_equals_quadrature_and_Vdot_is_its_derivative(k1):
    loop = ClosedLoop(k1, 0.7, D(50))
    th, dth = _omega_points(loop, 25, 1)
    vq = np.array([loop.V_quad(a, b) for a, b in zip(th, dth, strict=True)])
    np.testing.assert_allclose(loop.V(th, dth), vq, rtol=0, atol=1e-10)
    # (5.8) against grad V . f of the closed form, computed numerically
    vd, vn = loop.Vdot(th, dth), loop.Vdot_numeric(th, dth)
    assert np.max(np.abs(vd - vn)) < 1e-7 * max(1.0, np.max(np.abs(vd)))
    # along a simulated trajectory, V decreases at the rate V-dot
    x0, v0 = np.array([D(20)]), np.array([0.0])
    x1, v1 = simulate_closed_loop(loop, x0, v0, tau_final=0.01, h=0.001)
    rate = (loop.V(x1, v1) - loop.V(x0, v0)) / 0.01
    assert rate[0] == pytest.approx(0.5 * (loop.Vdot(x0, v0) + loop.Vdot(x1, v1))[0], rel=1e-4)


@pytest.mark.parametrize("k1", [0.5, 1.0, 1.2, 2.0, 3.0, 6.0])
@pytest.mark.parametrize("k2", [0.2, 2.0])
def test_appendix_c_vdot_is_never_positive_on_omega(k1, k2):
    r = verify_vdot(ClosedLoop(k1, k2, D(50)), n_theta=181, n_psi=91)
    assert r["max_vdot"] <= 1e-15
    assert r["closed_form_vs_numeric"] < 1e-4
    assert r["min_S"] >= -1e-12 and r["sign_P_R_ok"]
    assert r["S_identity"] < 1e-12  # (C.7) = ((P + R) R - Q^2) / sin^2 psi
    if k1 != 2.0:
        assert r["c5_vs_58"] < 1e-12  # (C.5) restates (5.8)


def test_appendix_c_k1_equals_2_limit_and_the_misprint():
    psi = np.linspace(-1.5, 1.5, 13)
    c = appendix_c(2.0, psi)
    e = 1e-5
    a, b = appendix_c(2 + e, psi), appendix_c(2 - e, psi)
    for key in "PQR":  # (C.10)-(C.12) are the limits
        np.testing.assert_allclose((a[key] - b[key]) / (2 * e), c[key], atol=1e-6)
    sp2 = np.sin(psi) ** 2
    limit = (a["S_from_PQR"] * sp2) / e**2  # ((P+R)R - Q^2) / (k1 - 2)^2
    ok = np.abs(psi) > 0.1
    np.testing.assert_allclose(limit[ok], (c["S"] * sp2)[ok], rtol=1e-3)
    assert np.max(np.abs(c["S_printed"] - c["S"])[ok]) > 0.01  # (C.14) as printed is not it
    assert np.all(c["S"] >= -1e-12)


def test_equilibria_hessian_and_third_derivative():
    loop = ClosedLoop(1.2, 0.2, D(50))
    np.testing.assert_allclose(
        loop.hessian_numeric(loop.theta_f, 0.0), loop.hessian_at_target(), atol=1e-6
    )
    assert np.all(np.linalg.eigvalsh(loop.hessian_at_target()) > 0)
    assert loop.d3V_numeric() == pytest.approx(loop.d3V_at_origin(), rel=1e-5)
    assert loop.V(0.0, 0.0) > 0 and loop.V(loop.theta_f, 0.0) == pytest.approx(0, abs=1e-15)
    # (0, 0) is not a minimum: V drops on one side along theta' = 0 (Fig. 5-3)
    assert min(loop.V(-0.01, 0.0), loop.V(0.01, 0.0)) < loop.V(0.0, 0.0)


def test_regions_of_attraction_are_inside_omega_and_converge():
    loop = ClosedLoop(1.2, 0.2, D(50))
    r = region_of_attraction(loop, n=81, tau_final=100.0)
    rep = r.report
    assert rep["appendix_e"]["l"] > 0 and rep["appendix_e_inside_omega"]
    assert rep["levels"]["numerical"] >= rep["levels"]["appendix_e"]
    assert rep["max_vdot_in_numerical"] <= 1e-15
    for key in ("numerical", "hamiltonian", "appendix_e"):
        m = r.masks[key]
        assert m.any() and not (m & ~r.omega).any()
        assert rep["estimate_converges"][key] == 1.0  # every grid point inside converges
        assert 0 < rep["coverage"][key] < 1
    assert rep["area"]["appendix_e"] < rep["area"]["numerical"]
    assert rep["area"]["hamiltonian"] <= rep["area"]["numerical"]
    # random states inside the direct estimate converge too (off the grid)
    rng = np.random.default_rng(3)
    th = rng.uniform(-1.0, 2.5, 4000)
    dth = rng.uniform(-1.0, 1.0, 4000)
    inside = loop.in_omega(th, dth) & (loop.V(th, dth) < rep["levels"]["numerical"])
    # keep those in the component of the target: within the grid mask's theta span
    span = r.theta[r.masks["numerical"].any(axis=1)]
    inside &= (th >= span.min()) & (th <= span.max())
    assert inside.sum() > 50
    xf, vf = simulate_closed_loop(loop, th[inside], dth[inside], tau_final=150.0)
    assert np.max(np.abs(xf - loop.theta_f)) < 1e-2 and np.max(np.abs(vf)) < 1e-2


def test_appendix_e_level_and_k1_two():
    """Appendix E's claim, checked on samples: every state of {V < l} within the level's
    theta span lies in Omega (|psi| <= pi/2) and converges to theta_f under (5.3)."""
    loop = ClosedLoop(0.8, 0.4, D(50))
    e = appendix_e_level(loop)
    w = e["theta_max"] - loop.theta_f
    rng = np.random.default_rng(5)
    th = loop.theta_f + rng.uniform(-w, w, 20000)
    dth = rng.uniform(-e["dtheta_max"], e["dtheta_max"], 20000)
    inside = loop.V(th, dth) < e["l"]
    assert inside.sum() > 200
    assert np.all(loop.in_omega(th[inside], dth[inside]))
    xf, vf = simulate_closed_loop(loop, th[inside][:200], dth[inside][:200], tau_final=150.0)
    assert np.max(np.abs(xf - loop.theta_f)) < 1e-2 and np.max(np.abs(vf)) < 1e-2
    with pytest.raises(ps.RangeError, match="k1 != 2"):
        appendix_e_level(ClosedLoop(2.0, 0.4, D(50)))


def test_controller_on_the_pendulum_converges_and_starts_at_5_14():
    fx = replace(Effects.ideal(), viscous=0.05)
    for k, k1, k2 in GAINS_612:
        c = LyapunovController(PEND, D(50), k=k, k1=k1, k2bar=k2)
        res = ps.simulate(PEND, c, 25.0, theta0=D(35), effects=fx, target=D(50))
        assert math.degrees(abs(res.phases[0]["error"][0])) < 0.1
        assert abs(res.dtheta[-1, 0]) < D(0.05)
        # (5.14) written out: phi_0 = asin(sin(k1 (theta_f - theta_0)) sin(theta_0 + alpha) / k)
        phi0 = math.asin(math.sin(k1 * D(50 - 35)) * math.sin(D(35) + PEND.alpha) / k)
        assert c.history()["phi_d"][0] == pytest.approx(phi0, abs=1e-12)
        assert np.degrees(res.max_tilt) < 1.3  # the wing-box clearance of 6.1.2


def test_time_varying_reference_needs_less_tilt():
    fx = replace(Effects.ideal(), viscous=0.05)
    fixed = LyapunovController(PEND, D(70), k=5, k1=1, k2bar=0.2)
    ref = LyapunovController(PEND, D(70), k=5, k1=1, k2bar=0.2, tf1=12.0)
    rf = ps.simulate(PEND, fixed, 25.0, theta0=D(10), effects=fx, target=D(70))
    rr = ps.simulate(PEND, ref, 25.0, theta0=D(10), effects=fx, target=D(70))
    assert rr.max_tilt < 0.6 * rf.max_tilt
    assert math.degrees(abs(rr.phases[0]["error"][0])) < 0.2
    r, dr, _ = sigmoid_reference(D(10), D(70), 12.0, np.array([0.0, 6.0, 12.0, 20.0]))
    np.testing.assert_allclose(r, [D(10), D(40), D(70), D(70)])
    assert dr[0] == 0 and dr[-1] == 0


def test_tilt_bound_clips_and_is_reported():
    c = LyapunovController(PEND, D(70), k=5, k1=1, k2bar=0.2, max_tilt=D(2.0))
    res = ps.simulate(PEND, c, 20.0, theta0=D(10), effects=Effects.ideal())
    assert np.degrees(res.max_tilt) <= 2.0 + 1e-9
    rep = c.bound_report()
    assert rep["active_s"] > 0 and rep["first_s"] is not None
    free = LyapunovController(PEND, D(70), k=5, k1=1, k2bar=0.2)
    ps.simulate(PEND, free, 20.0, theta0=D(10), effects=Effects.ideal())
    assert free.bound_report()["active_s"] == 0


def test_closed_loop_beats_open_loop_on_the_actual_system(sub_fixed3):
    """6.1.2's move (35 -> 50 deg, joint 3 at 30) with friction, hose, plant error, encoders:
    the open-loop plan (made on the nominal model with b_v = 0.2) misses; feedback does not."""
    th0, thf = D(35), D(50)
    plan = ps.plan_sigmoid(sub_fixed3, th0, thf, 4.0, eta=(0.33, 0.67), friction=0.2)
    assert plan.success
    opened = ps.simulate(
        sub_fixed3, plan, 8.0, theta0=th0, target=thf, lock_at_rest=True, lock_after=3.5
    )
    c = LyapunovController(sub_fixed3, thf, k=12, k1=1.2, k2bar=0.2)
    closed = ps.simulate(sub_fixed3, c, 15.0, theta0=th0, target=thf)
    e_open = math.degrees(abs(opened.phases[0]["error"][0]))
    e_closed = math.degrees(abs(closed.phases[0]["error"][0]))
    assert e_open > 1.0 and e_closed < 0.5 * e_open
    # the law's own dead band: stiction + hose at the target over its gravity torque
    fx = Effects()
    band = c.dead_band(fx.stiction + fx.hose_stiffness * thf)
    assert e_closed < math.degrees(band) + 0.09 + 0.05  # plus one encoder count


def test_command_filter_prevents_the_fast_coupling_loop(sub_fixed3):
    """The time-varying law of 6.1.2 (10 -> 70 deg, k = 5, k2bar = 0.2) on the exact fixed3
    with a perfect servo: raw, the loop through H_i1 phi_ddot (kappa = 0.040 s > 2 / lambda
    at the start, next to the fold) throws the link; filtered, it tracks (module docstring of
    pin_snake.control.lyapunov).  With no friction the law's light damping at 70 deg (the
    pendulum angle 156.78 deg, sin = 0.39) needs 30 s to settle within 0.3 deg.  Where the
    thrown link ends is chaotic: 0.93 deg off (2.66 deg while the frictionless link started
    stuck for the first 1 ms); the throw itself is the tilt (8.4 against 0.18 deg) that
    saturates the drive (33 times; never when filtered)."""
    sub = sub_fixed3.arm.subsystem(free=["joint2"])
    out = {}
    for w in (None, 40.0):
        c = LyapunovController(
            sub, D(70), k=5, k1=1, k2bar=0.2, tf1=12.0, filter_omega=w, observer_omega=None
        )
        res = ps.simulate(sub, c, 30.0, theta0=D(10), target=D(70), effects=Effects.ideal())
        sat = sum(e["kind"] == "saturation_start" for e in res.events)
        out[w] = (math.degrees(abs(res.phases[0]["error"][0])), math.degrees(res.max_tilt), sat)
    assert out[40.0][0] < 0.3 and out[None][0] > 3 * out[40.0][0]
    assert out[None][1] > 10 * out[40.0][1]
    assert out[None][2] >= 10 and out[40.0][2] == 0


def test_observer_removes_the_quantization_noise_from_the_tilt(sub_fixed3):
    """With 1000-count encoders, the differentiated angle makes the law shake the tilt; the
    model-based observer keeps phi'' two orders of magnitude quieter for the same move."""
    rms = {}
    for ob in (None, 10.0):
        c = LyapunovController(sub_fixed3, D(50), k=12, k1=1.2, k2bar=0.2, observer_omega=ob)
        fx = replace(Effects(), encoder_counts=1000)
        res = ps.simulate(sub_fixed3, c, 6.0, theta0=D(35), target=D(50), effects=fx)
        dd = np.gradient(res.dq[:, 0], res.t)[res.t > 0.5]
        rms[ob] = float(np.sqrt(np.mean(dd**2)))
        assert abs(math.degrees(res.phases[0]["error"][0])) < 1.0
    assert rms[10.0] < 0.1 * rms[None]


def test_controller_bad_input(sub_fixed3, hexapod4):
    with pytest.raises(ps.RangeError, match="k = 0.5 must be >= 1"):
        LyapunovController(PEND, D(50), k=0.5, k1=1, k2bar=0.2)
    with pytest.raises(ps.RangeError, match="k1 = -1"):
        LyapunovController(PEND, D(50), k=2, k1=-1, k2bar=0.2)
    with pytest.raises(ps.RangeError, match=r"thetaf = .* rad \(190 deg\) must be in \[0, pi\]"):
        LyapunovController(PEND, D(190), k=2, k1=1, k2bar=0.2)
    with pytest.raises(ps.RangeError, match="tf1"):
        LyapunovController(PEND, D(50), k=2, k1=1, k2bar=0.2, tf1=0)
    with pytest.raises(ps.RangeError, match="max_tilt"):
        LyapunovController(PEND, D(50), k=2, k1=1, k2bar=0.2, max_tilt=-1)
    two = hexapod4.subsystem(free=["joint2", "joint3"])
    with pytest.raises(ps.RangeError, match="exactly one free joint"):
        LyapunovController(two, D(50), k=2, k1=1, k2bar=0.2)
    with pytest.raises(ps.RangeError, match="k1 = 0"):
        ClosedLoop(0.0, 1.0, 0.5)


def test_controller_on_hexapod_tilts_along_gamma(hexapod4):
    sub = hexapod4.subsystem(free=["joint2"])
    c = LyapunovController(sub, D(60), k=12, k1=1, k2bar=1.0, gamma=D(90))
    res = ps.simulate(sub, c, 20.0, theta0=D(30), target=D(60))
    assert math.degrees(abs(res.phases[0]["error"][0])) < 0.5
    px, py = res.q[:, 0], res.q[:, 1]
    assert np.max(np.abs(px)) < 0.05 * np.max(np.abs(py))  # servo coupling only
