"""The digital servo and stiction (issue 13 part 2, audit-ch3-sim 5(c)): a released link that
stiction holds is locked in the servo's model too, and the servo's loop (its tilt observer
and encoder) is quiet enough that the stiction holds up to its breakaway tilt.

The breakaway tilt is computed here, independently of the simulator, by a static torque
balance on the model with Pinocchio: the tilt at which the gravity torque at joint 2 equals
the stiction.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

from pin_snake.sim import Effects, Simulator

from .conftest import Hold

TH2, TH3 = math.radians(10), math.radians(30)
STICTION, COULOMB = 0.05, 0.04


def _breakaway_tilt(arm) -> float:
    """Tilt [rad] at which |G_joint2| (at rest, Pinocchio's generalized gravity on the full
    URDF model) reaches the stiction."""
    model = pin.buildModelFromUrdf(str(arm.source))
    data = model.createData()
    i = model.joints[model.getJointId("joint2")].idx_v

    def excess(phi):
        q = pin.neutral(model)
        for name, value in (("tilt", phi), ("joint2", TH2), ("joint3", TH3)):
            q[model.joints[model.getJointId(name)].idx_q] = value
        return abs(pin.computeGeneralizedGravity(model, data, q)[i]) - STICTION

    return brentq(excess, 1e-6, math.radians(10), xtol=1e-15)


def _run(arm, phi, effects, t_final=2.0):
    sim = Simulator(arm, effects)
    q0 = arm.configuration({"tilt": phi, "joint2": TH2, "joint3": TH3})
    return sim.run(q0, [(0.0, t_final, Hold(phi))], t_final, released=("joint2",))


EFFECTS = {
    # the default sensors and servo; the plant exact so that the balance above is its own
    "default sensors": replace(
        Effects(),
        coulomb=COULOMB,
        stiction=STICTION,
        hose_stiffness=0.0,
        mass_error=0.0,
        com_error=0.0,
    ),
    # exact sensors: only the servo's model of the stuck link is in play
    "exact sensors": replace(Effects.ideal(), coulomb=COULOMB, stiction=STICTION, viscous=0.2),
}


@pytest.mark.parametrize("name", sorted(EFFECTS))
def test_stiction_holds_below_breakaway_under_the_digital_servo(fixed3, name):
    fx = EFFECTS[name]
    phi_b = _breakaway_tilt(fixed3)
    assert 0.5 < math.degrees(phi_b) < 1.0  # about 0.68 deg
    res = _run(fixed3, 0.99 * phi_b, fx)
    j = res.joint("joint2")
    assert np.all(j == TH2), f"moved {math.degrees(np.ptp(j)):.3g} deg"
    assert not [e for e in res.events if e["kind"] in ("slip", "reverse")]
    assert np.all(res.stuck[:, 0])
    # the holding torque is the static balance, to the ripple of the servo's encoder
    hold = res.tau[:, res.names.index("joint2")]
    assert np.abs(hold).max() < 0.995 * STICTION
    # above breakaway it slips at once and moves
    res = _run(fixed3, 1.05 * phi_b, fx)
    slips = [e for e in res.events if e["kind"] == "slip"]
    assert slips and slips[0]["t"] < 0.01
    assert np.ptp(res.joint("joint2")) > math.radians(1.0)


def test_servo_models_a_stuck_released_joint_as_locked(fixed3):
    """The servo's reduced model has the plant's moving joints, not the brake-released ones:
    its torque on a stuck link is the locked arm's (3.7)."""
    fx = EFFECTS["exact sensors"]
    sim = Simulator(fixed3, fx)
    q0 = fixed3.configuration({"tilt": 0.005, "joint2": TH2, "joint3": TH3})
    from pin_snake.sim.engine import _Run

    run = _Run(sim, q0, [], 1.0, ("joint2",), [], 1)
    assert run.phase.released == ("joint2",)
    assert run.phase.moving == run.phase.commanded == ("tilt",)


def test_stiction_holds_below_breakaway_on_the_perturbed_plant(fixed3):
    """Default effects with the 5 % plant error: the breakaway tilt is the perturbed plant's
    (its own static balance), and the servo's integral holds the tilt there, not 1e-4 rad off
    as (D.1) alone would with the model's gravity error."""
    fx = replace(Effects(), coulomb=COULOMB, stiction=STICTION, hose_stiffness=0.0)
    sim = Simulator(fixed3, fx)
    model = sim.plant_model
    data = model.createData()
    i = model.joints[model.getJointId("joint2")].idx_v

    def excess(phi):
        q = fixed3.configuration({"tilt": phi, "joint2": TH2, "joint3": TH3})
        return abs(pin.computeGeneralizedGravity(model, data, q)[i]) - STICTION

    phi_b = brentq(excess, 1e-6, math.radians(10), xtol=1e-15)
    assert abs(phi_b / _breakaway_tilt(fixed3) - 1) > 1e-3  # the plant differs
    res = _run(fixed3, 0.99 * phi_b, fx, t_final=3.0)
    assert np.all(res.joint("joint2") == TH2)
    assert not [e for e in res.events if e["kind"] in ("slip", "reverse")]
    assert np.abs(res.q[:, 0] - 0.99 * phi_b).max() < 1e-7  # the tilt is where it was sent
    res = _run(fixed3, 1.05 * phi_b, fx, t_final=3.0)
    assert np.ptp(res.joint("joint2")) > math.radians(1.0)


def test_no_stick_slip_relay_at_level_tilt(fixed3):
    """Default effects, the tilt held level, link 2 released at 10 deg: the servo leaves it
    alone (before the contact state and the integral: 443 'reverse' events in 5 s)."""
    res = _run(fixed3, 0.0, Effects(), t_final=5.0)
    kinds = [e["kind"] for e in res.events]
    assert kinds.count("reverse") + kinds.count("slip") <= 4
    assert abs(res.joint("joint2")[-1] - TH2) < math.radians(0.01)


def test_servo_integral_does_not_wind_up_at_the_speed_limit(fixed3):
    """A 14.3 deg tilt commanded in 0.1 s asks for more than the drive's 3.14 rad/s.  The
    integral froze only at the torque limit, so it wound up while the speed limiter held the
    acceleration at zero and carried the tilt to 16.6 deg (past the URDF's 15 deg) at
    4.55 rad/s (independent review).  Frozen at either limit, the tilt stays near its command
    and the speed near the limit (the limiter acts once per period)."""
    from pin_snake.sim import simulate
    from pin_snake.trajectory import RampHoldTilt

    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    res = simulate(sub, RampHoldTilt(0.25, 0.1, 0.5), 1.0, theta0=math.radians(10))
    i = res.names.index("tilt")
    assert res.saturated
    assert np.abs(res.q[:, i]).max() < 0.25 + math.radians(0.3)
    assert np.abs(res.dq[:, i]).max() < 1.05 * 3.14


def test_digital_servo_refuses_an_unstable_sampling(fixed3):
    """lam * dt >= 1 makes the sampled loop unstable (a 1 deg command reached 4.1 deg with
    23 saturations at dt = 20 ms); the simulator refuses lam * dt > 0.5 in one line."""
    from pin_snake.errors import RangeError

    with pytest.raises(RangeError, match=r"lam \* dt = 2 .*needs lam \* dt <= 0.5"):
        Simulator(fixed3, dt=0.02)
    Simulator(fixed3, dt=0.02, servo="ideal")  # the ideal servo has no sampled loop
    Simulator(fixed3, dt=0.005)
