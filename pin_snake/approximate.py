"""Approximate models of Ch. 3: the modulated pendulum and the modulated double pendulum.

The modulated pendulum is (3.9)-(3.11), (3.18); the modulated double pendulum (3.20)-(3.22).

Pure numpy, below :mod:`pin_snake.model`, so that an exact subsystem can hand out its
approximate models (``sub.pendulum()``) without a layer importing a higher one.

Angle conventions (DESIGN.md section 2, used across pin_snake):

* ``theta_i`` is the joint reading; the pendulum angle is ``theta = theta_i + alpha``.
* The tilt axis lies in the plane of the passive links at angle ``gamma`` (``gamma = 0`` is the
  fixed axis at azimuth 0 / ``tilt_x``; ``gamma = atan2(phi_y, phi_x)`` for the hexapod (4.17);
  ``gamma = -a`` for a fixed axis with the arm turned by the azimuth ``a``).  The uphill
  direction of the tilted plane is the direction at angle ``gamma`` from the links' reference
  direction (the model's ``Arm.uphill``: the direction a positive tilt at gamma = 0 raises,
  normal to the folded links in the frame of the thesis's figures), so a point at planar angle
  ``psi`` and radius ``r`` is raised by ``r sin(phi) cos(psi - gamma)``.  This is the reference
  of (3.18) and of (3.21): measured from it the folded link 2 points at -pi/2 (``beta`` of the
  double pendulum), which turns our ``cos`` terms into (3.21)'s ``sin`` terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import number
from .errors import RangeError

__all__ = [
    "G0",
    "ModulatedPendulum",
    "ModulatedDoublePendulum",
    "concurrent_controllability_matrix",
    "small_angle_tilt",
]

#: Standard gravity [m/s^2] (DESIGN.md section 2).
G0 = 9.81


def _finite(name: str, value: float) -> float:
    return number(name, value)


def concurrent_controllability_matrix(b: np.ndarray) -> np.ndarray:
    """Controllability matrix P = [B, AB, A^2 B, A^3 B] of (3.40) for two free links.

    The linearised system has the state (dq, q) and x_dot = A x + B u with A = [[0, 0], [I, 0]]
    and B = [b; 0].

    Args:
        b: input matrix of the accelerations d(qdd)/du [rad/s^2 per rad], shape (2, 2).

    Returns:
        P, shape (4, 8).
    """
    big_a = np.zeros((4, 4))
    big_a[2:, :2] = np.eye(2)
    big_b = np.zeros((4, 2))
    big_b[:2] = b
    cols = [big_b]
    for _ in range(3):
        cols.append(big_a @ cols[-1])
    return np.hstack(cols)


class _OwnAxis:
    """Mixin: :meth:`resolve_gamma` of a model with a tilt axis ``gamma`` [rad] of its own.

    The pendulum's is a field, the subsystem's a property.
    """

    __slots__ = ()
    gamma: float

    def resolve_gamma(self, gamma: float | None) -> float:
        """A tilt-axis angle, defaulting to the model's own axis.

        Args:
            gamma: tilt axis [rad], or None for :attr:`gamma`.

        Returns:
            gamma [rad] as a float.

        Raises:
            RangeError: ``gamma`` is not finite.
        """
        return self.gamma if gamma is None else _finite("gamma", gamma)


def small_angle_tilt(phi_x: float, phi_y: float) -> tuple[float, float]:
    """The tilt (phi, gamma) [rad] of the table tilted by phi_x, phi_y [rad], to small angles.

    gamma = atan2(phi_y, phi_x) (4.17), the axis of tilt, and phi = sqrt(phi_x^2 + phi_y^2)
    (4.18), its amplitude: how the hexapod's two tilts act on the approximate models (3.9),
    (3.22) and the concurrent planner (4.2).
    """
    return math.hypot(phi_x, phi_y), math.atan2(phi_y, phi_x)


@dataclass(frozen=True)
class ModulatedPendulum(_OwnAxis):
    """Pendulum in a modulated gravity field, (3.9) and (3.18).

    ``theta_ddot = A sin(theta_i + alpha - gamma) sin(phi) - (b / inertia) theta_i_dot``

    Attributes:
        A: square of the natural frequency at unit tilt [s^-2] (3.11), > 0.
        alpha: offset of the pendulum angle from the joint reading [rad] (3.10)-(3.11).
        inertia: moment of inertia of the moving body about its joint axis [kg m^2]; needed
            only to turn a viscous friction coefficient into an acceleration.
        mass: moving mass [kg] (informative).
        radius: distance of the moving centre of mass from the joint axis [m] (informative).
        axis_sign: +1 if the free joint's axis points along link 1's +z, -1 if it points
            down (joint3 of the zigzag arms); ``gamma`` is measured about link 1's +z, so the
            joint sees the tilt axis at ``axis_sign * gamma``.
        gamma: the tilt axis [rad] that calls use when they give none: 0 for the fixed axis
            at azimuth 0, ``-a`` for a fixed axis with the arm turned by the azimuth ``a``
            ((3.18) with gamma = -a).
    """

    A: float
    alpha: float = 0.0
    inertia: float | None = None
    mass: float | None = None
    radius: float | None = None
    axis_sign: int = 1
    gamma: float = 0.0

    def __post_init__(self) -> None:
        a = _finite("A", self.A)
        if a <= 0:
            raise RangeError(f"A = {self.A!r} s^-2 must be > 0")
        _finite("alpha", self.alpha)
        if self.inertia is not None and not (self.inertia > 0):
            raise RangeError(f"inertia = {self.inertia!r} kg m^2 must be > 0")
        if self.axis_sign not in (-1, 1):
            raise RangeError(f"axis_sign = {self.axis_sign!r} must be +1 or -1")
        _finite("gamma", self.gamma)

    # (3.10)
    def theta(self, theta_i):
        """Pendulum angle from the joint reading, (3.10).

        Args:
            theta_i: joint reading [rad], scalar or array.

        Returns:
            theta = theta_i + alpha [rad], of the shape of ``theta_i``.
        """
        return np.asarray(theta_i) + self.alpha

    def joint(self, theta):
        """Joint reading from the pendulum angle, the inverse of :meth:`theta`.

        Args:
            theta: pendulum angle [rad], scalar or array.

        Returns:
            theta_i = theta - alpha [rad], of the shape of ``theta``.
        """
        return np.asarray(theta) - self.alpha

    def g(self, theta_i, gamma=None):
        """Gravity modulating coefficient of (3.18), g_i = -A sin(theta_i - gamma + alpha).

        The joint sees the tilt axis at ``axis_sign * gamma``.

        Args:
            theta_i: joint reading [rad], scalar or array.
            gamma: tilt axis [rad] (default :attr:`gamma`).

        Returns:
            g_i [s^-2], of the shape of ``theta_i``.
        """
        gamma = self.resolve_gamma(gamma)
        return -self.A * np.sin(np.asarray(theta_i) - self.axis_sign * gamma + self.alpha)

    def acceleration(self, theta_i, dtheta_i, phi, gamma=None, friction: float = 0.0):
        """Free-link acceleration [rad/s^2], (3.9) with the tilt axis at ``gamma`` (3.18).

        Args:
            theta_i: joint reading [rad].
            dtheta_i: joint velocity [rad/s].
            phi: tilt [rad].
            gamma: orientation of the tilt axis [rad] (default :attr:`gamma`).
            friction: viscous friction coefficient b_v [N m s]; needs ``inertia``.

        Returns:
            theta_ddot = -g_i sin(phi) - (b_v / inertia) dtheta_i [rad/s^2], broadcast over
            the arguments.

        Raises:
            RangeError: ``friction`` given but ``inertia`` is None, or ``gamma`` not finite.
        """
        acc = -self.g(theta_i, gamma) * np.sin(phi)
        if friction:
            if self.inertia is None:
                raise RangeError(
                    f"friction = {friction} N m s needs the pendulum's inertia, which is None"
                )
            acc = acc - friction / self.inertia * np.asarray(dtheta_i)
        return acc

    def singular_theta(self, gamma: float | None = None) -> np.ndarray:
        """Joint readings in [0, pi] where g_i = 0, (3.29): no tilt moves the link there.

        Args:
            gamma: tilt axis [rad] (default :attr:`gamma`).

        Returns:
            The singular readings theta_i [rad], sorted, shape (1,) or (2,).
        """
        base = self.axis_sign * self.resolve_gamma(gamma) - self.alpha
        cands = np.mod(base + math.pi * np.arange(2), 2 * math.pi)
        cands = np.sort(np.where(cands > 2 * math.pi - 1e-12, 0.0, cands))  # wrap, then sort
        return cands[cands <= math.pi + 1e-12]


@dataclass(frozen=True)
class ModulatedDoublePendulum:
    """Two free links in a tilted plane, (3.20)-(3.22), with coupling to link 1 neglected.

    Geometry in the plane of motion (angles measured from the links' reference direction,
    positive about the axis of joint 2):

    * link 2 turns by ``theta2``; its centre of mass is at ``r2`` along ``theta2 + alpha2``;
      joint 3 at ``l2`` along ``theta2 + beta`` (``beta = 0`` in the thesis);
    * link 3 (with everything locked to it) turns by ``theta2 + s theta3``; its centre of mass
      is at ``O3 - r3 e(theta2 + s theta3 + alpha3)``.  ``s = -1`` is the thesis's convention
      (the absolute angle of link 3 is theta2 - theta3), which pin_snake's arms follow;
      ``s = +1`` when both joints turn the same way (example-robot-data's double pendulum).

    Attributes:
        m2: mass of link 2 [kg].
        m3: mass of link 3 and everything locked to it [kg].
        r2: distance of link 2's centre of mass from joint 2 [m].
        r3: distance of link 3's centre of mass from joint 3 [m].
        l2: distance from joint 2 to joint 3 [m].
        alpha2: angle of link 2's centre of mass [rad].
        alpha3: angle of link 3's centre of mass [rad].
        I2: centroidal moment of inertia of link 2 about the joint-axis direction [kg m^2].
        I3: centroidal moment of inertia of link 3 about the joint-axis direction [kg m^2].
        s: +1 or -1, the sense of joint 3 relative to joint 2.
        beta: angle of joint 3 seen from joint 2 [rad].
        g: gravitational acceleration [m/s^2].

    The mass matrix derived from (3.20) is::

        c   = cos(s theta3 + alpha3 - beta)
        H22 = m2 r2^2 + I2 + m3 (l2^2 + r3^2 - 2 l2 r3 c) + I3
        H23 = s (m3 r3^2 + I3 - m3 l2 r3 c)
        H33 = m3 r3^2 + I3

    For s = -1 this is (3.22) except that (3.22) prints H23 = m3 r3 (l2 c - r3), without the
    term -I3: the kinetic energy (3.20) has I3 (theta2_dot - theta3_dot)^2 / 2, whose cross term
    gives -I3.  The tests check this form against Pinocchio.
    """

    m2: float
    m3: float
    r2: float
    r3: float
    l2: float
    alpha2: float
    alpha3: float
    I2: float
    I3: float
    s: int = -1
    beta: float = 0.0
    g: float = G0

    def __post_init__(self) -> None:
        for name in ("m2", "m3", "I2", "I3"):
            v = _finite(name, getattr(self, name))
            if v <= 0:
                raise RangeError(f"{name} = {v!r} must be > 0")
        for name in ("r2", "r3", "l2"):
            if _finite(name, getattr(self, name)) < 0:
                raise RangeError(f"{name} = {getattr(self, name)!r} m must be >= 0")
        if self.s not in (-1, 1):
            raise RangeError(f"s = {self.s!r} must be +1 or -1")

    def _c(self, theta3):
        return np.cos(self.s * theta3 + self.alpha3 - self.beta)

    def _sig(self, theta3):
        return np.sin(self.s * theta3 + self.alpha3 - self.beta)

    def mass_matrix(self, q) -> np.ndarray:
        """Mass matrix H(q) of (3.22), with H23 corrected (see the class docstring).

        Args:
            q: joint readings (theta2, theta3) [rad].

        Returns:
            H [kg m^2], shape (2, 2), symmetric.
        """
        _, th3 = q
        K = self.m3 * self.l2 * self.r3
        K3 = self.m3 * self.r3**2 + self.I3
        K1 = self.m2 * self.r2**2 + self.I2 + self.m3 * (self.l2**2 + self.r3**2) + self.I3
        c = self._c(th3)
        h22 = K1 - 2 * K * c
        h23 = self.s * (K3 - K * c)
        return np.array([[h22, h23], [h23, K3]])

    def coriolis(self, q, dq) -> np.ndarray:
        """Coriolis and centrifugal terms C(q, dq) = Hdot dq - dT/dq of (3.22).

        Args:
            q: joint readings (theta2, theta3) [rad].
            dq: joint velocities [rad/s], shape (2,).

        Returns:
            C [N m], shape (2,).
        """
        _, th3 = q
        d2, d3 = dq
        K = self.m3 * self.l2 * self.r3
        sig = self._sig(th3)
        c2 = 2 * K * self.s * sig * d2 * d3 + K * sig * d3 * d3
        c3 = -K * self.s * sig * d2 * d2
        return np.array([c2, c3])

    def gravity(self, q, phi, gamma=0.0) -> np.ndarray:
        """Gravity torques G(phi, gamma, q): the gradient of the potential (3.21) in q.

        Args:
            q: joint readings (theta2, theta3) [rad].
            phi: tilt [rad].
            gamma: tilt axis [rad].

        Returns:
            G [N m], shape (2,).
        """
        th2, th3 = q
        gs = self.g * np.sin(phi)
        p3 = th2 + self.s * th3 + self.alpha3 - gamma
        g2 = -gs * (
            self.m2 * self.r2 * np.sin(th2 + self.alpha2 - gamma)
            + self.m3 * self.l2 * np.sin(th2 + self.beta - gamma)
            - self.m3 * self.r3 * np.sin(p3)
        )
        g3 = gs * self.m3 * self.r3 * self.s * np.sin(p3)
        return np.array([g2, g3])

    def potential(self, q, phi, gamma=0.0) -> float:
        """Potential energy V(phi, gamma, q) of (3.21), zero on the untilted plane.

        Args:
            q: joint readings (theta2, theta3) [rad].
            phi: tilt [rad].
            gamma: tilt axis [rad].

        Returns:
            V [J].
        """
        th2, th3 = q
        gs = self.g * np.sin(phi)
        return gs * (
            self.m2 * self.r2 * np.cos(th2 + self.alpha2 - gamma)
            + self.m3 * self.l2 * np.cos(th2 + self.beta - gamma)
            - self.m3 * self.r3 * np.cos(th2 + self.s * th3 + self.alpha3 - gamma)
        )

    def kinetic_energy(self, q, dq) -> float:
        """Kinetic energy T(q, dq) of (3.20), dq^T H(q) dq / 2.

        Args:
            q: joint readings (theta2, theta3) [rad].
            dq: joint velocities [rad/s], shape (2,).

        Returns:
            T [J].
        """
        dq = np.asarray(dq, float)
        return 0.5 * dq @ self.mass_matrix(q) @ dq

    def acceleration(self, q, dq, phi, gamma=0.0) -> np.ndarray:
        """Free-link accelerations from (3.22): H qdd + C + G = 0.

        Args:
            q: joint readings (theta2, theta3) [rad].
            dq: joint velocities [rad/s], shape (2,).
            phi: tilt [rad].
            gamma: tilt axis [rad].

        Returns:
            qdd [rad/s^2], shape (2,).
        """
        return np.linalg.solve(
            self.mass_matrix(q), -(self.coriolis(q, dq) + self.gravity(q, phi, gamma))
        )

    def acceleration_xy(self, q, dq, phi_x, phi_y) -> np.ndarray:
        """Free-link accelerations for table tilts (phi_x, phi_y), through (4.17)-(4.18).

        phi = hypot(phi_x, phi_y), gamma = atan2(phi_y, phi_x), then :meth:`acceleration`.

        Args:
            q: joint readings (theta2, theta3) [rad].
            dq: joint velocities [rad/s], shape (2,).
            phi_x: table tilt about x [rad].
            phi_y: table tilt about y [rad].

        Returns:
            qdd [rad/s^2], shape (2,).
        """
        phi, gamma = small_angle_tilt(phi_x, phi_y)
        return self.acceleration(q, dq, phi, gamma)

    def gravity_input_matrix(self, q) -> np.ndarray:
        """Gravity input matrix dG/du at u = (phi_x, phi_y) = 0, (3.36)-(3.39).

        Args:
            q: joint readings (theta2, theta3) [rad].

        Returns:
            dG/du [N m/rad], shape (2, 2): rows the joints, columns phi_x, phi_y.
        """
        th2, th3 = q
        # G = g phi [.. sin(x - gamma) ..] -> sin(x - gamma) phi = phi_x sin x - phi_y cos x
        g = self.g
        x2, xl = th2 + self.alpha2, th2 + self.beta
        x3 = th2 + self.s * th3 + self.alpha3
        col = np.empty((2, 2))
        for k, (fs, fc) in enumerate(((1.0, 0.0), (0.0, -1.0))):
            # d/du_k of sin(x - gamma) * phi = fs sin x + fc cos x
            def sx(x, fs=fs, fc=fc):
                return fs * np.sin(x) + fc * np.cos(x)

            col[0, k] = -g * (
                self.m2 * self.r2 * sx(x2) + self.m3 * self.l2 * sx(xl) - self.m3 * self.r3 * sx(x3)
            )
            col[1, k] = g * self.m3 * self.r3 * self.s * sx(x3)
        return col

    def input_matrix(self, q) -> np.ndarray:
        """Input matrix B of the linearisation (3.34) about a rest state.

        Args:
            q: rest configuration (theta2, theta3) [rad].

        Returns:
            d(qdd)/du = -H^-1 dG/du [rad/s^2 per rad], shape (2, 2).
        """
        return -np.linalg.solve(self.mass_matrix(q), self.gravity_input_matrix(q))

    def controllability_matrix(self, q) -> np.ndarray:
        """Controllability matrix P = [B, AB, A^2 B, A^3 B] of (3.40) for the state (dq, q).

        Args:
            q: rest configuration (theta2, theta3) [rad].

        Returns:
            P, shape (4, 8) (:func:`concurrent_controllability_matrix` of
            :meth:`input_matrix`).
        """
        return concurrent_controllability_matrix(self.input_matrix(q))

    def com_vectors(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Planar vectors O2C23 (combined centre of mass of links 2, 3) and O3C3 of (3.41).

        Args:
            q: joint readings (theta2, theta3) [rad].

        Returns:
            (O2C23 [m], O3C3 [m]), each of shape (2,), in the plane of motion.
        """
        th2, th3 = q

        def e(a):
            return np.array([math.cos(a), math.sin(a)])

        o3 = self.l2 * e(th2 + self.beta)
        c2 = self.r2 * e(th2 + self.alpha2)
        o3c3 = -self.r3 * e(th2 + self.s * th3 + self.alpha3)
        c23 = (self.m2 * c2 + self.m3 * (o3 + o3c3)) / (self.m2 + self.m3)
        return c23, o3c3
