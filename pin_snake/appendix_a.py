"""Appendix A: the closed-form dynamics of the 2-link arm (A.1)-(A.7), from DH parameters.

An implementation independent of Pinocchio: the URDF is read with yourdfpy, the links are
composed with numpy (joints not in the 2-DOF system locked at given angles), and the
closed forms are evaluated.  The tests hold Pinocchio's terms against these.

DH frames (fixed tilt axis horizontal through the pivot):

* Z0 is the tilt axis (-x on pin_snake's arms).  Frame 1 has Z1 on the joint-2 axis,
  X1 = Z1 x Z0 (horizontal, normal to Z0 and Z1, from Z0 towards Z1: -y on our arms),
  Y1 = Z1 x X1 (+x, along the folded links); its origin is the foot of the common normal on
  Z1, at distance a1 from Z0.
* Frame 2 is frame 1 turned by theta2 about Z1 and moved by d2 along Z1 and a2 along X2; we
  put its origin on the pin of joint 3 at the arm mid-plane, so d2 = arm height and a2 = the
  length of link 2 (joint 3's distance from joint 2).

**The printed frame is a quarter turn from the figures'.**  In (A.1)-(A.7) theta2 = 0 puts link
2 along X1, normal to the tilt axis, where gravity has no torque on it; the thesis's figures
(4.1.3: g2 changes sign near 90 deg; Fig. 4-3's 1 deg tilts from the fold) and pin_snake's
models have the folded link along the tilt axis (DESIGN.md section 2).  So the printed
theta2 is ours plus ``theta_offset`` (pi/2 on our arms, measured from the URDF), and the
printed alpha (3.11) is ours minus it: fixed3's alpha = -3.22 deg printed is 86.78 deg here.
:func:`terms` takes our joint reading and applies the offset.
* "Link 1" is everything the tilt moves before joint 2; "link 2" everything after it.  Centres
  of mass (x_ci, y_ci, z_ci) are in frame i, moments of inertia are centroidal in axes
  parallel to frame i, and products of inertia are I_xy = +integral of x y dm (the tensor
  entry is -I_xy).

Corrections to the closed forms as printed:

* (A.6) misplaces a parenthesis: the link-2 term is
  ``-M2 g ((y_c2 sin th2 - (x_c2 + a2) cos th2 - a1) cos phi + (z_c2 + d2) sin phi)``.
* (A.4): the coefficient of ``phidot th2dot`` is ``dH11/dth2``
  (F1 = dH11/dth2 phidot th2dot + dH12/dth2 th2dot^2).  As printed, its mass term and its
  ``(I_yy2 - I_xx2) sin 2 th2`` term have the wrong sign; only ``-2 I_xy2 cos 2 th2`` is right.
  The sign-corrected form is used here; :func:`terms` with ``as_printed=True`` gives the
  printed one, for the record.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from .approximate import G0
from .errors import ModelError

__all__ = ["DHArm", "dh_parameters", "terms", "pendulum_parameters"]


@dataclass(frozen=True)
class DHArm:
    """DH parameters and link inertias of the 2-link arm of Appendix A.

    Lengths [m], masses [kg], inertias [kg m^2].  ``theta_offset`` [rad] is the printed
    theta2 at our joint reading 0 (the folded link's angle from X1 about Z1).

    Attributes:
        a1: distance of Z1 (joint 2's axis) from Z0 (the tilt axis) along X1 [m].
        a2: distance of joint 3 from joint 2, along X2 [m].
        d2: offset of frame 2 along Z1, the arm mid-plane's height [m].
        M1: mass of "link 1", everything the tilt moves before joint 2 [kg].
        xc1: link 1's centre of mass along X1, from frame 1's origin [m].
        yc1: link 1's centre of mass along Y1 [m].
        zc1: link 1's centre of mass along Z1 [m].
        Iyy1: link 1's centroidal moment of inertia about Y1 [kg m^2].
        M2: mass of "link 2", everything after joint 2 [kg].
        xc2: link 2's centre of mass along X2, from frame 2's origin [m].
        yc2: link 2's centre of mass along Y2 [m].
        zc2: link 2's centre of mass along Z2 [m].
        Ixx2: link 2's centroidal moment of inertia about X2 [kg m^2].
        Iyy2: link 2's centroidal moment of inertia about Y2 [kg m^2].
        Izz2: link 2's centroidal moment of inertia about Z2 [kg m^2].
        Ixy2: link 2's product of inertia +integral of x y dm in frame 2 [kg m^2].
        Ixz2: link 2's product of inertia +integral of x z dm [kg m^2].
        Iyz2: link 2's product of inertia +integral of y z dm [kg m^2].
        theta_offset: printed theta2 at our joint reading 0 [rad].
    """

    a1: float
    a2: float
    d2: float
    M1: float
    xc1: float
    yc1: float
    zc1: float
    Iyy1: float
    M2: float
    xc2: float
    yc2: float
    zc2: float
    Ixx2: float
    Iyy2: float
    Izz2: float
    Ixy2: float
    Ixz2: float
    Iyz2: float
    theta_offset: float = 0.0


def _rot(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(4)
    r[:3, :3] = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    return r


def _world_links(robot: yourdfpy.URDF, q: dict[str, float]) -> dict[str, np.ndarray]:
    """4x4 world placement of every link, by walking the tree from the root."""
    children: dict[str, list] = {}
    for j in robot.robot.joints:
        children.setdefault(j.parent, []).append(j)
    root = _root(robot)
    out = {root: np.eye(4)}
    stack = [root]
    while stack:
        parent = stack.pop()
        for j in children.get(parent, []):
            t = out[parent] @ (j.origin if j.origin is not None else np.eye(4))
            if j.type in ("revolute", "continuous"):
                t = t @ _rot(j.axis, q.get(j.name, 0.0))
            out[j.child] = t
            stack.append(j.child)
    return out


def _root(robot: yourdfpy.URDF) -> str:
    """The link that is no joint's child (yourdfpy's base_link needs the scene graph)."""
    kids = {j.child for j in robot.robot.joints}
    roots = [lk.name for lk in robot.robot.links if lk.name not in kids]
    if len(roots) != 1:
        raise ModelError(f"URDF must have one root link, found {roots}")
    return roots[0]


def _subtree(robot: yourdfpy.URDF, joint: str) -> set[str]:
    children: dict[str, list] = {}
    for j in robot.robot.joints:
        children.setdefault(j.parent, []).append(j)
    start = robot.joint_map[joint].child
    out, stack = {start}, [start]
    while stack:
        for j in children.get(stack.pop(), []):
            out.add(j.child)
            stack.append(j.child)
    return out


def _composite(robot, links, placements):
    m, mc, items = 0.0, np.zeros(3), []
    for name in links:
        inertial = robot.link_map[name].inertial
        if inertial is None or inertial.mass <= 0:
            continue
        t = placements[name] @ (inertial.origin if inertial.origin is not None else np.eye(4))
        c = t[:3, 3]
        i_w = t[:3, :3] @ inertial.inertia @ t[:3, :3].T
        m += inertial.mass
        mc += inertial.mass * c
        items.append((inertial.mass, c, i_w))
    com = mc / m
    inertia = np.zeros((3, 3))
    for mi, c, i_w in items:
        d = c - com
        inertia += i_w + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, com, inertia


def _tilt_urdf(urdf) -> tuple:
    """The URDF of ``dh_parameters`` (yourdfpy, no meshes) and its tilt axis, checked."""
    robot = yourdfpy.URDF.load(
        str(urdf),
        build_scene_graph=False,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
    )
    for name in ("tilt", "joint2"):
        if name not in robot.joint_map:
            raise ModelError(f"Appendix A needs joints 'tilt' and 'joint2'; {urdf} lacks {name!r}")
    tilt = robot.joint_map["tilt"]
    z0 = np.asarray(tilt.axis, float)
    z0 = z0 / np.linalg.norm(z0)
    if abs(z0[2]) > 1e-12 or not np.allclose(tilt.origin, np.eye(4)):
        raise ModelError("Appendix A needs a horizontal tilt axis through the origin")
    return robot, z0


def dh_parameters(urdf: str | Path, locked: dict[str, float] | None = None) -> DHArm:
    """DH parameters of the (tilt, joint2) system of a fixed-axis arm, other joints locked.

    Args:
        urdf: path of a URDF with joints ``tilt`` (a horizontal axis through the origin; -x on
            pin_snake's arms), ``joint2`` (vertical at rest) and others.
        locked: {joint name: lock angle [rad]} of the other joints; those not named are at 0.

    Returns:
        The :class:`DHArm`: lengths [m], masses [kg], inertias [kg m^2], theta_offset [rad].

    Raises:
        ModelError: no ``tilt`` or ``joint2`` joint, a tilt axis that is not horizontal through
            the origin, joint2's axis not along +z at rest, or not one root link.
    """
    robot, z0 = _tilt_urdf(urdf)
    q = {k: float(v) for k, v in (locked or {}).items()}
    q["tilt"] = 0.0
    q["joint2"] = 0.0
    place = _world_links(robot, q)
    j2 = robot.joint_map["joint2"]
    t_j2 = place[j2.parent] @ j2.origin
    z1 = t_j2[:3, :3] @ np.asarray(j2.axis, float)
    if not np.allclose(z1, [0, 0, 1], atol=1e-12):
        raise ModelError(f"Appendix A needs joint2's axis along +z at rest, got {z1}")
    p_j2 = t_j2[:3, 3]
    x1 = np.cross(z1, z0)
    y1 = np.cross(z1, x1)
    a1 = float(p_j2 @ x1)
    o1 = np.array([p_j2[0], p_j2[1], 0.0])
    after = _subtree(robot, "joint2")
    moving = {lk.name for lk in robot.robot.links} - {_root(robot)}
    before = moving - after
    m1, c1, i1 = _composite(robot, before, place)
    m2, c2, i2 = _composite(robot, after, place)
    r1 = np.stack([x1, y1, np.array([0.0, 0.0, 1.0])], axis=1)  # frame-1 axes in world
    d1 = r1.T @ (c1 - o1)
    # link 2's direction at our theta2 = 0: towards joint 3's pin (a2 along X2, d2 along Z1)
    children = [j for j in robot.robot.joints if j.parent == j2.child and j.type == "revolute"]
    if children:
        pin3 = (place[j2.child] @ children[0].origin)[:3, 3] - p_j2
        a2 = float(math.hypot(pin3[0], pin3[1]))
        offset = math.atan2(float(pin3 @ y1), float(pin3 @ x1))
    else:
        a2, offset = 0.0, math.pi / 2
    r2 = r1 @ _rot([0.0, 0.0, 1.0], offset)[:3, :3]  # frame-2 axes in world at our theta2 = 0
    d2 = float(p_j2[2])
    o2 = o1 + a2 * r2[:, 0] + d2 * np.array([0.0, 0.0, 1.0])
    d2v = r2.T @ (c2 - o2)
    i1f = r1.T @ i1 @ r1
    i2f = r2.T @ i2 @ r2
    return DHArm(
        a1=a1,
        a2=a2,
        d2=d2,
        M1=m1,
        xc1=float(d1[0] - 0.0),
        yc1=float(d1[1]),
        zc1=float(d1[2]),
        Iyy1=float(i1f[1, 1]),
        M2=m2,
        xc2=float(d2v[0]),
        yc2=float(d2v[1]),
        zc2=float(d2v[2]),
        Ixx2=float(i2f[0, 0]),
        Iyy2=float(i2f[1, 1]),
        Izz2=float(i2f[2, 2]),
        Ixy2=float(-i2f[0, 1]),
        Ixz2=float(-i2f[0, 2]),
        Iyz2=float(-i2f[1, 2]),
        theta_offset=float(offset),
    )


def terms(
    p: DHArm,
    phi: float,
    th2: float,
    dphi: float,
    dth2: float,
    g: float = G0,
    as_printed: bool = False,
):
    """The closed-form H, F, G of (A.1)-(A.7) at (phi, theta2, phidot, theta2dot).

    ``th2`` is our joint reading; the closed forms are evaluated at the printed theta2 =
    ``th2 + p.theta_offset`` (a quarter turn on our arms).  Note that ``xc1`` here is measured
    from frame 1's origin, so ``xc1 + a1`` of (A.1) is the horizontal distance from the tilt
    axis only when frame 1's origin is a1 from Z0 along X1; with X1 normal to Z0 that is the
    case by construction.

    Args:
        p: the DH parameters (:func:`dh_parameters`).
        phi: tilt [rad].
        th2: our joint-2 reading [rad].
        dphi: tilt rate [rad/s].
        dth2: joint-2 rate [rad/s].
        g: gravitational acceleration [m/s^2].
        as_printed: use (A.4) as printed, with its sign errors (see the module docstring),
            instead of the corrected form; for the record only.

    Returns:
        (H [kg m^2] of shape (2, 2), F [N m] of shape (2,), G [N m] of shape (2,)), in the
        order (tilt, joint 2) of ``H qdd + F + G = tau`` (3.1).
    """
    th2 = th2 + p.theta_offset
    s, c = math.sin(th2), math.cos(th2)
    s2, c2 = math.sin(2 * th2), math.cos(2 * th2)
    xa = p.xc2 + p.a2
    zd = p.zc2 + p.d2
    x1 = p.xc1 + p.a1
    lever = p.yc2 * s - xa * c - p.a1
    h11 = (
        p.Iyy1
        + p.M1 * (x1**2 + p.zc1**2)
        + p.Ixx2 * s * s
        + p.Iyy2 * c * c
        - p.Ixy2 * s2
        + p.M2 * (lever**2 + zd**2)
    )  # (A.1)
    h12 = p.M2 * zd * (p.yc2 * c + xa * s) + p.Iyz2 * c + p.Ixz2 * s  # (A.2)
    h22 = p.Izz2 + p.M2 * (xa**2 + p.yc2**2)  # (A.3)
    radial = p.a1 + xa * c - p.yc2 * s
    tang = xa * s + p.yc2 * c
    coeff_pt = (
        2 * p.M2 * radial * tang - 2 * p.Ixy2 * c2 + (p.Iyy2 - p.Ixx2) * s2
        if as_printed
        else -2 * p.M2 * radial * tang - 2 * p.Ixy2 * c2 + (p.Ixx2 - p.Iyy2) * s2
    )
    f1 = (
        p.M2 * zd * (xa * c - p.yc2 * s) - p.Iyz2 * s + p.Ixz2 * c
    ) * dth2**2 + coeff_pt * dphi * dth2  # (A.4)
    f2 = (p.M2 * radial * tang + p.Ixy2 * c2 + 0.5 * (p.Iyy2 - p.Ixx2) * s2) * dphi**2  # (A.5)
    sp, cp = math.sin(phi), math.cos(phi)
    g1 = -p.M1 * g * (p.zc1 * sp - x1 * cp) - p.M2 * g * (lever * cp + zd * sp)  # (A.6)
    g2 = -p.M2 * g * (xa * s + p.yc2 * c) * sp  # (A.7)
    h = np.array([[h11, h12], [h12, h22]])
    return h, np.array([f1, f2]), np.array([g1, g2])


def pendulum_parameters(p: DHArm, g: float = G0) -> tuple[float, float]:
    """The pendulum parameters (A, alpha) of (3.11) from the DH parameters.

    alpha is in our frame: the printed atan2(y_c2, x_c2 + a2) plus ``theta_offset`` (-3.22 deg
    printed is 86.78 deg).

    Args:
        p: the DH parameters (:func:`dh_parameters`).
        g: gravitational acceleration [m/s^2].

    Returns:
        (A [s^-2], alpha [rad] in [-pi, pi]).
    """
    xa = p.xc2 + p.a2
    r2 = p.yc2**2 + xa**2
    a = p.M2 * g * math.sqrt(r2) / (p.Izz2 + p.M2 * r2)
    alpha = math.atan2(p.yc2, xa) + p.theta_offset
    return a, math.remainder(alpha, 2 * math.pi)
