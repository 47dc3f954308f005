"""Planning models of one free link behind one interface: ``accel(theta, dtheta, phi, dphi,
ddphi) -> theta_ddot`` with the tilt as pseudo-input (3.6), (3.9), floats in, float out.

``PendulumPlant`` wraps the modulated pendulum (3.9); ``ExactPlant`` an exact subsystem with one
free joint, the tilt along the axis at ``gamma`` (hexapod) or the fixed axis (at any azimuth a:
gamma = -a, the default).  Both may add the
viscous friction b_v [N m s] of 6.1.1.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..approximate import ModulatedDoublePendulum, ModulatedPendulum
from ..errors import RangeError
from ..model import Subsystem

__all__ = ["PendulumPlant", "ExactPlant", "planning_plant"]
# the two-link plants of the concurrent planner (4.2) are _DoublePendulumPlant (3.22) and
# _ExactTwoLinkPlant (3.14): accel and mass_bias, floats in, floats out


class PendulumPlant:
    """theta_ddot = A sin(theta + alpha - gamma) sin(phi) - b/I theta_dot (3.9), (3.18)."""

    def __init__(self, pend: ModulatedPendulum, friction: float = 0.0, gamma: float | None = None):
        if friction and pend.inertia is None:
            raise RangeError(
                f"friction {friction} N m s needs the pendulum's inertia: "
                "ModulatedPendulum(A, alpha, inertia=...)"
            )
        self.pend = pend
        self.A = float(pend.A)
        self.gamma = gamma = pend.resolve_gamma(gamma)
        self.offset = float(pend.alpha - pend.axis_sign * gamma)
        self.c = float(friction / pend.inertia) if friction else 0.0
        self.n_tilt = 1
        self.direction = None
        self.describe = (
            f"ModulatedPendulum(A={pend.A:.6g} s^-2, alpha={math.degrees(pend.alpha):.6g} deg)"
        )
        # 20 RK4 steps over the three segments: the parameters are within 1e-5 deg of the
        # converged (800-step) solution, and a plan costs 7 shoots of 0.13 ms
        self.default_steps = 20

    def accel(self, th, dth, phi, dphi, ddphi):
        return self.A * math.sin(th + self.offset) * math.sin(phi) - self.c * dth

    def shoot(self, phis, grid, theta0):
        """RK4 of (3.9) from rest at theta0; ``phis`` holds phi at the grid points and step
        midpoints (2 n + 1 values).  The model is inlined: this is the planner's inner loop."""
        big_a, off, c = self.A, self.offset, self.c
        sin = math.sin
        sp = [sin(x) for x in phis]
        th, dth = theta0, 0.0
        ths, dths = [th], [dth]
        for i in range(1, len(grid)):
            h = grid[i] - grid[i - 1]
            hh = 0.5 * h
            s0, sm, s1 = sp[2 * i - 2], sp[2 * i - 1], sp[2 * i]
            k1 = big_a * sin(th + off) * s0 - c * dth
            v2 = dth + hh * k1
            k2 = big_a * sin(th + hh * dth + off) * sm - c * v2
            v3 = dth + hh * k2
            k3 = big_a * sin(th + hh * v2 + off) * sm - c * v3
            v4 = dth + h * k3
            k4 = big_a * sin(th + h * v3 + off) * s1 - c * v4
            th = th + h / 6.0 * (dth + 2 * v2 + 2 * v3 + v4)
            dth = dth + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            ths.append(th)
            dths.append(dth)
        return ths, dths

    def singular(self, th) -> float:
        """The gravity coefficient's sign function sin(theta + alpha - gamma)."""
        return math.sin(th + self.offset)


class ExactPlant:
    """(3.6), (3.14) on an exact subsystem with one free joint (Pinocchio)."""

    def __init__(self, sub: Subsystem, friction: float = 0.0, gamma: float | None = None):
        if len(sub.free_joints) != 1:
            raise RangeError(
                "a single-link planner needs one free joint; the subsystem frees "
                f"{list(sub.free_joints)}"
            )
        self.sub = sub
        self.model = sub.model
        self.data = sub.model.createData()
        self.nt = sub.n_tilt
        self.gamma = gamma = sub.resolve_gamma(gamma)
        self.u = sub.tilt_direction(gamma)
        self.n_tilt = self.nt
        self.direction = None if self.nt == 1 else self.u.copy()
        self.b = float(friction)
        self.q = np.zeros(sub.nq)
        self.v = np.zeros(sub.nq)
        self.a = np.zeros(sub.nq)
        p = sub.pendulum()
        self.pend = p
        self.offset = float(p.alpha - p.axis_sign * gamma)
        self.A = float(p.A)
        self.describe = f"{sub.arm.name}: free {sub.free_joints[0]}, exact (Pinocchio)"
        #: the free joint's end stops [rad] (the shooting holds the link on them)
        self.stops = sub.arm.limits(sub.free_joints[0])
        #: the tilt joints' range (URDF), +- [rad]: a plan's |phi| must stay inside it
        self.tilt_limit = sub.tilt_limit
        self.default_steps = 60

    def accel(self, th, dth, phi, dphi, ddphi):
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

    def singular(self, th) -> float:
        return math.sin(th + self.offset)


