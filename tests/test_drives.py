"""The tilt drives (issue 13 part 2): the harmonic drive's reflected rotor inertia N^2 J on
fixed3's tilt, and hexapod4's ball-screw legs mapped to its tilt axes.

Checked against computations of this file: the drive torque against Pinocchio's RNEA on the
URDF (no armature) plus N^2 J phi'', the legs' Jacobian by finite differences of the leg
lengths, the force each leg carries at the torque limit by virtual work.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from pin_snake.kinematics import Hexapod
from pin_snake.sim import Effects, Simulator
from pin_snake.trajectory import RampHoldTilt

#: 100:1 harmonic drive, rotor 0.14e-4 kg m^2 (200 W, 0.64 N m AC servo; drives.py)
N2J = 100.0**2 * 0.14e-4


def test_tilt_torque_includes_the_reflected_rotor_inertia(fixed3):
    traj = RampHoldTilt(math.radians(1.0), 0.4, 0.2)
    sim = Simulator(fixed3, Effects.ideal(), servo="ideal")
    q0 = fixed3.configuration({"joint2": 0.6, "joint3": 0.4})
    res = sim.run(q0, [(0.0, 1.0, traj)], 1.0)  # every brake engaged: only the tilt moves
    model = pin.buildModelFromUrdf(str(fixed3.source))  # armature 0
    data = model.createData()
    # the ideal servo's tilt acceleration: (D.1) at the recorded state (lam = 100)
    ddphi = np.array(
        [
            float(traj.ddphi(t)[0])
            - 200.0 * (v[0] - float(traj.dphi(t)[0]))
            - 1e4 * (q[0] - float(traj.phi(t)[0]))
            for t, q, v in zip(res.t, res.q, res.dq, strict=True)
        ]
    )
    assert np.abs(N2J * ddphi).max() > 5e-3  # the rotor's share is not negligible
    i = model.joints[model.getJointId("tilt")].idx_v
    for k in range(0, len(res.t), 7):
        a = np.zeros(model.nv)
        a[i] = ddphi[k]
        tau_bodies = pin.rnea(model, data, res.q[k], res.dq[k], a)[i]
        assert res.tau[k, 0] - tau_bodies == pytest.approx(N2J * ddphi[k], abs=1e-9)


def _leg_lengths(hx: Hexapod, pose: np.ndarray) -> np.ndarray:
    """Leg lengths [m] at a table pose (rx, ry, rz rotation vector about the pivot, then the
    translation x, y, z)."""
    b, p = hx.anchors()
    r = pin.exp3(pose[:3])
    return np.linalg.norm((r @ p.T).T + pose[3:] - b, axis=1)


def test_hexapod_legs_give_the_tilt_its_armature_and_limits(hexapod4):
    hx = Hexapod()
    h = 1e-6
    jac = np.column_stack(
        [(_leg_lengths(hx, h * e) - _leg_lengths(hx, -h * e)) / (2 * h) for e in np.eye(6)]
    )
    m_r = 0.14e-4 * (2 * math.pi / 0.005) ** 2  # the rotor seen along a 5 mm lead screw
    f_max = 2 * math.pi * 0.9 * 0.64 / 0.005  # rated torque through the screw
    sim = Simulator(hexapod4)
    drive = sim.drive
    np.testing.assert_allclose(drive.armature, m_r * (jac[:, :2] ** 2).sum(axis=0), rtol=1e-8)
    np.testing.assert_allclose(drive.armature, [2.233, 2.233], atol=5e-4)  # the docstring's
    np.testing.assert_allclose(drive.effort, [418.7, 367.0], atol=0.05)
    np.testing.assert_allclose(drive.velocity, [1.450, 1.383], atol=5e-4)
    # the simulator's limits are the legs', not the fixed3 drive's 64 N m in the URDF
    np.testing.assert_array_equal(sim.effort, drive.effort)
    assert hexapod4.model.effortLimit[0] == pytest.approx(64.0)
    # at each axis' limit the most loaded leg carries exactly its rated force (virtual work:
    # the wrench [moment; force] at the pivot is J^T F), with the table and the arm's weight
    weight = sum(hexapod4.model.inertias[j].mass for j in range(1, hexapod4.model.njoints))
    for axis in (0, 1):
        w = np.zeros(6)
        w[5] = weight * 9.81
        worst = 0.0
        for sign in (1.0, -1.0):
            w[axis] = sign * drive.effort[axis]
            worst = max(worst, np.abs(np.linalg.solve(jac.T, w)).max())
        assert worst == pytest.approx(f_max, rel=1e-6)
    # speed: at the limit rate about an axis the fastest leg moves at 3000 rpm x 5 mm
    np.testing.assert_allclose(np.abs(jac[:, :2]).max(axis=0) * drive.velocity, 0.25, rtol=1e-9)
