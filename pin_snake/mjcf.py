"""MJCF export: the arms (or a braked subsystem) as a MuJoCo model, a second physics engine.

:func:`to_mjcf` writes one MuJoCo body per Pinocchio joint, straight from the Pinocchio model,
so the inertias are Pinocchio's (the links joined by fixed joints already merged, as
``buildReducedModel`` merges locked links): the masses, centres of mass and rotational
inertias, the joint axes and placements, the position limits, the armature, damping and
Coulomb friction, and the gravity vector are copied to full double precision (``repr``), and
the rotational inertia is diagonalised here (numpy's ``eigh``), so MuJoCo's compiler has
nothing to round.  MuJoCo's mass matrix and bias forces then equal Pinocchio's ``crba`` and
``rnea(q, v, 0)`` to rounding (``tests/test_mjcf.py`` checks 1e-10 relative).

**Massless bodies.**  MuJoCo refuses a moving body without mass ("mass and inertia of moving
bodies must be larger than mjMINVAL"); hexapod4's ``gimbal``, between ``tilt_x`` and
``tilt_y``, is one.  It is merged, not weighted: a massless body's joint moves into its only
child body, which then carries both hinges (MuJoCo applies the joints of one body in order,
each about its own axis and anchor in the body frame), with the earlier joint's axis and anchor
re-expressed in the child's frame.  That is the same kinematic chain, so the dynamics are
unchanged exactly (not to a tolerance, as a small dummy mass would be); only the gimbal's frame
has no MuJoCo body.

Other frames of a body (links fused by fixed or locked joints, such as ``link1`` on the
azimuth body) become ``<site>`` elements of that name.  The visual boxes, cylinders and spheres
become geoms without contacts (``contype`` and ``conaffinity`` 0: the nested channels overlap
by design) and without mass (``inertiafromgeom="false"``).  Each tilt joint gets a ``<motor>``
of gear 1 limited to its URDF effort.  Only revolute and prismatic joints of one degree of
freedom are exported, as :func:`pin_snake.load` accepts.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from .errors import ModelError, RangeError
from .model import Arm, Subsystem, load

__all__ = ["to_mjcf", "mjcf_joint_names", "simulate_mujoco", "MujocoRun"]

#: integrators MuJoCo accepts in ``<option integrator=...>``
INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")


@dataclass
class _Joint:
    """One MuJoCo joint of a body: name, kind, axis and anchor in the body frame, limits."""

    name: str
    kind: str  # "hinge" or "slide"
    axis: np.ndarray
    pos: np.ndarray
    jid: int  # Pinocchio joint index


@dataclass
class _Body:
    """One MuJoCo body: the Pinocchio joint(s) it carries and its placement in its parent."""

    jid: int  # the last Pinocchio joint of the body (its inertia and geometry are the body's)
    placement: pin.SE3
    joints: list[_Joint] = field(default_factory=list)
    children: list[_Body] = field(default_factory=list)


def _f(x: float) -> str:
    """A float in its shortest exact form (``repr``), -0 written as 0."""
    x = float(x)
    if not math.isfinite(x):
        raise ModelError(f"cannot write the non-finite number {x!r} to MJCF")
    return "0" if x == 0.0 else repr(x)


def _vec(v) -> str:
    return " ".join(_f(x) for x in np.asarray(v, float).ravel())


def _quat(rot: np.ndarray) -> str | None:
    """MJCF ``quat`` (w x y z) of a rotation matrix, or None for the identity."""
    if np.array_equal(rot, np.eye(3)):
        return None
    x, y, z, w = pin.Quaternion(np.asarray(rot, float)).coeffs()
    return _vec((w, x, y, z))


def _pose(m: pin.SE3) -> str:
    """``pos="..." quat="..."`` attributes of a placement (each omitted when trivial)."""
    out = ""
    if np.any(m.translation != 0.0):
        out += f' pos="{_vec(m.translation)}"'
    q = _quat(m.rotation)
    if q is not None:
        out += f' quat="{q}"'
    return out


def _is_massless(inertia: pin.Inertia) -> bool:
    return inertia.mass == 0.0 and not np.any(inertia.inertia)


def _joint_axes(model: pin.Model) -> dict[int, tuple[str, np.ndarray]]:
    """Kind and unit axis (joint frame) of every joint, from its motion subspace at q = 0."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    out = {}
    for j in range(1, model.njoints):
        jm = model.joints[j]
        s = np.asarray(data.joints[j].S, float).reshape(6, -1)
        lin, ang = s[:3, 0], s[3:, 0]
        if jm.nq != 1 or jm.nv != 1 or (np.any(lin) and np.any(ang)):
            raise ModelError(
                f"joint {model.names[j]!r} ({jm.shortname()}) is not a revolute or prismatic "
                "joint of one degree of freedom; MJCF export takes only those"
            )
        kind, axis = ("hinge", ang) if np.any(ang) else ("slide", lin)
        out[j] = (kind, axis / np.linalg.norm(axis))
    return out


