"""The tilt law (5.1) and its time-varying-reference form (5.15)-(5.16).

The tilt is a pseudo-input (Appendix D): the controller returns the desired tilt phi_d and the
simulator's servo (the computed torque (D.1) / (3.7) on the nominal model) makes the tilt
joint follow it.  The controller sees what the simulator measures: the free joint's quantized
encoder angle and its estimated (filtered) velocity.

    sin phi = sin(k1 (theta_ref - theta) + k2bar (theta_ref' - theta')) sin(theta) / k

with theta = theta_i + alpha the pendulum angle (3.10) (theta_i the joint reading), and
theta_ref = thetaf (5.1) or the quintic sigmoid (5.15) from theta0 to thetaf over tf1.

The command filter
------------------
On the exact model the tilt's acceleration drives the free link through the inertial coupling
-H_i1 / H_ii phi_ddot, which the pendulum (3.9), and so Appendix D's cascade argument, leaves
out.  The law's velocity term feeds theta_dot back into phi_d with gain
c = k2bar cos(psi) sin(theta) / k, so a servo that follows phi_d with bandwidth lambda closes
a fast loop theta_dot -> phi_d -> phi_ddot -> theta_ddot.  With kappa = (H_i1 / H_ii) c its
characteristic polynomial is s^2 + (2 - kappa lambda) lambda s + lambda^2: unstable when
kappa lambda > 2.  With the servo's lambda = 100 1/s that is kappa > 0.02 s, which 6.1.2's gains
reach near the fold, where the folded arm lies along the tilt axis and H_i1 is largest
(fixed3 with joint 3 at 0, k = 5, k2bar = 0.2: kappa = 0.040 s at 10 deg, 0.008 s at 70 deg;
hexapod4 about gamma = 0, k = 12, k2bar = 0.3: 0.031 s at the fold, 0.007 s at 67 deg), and
the link is then thrown by tilt accelerations of tens of rad/s^2.  The
controller therefore passes phi_d through a critically damped second-order filter of natural
frequency ``filter_omega`` (40 rad/s by default: stable up to kappa = 0.05 s, and its phase
lag at the closed loop's 1-2 rad/s is a few degrees, which the lightly damped gains of 6.1.2
(damping ratio about 0.1) tolerate; 10 rad/s already costs them a 0.2-0.5 deg limit cycle)
and hands the servo the filtered (phi_d, phi_d', phi_d''), so the servo's feedforward is
consistent.  ``filter_omega=None`` gives the raw law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import MISSING, angle, number, renamed
from .._record import Record
from ..analysis.lyapunov import ClosedLoop
from ..errors import RangeError
from ..plants import PendulumPlant, plant_of
from ..trajectory import smoothstep

__all__ = ["CommandHistory", "LyapunovController", "TiltBoundReport", "sigmoid_reference"]


@dataclass(frozen=True)
class CommandHistory(Record):
    """The commands :class:`LyapunovController` issued, one entry per call.

    ``history()["phi_d"]`` and ``dict(history())`` still work (the dict it returned before).

    Attributes:
        t: call times [s], shape (n,).
        phi_d: the law's tilt (5.1) / (5.16) before the command filter, clipped to
            ``max_tilt`` [rad], shape (n,).
        psi: the law's argument k1 (theta_ref - theta) + k2bar (theta_ref' - theta') [rad],
            shape (n,).
        bound_active: whether ``max_tilt`` clipped phi_d, shape (n,) (bool).
    """

    t: np.ndarray
    phi_d: np.ndarray
    psi: np.ndarray
    bound_active: np.ndarray

    @property
    def initial_tilt(self) -> float:
        """The first command phi_d [rad]: phi_0 of (5.14) for a start at rest (nan: no calls)."""
        return float(self.phi_d[0]) if self.phi_d.size else math.nan


@dataclass(frozen=True)
class TiltBoundReport(Record):
    """When the tilt bound of :class:`LyapunovController` was active.

    Attributes:
        max_tilt_deg: the bound [deg] (None: no bound).
        active_s: total time the bound clipped the command [s].
        first_s: the first clipped call's time [s] (None: never clipped).
        last_s: the last clipped call's time [s] (None: never clipped).
    """

    max_tilt_deg: float | None
    active_s: float
    first_s: float | None
    last_s: float | None


def sigmoid_reference(theta0: float, thetaf: float, tf1: float, t):
    """The time-varying reference (5.15): a quintic sigmoid from theta0 to thetaf over tf1.

    Args:
        theta0: the reference's start [rad].
        thetaf: its end, held after ``tf1`` [rad].
        tf1: its duration [s], > 0.
        t: time(s) [s], a scalar or an array of any shape.

    Returns:
        (theta_ref [rad], theta_ref' [rad/s], theta_ref'' [rad/s^2]), each of ``t``'s shape.

    Raises:
        RangeError: ``tf1`` not a finite positive duration.
    """
    if not (tf1 > 0 and math.isfinite(tf1)):
        raise RangeError(f"tf1 = {tf1!r} s must be > 0")
    p, dp, ddp = smoothstep(np.asarray(t, float) / tf1)
    d = thetaf - theta0
    return theta0 + p * d, dp * d / tf1, ddp * d / tf1**2


class LyapunovController:
    """Feedback tilt law (5.1), or (5.16) with ``tf1``, as a simulator controller.

    Args:
        model: the planning model: a ``ModulatedPendulum`` (its alpha turns joint readings
            into pendulum angles) or a ``Subsystem`` with one free joint (its pendulum is
            used, and the tilt is returned along the axis at ``gamma`` for the hexapod), or a
            one-link plant of either (:func:`pin_snake.plants.plant_of`).
        thetaf: target joint reading [rad], in [0, pi] (``theta_f=``: its deprecated name).
        k: scale k >= 1; k1: stiffness > 0; k2bar: damping k2bar > 0 [s] of (5.1)/(5.16)
            (``k2=``: its deprecated name; the non-dimensional k2 of (5.3) is
            sqrt(A / k) k2bar, :meth:`closed_loop`).
        tf1: duration of the sigmoid reference (5.15) [s]; None for the fixed reference.
        theta0: start of the reference [rad]; default: the first measured angle.
        max_tilt: bound on |phi| [rad] (wing-box clearance); the command is clipped to it and
            the time the bound is active is recorded.
        gamma: tilt axis [rad] (default the model's own: 0 for the hexapod, -azimuth for a
            fixed axis).
        filter_omega: natural frequency [rad/s] of the command filter (module docstring);
            None: return the raw law's phi_d; ``"auto"``: 40 rad/s on an exact subsystem, None
            on the pendulum (which has no inertial coupling, and whose tilt is the input).
        observer_omega: bandwidth [rad/s] of a state observer for (theta_i, theta_i'): it
            predicts with the pendulum (3.9) under the measured tilt and corrects with the
            encoder (critically damped gains 2 w dt, w^2 dt).  A 1000-count encoder (x1)
            differentiated and low-passed at 20 Hz gives velocity steps of 0.7 rad/s per
            count, which the law turns into tilt accelerations of several rad/s^2 RMS (3.2
            measured on 6.1.2's move): noise the link feels through H_i1.  None: use the
            simulator's measured velocity; ``"auto"``: 10 rad/s on an exact subsystem, None on
            the pendulum.

    Calling it with (t, measurement) returns (phi_d, phi_d', phi_d'') with the filter, or
    phi_d without it (each of shape (n_tilt,)).  ``history()`` gives the
    commands it issued; ``bound_active_time`` the time [s] the tilt bound clipped them.

    Raises:
        RangeError: k < 1 (then |sin phi| in (5.1) could exceed 1), k1 or k2 not > 0,
            thetaf or theta0 outside [0, pi], tf1 not > 0, max_tilt outside (0, pi/2],
            filter_omega or observer_omega not > 0 (or None, "auto"), or a model with other
            than one free joint.
    """

    def __init__(
        self,
        model,
        thetaf: float = MISSING,
        *,
        k: float,
        k1: float,
        k2bar: float = MISSING,
        tf1: float | None = None,
        theta0: float | None = None,
        max_tilt: float | None = None,
        gamma: float | None = None,
        filter_omega: float | str | None = "auto",
        observer_omega: float | str | None = "auto",
        theta_f: float = MISSING,
        k2: float = MISSING,
    ):
        thetaf = renamed("LyapunovController", "thetaf", thetaf, "theta_f", theta_f)
        k2bar = renamed("LyapunovController", "k2bar", k2bar, "k2", k2)
        plant = plant_of(model, gamma=gamma, n_free=1, user="LyapunovController")
        self.plant = plant
        self.pendulum = plant.approximation
        self.joint = plant.joints[0]
        gamma = plant.gamma
        self.direction = plant.tilt_vector
        if not (k >= 1 and math.isfinite(k)):
            raise RangeError(f"k = {k!r} must be >= 1 (so that |sin phi| <= 1 in (5.1))")
        number("k1", k1, lo=0, lo_open=True)
        number("k2bar", k2bar, "s", lo=0, lo_open=True)
        angle("thetaf", thetaf)
        if tf1 is not None and not (tf1 > 0 and math.isfinite(tf1)):
            raise RangeError(f"tf1 = {tf1!r} s must be > 0")
        if theta0 is not None:
            angle("theta0", theta0)
        if max_tilt is not None and not (0 < max_tilt <= math.pi / 2):
            raise RangeError(f"max_tilt = {max_tilt!r} rad must be in (0, pi/2]")
        if isinstance(filter_omega, str):
            if filter_omega != "auto":
                raise RangeError(f"filter_omega = {filter_omega!r}: a frequency, None or 'auto'")
            filter_omega = 40.0 if plant.exact else None
        if filter_omega is not None and not (filter_omega > 0 and math.isfinite(filter_omega)):
            raise RangeError(f"filter_omega = {filter_omega!r} rad/s must be > 0 (or None)")
        self.filter_omega = filter_omega
        if isinstance(observer_omega, str):
            if observer_omega != "auto":
                raise RangeError(
                    f"observer_omega = {observer_omega!r}: a frequency, None or 'auto'"
                )
            observer_omega = 10.0 if plant.exact else None
        if observer_omega is not None and not (
            observer_omega > 0 and math.isfinite(observer_omega)
        ):
            raise RangeError(f"observer_omega = {observer_omega!r} rad/s must be > 0 (or None)")
        self.observer_omega = observer_omega
        self.k, self.k1, self.k2bar = float(k), float(k1), float(k2bar)
        self.thetaf = float(thetaf)
        self.tf1 = tf1
        self.theta0 = theta0
        self.max_tilt = max_tilt
        self.gamma = float(gamma)
        # pendulum angle = joint reading + offset  (alpha, and the axis for the hexapod)
        self.offset = self.pendulum.alpha - self.pendulum.axis_sign * self.gamma
        #: the observer's predictor: the pendulum (3.9) about the controller's axis
        self._predictor = PendulumPlant(self.pendulum, gamma=self.gamma)
        self.reset()

    def reset(self) -> None:
        """Forget the latched start and the command history (to reuse the controller)."""
        self._theta0 = self.theta0
        self._log: list[tuple[float, float, float, bool]] = []
        self.bound_active_time = 0.0
        self._t_prev = None
        self._f = None  # filter state (phi, dphi)
        self._obs = None  # observer state (theta, dtheta, t)

    @property
    def theta_f(self) -> float:
        """The deprecated name of :attr:`thetaf` [rad]."""
        return self.thetaf

    @property
    def k2(self) -> float:
        """The deprecated name of :attr:`k2bar` [s] (not the non-dimensional k2 of (5.3))."""
        return self.k2bar

    # --- the law ---------------------------------------------------------------------
    def reference(self, t: float) -> tuple[float, float]:
        """The reference of the law at time ``t`` [s], as joint readings.

        Returns:
            (theta_ref [rad], theta_ref' [rad/s]): (thetaf, 0) for (5.1), the sigmoid (5.15)
            from the latched start for (5.16).
        """
        if self.tf1 is None:
            return self.thetaf, 0.0
        r, dr, _ = sigmoid_reference(self._theta0, self.thetaf, self.tf1, t)
        return float(r), float(dr)

    def tilt(self, t: float, theta_i: float, dtheta_i: float) -> tuple[float, float, bool]:
        """The law (5.1) / (5.16) for one state, before the command filter.

        sin phi_d = sin(psi) sin(theta_i + alpha) / k with
        psi = k1 (theta_ref - theta_i) + k2bar (theta_ref' - theta_i'); the first call latches
        the reference's start theta0 (when not given).

        Args:
            t: time [s].
            theta_i: the free joint's reading [rad].
            dtheta_i: its velocity [rad/s].

        Returns:
            (phi_d [rad], psi [rad], whether ``max_tilt`` clipped phi_d).

        Raises:
            RangeError: a non-finite time, angle or rate (no command is made of it; in the
                simulator this puts the arm in its safe state).
        """
        for name, v in (("t", t), ("theta", theta_i), ("theta_dot", dtheta_i)):
            if not math.isfinite(v):
                raise RangeError(
                    f"LyapunovController: {name} = {v!r} is not finite; no tilt is commanded"
                )
        if self._theta0 is None:
            self._theta0 = float(theta_i)
        ref, dref = self.reference(t)
        psi = self.k1 * (ref - theta_i) + self.k2bar * (dref - dtheta_i)
        s = math.sin(psi) * math.sin(theta_i + self.offset) / self.k
        phi = math.asin(min(1.0, max(-1.0, s)))
        active = False
        if self.max_tilt is not None and abs(phi) > self.max_tilt:
            phi = math.copysign(self.max_tilt, phi)
            active = True
        return phi, psi, active

    def estimate(self, t: float, meas) -> tuple[float, float]:
        """The free-joint state the law uses at ``t`` [s].

        Without an observer it is the measurement; with one, the observer predicts with the
        pendulum (3.9) under the measured tilt and corrects with the encoder reading.

        Args:
            t: time [s].
            meas: the simulator's measurement (``angle(joint)``, ``velocity(joint)``, ``phi``).

        Returns:
            (theta_i [rad], theta_i' [rad/s]).
        """
        y = meas.angle(self.joint)
        if self.observer_omega is None:
            return y, meas.velocity(self.joint)
        if self._obs is None:
            self._obs = [y, meas.velocity(self.joint), t]
            return y, self._obs[1]
        x, v, t0 = self._obs
        dt = t - t0
        if dt > 0:
            # predict with the pendulum (3.9) under the measured tilt, then correct
            phi = float(meas.phi @ self.direction)
            a = self._predictor.accel(x, v, phi, 0.0, 0.0)
            x += dt * v + 0.5 * dt * dt * a
            v += dt * a
            w = self.observer_omega
            e = y - x
            x += 2 * w * dt * e
            v += w * w * dt * e
        self._obs = [x, v, t]
        return x, v

    def __call__(self, t: float, meas):
        """The tilt command at ``t`` [s] from the measurement (the simulator's controller call).

        Args:
            t: time [s], non-decreasing between calls (the filter integrates over the step).
            meas: the simulator's measurement.

        Returns:
            phi_d [rad] along the tilt direction, shape (n_tilt,), without the command filter;
            with it (phi_d, phi_d' [rad/s], phi_d'' [rad/s^2]) of the filtered command.

        Raises:
            RangeError: a non-finite time or state (see :meth:`tilt`).
        """
        phi, psi, active = self.tilt(t, *self.estimate(t, meas))
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        if active:
            self.bound_active_time += dt
        self._t_prev = t
        self._log.append((t, phi, psi, active))
        if self.filter_omega is None:
            return phi * self.direction
        if self._f is None:  # start from the measured tilt, at rest
            self._f = [float(meas.phi @ self.direction), 0.0]
        x, v = self._f
        w = self.filter_omega
        n = max(1, math.ceil(dt * w / 0.02))
        h = dt / n
        for _ in range(n):  # semi-implicit Euler, w h <= 0.02
            v += h * (w * w * (phi - x) - 2 * w * v)
            x += h * v
        self._f = [x, v]
        acc = w * w * (phi - x) - 2 * w * v
        u = self.direction
        return x * u, v * u, acc * u

    # --- records and analysis ----------------------------------------------------------
    def history(self) -> CommandHistory:
        """The law's commands over the calls made since the last :meth:`reset`.

        Returns:
            A :class:`CommandHistory` (arrays of shape (n_calls,)).
        """
        a = np.array(self._log, float).reshape(-1, 4)
        return CommandHistory(t=a[:, 0], phi_d=a[:, 1], psi=a[:, 2], bound_active=a[:, 3] > 0.5)

    def bound_report(self) -> TiltBoundReport:
        """When the tilt bound ``max_tilt`` clipped the law's command.

        Returns:
            A :class:`TiltBoundReport` (total time [s], first and last clipped instants).
        """
        h = self.history()
        on = h.t[h.bound_active]
        return TiltBoundReport(
            max_tilt_deg=None if self.max_tilt is None else math.degrees(self.max_tilt),
            active_s=self.bound_active_time,
            first_s=float(on[0]) if on.size else None,
            last_s=float(on[-1]) if on.size else None,
        )

    def closed_loop(self) -> ClosedLoop:
        """The non-dimensional closed loop (5.3) of the fixed-reference law (5.1).

        On the planning pendulum, with the time scale tau = sqrt(A / k) t, so that
        k2 = sqrt(A / k) k2bar, and thetaf taken as a pendulum angle (3.10).

        Returns:
            A :class:`~pin_snake.analysis.lyapunov.ClosedLoop` (for V (5.5), its derivative
            (5.8) and the region of attraction).
        """
        return ClosedLoop.from_gains(
            self.pendulum.A, self.k, self.k1, self.k2bar, self.thetaf + self.offset
        )

    def dead_band(self, torque: float) -> float:
        """Half-width of the band around thetaf where the law cannot beat a resisting torque.

        There the law's gravity torque sin(k1 e) sin^2(theta) / k M g r (from (5.2), e the
        error) is below ``torque``, so a link stopped in the band stays stopped.  This is the
        steady-state error 5.1.4 attributes to Coulomb friction; it grows with k / k1.

        Args:
            torque: the resisting torque [N m] (Coulomb friction, stiction, hose).

        Returns:
            The half-width [rad]; pi / (2 k1) when the law cannot overcome ``torque`` at all.

        Raises:
            RangeError: the pendulum has no inertia (M g r = A H_ii needs it).
        """
        if self.pendulum.inertia is None:
            raise RangeError("dead_band needs the pendulum's inertia (M g r = A inertia)")
        mgr = self.pendulum.A * self.pendulum.inertia
        s2 = math.sin(self.thetaf + self.offset) ** 2
        x = torque * self.k / (mgr * s2)
        return math.asin(min(1.0, x)) / self.k1 if x < 1 else math.pi / (2 * self.k1)

    def initial_tilt(self, theta0: float) -> float:
        """The first tilt phi_0 of the fixed-reference law, (5.14).

        Args:
            theta0: the joint reading at the start, at rest [rad].

        Returns:
            phi_0 = asin(sin(k1 (thetaf - theta0)) sin(theta0 + alpha) / k) [rad] (before any
            ``max_tilt`` clipping).
        """
        s = math.sin(self.k1 * (self.thetaf - theta0)) * math.sin(theta0 + self.offset) / self.k
        return math.asin(s)
