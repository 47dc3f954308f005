"""MJCF export (issue 14): MuJoCo as a second, independent physics engine on the same arms.

MuJoCo's mass matrix and bias forces must equal Pinocchio's ``crba`` and ``rnea(q, v, 0)`` at
random states, and a frictionless planned swing must give the same theta2(t) in MuJoCo and in
``ps.simulate(..., effects=Effects.ideal())`` to 1e-9 rad.  ``mujoco`` is in the ``test``
extra; the MuJoCo tests skip only when it is missing (the CLI tests need no MuJoCo).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.cli import main
from pin_snake.errors import ModelError, RangeError
from pin_snake.mjcf import mjcf_joint_names, simulate_mujoco, to_mjcf

#: agreement of the planned swing, MuJoCo against pin_snake's simulator [rad] (issue 14)
SWING_TOL = 1e-9
#: the same swing with the same RK4 step in both engines: only rounding differs [rad]
EXACT_TOL = 1e-12


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco")


def _fixed3_sub():
    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})


SOURCES = {
    "fixed3": lambda: ps.load("fixed3"),
    "hexapod4": lambda: ps.load("hexapod4"),
    "fixed3 joint2 free, joint3 at 30 deg": _fixed3_sub,
    "hexapod4 joints 2, 4 free, azimuth 17 deg": lambda: ps.load("hexapod4").subsystem(
        free=["joint2", "joint4"], locked={"joint3": 0.7, "azimuth": math.radians(17)}
    ),
}


def _mj_model(mujoco, source, **kw):
    return mujoco.MjModel.from_xml_string(to_mjcf(source, **kw))


def _full_m(mujoco, m, d):
    out = np.zeros((m.nv, m.nv))
    try:
        mujoco.mj_fullM(m, d, out)
    except TypeError:  # MuJoCo < 4
        mujoco.mj_fullM(m, out, d.qM)
    return out


def _worst_errors(mujoco, pm: pin.Model, m, n: int = 40, seed: int = 0):
    """Largest relative errors of MuJoCo's M and bias against crba and rnea(q, v, 0)."""
    rng = np.random.default_rng(seed)
    d, pd = mujoco.MjData(m), pm.createData()
    err_m = err_b = 0.0
    for _ in range(n):
        q = rng.uniform(pm.lowerPositionLimit, pm.upperPositionLimit)
        v = rng.normal(0.0, 2.0, pm.nv)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        h = pin.crba(pm, pd, q)
        h = np.triu(h) + np.triu(h, 1).T
        b = pin.rnea(pm, pd, q, v, np.zeros(pm.nv))
        err_m = max(err_m, np.abs(_full_m(mujoco, m, d) - h).max() / np.abs(h).max())
        err_b = max(err_b, np.abs(d.qfrc_bias - b).max() / np.abs(b).max())
    return err_m, err_b


@pytest.mark.parametrize("key", list(SOURCES))
def test_mass_matrix_and_bias_equal_pinocchio(mujoco, key):
    """Measured: both below 1e-14 relative on every source (rounding only)."""
    src = SOURCES[key]()
    m = _mj_model(mujoco, src)
    pm = src.model
    assert tuple(m.joint(i).name for i in range(m.njnt)) == tuple(pm.names[1:])
    assert mjcf_joint_names(src) == tuple(pm.names[1:])
    err_m, err_b = _worst_errors(mujoco, pm, m)
    assert err_m < 1e-10 and err_b < 1e-10, (err_m, err_b)


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_limits_gravity_and_effort_are_the_models(mujoco, name):
    arm = ps.load(name)
    m = _mj_model(mujoco, arm)
    pm = arm.model
    np.testing.assert_array_equal(m.opt.gravity, pm.gravity.linear)
    assert m.opt.gravity[2] == -9.81
    for i in range(m.njnt):
        j = pm.getJointId(m.joint(i).name)
        assert tuple(m.jnt_range[i]) == arm.limits(m.joint(i).name)
        assert m.jnt_limited[i]
        assert m.dof_armature[i] == pm.armature[pm.joints[j].idx_v]
    assert m.nu == len(arm.tilt_joints)
    for k, tilt in enumerate(arm.tilt_joints):
        lim = pm.effortLimit[pm.joints[pm.getJointId(tilt)].idx_v]
        assert tuple(m.actuator_ctrlrange[k]) == (-lim, lim)
    mass = sum(pm.inertias[j].mass for j in range(1, pm.njoints))
    assert math.isclose(float(m.body_mass.sum()), mass, rel_tol=1e-15)