def _tree(model: pin.Model, geom_joints: set[int]) -> tuple[list[_Body], list[str]]:
    """MuJoCo bodies of the model, massless bodies merged into their only child.

    Returns:
        (the root bodies, the names of the merged massless bodies: their BODY frame's name,
        or their joint's when they have none).
    """
    axes = _joint_axes(model)
    frames = _body_names(model)
    merged: list[str] = []
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[model.parents[j]].append(j)

    def build(j: int, inherited: list[_Joint], placement: pin.SE3) -> _Body:
        kind, axis = axes[j]
        joints = [*inherited, _Joint(model.names[j], kind, axis, np.zeros(3), j)]
        if _is_massless(model.inertias[j]):
            if len(children[j]) != 1 or j in geom_joints:
                raise ModelError(
                    f"joint {model.names[j]!r} carries a massless body "
                    + ("with geometry" if j in geom_joints else "without exactly one child")
                    + "; MuJoCo needs mass on every moving body, and it cannot be merged"
                )
            merged.append(frames[j][0][0] if frames.get(j) else f"the body of {model.names[j]}")
            k = children[j][0]
            pk = model.jointPlacements[k]
            rt = pk.rotation.T
            moved = [
                _Joint(jt.name, jt.kind, rt @ jt.axis, rt @ (jt.pos - pk.translation), jt.jid)
                for jt in joints
            ]
            return build(k, moved, placement * pk)
        body = _Body(j, placement, joints)
        body.children = [build(k, [], model.jointPlacements[k]) for k in children[j]]
        return body

    return [build(k, [], model.jointPlacements[k]) for k in children[0]], merged


def _body_names(model: pin.Model) -> dict[int, list[tuple[str, pin.SE3]]]:
    """BODY frames of each joint, in model order, with their placement in the joint frame."""
    out: dict[int, list[tuple[str, pin.SE3]]] = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint > 0:
            out.setdefault(f.parentJoint, []).append((f.name, f.placement))
    return out


def _inertial(inertia: pin.Inertia) -> str:
    """``<inertial>`` of a Pinocchio inertia (centre of mass, mass, principal inertia)."""
    c, mass, rot = inertia.lever, inertia.mass, np.asarray(inertia.inertia, float)
    off = rot - np.diag(np.diag(rot))
    if not np.any(off):
        return f'<inertial pos="{_vec(c)}" mass="{_f(mass)}" diaginertia="{_vec(np.diag(rot))}"/>'
    vals, vecs = np.linalg.eigh(rot)
    if np.linalg.det(vecs) < 0:
        vecs[:, 2] = -vecs[:, 2]
    return (
        f'<inertial pos="{_vec(c)}" quat="{_quat(vecs)}" mass="{_f(mass)}" '
        f'diaginertia="{_vec(vals)}"/>'
    )


def _joint_xml(model: pin.Model, jt: _Joint, armature: dict[str, float]) -> str:
    iq, iv = model.joints[jt.jid].idx_q, model.joints[jt.jid].idx_v
    lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
    attrs = f'name={quoteattr(jt.name)} type="{jt.kind}" axis="{_vec(jt.axis)}"'
    if np.any(jt.pos):
        attrs += f' pos="{_vec(jt.pos)}"'
    if math.isfinite(lo) and math.isfinite(hi) and max(abs(lo), abs(hi)) < 1e10:
        attrs += f' limited="true" range="{_f(lo)} {_f(hi)}"'
    else:
        attrs += ' limited="false"'
    for attr, arr in (
        ("armature", model.armature),
        ("damping", model.damping),
        ("frictionloss", model.friction),
    ):
        value = armature.get(jt.name, arr[iv]) if attr == "armature" else arr[iv]
        attrs += f' {attr}="{_f(value)}"'
    return f"<joint {attrs}/>"


