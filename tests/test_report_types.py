"""The controllers' reports, viz.live's and the CLI's derived numbers as typed results: their
fields are what the old dicts held (recomputed here) and the mapping view keeps old callers
working."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.control import (
    CheckEvent,
    CommandHistory,
    IntermittentController,
    IntermittentReport,
    LyapunovController,
    ReplanOutcome,
    TiltBoundReport,
)
from pin_snake.sim import Measurement, SimulationResult

D = math.radians
PEND = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297)


def _meas(t, names, q, dq):
    return Measurement(
        t=t, q=np.asarray(q, float), dq=np.asarray(dq, float), names=names, tilt_joints=(),
        released=names,
    )  # fmt: skip


def test_lyapunov_history_and_bound_report_are_the_old_dicts():
    c = LyapunovController(PEND, D(70), k=5, k1=1, k2bar=0.2, max_tilt=D(2.0), filter_omega=None)
    ts = [0.0, 0.01, 0.02, 0.03]
    states = [(D(10), 0.0), (D(10.5), 0.1), (D(69.9), 0.0), (D(11), 0.2)]
    for t, (x, v) in zip(ts, states, strict=True):
        c(t, _meas(t, ("theta",), [x], [v]))
    # (5.1) written out, clipped at 2 deg
    psi = [1 * (D(70) - x) + 0.2 * (0.0 - v) for x, v in states]
    s = [math.sin(p) * math.sin(x + PEND.alpha) / 5 for p, (x, _) in zip(psi, states, strict=True)]
    raw = [math.asin(v) for v in s]
    phi = [max(-D(2), min(D(2), r)) for r in raw]
    clipped = [abs(r) > D(2) for r in raw]
    assert clipped == [True, True, False, True]  # the test's premise
    h = c.history()
    assert isinstance(h, CommandHistory)
    np.testing.assert_allclose(h.t, ts, rtol=0, atol=0)
    np.testing.assert_allclose(h.phi_d, phi, rtol=0, atol=1e-15)
    np.testing.assert_allclose(h.psi, psi, rtol=0, atol=1e-15)
    assert h.bound_active.tolist() == clipped
    assert h.initial_tilt == pytest.approx(phi[0], abs=1e-15)
    # the mapping view: the old dict's keys, in order, and the same arrays
    assert list(dict(h)) == ["t", "phi_d", "psi", "bound_active"]
    assert h["phi_d"] is h.phi_d and "psi" in h and h.get("nope") is None
    rep = c.bound_report()
    assert isinstance(rep, TiltBoundReport)
    # active time: the steps that end on a clipped call (0.01 and 0.03; the first has no step)
    assert rep.active_s == pytest.approx(0.02, abs=1e-15)
    assert (rep.first_s, rep.last_s) == (0.0, 0.03)
    assert rep.max_tilt_deg == pytest.approx(2.0, abs=1e-12)
    assert rep.as_dict() == {
        "max_tilt_deg": rep.max_tilt_deg,
        "active_s": rep.active_s,
        "first_s": 0.0,
        "last_s": 0.03,
    }
    assert rep["active_s"] == rep.active_s
    c.reset()
    assert math.isnan(c.history().initial_tilt) and c.history()["t"].size == 0
    free = LyapunovController(PEND, D(70), k=5, k1=1, k2bar=0.2).bound_report()
    assert dict(free) == {"max_tilt_deg": None, "active_s": 0.0, "first_s": None, "last_s": None}


@pytest.fixture(scope="module")
def intermittent(hexapod4):
    dp = hexapod4.subsystem(free=["joint2", "joint3"]).double_pendulum()
    q0, qf = np.radians([0.0, 0.0]), np.radians([100.0, 120.0])
    return IntermittentController(
        dp, ps.plan_concurrent(dp, q0, qf, 8.0), check_times=[2.0, 4.77], delta_tf=6.0
    )


def test_intermittent_report_and_events_keep_the_old_keys(intermittent):
    c = intermittent
    c.reset()
    names = ("tilt", *c.joints)
    q1, dq1 = c.predicted(2.0)  # on the plan: no replan
    c(2.0, _meas(2.0, names, [0.0, *q1], [0.0, *dq1]))
    q2, dq2 = c.predicted(4.77)
    off = np.radians([10.0, -30.0])  # Fig. 5-8's discrepancy
    c(4.77, _meas(4.77, names, [0.0, *(q2 + off)], [0.0, *dq2]))
    rep = c.report()
    assert isinstance(rep, IntermittentReport)
    assert (rep.checks, rep.replans) == (2, 1)
    assert rep.end_time == pytest.approx(4.77 + 6.0, abs=1e-12)
    assert rep["replans"] == 1 and list(dict(rep)) == ["checks", "replans", "end_time", "events"]
    calm, moved = rep.events
    assert isinstance(calm, CheckEvent) and isinstance(moved, ReplanOutcome)
    head = ["t", "measured", "measured_rate", "predicted", "predicted_rate"]
    head += ["discrepancy", "rate_discrepancy"]
    assert list(dict(calm)) == [*head, "replanned", "reason"]
    assert calm["reason"] == "within the threshold" and not calm["replanned"]
    assert calm.get("delta_tf") is None and "solve_s" not in calm
    assert list(dict(moved)) == [
        *head,
        *("replanned", "delta_tf", "params", "max_ddphi", "max_tilt", "solve_s", "tried"),
    ]
    np.testing.assert_allclose(moved["discrepancy"], off, atol=1e-12)
    np.testing.assert_allclose(moved.measured, q2 + off, atol=0)
    assert moved.replanned and moved["delta_tf"] == 6.0 and moved.reason is None
    # the new plan is the segment in force from 4.77 s: its peak tilt and parameters
    t0, p = c.segments[-1]
    assert t0 == 4.77 and moved.max_tilt == p.trajectory.max_abs()
    assert moved.max_ddphi == p.trajectory.max_abs_ddphi()
    assert moved.params == {k: p.params[k] for k in ("phi_xa", "phi_xb", "phi_ya", "phi_yb")}
    assert moved.tried == [(6.0, True, moved.max_ddphi)]


def _result(t, x):
    t, x = np.asarray(t, float), np.asarray(x, float)
    n = t.size
    q = np.column_stack([np.zeros(n), x])
    return SimulationResult(
        t=t, q=q, dq=np.zeros_like(q), tau=np.zeros_like(q), brake=np.zeros((n, 1), bool),
        stuck=np.zeros((n, 1), bool), names=("tilt", "j"), tilt_joints=("tilt",),
        passive_joints=("j",),
    )  # fmt: skip


def test_joint_at_and_settle_times_are_what_the_cli_computed():
    t = np.linspace(0.0, 2.0, 201)
    x = D(50) + D(5) * np.exp(-3 * t) * np.cos(6 * t)
    res = _result(t, x)
    for tf1 in (0.0, 0.5, 1.234, 2.0, 7.0):  # the CLI's old formula
        k = int(np.searchsorted(t, tf1 - 1e-9))
        assert res.joint_at("j", tf1) == float(x[min(k, len(x) - 1)])
    # a sample stored a rounding error before 0.3 s is the one at 0.3 s (the 1e-9 s slack)
    near = _result([0.0, 0.1, 0.3 - 1e-12, 0.4], [0.0, 1.0, 2.0, 3.0])
    assert near.joint_at("j", 0.3) == 2.0 and near.joint_at("j", 0.3 + 1e-6) == 3.0
    tol = D(0.1)
    bad = np.nonzero(np.abs(x - D(50)) > tol)[0]
    assert res.settle_times(["j"], [D(50)], tol) == {"j": float(t[bad[-1] + 1])}
    last = np.nonzero(np.abs(x - x[-1]) > tol)[0]
    assert res.settle_times(["j"], None, tol) == {"j": float(t[last[-1] + 1])}
    assert math.isnan(res.settle_times(["j"], [D(40)], tol)["j"])


def test_axis_plan_summary_is_the_clis_old_dict(hexapod4):
    sub = hexapod4.subsystem(free=["joint2"])
    ap = ps.plan_axis(sub, 0.0, D(90), D(1.0))
    s = ap.summary()
    assert s == {
        "success": ap.success,
        "status": ap.status,
        "message": ap.message,
        "landing_error_deg": [math.degrees(float(v)) for v in ap.landing_error],
        "gamma_deg": math.degrees(ap.gamma),
        "phi0_deg": math.degrees(ap.phi0),
        "phi_x_deg": math.degrees(ap.phi_xy[0]),
        "phi_y_deg": math.degrees(ap.phi_xy[1]),
        "max_tilt_deg": abs(math.degrees(ap.phi0)),
        "swing_time_s": ap.swing_time,
        "solve_ms": 1e3 * ap.solve_time,
    }
    assert s["success"] is True and ap.max_tilt == pytest.approx(D(1.0), abs=1e-12)


def test_live_view_and_demo_fold_error():
    from pin_snake.demo import DemoResult
    from pin_snake.viz import LiveView

    v = LiveView(url="http://127.0.0.1:7000/static/")
    assert dict(v) == {"url": "http://127.0.0.1:7000/static/"} and v["url"] == v.url
    anim = LiveView(frames=3, duration_s=0.1, fps=25.0, url="u")
    assert list(dict(anim)) == ["frames", "duration_s", "fps", "url"]
    res = _result([0.0, 1.0], [D(3), D(-0.25)])
    demo = DemoResult(phases=[], result=res, fasteners={}, wall_s=0.0)
    assert demo.max_fold_error_deg == pytest.approx(0.25, abs=1e-12)
