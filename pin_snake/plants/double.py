"""Plants of two free links (concurrent deployment, 4.2).

The modulated double pendulum (3.22), its tilts combined by (4.17)-(4.18), and the exact
hexapod subsystem with two free joints (3.14), with its end stops.  Floats in, floats out.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..approximate import ModulatedDoublePendulum, small_angle_tilt
from ..errors import RangeError
from ..integrate import rk4_pair, rk4_system
from ..model import Subsystem
from .base import Plant, joint_friction
from .single import bind_exact, interpolate_row
from .stops import PRESS_EPS, held_dynamics, release_pulled, stop_impulse, stop_push

__all__ = ["DoublePendulumPlant", "ExactTwoLinkPlant"]


def _friction_text(friction) -> str:
    """The plant description's friction: "" without, " + viscous 0.2 N m s" or per joint."""
    if isinstance(friction, tuple):
        return " + viscous (" + ", ".join(f"{b:g}" for b in friction) + ") N m s"
    return f" + viscous {friction:g} N m s" if friction else ""


class _TwoLinks(Plant):
    """What the two-link plants share: ``accel`` from ``mass_bias`` and the shooting."""

    n_free = 2
    n_tilt = 2
    direction = None
    tilt_vector = None
    gamma = None

    def _bind_friction(self, friction) -> None:
        """``friction`` (:func:`joint_friction` over :attr:`joints`) as ``b2``, ``b3``.

        ``friction`` and ``b`` keep the checked value (a float, or the pair (b2, b3)).
        """
        self.b = self.friction = friction
        self.b2, self.b3 = friction if isinstance(friction, tuple) else (friction, friction)

    def mass_bias(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        """(M, r) of the free links, M ddq = r.

        Returns:
            M as (m22, m23, m33) [kg m^2], r as (r2, r3) [N m].
        """
        raise NotImplementedError

    def accel(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        """(q2'', q3'') [rad/s^2] = M^-1 r (Cramer's rule on the 2x2 M)."""
        (a, b, d), (r0, r1) = self.mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy)
        det = a * d - b * b
        return (d * r0 - b * r1) / det, (a * r1 - b * r0) / det

    def shoot(self, tilt, grid, q0, dq0=None):
        """RK4 of the two free links from (q0, dq0) under the tilt rows (:meth:`Plant.shoot`).

        With :attr:`stops` the links meet them as on the arm (:func:`shoot_two_with_stops`).
        Returns (q, dq), each of shape (N, 2).
        """
        dq0 = (0.0, 0.0) if dq0 is None else dq0
        if self.stops is not None:
            return shoot_two_with_stops(self, tilt, grid, q0, dq0)
        return shoot_two(self.accel, tilt, grid, q0, dq0)


class DoublePendulumPlant(_TwoLinks):
    """(3.22) with the tilts combined by (4.17)-(4.18); floats in, floats out.

    Args:
        dp: the modulated double pendulum.
        friction: viscous friction [N m s]: b_v at both free joints, a pair (b2, b3), or
            {"joint2": b2, "joint3": b3} (:func:`~pin_snake.plants.joint_friction`); the
            torque -diag(b2, b3) dq.
    """

    exact = False
    subsystem = None
    tilt_limit = None
    joints = ("joint2", "joint3")
    #: (3.22) has no end stops: a path that leaves [0, 180] deg fails
    stops = None

    def __init__(self, dp: ModulatedDoublePendulum, friction=0.0):
        self._bind_friction(joint_friction(friction, self.joints))
        self.dp = self.approximation = dp
        self.description = "ModulatedDoublePendulum (3.22)" + _friction_text(self.friction)
        self.default_steps = 90

    def mass_bias(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        """(M, r) of (3.22), M ddq = r = -(C + G) - diag(b2, b3) dq, the tilt (4.17)-(4.18)."""
        dp = self.dp
        phi, gamma = small_angle_tilt(px, py)
        h = dp.mass_matrix((q2, q3))
        c = dp.coriolis((q2, q3), (d2, d3))
        g = dp.gravity((q2, q3), phi, gamma)
        r0, r1 = -(c[0] + g[0]) - self.b2 * d2, -(c[1] + g[1]) - self.b3 * d3
        return (h[0, 0], h[0, 1], h[1, 1]), (r0, r1)


class ExactTwoLinkPlant(_TwoLinks):
    """(3.14) on the hexapod subsystem with two free joints; floats in, floats out.

    Args:
        sub: the hexapod subsystem (two tilt joints) with two free joints.
        friction: viscous friction [N m s]: b_v at both free joints, a pair in the order of
            the free joints, or {joint name: b} (:func:`~pin_snake.plants.joint_friction`).
    """

    exact = True

    def __init__(self, sub: Subsystem, friction=0.0):
        if sub.n_tilt != 2 or len(sub.free_joints) != 2:
            raise RangeError(
                "a two-link plant needs the hexapod's two tilt joints and two free joints; got "
                f"tilts {list(sub.tilt_joints)}, free {list(sub.free_joints)}"
            )
        friction = joint_friction(friction, sub.free_joints)
        bind_exact(self, sub, friction)
        self._bind_friction(friction)
        self.description = (
            f"{sub.arm.name}: free {', '.join(sub.free_joints)}, exact (Pinocchio)"
            + _friction_text(friction)
        )
        self.default_steps = 90
        self._approximation = None

    @property
    def approximation(self) -> ModulatedDoublePendulum:
        """The subsystem's double pendulum (3.22) (computed once, on first use)."""
        if self._approximation is None:
            self._approximation = self.sub.double_pendulum()
        return self._approximation

    def mass_bias(self, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
        """(M, r) of (3.14), M ddq = r = -(H_ft phi'' + F_f + G_f) - diag(b2, b3) dq."""
        q, v, a = self.q, self.v, self.a
        q[0], q[1], q[2], q[3] = px, py, q2, q3
        v[0], v[1], v[2], v[3] = dpx, dpy, d2, d3
        a[0], a[1] = ddpx, ddpy
        a[2] = a[3] = 0.0
        r = pin.rnea(self.model, self.data, q, v, a)
        m = pin.crba(self.model, self.data, q)
        return (m[2, 2], m[2, 3], m[3, 3]), (-(r[2] + self.b2 * d2), -(r[3] + self.b3 * d3))


def shoot_two(acc, tilt, grid, q0, dq0=(0.0, 0.0)):
    """Fixed-step RK4 of two free links from (q0, dq0), no stops.

    Args:
        acc: ``acc(q2, q3, d2, d3, *row)`` -> (q2'', q3'') [rad/s^2].
        tilt: rows (px, py, dpx, dpy, ddpx, ddpy) at the grid points and step midpoints.
        grid: times [s], shape (N,).
        q0: initial joint readings [rad], shape (2,).
        dq0: initial rates [rad/s], shape (2,).

    Returns:
        (q, dq), each of shape (N, 2).
    """
    y = (float(q0[0]), float(q0[1]), float(dq0[0]), float(dq0[1]))
    out = [y]
    for i in range(1, len(grid)):
        y = rk4_pair(acc, *y, grid[i] - grid[i - 1], tilt[2 * i - 2], tilt[2 * i - 1], tilt[2 * i])
        out.append(y)
    arr = np.array(out)
    return arr[:, :2], arr[:, 2:]


def _rk4_held(plant, held, y, f0, fm, f1, h):
    """One RK4 step of the two links with the links in ``held`` resting on their stops."""

    def f(yy, ff):
        a, _ = held_dynamics(plant, held, *yy, *ff)
        return (0.0 if 0 in held else yy[2], 0.0 if 1 in held else yy[3], a[0], a[1])

    return rk4_system(f, y, h, f0, fm, f1)


def _settle(plant, lims, held, y, f):
    """Stop every free link at or past its stop (a plastic impulse), as the replay does.

    Holds the ones pressed into it, and lets go any held link whose stop would have to pull.
    Changes ``y`` in place; returns the new ``held``.
    """
    for k in (0, 1):
        if k in held:
            continue
        lo, hi = lims[k]
        side = -1.0 if y[k] <= lo else (1.0 if y[k] >= hi else 0.0)
        if not side:
            continue
        stop = lo if side < 0 else hi
        if y[2 + k] * side < 0.0:  # past the stop, already moving away: back on it
            y[k] = stop
            continue
        if 1 - k not in held:
            y[2], y[3] = stop_impulse(plant, k, *y, f)
        y[k], y[2 + k] = stop, 0.0
        held = {**held, k: side}
    return release_pulled(plant, held, y, f)


def _held_step(plant, held, y, f0, fm, f1, h):
    """One RK4 step from ``y`` with the links in ``held`` on their stops.

    Returns (y at the step's end, held after a release located inside the step by the stop
    force's linear interpolation).
    """
    y1 = _rk4_held(plant, held, y, f0, fm, f1, h)
    if not held:
        return y1, held
    turns = []
    for k in held:
        p0 = stop_push(plant, held, k, y, f0) + PRESS_EPS
        p1 = stop_push(plant, held, k, y1, f1) + PRESS_EPS
        if p1 < 0.0 or p0 < 0.0:
            turns.append((0.0 if p0 <= 0.0 else p0 / (p0 - p1), k))
    if not turns:
        return y1, held
    s0, k = min(turns)
    if s0 > 0.0:
        g_half, g_s = interpolate_row(f0, fm, f1, 0.5 * s0), interpolate_row(f0, fm, f1, s0)
        y = _rk4_held(plant, held, y, f0, g_half, g_s, s0 * h)
    held = {j: side for j, side in held.items() if j != k}
    g0 = interpolate_row(f0, fm, f1, s0)
    gm = interpolate_row(f0, fm, f1, 0.5 * (1.0 + s0))
    return _rk4_held(plant, held, y, g0, gm, f1, (1.0 - s0) * h), held


def shoot_two_with_stops(plant, tilt, grid, q0, dq0):
    """:func:`shoot_two` (same tilt, grid, start, result) with ``plant.stops``, as the arm moves.

    A link that reaches its stop is stopped by a plastic impulse (:func:`stop_impulse`), and a
    link on its stop stays there while the stop pushes it (:func:`held_dynamics`); the release
    is located inside its step by the stop force's linear interpolation and the rest of the
    step is free, the tilt interpolated quadratically from the rows.  ``plant`` needs
    ``mass_bias`` and ``stops``.
    """
    lims = [tuple(map(float, st)) for st in plant.stops]
    y = [float(q0[0]), float(q0[1]), float(dq0[0]), float(dq0[1])]
    held = _settle(plant, lims, {}, y, tilt[0])
    out = [tuple(y)]
    for i in range(1, len(grid)):
        h = grid[i] - grid[i - 1]
        f0, fm, f1 = tilt[2 * i - 2], tilt[2 * i - 1], tilt[2 * i]
        y, held = _held_step(plant, held, y, f0, fm, f1, h)
        held = _settle(plant, lims, held, y, f1)
        out.append(tuple(y))
    arr = np.array(out)
    return arr[:, :2], arr[:, 2:]