def _geom_xml(go, placement: pin.SE3, used: set[str]) -> str | None:
    """A contact-free visual geom for a box, cylinder or sphere (None for other shapes)."""
    g = go.geometry
    kind = type(g).__name__
    if kind == "Box":
        size = _vec(np.asarray(g.halfSide, float))
        gtype = "box"
    elif kind == "Cylinder":
        size = f"{_f(g.radius)} {_f(g.halfLength)}"
        gtype = "cylinder"
    elif kind == "Sphere":
        size, gtype = _f(g.radius), "sphere"
    else:
        return None
    name, k = go.name, 1
    while name in used:
        name, k = f"{go.name}_{k}", k + 1
    used.add(name)
    rgba = " ".join(f"{x:.4g}" for x in np.clip(np.asarray(go.meshColor, float), 0.0, 1.0))
    return (
        f'<geom name={quoteattr(name)} type="{gtype}" size="{size}"{_pose(placement)} '
        f'rgba="{rgba}"/>'
    )


def _write_body(model, body: _Body, frames, geoms, used, lines, depth, armature) -> None:
    pad = "  " * depth
    names = frames.get(body.jid, [])
    main = next((n for n, p in names if p.isIdentity()), names[0][0] if names else None)
    name = main or model.names[body.jid]
    lines.append(f"{pad}<body name={quoteattr(name)}{_pose(body.placement)}>")
    lines.append(f"{pad}  {_inertial(model.inertias[body.jid])}")
    lines.extend(f"{pad}  {_joint_xml(model, jt, armature)}" for jt in body.joints)
    for fname, p in names:
        if fname != name:
            lines.append(f"{pad}  <site name={quoteattr(fname)}{_pose(p)}/>")
    for go in geoms.get(body.jid, []):
        g = _geom_xml(go, go.placement, used)
        if g is not None:
            lines.append(f"{pad}  {g}")
    for child in body.children:
        _write_body(model, child, frames, geoms, used, lines, depth + 1, armature)
    lines.append(f"{pad}</body>")


def _source(model) -> tuple[str, pin.Model, pin.GeometryModel | None, tuple[str, ...], str]:
    """(name, Pinocchio model, visual model, tilt joints, note) of what ``to_mjcf`` takes."""
    if isinstance(model, (str, Path)):
        model = load(model)
    if isinstance(model, Subsystem):
        locks = ", ".join(f"{n} = {math.degrees(v):.6g} deg" for n, v in model.locked.items())
        note = f"{model.arm.name}, free {', '.join(model.free_joints) or 'none'}; locked {locks}"
        return model.arm.name, model.model, model.visual_model, model.tilt_joints, note
    if isinstance(model, Arm):
        return model.name, model.model, model.visual_model, model.tilt_joints, model.name
    if isinstance(model, pin.Model):
        return model.name or "model", model, None, (), model.name or "a Pinocchio model"
    raise ModelError(
        "to_mjcf() takes an arm's name or URDF path, an Arm, a Subsystem or a pinocchio.Model, "
        f"got {type(model).__name__}"
    )


