"""Plants of one free link: the modulated pendulum (3.9), (3.18) and the exact subsystem (3.6).

The exact plant tilts along the axis at ``gamma`` (hexapod) or the fixed axis (at any azimuth
a: gamma = -a, the default).  Both may add the viscous friction b_v [N m s] of 6.1.1.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..approximate import ModulatedPendulum
from ..errors import RangeError
from ..integrate import rk4_step, shoot_sine
from ..model import Subsystem
from .base import Plant, check_friction

__all__ = ["PendulumPlant", "ExactPlant"]


class _OneLink(Plant):
    """What the two one-link plants share: the pendulum's offset and the sign function."""

    n_free = 1
    offset: float
    A: float

    def singular(self, th) -> float:
        """The gravity coefficient's sign function sin(theta + alpha - gamma) (3.18), (3.29)."""
        return math.sin(th + self.offset)


class PendulumPlant(_OneLink):
    """theta_ddot = A sin(theta + alpha - gamma) sin(phi) - b/I theta_dot (3.9), (3.18).

    Args:
        pend: the modulated pendulum.
        friction: viscous b_v [N m s] (needs ``pend.inertia``).
        gamma: tilt axis [rad] (default the pendulum's own).
    """

    exact = False
    subsystem = None
    n_tilt = 1
    direction = None
    stops = None
    tilt_limit = None
    joints = ("theta",)

    def __init__(self, pend: ModulatedPendulum, friction: float = 0.0, gamma: float | None = None):
        friction = check_friction(friction)
        if friction and pend.inertia is None:
            raise RangeError(
                f"friction {friction} N m s needs the pendulum's inertia: "
                "ModulatedPendulum(A, alpha, inertia=...)"
            )
        self.pend = self.approximation = pend
        self.A = float(pend.A)
        self.gamma = gamma = pend.resolve_gamma(gamma)
        self.offset = float(pend.alpha - pend.axis_sign * gamma)
        self.friction = friction
        self.c = float(friction / pend.inertia) if friction else 0.0
        self.tilt_vector = np.array([1.0])
        self.description = (
            f"ModulatedPendulum(A={pend.A:.6g} s^-2, alpha={math.degrees(pend.alpha):.6g} deg)"
        )
        # 20 RK4 steps over the three segments: the parameters are within 1e-5 deg of the
        # converged (800-step) solution, and a plan costs 7 shoots of 0.13 ms
        self.default_steps = 20

    def accel(self, th, dth, phi, dphi, ddphi):
        """(3.9) with friction: theta_ddot [rad/s^2] (the tilt's rates do not enter)."""
        return self.A * math.sin(th + self.offset) * math.sin(phi) - self.c * dth

    def shoot(self, tilt, grid, q0, dq0=None):
        """RK4 of (3.9) from (q0, dq0) under the tilt rows (:meth:`Plant.shoot`).

        ``tilt`` holds rows (phi, phi', phi'') at the grid points and step midpoints.  The model
        is inlined (:func:`~pin_snake.integrate.shoot_sine`): this is the planner's inner loop.
        Returns (theta, theta_dot), each of shape (N, 1).
        """
        sin = math.sin
        sp = [sin(row[0]) for row in tilt]
        th, dth = float(np.ravel(q0)[0]), 0.0 if dq0 is None else float(np.ravel(dq0)[0])
        ths, dths = shoot_sine(self.A, self.offset, self.c, sp, grid, th, dth)
        return np.array(ths)[:, None], np.array(dths)[:, None]

    def swing_acceleration(self, phi_xy, phi: float, gamma: float):
        """theta_ddot(theta, theta') [rad/s^2] under the constant tilt phi about ``gamma``.

        The swing of the axis planner (4.1.4), (3.18), frictionless (``phi_xy``, the table's
        tilts, do not enter the pendulum).
        """
        pend = self.pend

        def acc(th, dth):
            return pend.acceleration(th, dth, phi, gamma)

        return acc


