"""Per-joint friction (issue 13 part 2): Effects' viscous, Coulomb and stiction accept a
number or a mapping {joint: value}; the default viscous friction gives every passive link
the damping ratio the thesis's b_v = 0.2 N m s gives fixed3's link 2 (6.1.1).

The damping ratios are computed here from the URDF with Pinocchio alone: H_ii from crba, the
gravity stiffness dG_i/dtheta_i at the link's stable equilibrium under a 1 deg tilt.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import brentq

import pin_snake as ps
from pin_snake.sim import Effects, Simulator
from pin_snake.sim.engine import _Run

TILT = math.radians(1.0)
LOCK = math.radians(30.0)


def _damping_ratio(arm, joint: str, b: float) -> float:
    """zeta = b / (2 sqrt(H k)) of ``joint`` at rest under a 1 deg tilt, the joints beyond it
    locked at 30 deg, those before it at 0 (Pinocchio on the URDF, nothing of pin_snake)."""
    model = pin.buildModelFromUrdf(str(arm.source))
    data = model.createData()
    names = list(model.names[1:])
    passive = [n for n in names if n.startswith("joint")]
    iq = {n: model.joints[model.getJointId(n)].idx_q for n in names}
    q = pin.neutral(model)
    q[iq["tilt" if "tilt" in names else "tilt_x"]] = TILT
    for n in passive[passive.index(joint) + 1 :]:
        q[iq[n]] = LOCK
    i = iq[joint]

    def g(theta):
        qq = q.copy()
        qq[i] = theta
        return pin.computeGeneralizedGravity(model, data, qq)[i]

    grid = np.linspace(-math.pi, math.pi, 721)
    vals = [g(x) for x in grid]
    # the stable equilibrium: G (on the left of H qdd + G = 0) rises through zero
    k0 = next(k for k in range(720) if vals[k] < 0 <= vals[k + 1])
    th = brentq(g, grid[k0], grid[k0 + 1], xtol=1e-14)
    stiff = (g(th + 1e-6) - g(th - 1e-6)) / 2e-6
    qq = q.copy()
    qq[i] = th
    h = pin.crba(model, data, qq)[i, i]
    return b / (2.0 * math.sqrt(h * stiff))


def test_default_viscous_gives_every_link_link_2s_damping_ratio(fixed3, hexapod4):
    zeta_ref = _damping_ratio(fixed3, "joint2", 0.2)  # the thesis's b_v on its link 2
    assert zeta_ref == pytest.approx(1.02, abs=0.005)  # the docstring's figure
    for arm in (fixed3, hexapod4):
        sim = Simulator(arm)
        for j, b in zip(arm.passive_joints, sim.viscous, strict=True):
            assert _damping_ratio(arm, j, b) == pytest.approx(zeta_ref, rel=1e-4), (arm.name, j)
    # fixed3's link 2 keeps the thesis's value; the docstring's per-joint values
    np.testing.assert_allclose(Simulator(fixed3).viscous, [0.200, 0.0203], atol=5e-5)
    np.testing.assert_allclose(Simulator(hexapod4).viscous, [0.657, 0.266, 0.147], atol=5e-4)
    # one b_v for every joint: link 3 of fixed3 ten times overdamped (the audit's figure)
    assert _damping_ratio(fixed3, "joint3", 0.2) == pytest.approx(10.0, rel=0.02)


def test_friction_takes_a_number_or_a_mapping(fixed3):
    sim = Simulator(fixed3, Effects(viscous=0.1, coulomb={"joint3": 0.003}, stiction=0.004))
    np.testing.assert_array_equal(sim.viscous, [0.1, 0.1])
    np.testing.assert_array_equal(sim.coulomb, [0.001, 0.003])  # joint2: the default
    np.testing.assert_array_equal(sim.stiction, [0.004, 0.004])
    matched = Simulator(fixed3).viscous
    sim = Simulator(fixed3, Effects(viscous={"joint3": 0.05}))
    np.testing.assert_array_equal(sim.viscous, [matched[0], 0.05])
    # each slipping joint feels its own friction
    fx = replace(
        Effects.ideal(), viscous={"joint2": 0.3, "joint3": 0.02}, coulomb=0.01, stiction=0.01
    )
    sim = Simulator(fixed3, fx)
    q = fixed3.configuration({"joint2": 1.0, "joint3": 0.5})
    run = _Run(sim, q, [], 1.0, ("joint2", "joint3"), [], 1)
    run.stuck[:] = False
    run.direction[:] = [1.0, -1.0]
    ph = run.new_phase()
    np.testing.assert_array_equal(ph.cv, [0.3, 0.02])
    np.testing.assert_array_equal(ph.bias, [-0.01, 0.01])


def test_bad_friction_is_refused_with_the_value_and_the_limit(fixed3):
    with pytest.raises(ps.RangeError, match=r"Effects.viscous\['joint2'\] = -1 must be >= 0"):
        Effects(viscous={"joint2": -1})
    with pytest.raises(ps.RangeError, match="Effects.coulomb = None must be a number"):
        Effects(coulomb=None)
    with pytest.raises(ps.RangeError, match="keys are joint names"):
        Effects(stiction={2: 0.01})
    with pytest.raises(ps.JointNameError, match="joint9"):
        Simulator(fixed3, Effects(viscous={"joint9": 0.1}))
    with pytest.raises(ps.RangeError, match="stiction at joint2 = 0.0005 N m must be >= its"):
        Simulator(fixed3, Effects(stiction={"joint2": 0.0005}))
    with pytest.raises(ps.RangeError, match="must be >= coulomb"):
        Effects(stiction=0.001, coulomb=0.002)
    with pytest.raises(
        ps.RangeError,
        match=r"Effects.viscous = None .*the modulated pendulum.s viscous friction as a number",
    ):
        ps.simulate(
            ps.ModulatedPendulum(A=32.8, alpha=1.5, inertia=0.13),
            lambda t, m: 0.0,
            0.1,
            effects=replace(Effects.ideal(), viscous=None),
        )