def test_armature_damping_and_friction_are_copied(mujoco):
    """The embedded arms have none; a model that has them keeps them (and M includes them)."""
    pm = pin.Model(ps.load("fixed3").model)
    pm.armature = np.array([0.3, 0.02, 0.01, 0.005])
    pm.damping = np.array([0.0, 0.1, 0.2, 0.3])
    pm.friction = np.array([0.0, 0.0, 0.4, 0.5])
    m = _mj_model(mujoco, pm)
    np.testing.assert_array_equal(m.dof_armature, pm.armature)
    np.testing.assert_array_equal(m.dof_damping, pm.damping)
    np.testing.assert_array_equal(m.dof_frictionloss, pm.friction)
    err_m, err_b = _worst_errors(mujoco, pm, m, n=10)
    assert err_m < 1e-10 and err_b < 1e-10, (err_m, err_b)


def test_the_massless_gimbal_is_merged_not_weighted(mujoco):
    """MuJoCo refuses hexapod4's massless gimbal as a moving body; the export moves tilt_x
    into the table's body (two hinges in one body), which is the same chain: no mass added,
    and the M/bias test above holds to rounding on hexapod4."""
    text = to_mjcf("hexapod4")
    root = ET.fromstring(text)
    assert root.find(".//body[@name='gimbal']") is None
    table = root.find("./worldbody/body")
    assert table.get("name") == "table"
    assert [j.get("name") for j in table.findall("joint")] == ["tilt_x", "tilt_y"]
    m = mujoco.MjModel.from_xml_string(text)
    assert m.nbody == 1 + 5  # world, table, neck, link2, link3, link4
    naive = text.replace(
        '<body name="table">',
        '<body name="gimbal"><joint name="g" axis="1 0 0"/><body name="table">',
    ).replace("</worldbody>", "</body></worldbody>")
    with pytest.raises(ValueError, match="mass and inertia of moving bodies"):
        mujoco.MjModel.from_xml_string(naive)


def test_a_chain_of_massless_bodies_with_offsets_is_merged_exactly(mujoco):
    """The merge in general: two massless bodies in a row, each with a rotated and shifted
    child (the gimbal's placement is the identity), and an unaligned axis."""
    rng = np.random.default_rng(3)

    def placement():
        return pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(0.0, 0.2, 3))

    pm = pin.Model()
    pm.name = "toy"
    a = pm.addJoint(0, pin.JointModelRX(), placement(), "a")
    b = pm.addJoint(a, pin.JointModelRevoluteUnaligned(*(rng.normal(size=3))), placement(), "b")
    c = pm.addJoint(b, pin.JointModelRY(), placement(), "c")
    d = pm.addJoint(c, pin.JointModelRZ(), placement(), "d")
    for j in (c, d):
        box = pin.Inertia.FromBox(rng.uniform(0.5, 2.0), 0.3, 0.1, 0.05)
        pm.appendBodyToJoint(j, box.se3Action(placement()), pin.SE3.Identity())
    pm.lowerPositionLimit[:] = -math.pi
    pm.upperPositionLimit[:] = math.pi
    text = to_mjcf(pm)
    assert "massless bodies merged" in text
    m = mujoco.MjModel.from_xml_string(text)
    assert m.nbody == 3 and m.njnt == 4  # world, the body of a, b, c, and the body of d
    err_m, err_b = _worst_errors(mujoco, pm, m)
    assert err_m < 1e-10 and err_b < 1e-10, (err_m, err_b)