def to_mjcf(
    model,
    *,
    timestep: float = 1e-3,
    integrator: str = "RK4",
    geometry: bool = True,
    armature=None,
) -> str:
    """The MJCF text of an arm or a braked subsystem (see the module docstring).

    Args:
        model: an embedded arm's name (``"fixed3"``, ``"hexapod4"``) or a URDF path, an
            :class:`~pin_snake.model.Arm` (every joint moves), a
            :class:`~pin_snake.model.Subsystem` (its reduced model: the locked joints are
            welded at their lock angles, exactly as Pinocchio's ``buildReducedModel`` does), or
            a ``pinocchio.Model``.
        timestep: MuJoCo's ``<option timestep>`` [s], > 0.
        integrator: MuJoCo's integrator, one of ``"Euler"``, ``"RK4"``, ``"implicit"``,
            ``"implicitfast"``.
        geometry: write the visual boxes, cylinders and spheres as contact-free geoms.
        armature: the tilt joints' armature [kg m^2], shape (n_tilt,), in place of the
            model's (None: the model's; the URDF's is 0).  The simulator's tilt drive has the
            rotor's reflected inertia (``ps.sim.Simulator(arm).drive.armature``, sim/drives.py):
            pass it for a MuJoCo model of the plant ``ps.simulate`` runs.

    Returns:
        The MJCF document (UTF-8 text).  Its joints have the Pinocchio model's names and order
        (:func:`mjcf_joint_names`); angles are in radians (``<compiler angle="radian">``).

    Raises:
        ModelError: an unknown arm, a joint MJCF export does not take, a massless body that
            cannot be merged, or a non-finite number in the model.
        RangeError: a bad ``timestep`` or ``integrator``.
    """
    if not (isinstance(timestep, (int, float)) and math.isfinite(timestep) and timestep > 0):
        raise RangeError(f"timestep = {timestep!r} s must be > 0 and finite")
    if integrator not in INTEGRATORS:
        raise RangeError(f"integrator = {integrator!r}: one of {', '.join(INTEGRATORS)}")
    name, pmodel, visual, tilt, note = _source(model)
    tilt_arm = _tilt_armature(pmodel, tilt, armature)
    geoms: dict[int, list] = {}
    if geometry and visual is not None:
        for go in visual.geometryObjects:
            geoms.setdefault(go.parentJoint, []).append(go)
    bodies, merged = _tree(pmodel, {j for j, gs in geoms.items() if gs})
    lines = [
        f"<mujoco model={quoteattr(name)}>",
        f"  <!-- generated by pin_snake.mjcf from {_comment(note)}; do not edit -->",
        *(
            [f"  <!-- massless bodies merged into their child: {_comment(', '.join(merged))} -->"]
            if merged
            else []
        ),
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{_f(timestep)}" integrator="{integrator}" '
        f'gravity="{_vec(pmodel.gravity.linear)}"/>',
        '  <default><geom contype="0" conaffinity="0" group="1"/></default>',
        "  <worldbody>",
    ]
    used: set[str] = set()
    frames = _body_names(pmodel)
    for body in bodies:
        _write_body(pmodel, body, frames, geoms, used, lines, 2, tilt_arm)
    lines.append("  </worldbody>")
    motors = [n for n in tilt if pmodel.existJointName(n)]
    if motors:
        lines.append("  <actuator>")
        for n in motors:
            lim = float(pmodel.effortLimit[pmodel.joints[pmodel.getJointId(n)].idx_v])
            limits = (
                f'ctrllimited="true" ctrlrange="{_f(-lim)} {_f(lim)}"'
                if 0 < lim < 1e10
                else 'ctrllimited="false"'
            )
            lines.append(f'    <motor name={quoteattr(n)} joint={quoteattr(n)} gear="1" {limits}/>')
        lines.append("  </actuator>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def _comment(text: str) -> str:
    return text.replace("--", "- -")


def mjcf_joint_names(model) -> tuple[str, ...]:
    """The joints of :func:`to_mjcf`'s model, in MuJoCo's (and Pinocchio's) order.

    Args:
        model: what :func:`to_mjcf` takes.

    Returns:
        Joint names: MuJoCo's ``qpos`` and ``qvel`` (one entry each) are in this order, the
        order of the Pinocchio model's configuration vector.
    """
    _, pmodel, _, _, _ = _source(model)
    return tuple(pmodel.names[1:])


@dataclass(frozen=True)
class MujocoRun:
    """A run of :func:`simulate_mujoco`: MuJoCo's states at the control ticks.

    Attributes:
        t: tick times [s], shape (n,).
        q: joint positions [rad], shape (n, nq), in the order of ``names``.
        dq: joint velocities [rad/s], shape (n, nq).
        tau: tilt torque held over the period that starts at each tick [N m], shape
            (n, n_tilt) (the last row repeats the one before).
        names: joint names, MuJoCo's (and Pinocchio's) order.
        wall_time_s: wall time of the loop [s].
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    names: tuple[str, ...]
    wall_time_s: float


def simulate_mujoco(
    sub: Subsystem,
    trajectory,
    t_final: float,
    theta0=None,
    *,
    dt: float = 1e-3,
    lam: float = 100.0,
    substeps: int = 1,
    armature=None,
) -> MujocoRun:
    """Run a tilt trajectory on MuJoCo: the reduced MJCF of ``sub`` under the digital servo.

    The servo is the simulator's (``pin_snake.simulate`` with ``servo="digital"`` and exact
    measurements): at each tick the computed torque (3.7) with the feedback (D.1), from
    MuJoCo's own mass matrix and bias forces (``mj_forward``, ``mj_fullM``, ``qfrc_bias``),
    with the period's mean acceleration fed forward and the servo's integral torque of the
    tilt error (:func:`_held_torque`), is held over the period (the tilt motors,
    clamped to the URDF effort) while MuJoCo takes ``substeps`` steps of its integrator
    (RK4).  Nothing else of the simulator (friction, sensors, events, the velocity limit) is
    modelled.  Needs the ``mujoco`` package (the ``test`` and ``bench`` extras).

    Args:
        sub: the braked subsystem; its locked joints are welded (:func:`to_mjcf`).
        trajectory: a tilt trajectory with ``phi``, ``dphi`` [rad, rad/s] (each returning
            shape (n_tilt,)) and optionally ``duration`` [s], such as a ``Plan``.
        t_final: simulated time [s], > 0.
        theta0: initial angles of the free joints [rad]: a number or a sequence in the order
            of ``sub.free_joints`` (default 0, folded).  The tilt starts at 0, everything at
            rest.
        dt: control period [s].
        lam: servo gain lambda of (D.1) [1/s].
        substeps: MuJoCo integrator steps per control period.
        armature: the tilt dofs' reflected drive inertia [kg m^2], shape (n_tilt,), written
            into the MJCF (:func:`to_mjcf`); default the URDF's, 0.  ``ps.simulate``'s plant
            and servo have the tilt drive's (``ps.sim.Simulator(sub.arm).drive.armature``,
            0.14 kg m^2 on fixed3): without it theta2(t) of a 10 s run differs by 9e-5 deg;
            with it, and ``Effects.ideal()`` there, by 2e-14 rad (``tests/test_mjcf.py``).

    Returns:
        The :class:`MujocoRun`, with ``round(t_final / dt) + 1`` ticks.

    Raises:
        ModelError: ``mujoco`` is not installed.
        RangeError: a number out of range.
    """
    _check_run(sub, t_final, dt, lam, substeps)
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - the extras install it
        raise ModelError("simulate_mujoco needs mujoco: pip install 'pin-snake[bench]'") from exc
    xml = to_mjcf(sub, timestep=dt / substeps, geometry=False, armature=armature)
    m = mujoco.MjModel.from_xml_string(xml)
    nt, nv = len(sub.tilt_joints), m.nv
    d = mujoco.MjData(m)
    d.qpos[nt:] = _initial(sub, theta0)
    dur = float(getattr(trajectory, "duration", math.inf))
    n = int(round(t_final / dt))
    q, dq, tau = np.empty((n + 1, nv)), np.empty((n + 1, nv)), np.empty((n + 1, nt))
    mm, tau_i = np.zeros((nv, nv)), np.zeros(nt)  # tau_i: the servo's integral [N m]
    limited = m.actuator_ctrllimited.astype(bool)
    lo = np.where(limited, m.actuator_ctrlrange[:, 0], -np.inf)
    hi = np.where(limited, m.actuator_ctrlrange[:, 1], np.inf)
    wall = time.perf_counter()
    for k in range(n + 1):
        q[k], dq[k] = d.qpos, d.qvel
        if k == n:
            tau[k] = tau[k - 1] if k else 0.0
            break
        tl = min(k * dt, dur)
        phi = np.atleast_1d(np.asarray(trajectory.phi(tl), float))
        dphi = np.atleast_1d(np.asarray(trajectory.dphi(tl), float))
        nxt = np.atleast_1d(np.asarray(trajectory.dphi(min(tl + dt, dur)), float))
        a = (nxt - dphi) / dt - 2 * lam * (d.qvel[:nt] - dphi) - lam * lam * (d.qpos[:nt] - phi)
        mujoco.mj_forward(m, d)
        _full_mass_matrix(mujoco, m, d, mm)
        tau[k] = _held_torque(mm, d.qfrc_bias, a, tau_i, (lo, hi), dt, lam, d.qpos[:nt] - phi)
        d.ctrl[:] = tau[k]
        for _ in range(int(substeps)):
            mujoco.mj_step(m, d)
    wall = time.perf_counter() - wall
    names = tuple(m.joint(i).name for i in range(m.njnt))
    return MujocoRun(np.arange(n + 1) * dt, q, dq, tau, names, wall)


def _initial(sub: Subsystem, theta0) -> np.ndarray:
    """The free joints' initial angles [rad], shape (n_free,), from a number or a sequence."""
    n = len(sub.free_joints)
    try:
        return np.broadcast_to(np.asarray(0.0 if theta0 is None else theta0, float), n)
    except (TypeError, ValueError) as exc:
        raise RangeError(
            f"theta0 = {theta0!r}: a number or {n} angles [rad], one per free joint "
            f"({', '.join(sub.free_joints)})"
        ) from exc


