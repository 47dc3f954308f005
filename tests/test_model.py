"""Loading, brakes as locked joints, and the exact terms' sign convention."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.errors import JointNameError, ModelError, RangeError

from .conftest import REPO


def test_embedded_models_have_their_roles(fixed3, hexapod4):
    assert fixed3.tilt_joints == ("tilt",)
    assert fixed3.passive_joints == ("joint2", "joint3")
    assert hexapod4.tilt_joints == ("tilt_x", "tilt_y")
    assert hexapod4.passive_joints == ("joint2", "joint3", "joint4")
    # brake ratings are the joints' effort limits (6.2)
    eff = [
        hexapod4.model.effortLimit[hexapod4.model.joints[hexapod4.joint_id(j)].idx_v]
        for j in hexapod4.passive_joints
    ]
    np.testing.assert_allclose(eff, [50.0, 20.0, 12.0])
    # drive: 0.64 N m x 100, 3000 rpm / 100
    i = fixed3.model.joints[fixed3.joint_id("tilt")].idx_v
    assert math.isclose(fixed3.model.effortLimit[i], 64.0)
    assert math.isclose(fixed3.model.velocityLimit[i], 3000 * 2 * math.pi / 60 / 100)
    assert len(fixed3.visual_model.geometryObjects) > 10


def test_load_by_path_equals_load_by_name(fixed3):
    arm = ps.load(REPO / "pin_snake" / "models" / "data" / "fixed3.urdf")
    q = fixed3.configuration(tilt=0.01, joint2=0.3)
    np.testing.assert_allclose(
        pin.crba(arm.model, arm.model.createData(), q),
        pin.crba(fixed3.model, fixed3.model.createData(), q),
        rtol=1e-15,
    )


def test_load_errors(tmp_path):
    with pytest.raises(ModelError, match="unknown model 'fixed4'.*fixed3, hexapod4"):
        ps.load("fixed4")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="cannot parse URDF"):
        ps.load(bad)
    text = (REPO / "pin_snake" / "models" / "data" / "fixed3.urdf").read_text()
    # strip the inertial of link2 (it has geometry): missing inertia is an error
    start = text.index('<link name="link2">')
    i0 = text.index("<inertial>", start)
    i1 = text.index("</inertial>", start) + len("</inertial>")
    noinertia = tmp_path / "noinertia.urdf"
    noinertia.write_text(text[:i0] + text[i1:])
    with pytest.raises(ModelError, match="joint2.*mass 0"):
        ps.load(noinertia)
    norole = tmp_path / "norole.urdf"
    norole.write_text(text.replace('name="tilt"', 'name="pitch"'))
    with pytest.raises(ModelError, match="no tilt joint"):
        ps.load(norole)
    with pytest.raises(ModelError, match="cannot read"):
        ps.load(tmp_path / "missing.urdf")


def test_subsystem_errors(fixed3):
    with pytest.raises(JointNameError, match="no joint 'joint7'.*tilt, azimuth, joint2, joint3"):
        fixed3.subsystem(free=["joint7"])
    with pytest.raises(
        RangeError, match=r"joint3 = .* \(200.0 deg\) is outside its range .*\[0, 180\] deg"
    ):
        fixed3.subsystem(free=["joint2"], locked={"joint3": math.radians(200)})
    with pytest.raises(RangeError, match="tilt joint"):
        fixed3.subsystem(free=["tilt"])
    with pytest.raises(RangeError, match="both free and locked"):
        fixed3.subsystem(free=["joint2"], locked={"joint2": 0.1})
    sub = fixed3.subsystem(free=["joint2"])
    with pytest.raises(RangeError, match=r"shape \(3,\).*needs shape \(2,\)"):
        sub.terms(np.zeros(3), np.zeros(2))
    with pytest.raises(RangeError, match="exactly one free joint"):
        fixed3.subsystem(free=["joint2", "joint3"]).pendulum()


def test_locked_joints_stay_at_their_angles(fixed3):
    lock = math.radians(30)
    sub = fixed3.subsystem(free=["joint2"], locked={"joint3": lock})
    assert sub.locked == {"azimuth": 0.0, "joint3": lock}
    q = np.array([0.02, 1.1])
    full = sub.full_configuration(q)
    assert full[fixed3.model.joints[fixed3.joint_id("joint3")].idx_q] == lock
    # the reduced model's kinematics equal the full model's at the lock angle
    fid_r = sub.model.getFrameId("link3")
    fid_f = fixed3.model.getFrameId("link3")
    dr, df = sub.model.createData(), fixed3.model.createData()
    pin.framesForwardKinematics(sub.model, dr, q)
    pin.framesForwardKinematics(fixed3.model, df, full)
    np.testing.assert_allclose(dr.oMf[fid_r].homogeneous, df.oMf[fid_f].homogeneous, atol=1e-15)


def test_terms_follow_the_thesis_convention(sub_fixed3):
    """H qdd + F + G = tau with F, G on the left, as (3.1): equal to rnea."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = np.r_[rng.uniform(-0.2, 0.2), rng.uniform(0, math.pi)]
        dq, ddq = rng.normal(size=2), rng.normal(size=2)
        h, f, g = sub_fixed3.terms(q, dq)
        tau = pin.rnea(sub_fixed3.model, sub_fixed3.model.createData(), q, dq, ddq)
        np.testing.assert_allclose(h @ ddq + f + g, tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(h, h.T, rtol=0, atol=0)
        assert np.linalg.eigvalsh(h).min() > 0
        # forward dynamics inverts it
        np.testing.assert_allclose(
            sub_fixed3.forward_dynamics(q, dq, tau), ddq, rtol=1e-10, atol=1e-10
        )


def test_gravity_sign_gives_positive_A(sub_fixed3):
    """DESIGN 2: tilting by +phi accelerates the link by +A sin(theta) sin(phi)."""
    th = math.radians(90)
    q = np.array([math.radians(1.0), th])
    acc = sub_fixed3.free_acceleration(q, np.zeros(2), [0.0])[0]
    pend = sub_fixed3.pendulum()
    assert acc > 0
    np.testing.assert_allclose(acc, pend.A * math.sin(th + pend.alpha) * math.sin(q[0]), rtol=1e-12)


def test_free_acceleration_is_the_second_row_of_the_dynamics(hexapod4):
    """(3.6)/(3.14): imposing the tilt accelerations and applying tilt_torque reproduces aba."""
    sub = hexapod4.subsystem(free=["joint2", "joint3"], locked={"joint4": 0.4})
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = np.r_[rng.uniform(-0.05, 0.05, 2), rng.uniform(0, math.pi, 2)]
        dq = rng.normal(size=4)
        ddphi = rng.normal(size=2)
        tau = np.r_[sub.tilt_torque(q, dq, ddphi), 0.0, 0.0]
        ddq = sub.forward_dynamics(q, dq, tau)
        np.testing.assert_allclose(ddq[:2], ddphi, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(
            ddq[2:], sub.free_acceleration(q, dq, ddphi), rtol=1e-10, atol=1e-10
        )


def test_configuration_helpers(fixed3):
    q = fixed3.configuration(joint2=1.0, tilt=0.01)
    assert fixed3.angles(q)["joint2"] == 1.0
    sub = fixed3.subsystem(free=["joint2"])
    np.testing.assert_array_equal(sub.configuration(joint2=0.5), [0.0, 0.5])
    with pytest.raises(JointNameError, match="does not move in this subsystem"):
        sub.configuration(joint3=0.5)
    with pytest.raises(RangeError, match=r"tilt = .* outside its range"):
        fixed3.configuration(tilt=1.0)


@pytest.mark.parametrize("free", [["joint2"], ["joint2", "joint3"], ["joint2", "joint3", "joint4"]])
def test_free_acceleration_every_size(hexapod4, free):
    """The 1-, 2- and n-link solve paths of (3.14) agree with a plain solve of (3.1)."""
    sub = hexapod4.subsystem(free=free)
    rng = np.random.default_rng(len(free))
    for _ in range(5):
        q = np.r_[rng.uniform(-0.05, 0.05, 2), rng.uniform(0, math.pi, len(free))]
        dq = rng.normal(size=sub.nq)
        ddphi = rng.normal(size=2)
        tau_f = rng.normal(size=len(free))
        h, f, g = sub.terms(q, dq)
        expect = np.linalg.solve(h[2:, 2:], tau_f - h[2:, :2] @ ddphi - f[2:] - g[2:])
        np.testing.assert_allclose(
            sub.free_acceleration(q, dq, ddphi, tau_f), expect, rtol=1e-10, atol=1e-12
        )