def test_bad_arguments_are_refused():
    with pytest.raises(ModelError, match="unknown model 'nosuch'"):
        to_mjcf("nosuch")
    with pytest.raises(ModelError, match="takes an arm's name"):
        to_mjcf(3.0)
    with pytest.raises(RangeError, match="timestep = 0"):
        to_mjcf("fixed3", timestep=0)
    with pytest.raises(RangeError, match="integrator = 'rk45'"):
        to_mjcf("fixed3", integrator="rk45")
    leaf = pin.Model()
    leaf.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "alone")
    with pytest.raises(ModelError, match="massless body without exactly one child"):
        to_mjcf(leaf)
    with pytest.raises(RangeError, match="theta0 = "):
        simulate_mujoco(_fixed3_sub(), ps.plan_sigmoid(_fixed3_sub(), 0.3, 0.5, 2.0), 0.1, [1, 2])
    with pytest.raises(RangeError, match=r"armature = \[0.1, 0.2\]: 1 inertia"):
        to_mjcf(_fixed3_sub(), armature=[0.1, 0.2])
    with pytest.raises(RangeError, match="armature = -1"):
        to_mjcf("fixed3", armature=-1.0)


def test_the_tilt_drives_armature_is_written_on_the_tilt_joints_only(mujoco):
    """to_mjcf(armature=): the tilt joints' armature in the document, the others the model's."""
    hexa = ps.load("hexapod4")
    drive = ps.sim.Simulator(hexa).drive.armature  # (tilt_x, tilt_y), 2.23 kg m^2 each
    m = _mj_model(mujoco, hexa, armature=drive)
    pm = hexa.model
    for i in range(m.njnt):
        name = m.joint(i).name
        want = pm.armature[pm.joints[pm.getJointId(name)].idx_v]
        if name in hexa.tilt_joints:
            want = drive[list(hexa.tilt_joints).index(name)]
        assert m.dof_armature[i] == want, name
    assert np.all(m.dof_armature[:2] > 2.0)


def _swing(sub, gamma=None, t_final=5.0):
    """The sigmoid plan 20 -> 50 deg in 4 s, then 1 s of hold, on our simulator (ideal)."""
    th0, thf = math.radians(20), math.radians(50)
    plan = ps.plan_sigmoid(sub, th0, thf, 4.0, gamma=gamma)
    assert plan.success
    res = ps.simulate(sub, plan, t_final, theta0=th0, effects=ps.Effects.ideal())
    return plan, res, th0


@pytest.mark.parametrize("substeps", [1, 4])
def test_fixed3_swing_agrees_with_mujoco(mujoco, substeps):
    """fixed3, link 2 free, joint 3 welded at 30 deg (the reduced MJCF): the tilt moves under
    the digital servo, as in benchmarks/issue14_simulate.py.  Both engines run the same servo
    (computed torque from their own M and bias, held over each 1 ms period, with the servo's
    integral of the tilt error) on the same plant (the tilt drive's 0.14 kg m^2 armature).
    ``substeps=1``: the same RK4 step, so only the dynamics differ (measured 2.0e-14 rad;
    1.3e-10 rad while the simulator started the frictionless link stuck and modelled it
    locked for the first period).  ``substeps=4``: MuJoCo's RK4 at 0.25 ms, four times finer
    than our default step, so the difference is our simulator's discretisation error at its
    default (measured 9.0e-12 rad): the default settings reach 1e-9 rad."""
    sub = _fixed3_sub()
    plan, res, th0 = _swing(sub)
    # the simulator's tilt drive has the rotor's reflected inertia (sim/drives.py): MuJoCo too
    drive = ps.sim.Simulator(sub.arm).drive.armature
    run = simulate_mujoco(sub, plan, 5.0, th0, substeps=substeps, armature=drive)
    np.testing.assert_array_equal(run.t, res.t)
    j = res.names.index("joint2")
    assert run.names == ("tilt", "joint2")
    tol = EXACT_TOL if substeps == 1 else SWING_TOL
    diff = np.abs(run.q[:, 1] - res.q[:, j]).max()
    assert diff < tol, diff
    assert np.abs(run.q[:, 0] - res.q[:, 0]).max() < tol
    assert abs(math.degrees(run.q[-1, 1]) - 50.0) < 0.01  # the plan lands, in MuJoCo too
    if substeps == 1:  # the first period's torque: the link free in both servos' models
        assert abs(res.tau[0, 0] - run.tau[0, 0]) < 1e-12 * abs(run.tau[0, 0])
        assert not [e for e in res.events if e["kind"] == "slip"]