def _check_run(sub, t_final: float, dt: float, lam: float, substeps: int) -> None:
    """Refuse (RangeError) a non-Subsystem, times or gain not > 0, or a bad substeps count."""
    if not isinstance(sub, Subsystem):
        raise RangeError(
            f"simulate_mujoco() takes a Subsystem (arm.subsystem(free=..., locked=...)), got "
            f"{type(sub).__name__}"
        )
    if not all(math.isfinite(x) and x > 0 for x in (t_final, dt, lam)) or not (
        int(substeps) == substeps >= 1
    ):
        raise RangeError(
            f"t_final = {t_final!r} s, dt = {dt!r} s, lam = {lam!r} 1/s must be > 0 and "
            f"finite, substeps = {substeps!r} a positive integer"
        )


def _computed_torque(mm: np.ndarray, bias: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Tilt torque (3.7) that gives the tilt joints the acceleration ``a`` (free joints unforced).

    Args:
        mm: mass matrix, shape (nv, nv), tilt joints first.
        bias: bias forces (Coriolis, centrifugal, gravity), shape (nv,).
        a: tilt accelerations [rad/s^2], shape (n_tilt,).

    Returns:
        Tilt torques [N m], shape (n_tilt,).
    """
    nt = len(a)
    if mm.shape[0] == nt:
        return mm @ a + bias
    # the free joints' accelerations that the tilt's acceleration implies
    aff = -np.linalg.solve(mm[nt:, nt:], mm[nt:, :nt] @ a + bias[nt:])
    return mm[:nt, :nt] @ a + mm[:nt, nt:] @ aff + bias[:nt]


def _tilt_armature(pmodel: pin.Model, tilt, armature) -> dict[str, float]:
    """{tilt joint: armature [kg m^2]} to write in place of the model's ({} for None)."""
    if armature is None:
        return {}
    names = [n for n in tilt if pmodel.existJointName(n)]
    arm_t = np.asarray(armature, float)
    if arm_t.shape != (len(names),) or not (np.isfinite(arm_t).all() and (arm_t >= 0).all()):
        raise RangeError(
            f"armature = {armature!r}: {len(names)} inertia(s) >= 0 [kg m^2], one per tilt joint"
        )
    return dict(zip(names, arm_t.tolist(), strict=True))


def _held_torque(mm, bias, a, tau_i, limits, dt, lam, err) -> np.ndarray:
    """The servo's torque for one period [N m], and its integral's update (sim/servo.py).

    Args:
        mm: mass matrix, shape (nv, nv), tilt joints first.
        bias: bias forces, shape (nv,).
        a: the tilt accelerations (D.1) asks for [rad/s^2], shape (nt,).
        tau_i: the integral torque [N m], shape (nt,); unless the torque is clipped it takes
            -k_i dt m_eff err with k_i = lam^3 / 10 (updated in place).
        limits: (lower, upper) torque limits [N m].
        dt: control period [s].
        lam: servo gain [1/s].
        err: the tilt error [rad], shape (nt,).

    Returns:
        (3.7) for ``a`` plus ``tau_i``, clipped to ``limits``.
    """
    raw = _computed_torque(mm, bias, a) + tau_i
    out = np.clip(raw, *limits)
    if np.array_equal(out, raw):
        tau_i -= (0.1 * lam**3 * dt) * (_effective_inertia(mm, len(a)) @ err)
    return out


def _effective_inertia(mm: np.ndarray, nt: int) -> np.ndarray:
    """The tilt's effective inertia with the free joints unforced [kg m^2], shape (nt, nt).

    The Schur complement M_tt - M_tf M_ff^-1 M_ft of the mass matrix ``mm`` (tilt first).
    """
    if mm.shape[0] == nt:
        return mm.copy()
    return mm[:nt, :nt] - mm[:nt, nt:] @ np.linalg.solve(mm[nt:, nt:], mm[nt:, :nt])


def _full_mass_matrix(mujoco, m, d, out: np.ndarray) -> None:
    """MuJoCo's dense mass matrix into ``out`` (mj_fullM's signature changed in 3.x-4.x)."""
    try:
        mujoco.mj_fullM(m, d, out)
    except TypeError:  # MuJoCo < 4: mj_fullM(m, dst, qM)
        mujoco.mj_fullM(m, out, d.qM)