class ExactPlant(_OneLink):
    """(3.6), (3.14) on an exact subsystem with one free joint (Pinocchio).

    Args:
        sub: the subsystem (fixed axis or hexapod) with one free joint.
        friction: viscous b_v at the free joint [N m s].
        gamma: tilt axis [rad] (default the subsystem's own: 0, or -azimuth on a fixed axis);
            the hexapod's table then tilts along ``tilt_direction(gamma)``.
    """

    exact = True

    def __init__(self, sub: Subsystem, friction: float = 0.0, gamma: float | None = None):
        friction = check_friction(friction)
        if len(sub.free_joints) != 1:
            raise RangeError(
                "a single-link plant needs exactly one free joint; the subsystem frees "
                f"{list(sub.free_joints)}"
            )
        bind_exact(self, sub, friction)
        self.nt = sub.n_tilt
        self.gamma = gamma = sub.resolve_gamma(gamma)
        self.u = self.tilt_vector = sub.tilt_direction(gamma)
        self.n_tilt = self.nt
        self.direction = None if self.nt == 1 else self.u.copy()
        p = sub.pendulum()
        self.pend = self.approximation = p
        self.offset = float(p.alpha - p.axis_sign * gamma)
        self.A = float(p.A)
        self.description = f"{sub.arm.name}: free {sub.free_joints[0]}, exact (Pinocchio)"
        self.default_steps = 60

    def accel(self, th, dth, phi, dphi, ddphi):
        """(3.6): theta_ddot = -(H_ft phi'' + F_f + G_f + b theta') / H_ff [rad/s^2].

        The table tilts along :attr:`tilt_vector` (RNEA with the free acceleration at 0, CRBA).
        """
        nt, q, v, a = self.nt, self.q, self.v, self.a
        if nt == 1:
            q[0], v[0], a[0] = phi, dphi, ddphi
        else:
            q[:nt] = phi * self.u
            v[:nt] = dphi * self.u
            a[:nt] = ddphi * self.u
        q[nt], v[nt], a[nt] = th, dth, 0.0
        r = pin.rnea(self.model, self.data, q, v, a)[nt]
        m = pin.crba(self.model, self.data, q)[nt, nt]
        return -(r + self.b * dth) / m

    def shoot(self, tilt, grid, q0, dq0=None):
        """RK4 of (3.6) with the joint's end stops as on the arm (:func:`shoot_with_stops`)."""
        th0 = float(np.ravel(q0)[0])
        dth0 = 0.0 if dq0 is None else float(np.ravel(dq0)[0])
        ths, dths = shoot_with_stops(self.accel, self.stops[0], tilt, grid, th0, dth0)
        return np.array(ths)[:, None], np.array(dths)[:, None]

    def swing_acceleration(self, phi_xy, phi: float, gamma: float):
        """theta_ddot(theta, theta') [rad/s^2] with the table held at the tilts ``phi_xy`` [rad].

        The swing of the axis planner (4.1.4): (3.6) at phi'' = 0 on the exact rotation,
        frictionless (``phi`` and ``gamma`` are its reading).
        """
        sub = self.sub
        ddphi = np.zeros(sub.n_tilt)

        def acc(th, dth):
            return float(sub.free_acceleration(np.r_[phi_xy, th], np.r_[0.0, 0.0, dth], ddphi)[0])

        return acc


def bind_exact(plant, sub: Subsystem, friction: float) -> None:
    """Give an exact plant its subsystem and what comes with it.

    That is: Pinocchio work buffers (its own ``data``; q, v, a of shape (nq,)), friction b_v
    [N m s], joint names, the free joints' end stops (URDF; the shooting and the replay stop the
    links there) and the tilt joints' range +- [rad] (a plan's |phi| must stay inside it).
    """
    plant.sub = plant.subsystem = sub
    plant.model = sub.model
    plant.data = sub.model.createData()
    plant.q, plant.v, plant.a = np.zeros(sub.nq), np.zeros(sub.nq), np.zeros(sub.nq)
    plant.b = plant.friction = friction
    plant.joints = tuple(sub.free_joints)
    plant.stops = tuple(sub.arm.limits(j) for j in sub.free_joints)
    plant.tilt_limit = sub.tilt_limit