def test_without_the_drives_armature_mujoco_drifts_apart(mujoco):
    """Without the tilt drive's armature in MuJoCo, theta2(t) drifts apart (the benchmark's
    9e-5 deg over 10 s; measured 7.0e-7 rad over these 5 s): the exact agreement above is not
    an accident of a swing the armature does not touch."""
    sub = _fixed3_sub()
    plan, res, th0 = _swing(sub)
    run = simulate_mujoco(sub, plan, 5.0, th0)
    assert np.abs(run.q[:, 1] - res.q[:, res.names.index("joint2")]).max() > 1e3 * EXACT_TOL


def test_hexapod4_swing_on_both_tilt_axes_agrees_with_mujoco(mujoco):
    """hexapod4 with the merged gimbal, tilted about gamma = 35 deg (tilt_x and tilt_y both
    move), link 2 free, joints 3 and 4 and the azimuth welded."""
    sub = ps.load("hexapod4").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    plan, res, th0 = _swing(sub, gamma=math.radians(35))
    run = simulate_mujoco(sub, plan, 5.0, th0, armature=ps.sim.Simulator(sub.arm).drive.armature)
    assert run.names == ("tilt_x", "tilt_y", "joint2")
    assert np.abs(run.q[:, 1]).max() > 1e-3  # tilt_y moves
    diff = np.abs(run.q[:, 2] - res.q[:, res.names.index("joint2")]).max()
    assert diff < SWING_TOL, diff
    assert np.abs(run.q[:, :2] - res.q[:, :2]).max() < SWING_TOL


# the CLI: `pin-snake export ARM --mjcf OUT.xml [--force] [--free J ...] [--lock J=DEG ...]`


@pytest.mark.parametrize("name", ["fixed3", "hexapod4"])
def test_export_writes_the_mjcf(tmp_path, capsys, name):
    out = tmp_path / f"{name}.xml"
    assert main(["export", name, "--mjcf", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert out.read_text() == to_mjcf(name)
    ET.fromstring(out.read_text())


def test_export_subsystem_json_and_force(tmp_path, capsys, mujoco):
    import json

    out = tmp_path / "f3.xml"
    out.write_text("old")
    args = ["export", "fixed3", "--mjcf", str(out), "--free", "joint2", "--lock", "joint3=30"]
    assert main([*args, "--force", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["joints"] == ["tilt", "joint2"] and rep["welded"] == ["azimuth", "joint3"]
    assert out.read_text() == to_mjcf(_fixed3_sub())
    assert mujoco.MjModel.from_xml_path(str(out)).nq == 2


def test_export_makes_a_missing_folder_as_every_output_option_does(tmp_path, capsys):
    out = tmp_path / "new" / "x.xml"
    assert main(["export", "fixed3", "--mjcf", str(out)]) == 0
    assert out.read_text() == to_mjcf("fixed3")
    # a refused export makes no folder
    assert main(["export", "nosuch", "--mjcf", str(tmp_path / "no" / "x.xml")]) == 2
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize(
    "argv,expected",
    [
        ("export nosuch --mjcf {d}/x.xml", "unknown model 'nosuch'"),
        ("export fixed3 --mjcf {d}/exists.xml", "exists; --force replaces it"),
        ("export fixed3 --mjcf {d}/afile.txt/x.xml", "afile.txt is a file, not a folder"),
        ("export fixed3 --mjcf {d} --force", "is a folder; give a file name"),
        ("export fixed3 --mjcf {d}/x.xml --lock joint3=30", "--lock needs --free"),
        ("export fixed3 --mjcf {d}/x.xml --free tilt", "'tilt' is a tilt joint"),
        ("export fixed3 --mjcf {d}/x.xml --free joint2 --lock joint3=400", "outside its range"),
        ("export fixed3 --mjcf {d}/x.xml --timestep 0", "timestep = 0.0 s must be > 0"),
    ],
)
def test_export_bad_input_gets_one_clear_line(tmp_path, capsys, argv, expected):
    (tmp_path / "exists.xml").write_text("mine")
    (tmp_path / "afile.txt").write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    rc = main(argv.format(d=tmp_path).split())
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == "", (rc, cap)
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and expected.format(d=tmp_path) in lines[0], cap.err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "exists.xml").read_text() == "mine"
