"""Tilt trajectories: the sigmoids (4.8), (4.9), the sin^3 tilt (4.10)-(4.11), the patch (5.17).

The quintic sigmoid (4.8), the three-segment sigmoid (4.9), the sin^3 tilt (4.10)-(4.11), the
quintic patch (5.17)-(5.23) and a ramp-hold-return profile.

Pure numpy, below the planners and the simulator.  A trajectory has ``evaluate(t)`` giving
(phi, dphi, ddphi), ``phi(t)``, ``dphi(t)``, ``ddphi(t)`` (arrays of shape (n_tilt,): (1,) for
the fixed axis, (2,) = (phi_x, phi_y) for the hexapod) and a ``duration`` [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import number
from .errors import RangeError

__all__ = [
    "TiltTrajectory",
    "smoothstep",
    "RampHoldTilt",
    "SigmoidTilt",
    "SinusoidTilt",
    "quintic_patch",
    "QuinticPatch",
    "PatchedSigmoidTilt",
]


class TiltTrajectory:
    """Base of tilt trajectories: ``evaluate(t)`` gives (phi, dphi, ddphi).

    The single-value accessors :meth:`phi`, :meth:`dphi` and :meth:`ddphi` are derived from it.
    Subclasses also have a ``duration`` [s].
    """

    def evaluate(self, t):
        """Tilt, tilt rate and tilt acceleration at one time.

        Args:
            t: time [s] from the start of the trajectory.

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each an array of shape (n_tilt,):
            (1,) for the fixed axis, (2,) = (x, y) components for the hexapod.
        """
        raise NotImplementedError

    def phi(self, t):
        """Tilt at one time.

        Args:
            t: time [s].

        Returns:
            phi [rad], shape (n_tilt,).
        """
        return self.evaluate(t)[0]

    def dphi(self, t):
        """Tilt rate at one time.

        Args:
            t: time [s].

        Returns:
            dphi/dt [rad/s], shape (n_tilt,).
        """
        return self.evaluate(t)[1]

    def ddphi(self, t):
        """Tilt acceleration at one time.

        Args:
            t: time [s].

        Returns:
            d^2 phi/dt^2 [rad/s^2], shape (n_tilt,).
        """
        return self.evaluate(t)[2]


def _smooth(s: float) -> tuple[float, float, float]:
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        s * s * s * (10 + s * (-15 + 6 * s)),
        30 * s * s * (1 - s) ** 2,
        60 * s * (1 - s) * (1 - 2 * s),
    )


def smoothstep(s):
    """The quintic sigmoid 10 s^3 - 15 s^4 + 6 s^5 of (4.8) and its derivatives in s.

    Args:
        s: normalised time (dimensionless), scalar or array of any shape; clipped to [0, 1].

    Returns:
        (p, dp/ds, d^2p/ds^2), each of the shape of ``s`` (dimensionless).
    """
    s = np.clip(s, 0.0, 1.0)
    p = s * s * s * (10 + s * (-15 + 6 * s))
    dp = 30 * s * s * (1 - s) ** 2
    ddp = 60 * s * (1 - s) * (1 - 2 * s)
    return p, dp, ddp


@dataclass(frozen=True)
class RampHoldTilt(TiltTrajectory):
    """Tilt to ``phi0`` along ``gamma`` with a quintic ramp, hold, and return (4.1.4).

    phi_x = phi(t) cos(gamma), phi_y = phi(t) sin(gamma) for the hexapod; the fixed axis uses
    phi(t) (``gamma`` must then be 0 or pi).

    Attributes:
        phi0: tilt held [rad].
        ramp: duration of each ramp [s], > 0.
        hold: time at phi0 [s], >= 0.
        gamma: azimuth of the tilt axis [rad].
        n_tilt: 1 (fixed axis) or 2 (hexapod).

    Raises:
        RangeError: a non-finite value, ramp <= 0, hold < 0, n_tilt not 1 or 2, or a fixed
            axis with gamma not 0 or pi.
    """

    phi0: float
    ramp: float
    hold: float
    gamma: float = 0.0
    n_tilt: int = 1

    def __post_init__(self) -> None:
        for name in ("phi0", "gamma"):
            if not math.isfinite(getattr(self, name)):
                raise RangeError(f"{name} = {getattr(self, name)!r} rad must be finite")
        if not (self.ramp > 0 and math.isfinite(self.ramp)):
            raise RangeError(f"ramp = {self.ramp!r} s must be > 0")
        if not (self.hold >= 0 and math.isfinite(self.hold)):
            raise RangeError(f"hold = {self.hold!r} s must be >= 0")
        if self.n_tilt not in (1, 2):
            raise RangeError(f"n_tilt = {self.n_tilt!r} must be 1 or 2")
        if self.n_tilt == 1 and abs(math.sin(self.gamma)) > 1e-12:
            raise RangeError(f"a fixed tilt axis needs gamma = 0 or pi, got {self.gamma!r} rad")

    @property
    def duration(self) -> float:
        """Total duration [s]: two ramps and the hold, 2 ramp + hold."""
        return 2 * self.ramp + self.hold

    def _scalar(self, t):
        t = float(t)
        r, h = self.ramp, self.hold
        if t <= r:
            p, dp, ddp = _smooth(t / r)
            return self.phi0 * p, self.phi0 * dp / r, self.phi0 * ddp / r**2
        if t <= r + h:
            return self.phi0, 0.0, 0.0
        p, dp, ddp = _smooth((self.duration - t) / r)
        return self.phi0 * p, -self.phi0 * dp / r, self.phi0 * ddp / r**2

    def evaluate(self, t):
        """Tilt, rate and acceleration at t in one call.

        Args:
            t: time [s]; before 0 and after ``duration`` the ramps are clamped at rest.

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (n_tilt,): for
            n_tilt = 1 the signed scalar profile (sign of cos gamma), for n_tilt = 2 the profile
            times (cos gamma, sin gamma).
        """
        p, dp, ddp = self._scalar(t)
        if self.n_tilt == 1:
            c = math.copysign(1.0, math.cos(self.gamma))
            return np.array([p * c]), np.array([dp * c]), np.array([ddp * c])
        u = np.array([math.cos(self.gamma), math.sin(self.gamma)])
        return p * u, dp * u, ddp * u


def _check_time(name: str, value: float) -> float:
    return number(name, value, "s", lo=0.0, lo_open=True)


#: a basis function and its derivatives where it vanishes
_REST = (0.0, 0.0, 0.0)


class _LinearTilt(TiltTrajectory):
    """phi(t) = phi_a a(t) + phi_b b(t) for subclasses that define ``basis(t)``."""

    phi_a: float
    phi_b: float
    direction: np.ndarray | None

    def __init__(self, phi_a: float, phi_b: float, direction=None):
        self.phi_a, self.phi_b = float(phi_a), float(phi_b)
        self.direction = None if direction is None else np.asarray(direction, float)

    def basis(self, t: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The two basis functions of the class's equation and their time derivatives at t.

        Args:
            t: time [s]; both functions vanish outside (0, duration).

        Returns:
            ((a, a', a''), (b, b', b'')) with phi(t) = phi_a a(t) + phi_b b(t): a, b
            dimensionless, a', b' [1/s], a'', b'' [1/s^2].
        """
        t = float(t)
        if t <= 0.0 or t >= self.duration:
            return _REST, _REST
        return self._basis(t)

    def basis_array(self, t: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`basis`.

        Args:
            t: times [s], shape (m,).

        Returns:
            Array of shape (6, m), rows a, a', a'', b, b', b'' (units as in :meth:`basis`).
        """
        t = np.asarray(t, float)
        out = np.zeros((6, t.size))
        self._fill_basis(t, out)
        return out

    def _basis(self, t: float):
        """:meth:`basis` at 0 < t < duration."""
        raise NotImplementedError

    def _fill_basis(self, t: np.ndarray, out: np.ndarray) -> None:
        """:meth:`basis_array` into ``out`` (zeros), shape (6, m)."""
        raise NotImplementedError

    def _scalar(self, t):
        (a, da, dda), (b, db, ddb) = self.basis(float(t))
        pa, pb = self.phi_a, self.phi_b
        return pa * a + pb * b, pa * da + pb * db, pa * dda + pb * ddb

    def _out(self, x):
        if self.direction is None:
            return np.array([x])
        return x * self.direction

    def evaluate(self, t):
        """Tilt, rate and acceleration at t in one call.

        Args:
            t: time [s].

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (1,), or (2,) = profile
            times ``direction`` when a direction is set.
        """
        p, dp, ddp = self._scalar(t)
        return self._out(p), self._out(dp), self._out(ddp)

    def max_abs(self) -> float:
        """Largest tilt magnitude over the trajectory.

        Returns:
            max |phi| [rad]: the larger of |phi_a| and |phi_b| (each segment is monotone).
        """
        return max(abs(self.phi_a), abs(self.phi_b))


class SigmoidTilt(_LinearTilt):
    """The three-segment sigmoid tilt of (4.9): 0 -> phi_a -> phi_b -> 0, each by the quintic (4.8).

    phi goes 0 -> phi_a on [0, eta1 tf], phi_a -> phi_b on [eta1 tf, eta2 tf], phi_b -> 0 on
    [eta2 tf, tf], so phi is C2 with zero rate and acceleration at 0, eta1 tf, eta2 tf and tf.

    phi(t) = phi_a a(t) + phi_b b(t) is linear in the parameters; :meth:`basis` gives a, b and
    their derivatives.  For the hexapod the tilt is along ``direction`` (a unit 2-vector:
    phi_x, phi_y = phi(t) * direction).

    Args:
        phi_a: tilt at the end of the first segment, t = eta1 tf [rad].
        phi_b: tilt at the end of the second segment, t = eta2 tf [rad].
        tf: duration [s], > 0.
        eta1: first switching fraction (dimensionless).
        eta2: second switching fraction, 0 < eta1 < eta2 < 1.
        direction: None for the fixed axis (outputs of shape (1,)), or a unit 2-vector
            (phi_x, phi_y) per unit tilt for the hexapod (outputs of shape (2,)).

    Raises:
        RangeError: tf not > 0, or the etas out of order.
    """

    def __init__(
        self,
        phi_a: float,
        phi_b: float,
        tf: float,
        eta1: float = 0.33,
        eta2: float = 0.67,
        direction=None,
    ):
        self.tf = _check_time("tf", tf)
        e1, e2 = float(eta1), float(eta2)
        if not 0.0 < e1 < e2 < 1.0:
            raise RangeError(f"eta = ({eta1!r}, {eta2!r}) must satisfy 0 < eta1 < eta2 < 1")
        self.eta1, self.eta2 = e1, e2
        super().__init__(phi_a, phi_b, direction)

    @property
    def duration(self) -> float:
        """Duration tf [s]."""
        return self.tf

    @property
    def breakpoints(self) -> tuple[float, float]:
        """Switching times (eta1 tf, eta2 tf) [s]."""
        return self.eta1 * self.tf, self.eta2 * self.tf

    def _basis(self, t: float):
        """:meth:`basis` of (4.9) at 0 < t < tf."""
        t1, t2 = self.breakpoints
        tf = self.tf
        if t <= t1:
            p, dp, ddp = _smooth(t / t1)
            return (p, dp / t1, ddp / t1**2), _REST
        if t <= t2:
            d = t2 - t1
            p, dp, ddp = _smooth((t2 - t) / d)
            return (p, -dp / d, ddp / d**2), (1.0 - p, dp / d, -ddp / d**2)
        d = tf - t2
        p, dp, ddp = _smooth((tf - t) / d)
        return _REST, (p, -dp / d, ddp / d**2)

    def _fill_basis(self, t: np.ndarray, out: np.ndarray) -> None:
        """:meth:`basis_array` of (4.9) into ``out``."""
        t1, t2 = self.breakpoints
        tf = self.tf
        s1 = (t > 0) & (t <= t1)
        s2 = (t > t1) & (t <= t2)
        s3 = (t > t2) & (t < tf)
        p, dp, ddp = smoothstep(t[s1] / t1)
        out[0, s1], out[1, s1], out[2, s1] = p, dp / t1, ddp / t1**2
        d = t2 - t1
        p, dp, ddp = smoothstep((t2 - t[s2]) / d)
        out[0, s2], out[1, s2], out[2, s2] = p, -dp / d, ddp / d**2
        out[3, s2], out[4, s2], out[5, s2] = 1.0 - p, dp / d, -ddp / d**2
        d = tf - t2
        p, dp, ddp = smoothstep((tf - t[s3]) / d)
        out[3, s3], out[4, s3], out[5, s3] = p, -dp / d, ddp / d**2

    def reversed(self) -> SigmoidTilt:
        """The time-reversed tilt phi'(t) = phi(tf - t) of 4.1.2 (the retraction).

        For eta1 = 1 - eta2 its parameters are (phi_b, phi_a) with the same etas; otherwise the
        etas become (1 - eta2, 1 - eta1).

        Returns:
            A new :class:`SigmoidTilt` with the same tf and direction.
        """
        return SigmoidTilt(
            self.phi_b, self.phi_a, self.tf, 1.0 - self.eta2, 1.0 - self.eta1, self.direction
        )


class SinusoidTilt(_LinearTilt):
    """The sin^3 tilt of Remark 4.1.1, (4.10)-(4.11): two sin^3 lobes of heights phi_a, phi_b.

    phi = phi_a sin^3(w1 t) on [0, tf1], phi_b sin^3(w2 (t - tf1)) on [tf1, tf2], with
    w1 tf1 = pi and w2 (tf2 - tf1) = pi.  phi, phi' and phi'' vanish at 0, tf1 and tf2, so phi
    is C2.

    Args:
        phi_a: amplitude of the first lobe [rad].
        phi_b: amplitude of the second lobe [rad].
        tf1: end of the first lobe [s], > 0.
        tf2: end of the second lobe, the duration [s], > tf1.
        direction: None for the fixed axis (outputs of shape (1,)), or a unit 2-vector for the
            hexapod (outputs of shape (2,)).

    Raises:
        RangeError: tf1 or tf2 not > 0, or tf2 <= tf1.
    """

    def __init__(self, phi_a: float, phi_b: float, tf1: float, tf2: float, direction=None):
        self.tf1 = _check_time("tf1", tf1)
        self.tf2 = _check_time("tf2", tf2)
        if not self.tf2 > self.tf1:
            raise RangeError(f"tf2 = {tf2!r} s must exceed tf1 = {tf1!r} s")
        super().__init__(phi_a, phi_b, direction)

    @property
    def duration(self) -> float:
        """Duration tf2 [s]."""
        return self.tf2

    @staticmethod
    def _s3(x, w):
        s, c = math.sin(x), math.cos(x)
        return s**3, 3 * s * s * c * w, w * w * (6 * s * c * c - 3 * s**3)

    def _basis(self, t: float):
        """:meth:`basis` of (4.10)-(4.11) at 0 < t < tf2.

        a = sin^3(w1 t) on [0, tf1], b = sin^3(w2 (t - tf1)) on [tf1, tf2].
        """
        if t <= self.tf1:
            w = math.pi / self.tf1
            return self._s3(w * t, w), _REST
        w = math.pi / (self.tf2 - self.tf1)
        return _REST, self._s3(w * (t - self.tf1), w)

    def _fill_basis(self, t: np.ndarray, out: np.ndarray) -> None:
        """:meth:`basis_array` of (4.10)-(4.11) into ``out``."""
        for row, sel, w, t0 in (
            (0, (t > 0) & (t <= self.tf1), math.pi / self.tf1, 0.0),
            (3, (t > self.tf1) & (t < self.tf2), math.pi / (self.tf2 - self.tf1), self.tf1),
        ):
            x = w * (t[sel] - t0)
            sn, cs = np.sin(x), np.cos(x)
            out[row, sel] = sn**3
            out[row + 1, sel] = 3 * sn * sn * cs * w
            out[row + 2, sel] = w * w * (6 * sn * cs * cs - 3 * sn**3)


def quintic_patch(phi_c, w_c, a_c, phi_f, w_f, a_f, dt: float) -> np.ndarray:
    """Coefficients a_0..a_5 of the quintic patch (5.17)-(5.23) between two tilt states.

    phi(t) = sum a_i (t / dt)^i matches (phi_c, w_c, a_c) at t = 0 and (phi_f, w_f, a_f) at
    t = dt.

    Args:
        phi_c: tilt at the start [rad].
        w_c: tilt rate at the start [rad/s].
        a_c: tilt acceleration at the start [rad/s^2].
        phi_f: tilt at the end [rad].
        w_f: tilt rate at the end [rad/s].
        a_f: tilt acceleration at the end [rad/s^2].
        dt: duration of the patch [s], > 0.

    Returns:
        Coefficients (a_0, ..., a_5) [rad], shape (6,), of the polynomial in s = t / dt.

    Raises:
        RangeError: dt not > 0.
    """
    dt = _check_time("dt", dt)
    d = phi_f - phi_c
    a5 = 6 * d - 3 * (w_f + w_c) * dt + 0.5 * (a_f - a_c) * dt**2
    a4 = -15 * d + (7 * w_f + 8 * w_c) * dt - 0.5 * (2 * a_f - 3 * a_c) * dt**2
    a3 = 10 * d - (4 * w_f + 6 * w_c) * dt + 0.5 * (a_f - 3 * a_c) * dt**2
    return np.array([phi_c, w_c * dt, 0.5 * a_c * dt**2, a3, a4, a5])


def _quintic(c, s: float, dt: float) -> tuple[float, float, float]:
    """(phi, phi', phi'') of sum c_i s^i at s = t / dt (Horner), derivatives in time."""
    p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
    dp = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
    ddp = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
    return p, dp / dt, ddp / dt**2


class QuinticPatch(TiltTrajectory):
    """A tilt segment given by :func:`quintic_patch` (5.17)-(5.23), starting at ``t0``.

    Args:
        start: (phi [rad], dphi [rad/s], ddphi [rad/s^2]) at t0.
        end: (phi [rad], dphi [rad/s], ddphi [rad/s^2]) at t0 + dt.
        dt: duration [s], > 0.
        t0: start time [s]; before t0 and after t0 + dt the patch is clamped at its ends.
    """

    def __init__(self, start, end, dt: float, t0: float = 0.0):
        self.coef = quintic_patch(*start, *end, dt)
        self.dt = float(dt)
        self.t0 = float(t0)

    @property
    def duration(self) -> float:
        """Duration dt [s]."""
        return self.dt

    def _scalar(self, t):
        s = min(max((float(t) - self.t0) / self.dt, 0.0), 1.0)
        return _quintic(self.coef, s, self.dt)

    def evaluate(self, t):
        """Tilt, rate and acceleration at t in one call.

        Args:
            t: time [s]; clamped to [t0, t0 + dt].

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (1,).
        """
        p, dp, ddp = self._scalar(t)
        return np.array([p]), np.array([dp]), np.array([ddp])


class PatchedSigmoidTilt(SigmoidTilt):
    """The three-segment sigmoid (4.9) whose first segment starts from a moving tilt.

    On [0, eta1 tf] the quintic patch (5.17)-(5.23) from ``start`` = (phi_c, omega_c, alpha_c)
    to (phi_a, 0, 0), then phi_a -> phi_b -> 0 as in (4.9).  This is the updated trajectory of
    5.2.1 (Fig. 5-7): it joins the running one with phi, phi' and phi'' continuous.

    phi(t) = c(t) + phi_a a(t) + phi_b b(t) stays affine in the parameters: the patch from
    (phi_c, omega_c, alpha_c) to (phi_a, 0, 0) is the patch from the start to rest at 0, c(t),
    plus phi_a times the quintic sigmoid (4.8), which is a(t) on the first segment.

    Args:
        start: (phi_c [rad], omega_c [rad/s], alpha_c [rad/s^2]) at t = 0.
        phi_a: tilt at t = eta1 tf [rad].
        phi_b: tilt at t = eta2 tf [rad].
        tf: duration [s], > 0.
        eta1: first switching fraction (dimensionless).
        eta2: second switching fraction, 0 < eta1 < eta2 < 1.
        direction: None for the fixed axis, or a unit 2-vector for the hexapod.

    Raises:
        RangeError: as :class:`SigmoidTilt`, or ``start`` not three finite numbers.
    """

    def __init__(
        self,
        start,
        phi_a: float,
        phi_b: float,
        tf: float,
        eta1: float = 0.33,
        eta2: float = 0.67,
        direction=None,
    ):
        super().__init__(phi_a, phi_b, tf, eta1, eta2, direction)
        st = tuple(float(x) for x in start)
        if len(st) != 3 or not all(math.isfinite(x) for x in st):
            raise RangeError(f"start = {start!r} must be finite (phi, dphi, ddphi)")
        self.start = st
        self.offset_coef = quintic_patch(*st, 0.0, 0.0, 0.0, self.eta1 * self.tf)

    def offset(self, t: float) -> tuple[float, float, float]:
        """The offset c(t): the patch from the start to rest at 0 over [0, eta1 tf].

        Args:
            t: time [s]; the offset is zero outside [0, eta1 tf).

        Returns:
            (c [rad], c' [rad/s], c'' [rad/s^2]).
        """
        t1 = self.eta1 * self.tf
        if t < 0.0 or t >= t1:
            return 0.0, 0.0, 0.0
        return _quintic(self.offset_coef, t / t1, t1)

    def offset_array(self, t: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`offset`.

        Args:
            t: times [s], shape (m,).

        Returns:
            Array of shape (3, m), rows c [rad], c' [rad/s], c'' [rad/s^2].
        """
        t = np.asarray(t, float)
        return np.array([self.offset(float(x)) for x in t]).T.reshape(3, t.size)

    def _scalar(self, t):
        p, dp, ddp = super()._scalar(t)
        c, dc, ddc = self.offset(float(t))
        return p + c, dp + dc, ddp + ddc

    def max_abs(self) -> float:
        """Largest tilt magnitude, sampled at 801 points (the patch need not be monotone).

        Returns:
            max |phi| [rad] over [0, tf].
        """
        t = np.linspace(0.0, self.tf, 801)
        return float(max(abs(self._scalar(x)[0]) for x in t))

    def reversed(self):
        """Not available: a patched sigmoid starts from a moving tilt, so it has no retraction.

        Raises:
            NotImplementedError: always.
        """
        raise NotImplementedError("a patched sigmoid starts from a moving tilt: no retraction")
