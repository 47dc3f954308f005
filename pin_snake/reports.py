"""Reports on the exact dynamics of Ch. 3: modulating coefficients and approximation errors.

Above :mod:`pin_snake.model` (which owns the exact terms) and
:mod:`pin_snake.approximate` (the approximate models); every number here is computed from a
loaded model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._record import Record
from .approximate import ModulatedDoublePendulum, small_angle_tilt
from .errors import RangeError
from .model import Subsystem

__all__ = [
    "PseudoInputBounds",
    "sigmoid_bounds",
    "ModulatingReport",
    "PendulumError",
    "DoublePendulumError",
    "modulating_report",
    "pendulum_error",
    "double_pendulum_error",
    "tilt_small_angle",
    "tilt_exact",
    "link_summary",
    "double_pendulum_summary",
]


@dataclass(frozen=True)
class PseudoInputBounds:
    """Bounds on the pseudo-input of (3.6): |phi| <= phi, |phidot| <= dphi, |phiddot| <= ddphi."""

    phi: float
    dphi: float
    ddphi: float


def sigmoid_bounds(amplitude: float, segment: float) -> PseudoInputBounds:
    """Peak tilt, rate and acceleration of a quintic sigmoid (4.8).

    Args:
        amplitude: the sigmoid's change a [rad].
        segment: its duration T [s], > 0.

    Returns:
        The bounds |a| [rad], 15/8 |a|/T [rad/s] and 10/sqrt(3) |a|/T^2 [rad/s^2].

    Raises:
        RangeError: ``segment`` is not > 0.
    """
    if not segment > 0:
        raise RangeError(f"segment duration {segment} s must be > 0")
    a = abs(amplitude)
    return PseudoInputBounds(a, 1.875 * a / segment, 10 / math.sqrt(3) * a / segment**2)


@dataclass(frozen=True)
class ModulatingReport(Record):
    """The modulating coefficients of (3.6) over the free angle (Fig. 3-2).

    Attributes:
        theta: free-joint angles [rad], shape (n,).
        inertial: H12/H22 (dimensionless, times phiddot), shape (n,).
        centrifugal: f2/H22 (dimensionless, times phidot^2), shape (n,).
        gravity: g2/H22 [1/m] (times g sin phi it is an acceleration), shape (n,).
        gravity_accel: g times ``gravity`` [s^-2], shape (n,).
        max: the largest magnitude of each of the four arrays, keyed by their names.
        ratio_gravity_to_inertial: max |g2/H22| / max |H12/H22| [1/m].
        ratio_inertial_to_centrifugal: max |H12/H22| / max |f2/H22|.
        ordering_holds: max |g2/H22| > max |H12/H22| > max |f2/H22| (Fig. 3-2's claim).
    """

    theta: np.ndarray
    inertial: np.ndarray
    centrifugal: np.ndarray
    gravity: np.ndarray
    gravity_accel: np.ndarray
    max: dict
    ratio_gravity_to_inertial: float
    ratio_inertial_to_centrifugal: float
    ordering_holds: bool


@dataclass(frozen=True)
class PendulumError(Record):
    """How well the modulated pendulum (3.9) matches the exact free link (3.6).

    Attributes:
        A: the pendulum's A [s^-2].
        alpha: its alpha [rad].
        gravity_rel: max |exact gravity term - pendulum| / (A sin phi_max).
        accel_rel: max |pendulum - exact| / max |exact| acceleration.
        accel_rms_rel: the same in RMS.
        bounds: the pseudo-input bounds sampled.
        samples: the number of sampled states.
    """

    A: float
    alpha: float
    gravity_rel: float
    accel_rel: float
    accel_rms_rel: float
    bounds: PseudoInputBounds
    samples: int


@dataclass(frozen=True)
class DoublePendulumError(Record):
    """How well the modulated double pendulum (3.22) matches the exact two-link subsystem.

    Attributes:
        double_pendulum: the model compared.
        mass_matrix_rel: max error of the free-free block of H, relative to its largest entry.
        coriolis_rel: the same for the in-plane Coriolis terms at zero tilt rate.
        gravity_rel: exact gravity against (3.21) with the exact (phi, gamma).
        gravity_small_angle_rel: the same with (4.17)-(4.18).
        accel_rel: max free-link acceleration error relative to the largest exact one.
        accel_rms_rel: the same in RMS.
        bounds: the pseudo-input bounds sampled.
        samples: the number of sampled states.
    """

    double_pendulum: ModulatedDoublePendulum
    mass_matrix_rel: float
    coriolis_rel: float
    gravity_rel: float
    gravity_small_angle_rel: float
    accel_rel: float
    accel_rms_rel: float
    bounds: PseudoInputBounds
    samples: int


def _sampled_fit(approx, exact, bounds: PseudoInputBounds, n: int) -> dict:
    """The fields both error reports end with.

    The model's free-link accelerations ``approx`` against the exact ones (arrays of one shape
    [rad/s^2]), max and RMS, relative to the largest exact one; the bounds sampled and the
    number of samples.
    """
    err = np.asarray(approx) - np.asarray(exact)
    peak = np.max(np.abs(exact))
    return {
        "accel_rel": float(np.max(np.abs(err)) / peak),
        "accel_rms_rel": float(np.sqrt(np.mean(err**2)) / peak),
        "bounds": bounds,
        "samples": n,
    }


def modulating_report(sub: Subsystem, n: int = 181, gamma: float | None = None) -> ModulatingReport:
    """The modulating coefficients of (3.6) over [0, pi] and the ordering claimed for Fig. 3-2.

    Returns ``theta`` [rad], the coefficient arrays (see
    :meth:`Subsystem.modulating_coefficients`), their maxima, and ``ordering_holds``: whether
    max |g2/H22| > max |H12/H22| > max |f2/H22|.  g2/H22 is in 1/m (times g sin(phi) it is
    an acceleration), the other two are dimensionless (times phiddot and phidot^2), so the
    ordering compares magnitudes of coefficients as Fig. 3-2 does, not of accelerations.

    Args:
        sub: a subsystem with one free joint.
        n: the number of angles in [0, pi].
        gamma: the tilt axis [rad]; None: the subsystem's own.

    Returns:
        A :class:`ModulatingReport` (arrays of shape (n,)).
    """
    theta = np.linspace(0.0, math.pi, n)
    c = sub.modulating_coefficients(theta, gamma)
    maxima = {k: float(np.max(np.abs(v))) for k, v in c.items()}
    holds = maxima["gravity"] > maxima["inertial"] > maxima["centrifugal"]
    return ModulatingReport(
        theta=theta,
        **c,
        max=maxima,
        ratio_gravity_to_inertial=maxima["gravity"] / maxima["inertial"],
        ratio_inertial_to_centrifugal=maxima["inertial"] / maxima["centrifugal"],
        ordering_holds=bool(holds),
    )


def pendulum_error(
    sub: Subsystem,
    bounds: PseudoInputBounds,
    n: int = 2000,
    seed: int = 0,
) -> PendulumError:
    """Error of the modulated pendulum (3.9) against the exact free-link acceleration (3.6).

    Samples states with theta_i in [0, pi], free-link velocity in +-1 rad/s and the
    pseudo-input inside ``bounds`` (fixed axis), and returns:

    * ``gravity_rel``: max |exact gravity term - pendulum| / A sin(phi_max): the gravity term
      itself (a rigid body about a fixed axis gives exactly -A sin(theta) sin(phi)).
    * ``accel_rel``: max |pendulum - exact| / max |exact|: what neglecting the inertial and
      centrifugal terms costs at these pseudo-input bounds.
    * ``accel_rms_rel``: the same in RMS.

    Args:
        sub: a subsystem with one free joint.
        bounds: the pseudo-input's bounds.
        n: the number of sampled states.
        seed: the sampler's seed.

    Returns:
        A :class:`PendulumError`.
    """
    k = sub.n_tilt
    pend = sub.pendulum()
    rng = np.random.default_rng(seed)
    u = sub.tilt_direction(0.0)
    exact = np.empty(n)
    approx = np.empty(n)
    grav_err = 0.0
    for i in range(n):
        th = rng.uniform(0, math.pi)
        phi = rng.uniform(-bounds.phi, bounds.phi)
        dphi = rng.uniform(-bounds.dphi, bounds.dphi)
        ddphi = rng.uniform(-bounds.ddphi, bounds.ddphi)
        dth = rng.uniform(-1, 1)
        q = np.zeros(sub.nq)
        dq = np.zeros(sub.nq)
        q[: sub.n_tilt] = phi * u
        q[k] = th
        dq[: sub.n_tilt] = dphi * u
        dq[k] = dth
        exact[i] = sub.free_acceleration(q, dq, ddphi * u)[0]
        approx[i] = pend.acceleration(th, dth, phi)
        h, _, g = sub.terms(q, dq)
        grav_err = max(grav_err, abs(-g[k] / h[k, k] - approx[i]))
    return PendulumError(
        A=pend.A,
        alpha=pend.alpha,
        gravity_rel=grav_err / (pend.A * math.sin(bounds.phi)),
        **_sampled_fit(approx, exact, bounds, n),
    )


#: (phi, gamma) from the table tilts by (4.17)-(4.18): the old address of
#: :func:`pin_snake.approximate.small_angle_tilt`
tilt_small_angle = small_angle_tilt


def tilt_exact(sub: Subsystem, phi_x: float, phi_y: float) -> tuple[float, float]:
    """The exact tilt (phi, gamma) of link 1 for the table tilts (tilt_x then tilt_y).

    Args:
        sub: a hexapod subsystem (two tilt joints).
        phi_x: the ``tilt_x`` joint's angle [rad].
        phi_y: the ``tilt_y`` joint's angle [rad].

    Returns:
        (phi [rad], gamma [rad]) of :meth:`Subsystem.tilt_state`.
    """
    q = np.zeros(sub.nq)
    q[:2] = (phi_x, phi_y)
    return sub.tilt_state(q)


def double_pendulum_error(
    sub: Subsystem,
    bounds: PseudoInputBounds,
    n: int = 500,
    seed: int = 0,
) -> DoublePendulumError:
    """Errors of the modulated double pendulum (3.22) against the exact hexapod subsystem.

    Samples states with (theta2, theta3) in [0, pi]^2, free-link rates in +-1 rad/s and the
    pseudo-input inside ``bounds``.

    Args:
        sub: the hexapod subsystem with two free joints.
        bounds: the pseudo-input's bounds.
        n: the number of sampled states.
        seed: the sampler's seed.

    Returns:
        A :class:`DoublePendulumError`: ``mass_matrix_rel``, ``coriolis_rel``: the free-free
        block of H and the in-plane Coriolis terms at zero tilt rate (exact in the model:
        should be round-off);
        ``gravity_rel``: the exact gravity against (3.21) with the exact (phi, gamma);
        ``gravity_small_angle_rel``: the same with (4.17)-(4.18);
        ``accel_rel``, ``accel_rms_rel``: the free-link accelerations of (3.22) against the
        exact ones with the pseudo-input inside ``bounds`` (what neglecting the coupling
        with link 1 and the non-commuting tilts costs).

    Raises:
        RangeError: ``sub`` lacks the two tilt joints or the two free joints.
    """
    if sub.n_tilt != 2 or len(sub.free_joints) != 2:
        raise RangeError("double_pendulum_error needs the hexapod subsystem with two free joints")
    dp = sub.double_pendulum()
    rng = np.random.default_rng(seed)
    e_h = e_c = e_g = e_gs = 0.0
    scale_h = scale_c = scale_g = 0.0
    exact, approx = [], []
    for _ in range(n):
        qf = rng.uniform(0, math.pi, 2)
        dqf = rng.uniform(-1, 1, 2)
        ang = rng.uniform(0, 2 * math.pi)
        mag = rng.uniform(0, bounds.phi)
        phi_xy = mag * np.array([math.cos(ang), math.sin(ang)])
        dphi = rng.uniform(-bounds.dphi, bounds.dphi, 2)
        ddphi = rng.uniform(-bounds.ddphi, bounds.ddphi, 2)
        q0 = np.r_[0.0, 0.0, qf]
        dq0 = np.r_[0.0, 0.0, dqf]
        h, f, _ = sub.terms(q0, dq0)
        hd = dp.mass_matrix(qf)
        e_h = max(e_h, np.abs(h[2:, 2:] - hd).max())
        scale_h = max(scale_h, np.abs(h[2:, 2:]).max())
        e_c = max(e_c, np.abs(f[2:] - dp.coriolis(qf, dqf)).max())
        scale_c = max(scale_c, np.abs(f[2:]).max())
        q = np.r_[phi_xy, qf]
        g_exact = sub.gravity(q)[2:]
        phi, gamma = sub.tilt_state(q)
        ps, gs = tilt_small_angle(*phi_xy)
        e_g = max(e_g, np.abs(g_exact - dp.gravity(qf, phi, gamma)).max())
        e_gs = max(e_gs, np.abs(g_exact - dp.gravity(qf, ps, gs)).max())
        scale_g = max(scale_g, np.abs(g_exact).max())
        dq = np.r_[dphi, dqf]
        exact.append(sub.free_acceleration(q, dq, ddphi))
        approx.append(dp.acceleration(qf, dqf, ps, gs))
    return DoublePendulumError(
        double_pendulum=dp,
        mass_matrix_rel=e_h / scale_h,
        coriolis_rel=e_c / scale_c,
        gravity_rel=e_g / scale_g,
        gravity_small_angle_rel=e_gs / scale_g,
        **_sampled_fit(approx, exact, bounds, n),
    )


def link_summary(sub: Subsystem) -> dict:
    """The one free link of ``sub`` as ``pin-snake inspect`` reports it (degrees in ``_deg``).

    Args:
        sub: a subsystem with one free joint.

    Returns:
        ``A`` [s^-2], ``alpha_deg``, ``gamma_deg`` of its pendulum (3.18), ``H22`` [kg m^2]
        (the free link's inertia at zero tilt), ``moving_mass_kg``, ``com_radius_m``,
        ``modulating_max`` (the maxima of :func:`modulating_report`: two ratios, one in 1/m,
        and the gravity acceleration [s^-2]) and ``gravity_dominant`` (Fig. 3-2's ordering).
    """
    pend = sub.pendulum()
    rep = modulating_report(sub)
    h22 = float(sub.mass_matrix(np.zeros(sub.nq))[sub.n_tilt, sub.n_tilt])
    return {
        "A": pend.A,
        "alpha_deg": math.degrees(pend.alpha),
        "gamma_deg": math.degrees(pend.gamma),
        "H22": h22,
        "moving_mass_kg": pend.mass,
        "com_radius_m": pend.radius,
        "modulating_max": {
            "inertial_H12_over_H22": rep.max["inertial"],
            "centrifugal_f2_over_H22": rep.max["centrifugal"],
            "gravity_g2_over_H22_per_m": rep.max["gravity"],
            "gravity_accel_s-2": rep.max["gravity_accel"],
        },
        "gravity_dominant": rep.ordering_holds,
    }


def double_pendulum_summary(dp: ModulatedDoublePendulum) -> dict:
    """The parameters of a modulated double pendulum (3.22), with units in the names.

    Args:
        dp: the :class:`~pin_snake.approximate.ModulatedDoublePendulum`.

    Returns:
        Masses [kg], radii and length [m], angles [deg], inertias ``Izz2``, ``Izz3`` [kg m^2]
        and ``s`` (+1 or -1, the sense of joint 3 relative to joint 2).
    """
    return {
        "m2_kg": dp.m2,
        "m3_kg": dp.m3,
        "r2_m": dp.r2,
        "r3_m": dp.r3,
        "l2_m": dp.l2,
        "alpha2_deg": math.degrees(dp.alpha2),
        "alpha3_deg": math.degrees(dp.alpha3),
        "Izz2": dp.I2,
        "Izz3": dp.I3,
        "s": dp.s,
    }