def planning_plant(model, friction: float = 0.0, gamma: float | None = None):
    """The planning plant of a ModulatedPendulum or a one-free-joint Subsystem."""
    if not (isinstance(friction, (int, float)) and math.isfinite(friction) and friction >= 0):
        raise RangeError(f"friction = {friction!r} N m s must be >= 0 and finite")
    if isinstance(model, ModulatedPendulum):
        return PendulumPlant(model, friction, gamma)
    if isinstance(model, Subsystem):
        return ExactPlant(model, friction, gamma)
    if isinstance(model, (PendulumPlant, ExactPlant)):
        return model
    raise RangeError(
        f"a planner takes a ModulatedPendulum or a Subsystem, got {type(model).__name__}"
    )


class _DoublePendulumPlant:
    """(3.22) with the tilts combined by (4.17)-(4.18); floats in, floats out."""

    def __init__(self, dp: ModulatedDoublePendulum, friction: float = 0.0):
        self.dp = dp
        self.b = float(friction)
        self.describe = "ModulatedDoublePendulum (3.22)" + (
            f" + viscous {friction:g} N m s" if friction else ""
        )
        self.default_steps = 90

    #: (3.22) has no end stops: a path that leaves [0, 180] deg fails
    stops = None

    def mass_bias(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        """(M, r) of the free links, M ddq = r: M as (m22, m23, m33), r as (r2, r3)."""
        dp = self.dp
        phi, gamma = math.hypot(px, py), math.atan2(py, px)
        h = dp.mass_matrix((q2, q3))
        c = dp.coriolis((q2, q3), (d2, d3))
        g = dp.gravity((q2, q3), phi, gamma)
        r0, r1 = -(c[0] + g[0]) - self.b * d2, -(c[1] + g[1]) - self.b * d3
        return (h[0, 0], h[0, 1], h[1, 1]), (r0, r1)

    def accel(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        (a, b, d), (r0, r1) = self.mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy)
        det = a * d - b * b
        return (d * r0 - b * r1) / det, (a * r1 - b * r0) / det


class _ExactTwoLinkPlant:
    """(3.14) on the hexapod subsystem with two free joints; floats in, floats out."""

    def __init__(self, sub: Subsystem, friction: float = 0.0):
        if sub.n_tilt != 2 or len(sub.free_joints) != 2:
            raise RangeError(
                "the concurrent planner needs the hexapod's two tilts and two free joints; got "
                f"tilts {list(sub.tilt_joints)}, free {list(sub.free_joints)}"
            )
        self.sub = sub
        self.model = sub.model
        self.data = sub.model.createData()
        self.q, self.v, self.a = np.zeros(4), np.zeros(4), np.zeros(4)
        self.b = float(friction)
        self.describe = f"{sub.arm.name}: free {', '.join(sub.free_joints)}, exact (Pinocchio)" + (
            f" + viscous {friction:g} N m s" if friction else ""
        )
        self.default_steps = 90
        #: the free joints' end stops [rad] (URDF): the certifying replay stops the links there
        self.stops = tuple(sub.arm.limits(j) for j in sub.free_joints)

    def mass_bias(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        """(M, r) of the free links, M ddq = r: M as (m22, m23, m33), r as (r2, r3)."""
        q, v, a = self.q, self.v, self.a
        q[0], q[1], q[2], q[3] = px, py, q2, q3
        v[0], v[1], v[2], v[3] = dpx, dpy, d2, d3
        a[0], a[1] = ddpx, ddpy
        a[2] = a[3] = 0.0
        r = pin.rnea(self.model, self.data, q, v, a)
        m = pin.crba(self.model, self.data, q)
        return (m[2, 2], m[2, 3], m[3, 3]), (-(r[2] + self.b * d2), -(r[3] + self.b * d3))

    def accel(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        (ma, mb, md), (r0, r1) = self.mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy)
        det = ma * md - mb * mb
        return (md * r0 - mb * r1) / det, (ma * r1 - mb * r0) / det
