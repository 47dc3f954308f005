"""The braked arm: :class:`Subsystem`, the tilt from gravity, and (3.22) from a Pinocchio model.

:class:`Subsystem` gives the exact H, F, G of (3.1) from Pinocchio and the parameters of the
approximate models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..approximate import G0, ModulatedDoublePendulum, ModulatedPendulum, _OwnAxis
from ..errors import JointNameError, ModelError, RangeError
from .validate import _joint_axis

if TYPE_CHECKING:
    from .arm import Arm


def tilt_from_gravity(gravity_local: np.ndarray, reference=(0.0, 1.0, 0.0)) -> tuple[float, float]:
    """Exact tilt (phi, gamma) [rad] from gravity expressed in the link-1 frame.

    ``phi`` >= 0 is the angle between the link-1 z axis and the vertical, ``gamma`` the
    orientation of the tilt axis in link 1's x-y plane, so that a point at planar angle psi
    (from ``reference``, about +z; :attr:`Arm.uphill`) and radius r is raised by
    r sin(phi) cos(psi - gamma).

    Args:
        gravity_local: gravity direction (any scale) in the link-1 frame, shape (3,).
        reference: planar direction in link 1's frame from which gamma is measured, shape
            (3,) (only x and y are used); usually :attr:`Arm.uphill`.

    Returns:
        (phi [rad] in [0, pi], gamma [rad] in (-pi, pi]); gamma is 0 when phi = 0.
    """
    gx, gy, gz = gravity_local
    phi = math.atan2(math.hypot(gx, gy), -gz)
    if not (gx or gy):
        return phi, 0.0
    rx, ry = float(reference[0]), float(reference[1])
    ux, uy = -gx, -gy  # the uphill direction
    gamma = math.atan2(rx * uy - ry * ux, rx * ux + ry * uy)
    return phi, gamma


def _planar_angle(v: np.ndarray, axis: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """(radius, angle) of v projected on the plane normal to ``axis``; angle from ``ref``."""
    e = ref - axis * (ref @ axis)
    e /= np.linalg.norm(e)
    f = np.cross(axis, e)
    x, y = v @ e, v @ f
    return math.hypot(x, y), math.atan2(y, x)


def double_pendulum_from_pinocchio(
    model: pin.Model,
    joint_a: int,
    joint_b: int,
    q: np.ndarray | None = None,
    reference: np.ndarray | None = None,
    g: float = G0,
) -> ModulatedDoublePendulum:
    """Parameters of (3.20)-(3.22) for two consecutive parallel revolute joints of ``model``.

    Link "2" is the body of ``joint_a``; link "3" is everything in the subtree of ``joint_b``.
    Masses and centres of mass come from Pinocchio's subtree sums, the centroidal moments of
    inertia about the joint-axis direction from the joint-space inertia matrix (``crba``).

    Args:
        model: a model in which ``joint_b``'s parent is ``joint_a``, both revolute, axes parallel.
        joint_a: Pinocchio joint index of link "2"'s joint.
        joint_b: Pinocchio joint index of link "3"'s joint, a child of ``joint_a``.
        q: configuration [rad], shape (model.nq,), at which joint readings are zero-referenced
            (default neutral).
        reference: world direction, shape (3,), from which planar angles are measured (default:
            from joint a to joint b, so that beta = 0).
        g: gravitational acceleration [m/s^2].

    Returns:
        The :class:`ModulatedDoublePendulum` with masses [kg], lengths [m], angles [rad] and
        centroidal inertias [kg m^2].

    Raises:
        ModelError: ``joint_b`` is not a child of ``joint_a``, or their axes are not parallel.
    """
    if model.parents[joint_b] != joint_a:
        raise ModelError(
            f"joint {model.names[joint_b]!r} is not a child of {model.names[joint_a]!r}"
        )
    q = pin.neutral(model) if q is None else np.asarray(q, float)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.centerOfMass(model, data, q, True)
    h = pin.crba(model, data, q)
    ma, mb = data.oMi[joint_a], data.oMi[joint_b]

    za, zb = _joint_axis(model, data, q, joint_a), _joint_axis(model, data, q, joint_b)
    dot = float(za @ zb)
    if abs(abs(dot) - 1) > 1e-9:
        raise ModelError(
            f"axes of {model.names[joint_a]!r} and {model.names[joint_b]!r} are not parallel"
        )
    s = 1 if dot > 0 else -1
    o2, o3 = ma.translation, mb.translation
    ref = (o3 - o2) if reference is None else np.asarray(reference, float)
    m3 = float(data.mass[joint_b])
    c3 = mb.act(data.com[joint_b])
    inertia_a = model.inertias[joint_a]
    m2 = float(inertia_a.mass)
    c2 = ma.act(inertia_a.lever)
    l2, beta = _planar_angle(o3 - o2, za, ref)
    r2, alpha2 = _planar_angle(c2 - o2, za, ref)
    r3, alpha3 = _planar_angle(o3 - c3, za, ref)
    ia, ib = model.joints[joint_a].idx_v, model.joints[joint_b].idx_v
    i3 = float(h[ib, ib]) - m3 * r3 * r3
    rho3, _ = _planar_angle(c3 - o2, za, ref)
    i2 = float(h[ia, ia]) - m2 * r2 * r2 - i3 - m3 * rho3 * rho3
    return ModulatedDoublePendulum(
        m2=m2,
        m3=m3,
        r2=r2,
        r3=r3,
        l2=l2,
        alpha2=alpha2,
        alpha3=alpha3,
        I2=i2,
        I3=i3,
        s=s,
        beta=beta,
        g=g,
    )


@dataclass(frozen=True)
class Subsystem(_OwnAxis):
    """A braked arm: the reduced model in which the tilt joint(s) and the free joints move.

    The reduced configuration is ``q = [tilt joint(s) ..., free joints ...]`` in kinematic order
    (``[phi, theta_i]`` for the fixed axis, ``[phi_x, phi_y, theta_i, ...]`` for the hexapod).

    Attributes:
        arm: the full arm.
        model: the reduced Pinocchio model (immutable description; make work buffers with
            ``model.createData()`` or use :meth:`new_data`).
        visual_model, collision_model: reduced geometry models.
        tilt_joints, free_joints: names in the order of q.
        locked: {joint: lock angle [rad]} of every locked joint.
    """

    arm: Arm = field(repr=False)
    model: pin.Model = field(repr=False)
    visual_model: pin.GeometryModel = field(repr=False)
    collision_model: pin.GeometryModel = field(repr=False)
    tilt_joints: tuple[str, ...]
    free_joints: tuple[str, ...]
    locked: dict[str, float]
    data: pin.Data = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "data", self.model.createData())
        object.__setattr__(self, "_lower", np.tril_indices(self.model.nv, -1))
        names = tuple(self.model.names[1:])
        if names != (*self.tilt_joints, *self.free_joints):
            raise ModelError(f"reduced model joints {names} are not tilt then free joints")

    # --- sizes and indices ------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Size of the reduced configuration: tilt joints plus free joints."""
        return self.model.nq

    @property
    def n_tilt(self) -> int:
        """Number of tilt joints: 1 (fixed axis) or 2 (hexapod)."""
        return len(self.tilt_joints)

    @property
    def tilt_index(self) -> slice:
        """Slice of the tilt joints in the reduced q, ``0:n_tilt``."""
        return slice(0, self.n_tilt)

    @property
    def free_index(self) -> slice:
        """Slice of the free joints in the reduced q, ``n_tilt:nq``."""
        return slice(self.n_tilt, self.nq)

    def new_data(self) -> pin.Data:
        """A fresh work buffer (for use from another thread).

        Returns:
            ``model.createData()``, a new Pinocchio data for the reduced model.
        """
        return self.model.createData()

    def _vec(self, x, name: str) -> np.ndarray:
        try:
            a = np.asarray(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RangeError(f"{name} = {x!r} must be numbers: {exc}") from None
        if a.shape != (self.nq,):
            raise RangeError(
                f"{name} has shape {a.shape}; this subsystem ({', '.join(self.model.names[1:])}) "
                f"needs shape ({self.nq},)"
            )
        if not np.all(np.isfinite(a)):
            raise RangeError(f"{name} = {a.tolist()} has non-finite values")
        return a

    def configuration(self, **angles: float) -> np.ndarray:
        """Reduced configuration from named angles; joints not named are 0.

        Args:
            **angles: {joint name: angle [rad]} of the subsystem's moving joints.

        Returns:
            q [rad], shape (nq,).

        Raises:
            JointNameError: a joint that does not move in this subsystem.
            RangeError: an angle outside its joint's limits.
        """
        q = np.zeros(self.nq)
        names = list(self.model.names[1:])
        for n, v in angles.items():
            if n not in names:
                raise JointNameError(
                    f"joint {n!r} does not move in this subsystem; "
                    f"its joints are {', '.join(names)}"
                )
            q[names.index(n)] = self.arm.check_angle(n, v)
        return q

    def full_configuration(self, q) -> np.ndarray:
        """The arm's full configuration for a reduced q, the locked joints at their locks.

        Args:
            q: reduced configuration [rad], shape (nq,).

        Returns:
            Full configuration [rad], shape (arm.model.nq,).

        Raises:
            RangeError: ``q`` has the wrong shape or non-finite values.
        """
        q = self._vec(q, "q")
        angles = dict(self.locked)
        angles.update(zip(self.model.names[1:], q, strict=True))
        full = pin.neutral(self.arm.model)
        for n, v in angles.items():
            full[self.arm.model.joints[self.arm.model.getJointId(n)].idx_q] = v
        return full

    # --- exact dynamics (3.1) -------------------------------------------------------
    def _crba(self, q: np.ndarray) -> np.ndarray:
        """H from ``crba`` with the lower triangle filled (Pinocchio fills the upper), a copy."""
        h = pin.crba(self.model, self.data, q).copy()
        lo = self._lower
        h[lo] = h.T[lo]
        return h

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space mass matrix H(q) of (3.1).

        Args:
            q: reduced configuration [rad], shape (nq,).

        Returns:
            H [kg m^2], shape (nq, nq), symmetric.
        """
        return self._crba(self._vec(q, "q"))

    def gravity(self, q) -> np.ndarray:
        """Generalised gravity G(q) of (3.1), (3.4).

        Args:
            q: reduced configuration [rad], shape (nq,).

        Returns:
            G [N m], shape (nq,).
        """
        return pin.computeGeneralizedGravity(self.model, self.data, self._vec(q, "q")).copy()

    def terms(self, q, dq) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact terms of ``H qdd + F + G = tau`` (3.1).

        Args:
            q: reduced configuration [rad], shape (nq,).
            dq: reduced velocity [rad/s], shape (nq,).

        Returns:
            (H [kg m^2] of shape (nq, nq), F [N m] of shape (nq,): Coriolis and centrifugal,
            G [N m] of shape (nq,)).
        """
        q = self._vec(q, "q")
        dq = self._vec(dq, "dq")
        h = self._crba(q)
        g = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        f = pin.nonLinearEffects(self.model, self.data, q, dq) - g
        return h, f, g

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """Forward dynamics of (3.1) (Pinocchio's ABA).

        Args:
            q: reduced configuration [rad], shape (nq,).
            dq: reduced velocity [rad/s], shape (nq,).
            tau: joint torques [N m], shape (nq,); on the free joints this is friction etc.

        Returns:
            qdd [rad/s^2], shape (nq,).
        """
        return pin.aba(
            self.model, self.data, self._vec(q, "q"), self._vec(dq, "dq"), self._vec(tau, "tau")
        ).copy()

    def free_acceleration(self, q, dq, ddphi, tau_free=None) -> np.ndarray:
        """Free-joint accelerations when the tilt acceleration is imposed, (3.6), (3.14).

        ``qdd_f = -H_ff^-1 (H_ft ddphi + F_f + G_f - tau_f)``.

        Args:
            q: reduced configuration [rad], shape (nq,).
            dq: reduced velocity [rad/s], shape (nq,).
            ddphi: tilt acceleration(s), shape (n_tilt,) [rad/s^2].
            tau_free: torques on the free joints (friction, cables) [N m], shape
                (nq - n_tilt,); default 0.

        Returns:
            qdd_f [rad/s^2], shape (nq - n_tilt,).
        """
        q = self._vec(q, "q")
        dq = self._vec(dq, "dq")
        nt = self.n_tilt
        acc = np.zeros(self.nq)
        acc[:nt] = ddphi
        # rnea with the free accelerations at 0 gives H_ft ddphi + F_f + G_f in its free rows
        rhs = pin.rnea(self.model, self.data, q, dq, acc)[nt:]
        if tau_free is not None:
            rhs = rhs - np.asarray(tau_free, float)
        m = pin.crba(self.model, self.data, q)  # upper triangle
        nf = self.nq - nt
        if nf == 1:
            return -rhs / m[nt, nt]
        if nf == 2:
            a, b, d = m[nt, nt], m[nt, nt + 1], m[nt + 1, nt + 1]
            det = a * d - b * b
            return -np.array([d * rhs[0] - b * rhs[1], a * rhs[1] - b * rhs[0]]) / det
        hff = m[nt:, nt:].copy()
        lo = np.tril_indices(nf, -1)
        hff[lo] = hff.T[lo]
        return -np.linalg.solve(hff, rhs)

    def tilt_torque(self, q, dq, ddphi, tau_free=None) -> np.ndarray:
        """Tilt torque(s) that realise the tilt acceleration ``ddphi``, (3.7).

        ``tau_t = H_tt ddphi + H_tf qdd_f + F_t + G_t`` with qdd_f from
        :meth:`free_acceleration`.

        Args:
            q: reduced configuration [rad], shape (nq,).
            dq: reduced velocity [rad/s], shape (nq,).
            ddphi: tilt acceleration(s) [rad/s^2], shape (n_tilt,) (a scalar for one tilt joint).
            tau_free: torques on the free joints [N m], shape (nq - n_tilt,); default 0.

        Returns:
            Tilt torque(s) [N m], shape (n_tilt,).
        """
        h, f, g = self.terms(q, dq)
        t, fr = self.tilt_index, self.free_index
        ddphi = np.atleast_1d(np.asarray(ddphi, float))
        ddf = self.free_acceleration(q, dq, ddphi, tau_free)
        return h[t, t] @ ddphi + h[t, fr] @ ddf + f[t] + g[t]

    # --- tilt geometry -----------------------------------------------------------------
    def link1_rotation(self, q) -> np.ndarray:
        """World orientation of link 1.

        Args:
            q: reduced configuration [rad], shape (nq,).

        Returns:
            Rotation matrix from link 1's frame to the world, shape (3, 3).
        """
        pin.forwardKinematics(self.model, self.data, self._vec(q, "q"))
        fid = self.model.getFrameId("link1")
        pin.updateFramePlacement(self.model, self.data, fid)
        return self.data.oMf[fid].rotation.copy()

    def tilt_state(self, q) -> tuple[float, float]:
        """Exact tilt of link 1 (see :func:`tilt_from_gravity`).

        Args:
            q: reduced configuration [rad], shape (nq,).

        Returns:
            (phi [rad] >= 0, gamma [rad]), gamma measured from :attr:`Arm.uphill`.
        """
        r = self.link1_rotation(q)
        return tilt_from_gravity(r.T @ np.array([0.0, 0.0, -1.0]), self.arm.uphill)

    @property
    def tilt_limit(self) -> float:
        """The tilt joints' range from the URDF, +- [rad] (the smallest of their limits)."""
        return min(min(abs(x) for x in self.arm.limits(j)) for j in self.tilt_joints)

    @property
    def azimuth_angle(self) -> float:
        """The locked azimuth [rad] (0 if the azimuth moves)."""
        return float(self.locked.get(self.arm.azimuth, 0.0))

    @property
    def gamma(self) -> float:
        """The subsystem's own tilt axis relative to the arm [rad], used when a call gives none.

        Fixed axis: ``-azimuth``, the only axis there is ((3.18) with gamma = -a for the arm
        turned by the azimuth a).  Hexapod: 0 (the table tilts about the axis that is
        ``tilt_x`` at azimuth 0, turned with the arm).
        """
        if self.n_tilt == 1:
            return float(math.remainder(-self.azimuth_angle, 2 * math.pi))
        return 0.0

    def tilt_direction(self, gamma: float | None = None) -> np.ndarray:
        """Unit tilt-joint velocity that tilts link 1 about the axis at ``gamma``, at phi = 0.

        Fixed axis: only gamma = -azimuth (or that plus pi) is reachable; returns [1] (or [-1]).
        Hexapod: [cos(gamma'), sin(gamma')] with gamma' = gamma + the locked azimuth.

        Args:
            gamma: tilt axis [rad]; None: the subsystem's own axis (:attr:`gamma`).

        Returns:
            Unit tilt-joint velocity (dimensionless), shape (n_tilt,).

        Raises:
            RangeError: a fixed axis asked for a gamma it cannot reach.
        """
        gamma = self.resolve_gamma(gamma)
        az = self.azimuth_angle
        g_table = gamma + az
        if self.n_tilt == 1:
            c = math.cos(g_table)
            if abs(abs(c) - 1) > 1e-9:
                raise RangeError(
                    f"the fixed tilt axis cannot be turned to gamma = "
                    f"{math.degrees(gamma):.4g} deg: with the azimuth locked at "
                    f"{math.degrees(az):.4g} deg it tilts about gamma = "
                    f"{math.degrees(self.gamma):.4g} deg (or that + 180 deg)"
                )
            return np.array([math.copysign(1.0, c)])
        return np.array([math.cos(g_table), math.sin(g_table)])

    # --- single free link: modulating coefficients and the pendulum --------------------
    def _single_free(self) -> int:
        if len(self.free_joints) != 1:
            raise RangeError(
                f"this needs exactly one free joint; the subsystem frees {list(self.free_joints)}"
            )
        return self.n_tilt

    def modulating_coefficients(self, theta, gamma: float | None = None) -> dict[str, np.ndarray]:
        """The modulating coefficients of (3.6) over free-joint readings ``theta`` [rad].

        With the tilt about the axis at ``gamma`` (default the subsystem's own): H12/H22 (inertial,
        dimensionless), f2/H22 (centrifugal, dimensionless; F2 = f2 phidot^2, (3.3)),
        g2/H22 (gravity [1/m]; G2 = g2 g sin(phi), (3.4)) and g*g2/H22 [s^-2].

        Args:
            theta: free-joint readings [rad], scalar or shape (m,).
            gamma: tilt axis [rad]; None: the subsystem's own (:attr:`gamma`).

        Returns:
            {"inertial", "centrifugal", "gravity", "gravity_accel"}: the four coefficients
            above, each of shape (m,).

        Raises:
            RangeError: the subsystem does not free exactly one joint, or ``gamma`` is not
                reachable (:meth:`tilt_direction`).
        """
        k = self._single_free()
        u = self.tilt_direction(gamma)
        th = np.atleast_1d(np.asarray(theta, float))
        out = {name: np.empty_like(th) for name in ("inertial", "centrifugal", "gravity")}
        t = self.tilt_index
        for n, x in enumerate(th):
            q = np.zeros(self.nq)
            q[k] = x
            dq = np.zeros(self.nq)
            dq[t] = u
            h, f, _ = self.terms(q, dq)
            dg = pin.computeGeneralizedGravityDerivatives(self.model, self.data, q)
            h22 = h[k, k]
            out["inertial"][n] = (h[k, t] @ u) / h22
            out["centrifugal"][n] = f[k] / h22
            out["gravity"][n] = (dg[k, t] @ u) / (G0 * h22)
        out["gravity_accel"] = G0 * out["gravity"]
        return out

    def pendulum(self) -> ModulatedPendulum:
        """The modulated pendulum (3.9)-(3.11), (3.18) of the single free link.

        A = M g r / H_ii and alpha from the centre of mass of everything the free joint moves
        (mass M at distance r from its axis), angles measured from link 1's uphill direction
        (:attr:`Arm.uphill`) about the joint's own axis; H_ii from ``crba``.  The pendulum's
        ``gamma`` is the subsystem's own axis (:attr:`gamma`, -azimuth), so that a fixed axis
        at any azimuth is (3.18) with gamma = -a.

        Returns:
            The :class:`ModulatedPendulum`: A [rad/s^2], alpha [rad], inertia H_ii [kg m^2],
            mass M [kg], radius r [m], axis_sign, gamma [rad].

        Raises:
            RangeError: the subsystem does not free exactly one joint.
        """
        k = self._single_free()
        j = k + 1  # joint id in the reduced model
        q = np.zeros(self.nq)
        data = self.data
        pin.forwardKinematics(self.model, data, q)
        pin.centerOfMass(self.model, data, q, True)
        m = float(data.mass[j])
        oj = data.oMi[j]
        com = oj.act(data.com[j])
        axis = _joint_axis(self.model, data, q, j)
        ref = self.link1_rotation(q) @ self.arm.uphill
        r, alpha = _planar_angle(com - oj.translation, axis, ref)
        h = self.mass_matrix(q)[k, k]
        z1 = self.link1_rotation(q)[:, 2]
        sign = 1 if axis @ z1 > 0 else -1
        return ModulatedPendulum(
            A=float(m * G0 * r / h),
            alpha=float(alpha),
            inertia=float(h),
            mass=m,
            radius=float(r),
            axis_sign=sign,
            gamma=self.gamma,
        )

    def singular_angles(self, gamma: float | None = None) -> np.ndarray:
        """Free-joint readings in [0, pi] where g_i = 0, (3.29).

        Args:
            gamma: tilt axis [rad]; None: the subsystem's own (:attr:`gamma`).

        Returns:
            The singular readings theta [rad] (see :meth:`ModulatedPendulum.singular_theta`).

        Raises:
            RangeError: the subsystem does not free exactly one joint.
        """
        return self.pendulum().singular_theta(gamma)

    # --- two free links: the double pendulum --------------------------------------------
    def double_pendulum(self) -> ModulatedDoublePendulum:
        """The modulated double pendulum (3.20)-(3.22) of two consecutive free links.

        Returns:
            The :class:`ModulatedDoublePendulum` (:func:`double_pendulum_from_pinocchio`),
            angles measured from link 1's uphill direction.

        Raises:
            RangeError: the subsystem does not free exactly two joints.
        """
        if len(self.free_joints) != 2:
            raise RangeError(
                f"the double pendulum needs two free joints; the subsystem frees "
                f"{list(self.free_joints)}"
            )
        ja, jb = self.n_tilt + 1, self.n_tilt + 2
        q = np.zeros(self.nq)
        ref = self.link1_rotation(q) @ self.arm.uphill
        return double_pendulum_from_pinocchio(self.model, ja, jb, q, reference=ref)
