"""A non-finite value never becomes a tilt command (DESIGN section 6, issue 12): controllers
raise offline; in the simulated loop the arm goes to its safe state (every brake engaged, the
tilt levelled) and the result records the fault."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.control import LyapunovController
from pin_snake.sim import BrakeEvent

D = math.radians


@pytest.fixture(scope="module")
def sub30():
    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_offline_a_non_finite_state_raises(sub30, bad):
    c = LyapunovController(sub30, D(50), k=12, k1=1.2, k2bar=0.2)
    for args in ((0.0, bad, 0.0), (0.0, 0.6, bad), (bad, 0.6, 0.0)):
        with pytest.raises(ps.RangeError, match="not finite; no tilt is commanded"):
            c.tilt(*args)
    # max(-1, nan) is -1: without the check, NaN became a -90 deg command
    with pytest.raises(ps.RangeError, match="gamma"):
        LyapunovController(sub30, D(50), k=12, k1=1.2, k2bar=0.2, gamma=math.nan)


class _Corrupted:
    """The law, fed a NaN angle from ``t_bad`` on (a failed sensor read upstream)."""

    def __init__(self, law, t_bad):
        self.law, self.t_bad = law, t_bad

    def __call__(self, t, meas):
        if t >= self.t_bad:
            meas = replace(meas, q=np.full_like(meas.q, math.nan))
        return self.law(t, meas)


class _NanCommand:
    def __init__(self, law, t_bad):
        self.law, self.t_bad = law, t_bad

    def __call__(self, t, meas):
        out = self.law(t, meas)
        if t < self.t_bad:
            return out
        if isinstance(out, tuple):
            return tuple(np.asarray(x) * math.nan for x in out)
        return np.asarray(out) * math.nan


@pytest.mark.parametrize("kind", [_Corrupted, _NanCommand])
def test_in_the_loop_the_arm_goes_to_its_safe_state(sub30, kind):
    law = LyapunovController(sub30, D(50), k=12, k1=1.2, k2bar=0.2)
    later = [BrakeEvent("joint2", "release", at=4.0)]  # refused once faulted
    res = ps.simulate(
        sub30, kind(law, 2.0), 6.0, theta0=D(35), effects=ps.Effects.ideal(), brake_events=later
    )
    faults = [e for e in res.events if e["kind"] == "fault"]
    assert len(faults) == 1 and faults[0]["t"] == pytest.approx(2.0)
    assert "not finite" in faults[0]["reason"] or "non-finite" in faults[0]["reason"]
    assert np.isfinite(res.q).all() and np.isfinite(res.tau).all()
    after = res.t > 2.0 + 0.5 + 0.1  # the tilt is levelled within the safe ramp
    assert np.abs(res.phi[after]).max() < D(0.01)
    k = res.names.index("joint2")
    assert res.brake[res.t > 2.0].all()  # braked from the fault on, the release refused
    assert np.ptp(res.q[res.t > 2.01, k]) == 0.0
    assert not [e for e in res.events if e["kind"] == "brake_release" and e["t"] > 2.0]


def test_the_pendulum_loop_locks_and_levels_too(sub30):
    pend = sub30.pendulum()
    law = LyapunovController(pend, D(50), k=12, k1=1.2, k2bar=0.2)
    res = ps.simulate(pend, _NanCommand(law, 1.0), 3.0, theta0=D(35))
    kinds = [e["kind"] for e in res.events]
    assert "fault" in kinds
    assert np.isfinite(res.theta).all()
    assert np.ptp(res.theta[res.t > 1.01]) == 0.0
    assert abs(res.phi[-1, 0]) < 1e-12


def test_keywords_a_path_does_not_use_are_refused(sub30):
    pend = sub30.pendulum()
    law = LyapunovController(pend, D(50), k=12, k1=1.2, k2bar=0.2)
    for kw in ({"servo": "ideal"}, {"servo": "digital"}, {"lam": 50.0}):
        with pytest.raises(ps.RangeError, match="would be ignored"):
            ps.simulate(pend, law, 1.0, theta0=D(35), **kw)
    # the pendulum runs on the arms' engine (issue 13): its joint theta has a brake
    with pytest.raises(ps.JointNameError, match="'x' is not a passive joint"):
        ps.simulate(pend, law, 1.0, theta0=D(35), brake_events=[BrakeEvent("x", "engage", at=1)])
    res = ps.simulate(
        pend, law, 1.0, theta0=D(35), brake_events=[BrakeEvent("theta", "engage", at=0.5)]
    )
    assert res.brake[res.t >= 0.5].all() and np.ptp(res.theta[res.t > 0.51]) == 0.0


def test_a_controller_reused_for_a_second_run_starts_fresh(sub30):
    law = LyapunovController(sub30, D(50), k=12, k1=1.2, k2bar=0.2, tf1=4.0)
    first = ps.simulate(sub30, law, 3.0, theta0=D(35), effects=ps.Effects.ideal())
    calls = law.history()["t"].size
    second = ps.simulate(sub30, law, 3.0, theta0=D(35), effects=ps.Effects.ideal())
    np.testing.assert_array_equal(first.q, second.q)  # the same latched start, filter, observer
    assert law.history()["t"][0] == 0.0 and law.history()["t"].size == calls


def test_a_link_resting_on_its_end_stop_logs_one_event():
    """The pendulum falls onto its fold stop and rests there, pressed into it, for 60 s: one
    end_stop event on arrival (it was one per millisecond: 299,000 in 300 s)."""
    from pin_snake.trajectory import RampHoldTilt

    pend = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.13)
    prof = RampHoldTilt(D(-1.0), ramp=0.5, hold=59.0)
    res = ps.simulate(pend, prof, 60.0, theta0=D(20), effects=ps.Effects.ideal())
    stops = [e for e in res.events if e["kind"] == "end_stop"]
    assert len(stops) == 1 and stops[0]["angle"] == 0.0 and stops[0]["energy_lost"] > 0.0
    k = int(np.searchsorted(res.t, stops[0]["t"])) + 1
    assert np.all(res.theta[k:, 0] == 0.0)  # held there, not chattering
    assert res.summary()["event_counts"] == {"end_stop": 1}