def shoot_with_stops(acc, stops, tilt, grid, theta0: float, dtheta0: float = 0.0):
    """Fixed-step RK4 of one free link with its end stops acting as on the arm.

    A link at rest on its stop whose acceleration pushes into it stays there (at the fold, the
    tilt's inertial coupling H_i1 phi'' presses the link into its stop before gravity, growing
    with sin(phi), pulls it out), and a link that reaches a stop is stopped there (a plastic
    impact; the planner rejects a plan whose link strikes a stop).  The release is located
    inside its step (the root of the quadratic through the held link's acceleration at the
    step's ends and midpoint), and the rest of the step is one RK4 step from rest, the tilt
    interpolated quadratically from the rows.

    Args:
        acc: ``acc(theta, theta', phi, phi', phi'')`` [rad/s^2].
        stops: (low, high) [rad].
        tilt: rows (phi, phi', phi'') at the grid points and step midpoints.
        grid: times [s], shape (N,).
        theta0: initial joint reading [rad].
        dtheta0: initial rate [rad/s].

    Returns:
        (theta, theta_dot) as lists of N floats.
    """
    lo, hi = stops
    th, dth = theta0, dtheta0
    ths, dths = [th], [dth]
    t0 = grid[0]
    for i in range(1, len(grid)):
        t1 = grid[i]
        h = t1 - t0
        f0, fm, f1 = tilt[2 * i - 2], tilt[2 * i - 1], tilt[2 * i]
        k1 = acc(th, dth, f0[0], f0[1], f0[2])
        side = -1.0 if th <= lo else (1.0 if th >= hi else 0.0)
        if side and dth * side >= 0.0 and k1 * side >= 0.0:
            th, dth = _held_step(acc, th, f0, fm, f1, k1 * side, side, h)
        else:
            th, dth = rk4_step(acc, th, dth, h, f0, fm, f1, a1=k1)
            if th < lo or th > hi:  # reached a stop: stopped there
                th, dth = (lo if th < lo else hi), 0.0
        t0 = t1
        ths.append(th)
        dths.append(dth)
    return ths, dths


def _held_step(acc, th, f0, fm, f1, a0, side, h):
    """(theta, theta_dot) at the end of a step that starts resting on the stop at ``th``.

    The link is pressed into it (``a0`` >= 0, signed by ``side``): held, or released inside
    the step.
    """
    am = acc(th, 0.0, fm[0], fm[1], fm[2]) * side
    a1 = acc(th, 0.0, f1[0], f1[1], f1[2]) * side
    if am >= 0.0 and a1 >= 0.0:
        return th, 0.0
    stop = th
    th, dth = _release(acc, th, f0, fm, f1, a0, am, a1, h)
    if (th - stop) * side > 0.0:  # pushed back onto the stop within the step
        return stop, 0.0
    return th, dth


def _release(acc, th, f0, fm, f1, a0, am, a1, h):
    """(theta, theta_dot) at the step's end for a link released from its stop at ``th``.

    It is held until its acceleration (a0, am, a1 at 0, h/2, h, signed so that >= 0 presses
    into the stop) turns, then free: one RK4 step from rest over the remainder, the tilt
    interpolated.
    """
    # quadratic a(s) = a0 + b s + c s^2 on s in [0, 1]; first root where it turns negative
    c = 2.0 * (a1 - 2.0 * am + a0)
    b = a1 - a0 - c
    roots = np.roots([c, b, a0]) if abs(c) > 1e-300 else np.array([-a0 / b]) if b else []
    s0 = min(
        (
            float(r.real)
            for r in np.atleast_1d(roots)
            if abs(r.imag) < 1e-12 and 0.0 <= r.real <= 1.0
        ),
        default=0.0,
    )
    hr = (1.0 - s0) * h
    g0 = interpolate_row(f0, fm, f1, s0)
    gm = interpolate_row(f0, fm, f1, 0.5 * (1.0 + s0))
    g1 = interpolate_row(f0, fm, f1, 1.0)
    return rk4_step(acc, th, 0.0, hr, g0, gm, g1)


def interpolate_row(f0, fm, f1, s):
    """The tilt row at fraction s of a step, quadratic through its ends and midpoint.

    Args:
        f0: the tilt row at the step's start.
        fm: the tilt row at its midpoint.
        f1: the tilt row at its end.
        s: fraction of the step, in [0, 1].

    Returns:
        The row (a tuple of the same length).
    """
    w0 = 2.0 * (s - 0.5) * (s - 1.0)
    wm = -4.0 * s * (s - 1.0)
    w1 = 2.0 * s * (s - 0.5)
    return tuple(w0 * a + wm * b + w1 * c for a, b, c in zip(f0, fm, f1, strict=True))
