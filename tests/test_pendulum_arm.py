"""The modulated pendulum as an arm (issue 13): Pinocchio's dynamics of the built body are
(3.9)/(3.18) exactly, whatever the tilt's rate and acceleration."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.model import pendulum_arm


@pytest.mark.parametrize(
    "A, alpha, gamma, sign, inertia",
    [
        (32.8, math.radians(86.78), 0.0, 1, 0.1297),
        (5.0, -0.4, 0.7, -1, None),
        (100.0, 2.0, -1.2, 1, 2.0),
        (1.0, math.pi, 2.5, -1, 0.01),
    ],
)
def test_aba_on_the_built_arm_is_the_pendulum(A, alpha, gamma, sign, inertia):
    pend = ps.ModulatedPendulum(A=A, alpha=alpha, inertia=inertia, axis_sign=sign, gamma=gamma)
    arm = pendulum_arm(pend)
    assert arm.joint_names == ("phi", "theta") and arm.limits("theta") == (0.0, math.pi)
    m, d = arm.model, arm.model.createData()
    rng = np.random.default_rng(7)
    i_z = 1.0 if inertia is None else inertia
    for _ in range(40):
        q = rng.uniform([-1.5, 0.0], [1.5, math.pi])
        v = rng.normal(0.0, 3.0, 2)
        ddphi = rng.normal(0.0, 20.0)
        # the tilt torque that gives ddphi; no torque on the passive joint
        tau = pin.rnea(m, d, q, v, np.array([ddphi, 0.0])).copy()
        tau[1] = 0.0
        acc = pin.aba(m, d, q, v, tau)
        ref = float(pend.acceleration(q[1], v[1], q[0]))
        assert acc[1] == pytest.approx(ref, rel=1e-12, abs=1e-12 * A)
        assert acc[0] == pytest.approx(ddphi, rel=1e-12, abs=1e-12)
        mm = pin.crba(m, d, q)
        assert abs(mm[0, 1]) < 1e-14 * i_z and mm[1, 1] == pytest.approx(i_z, rel=1e-13)
        # and the tilt rate does not matter: the same state with another dphi
        v2 = np.array([rng.normal(0.0, 30.0), v[1]])
        tau2 = pin.rnea(m, d, q, v2, np.array([ddphi, 0.0])).copy()
        tau2[1] = 0.0
        assert pin.aba(m, d, q, v2, tau2)[1] == pytest.approx(ref, rel=1e-12, abs=1e-12 * A)


def test_a_non_pendulum_is_refused():
    with pytest.raises(ps.RangeError, match="takes a Subsystem, an Arm or a ModulatedPendulum"):
        ps.simulate("fixed3", lambda t, m: 0.0, 1.0)
