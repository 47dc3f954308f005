"""Lyapunov analysis of the tilt law (5.1) (5.1.2, Appendices C and E).

Everything here is about the closed loop (5.3) in the non-dimensional time tau = omega_n t,
omega_n = sqrt(A / k):

    theta'' = sin(psi) sin^2(theta),    psi = k1 (theta_f - theta) - k2 theta',

with theta the pendulum angle (joint reading + alpha) and k2 = omega_n k2bar.

* :class:`ClosedLoop`: the vector field, the domain Omega, V by quadrature (5.5) and in closed
  form (5.7) (both branches), V-dot in closed form (5.8) and numerically (grad V . f), the
  Hamiltonian of Remark 5.1.2, the Hessian at the target and the third derivative at (0, 0).
* :func:`appendix_c`: P, Q, R, S, F of (C.1)-(C.7) and their k1 = 2 limits (C.10)-(C.14).
* :func:`verify_vdot`: the largest V-dot found on a grid of Omega (Appendix C's claim).
* :func:`appendix_e_level`: the level l(k1, k2) of Appendix E (in a corrected form, see there).
* Regions of attraction on a grid: :mod:`pin_snake.analysis.regions`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from .._checks import number
from .._record import OMIT_NONE, Record
from ..errors import RangeError

__all__ = [
    "VdotCheck",
    "AppendixELevel",
    "ClosedLoop",
    "appendix_c",
    "verify_vdot",
    "appendix_e_level",
]

HALF_PI = 0.5 * math.pi


def _positive(name: str, v: float) -> float:
    return number(name, v, lo=0.0, lo_open=True)


def _v_closed(k1, k2, theta_f, theta, dtheta):
    """(5.7) for gains k1 > 0, k2 >= 0."""
    theta = np.asarray(theta, float)
    dtheta = np.asarray(dtheta, float)
    psi = k1 * (theta_f - theta) - k2 * dtheta
    if k1 != 2.0:
        c2, s2 = np.cos(2 * theta), np.sin(2 * theta)
        num = (
            k1 * (np.cos(psi) - np.cos(2 * psi / k1)) * c2
            + (k1 * np.sin(2 * psi / k1) - 2 * np.sin(psi)) * s2
        )
        return num / (2 * (k1 * k1 - 4)) + (1 - np.cos(psi)) / (2 * k1) + 0.5 * dtheta**2
    return (
        np.sin(psi) * np.sin(2 * theta) - psi * np.sin(psi + 2 * theta) + 4 * np.sin(psi / 2) ** 2
    ) / 8 + 0.5 * dtheta**2


@dataclass(frozen=True)
class ClosedLoop:
    """The non-dimensional closed loop (5.3) of the tilt law (5.1).

    Methods take the pendulum angle theta [rad] and its rate theta' = d theta / d tau in
    non-dimensional time tau = omega_n t, scalars or arrays of one shape.

    Attributes:
        k1: position gain of psi = k1 (theta_f - theta) - k2 theta', > 0.
        k2: rate gain, k2 = omega_n k2bar, > 0.
        theta_f: target pendulum angle [rad], |theta_f| < pi.

    Raises:
        RangeError: k1 or k2 not > 0, or |theta_f| >= pi.
    """

    k1: float
    k2: float
    theta_f: float

    def __post_init__(self) -> None:
        _positive("k1", self.k1)
        _positive("k2", self.k2)
        if not (math.isfinite(self.theta_f) and abs(self.theta_f) < math.pi):
            raise RangeError(f"theta_f = {self.theta_f!r} rad must satisfy |theta_f| < pi")

    @classmethod
    def from_gains(cls, A: float, k: float, k1: float, k2bar: float, theta_f: float):
        """The loop of the physical gains of (5.1): k2 = sqrt(A / k) k2bar.

        Args:
            A: the pendulum's gravity coefficient [s^-2] (3.11), > 0.
            k: the tilt law's gain k >= 1 of (5.1).
            k1: position gain, > 0.
            k2bar: rate gain [s], > 0.
            theta_f: target pendulum angle [rad].

        Returns:
            The :class:`ClosedLoop`.

        Raises:
            RangeError: A, k1 or k2bar not > 0, or k < 1.
        """
        _positive("A", A)
        if not (k >= 1 and math.isfinite(k)):
            raise RangeError(f"k = {k!r} must be >= 1 (so that |sin phi| <= 1 in (5.1))")
        return cls(k1, math.sqrt(A / k) * _positive("k2bar", k2bar), theta_f)

    # --- the closed loop -------------------------------------------------------------
    def psi(self, theta, dtheta):
        """The argument psi = k1 (theta_f - theta) - k2 theta' of (5.3) [rad]."""
        return self.k1 * (self.theta_f - np.asarray(theta)) - self.k2 * np.asarray(dtheta)

    def field(self, theta, dtheta):
        """(theta', theta'') of (5.3)."""
        theta = np.asarray(theta, float)
        return np.asarray(dtheta, float), np.sin(self.psi(theta, dtheta)) * np.sin(theta) ** 2

    def in_omega(self, theta, dtheta):
        """Omega = {|psi| <= pi/2 and |theta| < pi}."""
        return (np.abs(self.psi(theta, dtheta)) <= HALF_PI) & (np.abs(np.asarray(theta)) < math.pi)

    # --- V --------------------------------------------------------------------------
    def V_quad(self, theta: float, dtheta: float) -> float:
        """V of (5.5) by adaptive quadrature (scalar)."""
        k1, k2, tf = self.k1, self.k2, self.theta_f
        psi = float(self.psi(theta, dtheta))

        def f(x):
            return math.sin(x) * math.sin((x + k2 * dtheta) / k1 - tf) ** 2

        val, _ = quad(f, 0.0, psi, epsabs=1e-15, epsrel=1e-13, limit=200)
        return val / k1 + 0.5 * dtheta**2

    def V(self, theta, dtheta):
        """V in closed form (5.7), both branches (k1 != 2 and k1 = 2); vectorised."""
        return _v_closed(self.k1, self.k2, self.theta_f, theta, dtheta)

    def Vdot(self, theta, dtheta):
        """dV/dtau along (5.3) in closed form (5.8), both branches; vectorised."""
        theta = np.asarray(theta, float)
        k1, k2 = self.k1, self.k2
        psi = self.psi(theta, dtheta)
        s = np.sin(theta)
        sp = np.sin(psi)
        if k1 != 2.0:
            inner = k1 * sp * (np.sin(2 * theta) * np.cos(psi) - np.sin(2 * (psi / k1 + theta)))
            inner = inner + (2 - k1 * k1 * s * s) * sp * sp
            return -k2 * s * s / (k1 * (4 - k1 * k1)) * inner
        return -k2 * s * s / 8 * ((1 + 2 * s * s) * sp * sp - psi * sp * np.cos(2 * theta + psi))

    def grad_V(self, theta, dtheta, h: float = 1e-6):
        """(dV/dtheta, dV/dtheta') by central differences of the closed form."""
        return (
            (self.V(theta + h, dtheta) - self.V(theta - h, dtheta)) / (2 * h),
            (self.V(theta, dtheta + h) - self.V(theta, dtheta - h)) / (2 * h),
        )

    def Vdot_numeric(self, theta, dtheta, h: float = 1e-6):
        """The derivative of V along the vector field (5.3) numerically, grad V . f."""
        gt, gv = self.grad_V(theta, dtheta, h)
        d1, d2 = self.field(theta, dtheta)
        return gt * d1 + gv * d2

    def hamiltonian(self, theta, dtheta):
        """H of Remark 5.1.2 (V with k2 = 0), closed form; vectorised."""
        return _v_closed(self.k1, 0.0, self.theta_f, theta, dtheta)

    def in_omega_hamiltonian(self, theta, dtheta):
        """Where H is a Lyapunov function of the damped loop (Remark 5.1.2), a boolean mask.

        That is |k1 (theta_f - theta)| <= pi/2 (H > 0), |psi| <= pi/2 (then dH/dtau = theta'
        sin^2 theta (sin psi - sin(k1 (theta_f - theta))) <= 0) and |theta| < pi.
        """
        u = self.k1 * (self.theta_f - np.asarray(theta))
        return (np.abs(u) <= HALF_PI) & self.in_omega(theta, dtheta)

    def hamiltonian_dot(self, theta, dtheta):
        """dH/dtau along the damped loop (5.3)."""
        theta = np.asarray(theta, float)
        u = self.k1 * (self.theta_f - theta)
        return (
            np.asarray(dtheta) * np.sin(theta) ** 2 * (np.sin(self.psi(theta, dtheta)) - np.sin(u))
        )

    # --- the equilibria (proof of 5.1.2) ---------------------------------------------
    def hessian_at_target(self) -> np.ndarray:
        """The Hessian of V at (theta_f, 0) as printed in 5.1.2."""
        s2 = math.sin(self.theta_f) ** 2
        k1, k2 = self.k1, self.k2
        return np.array([[k1 * s2, k2 * s2], [k2 * s2, k2 * k2 / k1 * s2 + 1.0]])

    def hessian_numeric(self, theta: float, dtheta: float, h: float = 1e-4) -> np.ndarray:
        """The Hessian of the closed form by central differences."""
        f = self.V
        x, v = theta, dtheta
        fxx = (f(x + h, v) - 2 * f(x, v) + f(x - h, v)) / h**2
        fvv = (f(x, v + h) - 2 * f(x, v) + f(x, v - h)) / h**2
        fxv = (f(x + h, v + h) - f(x + h, v - h) - f(x - h, v + h) + f(x - h, v - h)) / (4 * h * h)
        return np.array([[fxx, fxv], [fxv, fvv]], float)

    def d3V_at_origin(self) -> float:
        """d^3 V / d theta^3 at (0, 0) as printed: -2 sin(k1 theta_f)."""
        return -2.0 * math.sin(self.k1 * self.theta_f)

    def d3V_numeric(self, h: float = 1e-3) -> float:
        """d^3 V / d theta^3 at (0, 0) by central differences of the closed form, step h [rad]."""
        f = self.V
        return float((f(2 * h, 0) - 2 * f(h, 0) + 2 * f(-h, 0) - f(-2 * h, 0)) / (2 * h**3))


# --------------------------------------------------------------------------------------
# Appendix C
# --------------------------------------------------------------------------------------
def appendix_c(k1: float, psi):
    """The functions P, Q, R, S of Appendix C, (C.2)-(C.4) and (C.7), at psi.

    For k1 = 2 they are the limits p2, q2, r2, s2 of (C.10)-(C.13) (each divided by k1 - 2, s2
    by (k1 - 2)^2).

    Args:
        k1: position gain, > 0.
        psi: psi [rad], scalar or array.

    Returns:
        A dict of arrays of the shape of ``psi``: ``P``, ``Q``, ``R`` and

    * ``S``: (C.7) as printed (k1 != 2); for k1 = 2 the correct limit
      3 sin^2 psi - 2 psi sin psi cos psi - psi^2 (see below);
    * ``S_from_PQR``: ((P + R) R - Q^2) / sin^2 psi from (C.2)-(C.4), the definition (C.6).
      (C.6) and (C.7) differ by that factor sin^2 psi >= 0, which the thesis drops.
    * ``S_printed``: for k1 = 2, (C.14) as printed, 3 sin^2 psi - 2 psi sin psi cos psi + psi^2,
      which is not the limit of (C.13) (the sign of psi^2 is wrong; its derivative (C.15)
      follows the misprint).  The correct s2 has derivative 4 cos psi (sin psi - psi cos psi),
      also >= 0 on [0, pi/2], so the conclusion s2 >= 0 stands.

    Raises:
        RangeError: k1 is not > 0.
    """
    _positive("k1", k1)
    psi = np.asarray(psi, float)
    sp, cp = np.sin(psi), np.cos(psi)
    sp2 = np.where(np.abs(sp) > 1e-12, sp * sp, np.nan)
    if k1 == 2.0:
        p = 2 * sp * sp + 2 * psi * sp * cp
        q = psi * sp * sp
        r = sp * sp - psi * sp * cp
        return {
            "P": p,
            "Q": q,
            "R": r,
            "S": 3 * sp * sp - 2 * psi * sp * cp - psi * psi,
            "S_printed": 3 * sp * sp - 2 * psi * sp * cp + psi * psi,
            "S_from_PQR": ((p + r) * r - q * q) / sp2,
        }
    x = 2 * psi / k1
    p = k1 * k1 * sp * sp - 2 * k1 * sp * np.sin(x)
    q = k1 * sp * (np.cos(x) - cp)
    r = k1 * sp * np.sin(x) - 2 * sp * sp
    s = (
        k1**3 * sp * np.sin(x)
        + 2 * k1 * k1 * np.cos(x) * cp
        - (k1 * k1 - 4) * sp * sp
        - 2 * k1 * k1
    )
    return {"P": p, "Q": q, "R": r, "S": s, "S_from_PQR": ((p + r) * r - q * q) / sp2}


def _omega_grid(loop: ClosedLoop, n_theta: int, n_psi: int):
    """Points covering Omega exactly: theta in (-pi, pi), psi in [-pi/2, pi/2]."""
    th = np.linspace(-math.pi, math.pi, n_theta + 2)[1:-1]
    ps = np.linspace(-HALF_PI, HALF_PI, n_psi)
    T, P = np.meshgrid(th, ps, indexing="ij")
    D = (loop.k1 * (loop.theta_f - T) - P) / loop.k2
    return T, D, P


@dataclass(frozen=True)
class VdotCheck(Record):
    """Appendix C checked on a grid covering Omega (:func:`verify_vdot`).

    Attributes:
        k1, k2, theta_f: the loop's gains and target [rad] (non-dimensional (5.3)).
        points: grid points.
        max_vdot: the largest V-dot found (should be <= 0).
        max_vdot_relative: ``max_vdot`` over the largest |V-dot|.
        closed_form_vs_numeric: max |(5.8) - grad V . f|.
        c5_vs_58: max |(C.5) - (5.8)| (NaN for k1 = 2).
        min_S: the smallest S of Appendix C (should be >= 0).
        S_identity: max |S - ((P + R) R - Q^2) / sin^2 psi|.
        sign_P_R_ok: the signs of P and R that Appendix C relies on hold.
    """

    k1: float
    k2: float
    theta_f: float
    points: int
    max_vdot: float
    max_vdot_relative: float
    closed_form_vs_numeric: float
    c5_vs_58: float
    min_S: float
    S_identity: float
    sign_P_R_ok: bool


@dataclass(frozen=True)
class AppendixELevel(Record):
    """The level of Appendix E (:func:`appendix_e_level`).

    Attributes:
        l: the level; {V < l} lies in Omega (0.0 if none was found).
        psi_max: the psi bound [rad] it was found for (None if none).
        delta: the angle bound of (E.9) [rad] (None if none).
        theta_max: the largest |theta| inside [rad] (absent if none).
        dtheta_max: the largest |theta'| inside, sqrt(2 l) (absent if none).
    """

    l: float  # noqa: E741 (the thesis's name)
    psi_max: float | None
    delta: float | None
    theta_max: float | None = field(default=None, metadata=OMIT_NONE)
    dtheta_max: float | None = field(default=None, metadata=OMIT_NONE)


def verify_vdot(loop: ClosedLoop, n_theta: int = 361, n_psi: int = 181) -> VdotCheck:
    """Appendix C numerically: V-dot (5.8) and grad V . f on a grid covering Omega.

    Args:
        loop: the closed loop.
        n_theta: grid points in theta, over (-pi, pi).
        n_psi: grid points in psi, over [-pi/2, pi/2].

    Returns:
        A :class:`VdotCheck`: the largest V-dot found, the largest relative V-dot (over the
        |V-dot| scale), the largest difference between (5.8) and grad V . f, and Appendix C's
        sign claims (S >= 0, S = ((P + R) R - Q^2) / sin^2 psi, the signs of P and R).
    """
    T, D, P = _omega_grid(loop, n_theta, n_psi)
    vd = loop.Vdot(T, D)
    vn = loop.Vdot_numeric(T, D)
    scale = float(np.abs(vd).max()) or 1.0
    c = appendix_c(loop.k1, P[0])
    # (C.5): V-dot = -k2 sin^2 cos^2 F / (k1 (k1^2 - 4)), F of (C.1)
    if loop.k1 != 2.0:
        tt = np.tan(T)
        F = (c["P"] + c["R"]) * tt * tt + 2 * c["Q"] * tt + c["R"]
        c5 = -loop.k2 * np.sin(T) ** 2 * np.cos(T) ** 2 * F / (loop.k1 * (loop.k1**2 - 4))
        c5_err = float(np.nanmax(np.abs(c5 - vd)[np.abs(np.cos(T)) > 1e-3]))
    else:
        c5_err = float("nan")
    return VdotCheck(
        k1=loop.k1,
        k2=loop.k2,
        theta_f=loop.theta_f,
        points=int(T.size),
        max_vdot=float(vd.max()),
        max_vdot_relative=float(vd.max()) / scale,
        closed_form_vs_numeric=float(np.abs(vd - vn).max()),
        c5_vs_58=c5_err,
        min_S=float(c["S"].min()),
        S_identity=float(np.nanmax(np.abs(c["S"] - c["S_from_PQR"]))),
        # the signs Appendix C relies on: P, R >= 0 (k1 > 2), R <= 0 and P + R <= 0 (k1 < 2)
        sign_P_R_ok=bool(
            np.all(c["R"] >= -1e-12) and np.all(c["P"] >= -1e-12)
            if loop.k1 >= 2
            else np.all(c["R"] <= 1e-12) and np.all(c["P"] + c["R"] <= 1e-12)
        ),
    )


# --------------------------------------------------------------------------------------
# Appendix E
# --------------------------------------------------------------------------------------
def _E(k1: float, psi):
    psi = np.asarray(psi, float)
    C = k1 * (np.cos(psi) - np.cos(2 * psi / k1))
    D = k1 * np.sin(2 * psi / k1) - 2 * np.sin(psi)
    return np.arctan2(C, D)


def appendix_e_level(loop: ClosedLoop, n_psi: int = 200) -> AppendixELevel:
    """The level l(k1, k2) of Appendix E, so that {V < l} lies in Omega.

    (E.4) bounds V below by Vbar = (1 - cos psi)(1 - |sin(2 theta + E)|) / (2 k1) + theta'^2 / 2.
    On the set where 2 theta + E stays within ``delta`` of a multiple m pi, |sin(2 theta + E)|
    <= sin(delta), so Vbar < l = (1 - cos psi_max)(1 - sin delta) / (2 k1) gives |psi| <= psi_max
    and |theta'| < sqrt(2 l).  The thesis writes this set as |2 theta + E| <= gamma_max with
    gamma_max in (0, pi/2) or (pi, 3 pi/2); the second branch only bounds |sin| if it is read
    as |2 theta + E - pi| <= gamma_max - pi, which is the form used here (for theta_f = 50 deg,
    2 theta_f + E is near pi, so it is the branch that matters).  theta then lies within
    w = (psi_max + k2 sqrt(2 l)) / k1 of theta_f, and (E.9) becomes
    2 w + (spread of E) + |2 theta_f + E_mid - m pi| <= delta.  For each psi_max the largest l
    meeting it is found by root finding; l is the best over psi_max.

    Args:
        loop: the closed loop, k1 != 2.
        n_psi: psi_max values tried, over (0, pi/2).

    Returns:
        An :class:`AppendixELevel` (l = 0.0 if no level was found).

    Raises:
        RangeError: k1 = 2, which (E.1) does not cover.
    """
    k1, k2, tf = loop.k1, loop.k2, loop.theta_f
    if k1 == 2.0:
        raise RangeError("Appendix E's (E.1) needs k1 != 2 (it divides by k1^2 - 4)")
    best = {"l": 0.0, "psi_max": None, "delta": None}
    for psi_max in np.linspace(0.02, HALF_PI - 1e-3, n_psi):
        ps = np.r_[np.linspace(-psi_max, -1e-4, 60), np.linspace(1e-4, psi_max, 60)]
        e = np.unwrap(_E(k1, ps))
        spread = 0.5 * float(e.max() - e.min())
        mid = 0.5 * float(e.max() + e.min())
        c = 2 * tf + mid
        m = round(c / math.pi)
        offset = abs(c - m * math.pi)
        top = (1 - math.cos(psi_max)) / (2 * k1)

        def excess(l, psi_max=psi_max, spread=spread, offset=offset, top=top):
            w = (psi_max + k2 * math.sqrt(2 * l)) / k1
            delta = 2 * w + spread + offset
            if delta >= HALF_PI or abs(tf) + w >= math.pi:
                return -1.0
            return top * (1 - math.sin(delta)) - l

        lo = 1e-14
        if excess(lo) <= 0:
            continue
        l = brentq(excess, lo, top, xtol=1e-14) if excess(top) < 0 else top
        if l > best["l"]:
            w = (psi_max + k2 * math.sqrt(2 * l)) / k1
            best = {
                "l": float(l),
                "psi_max": float(psi_max),
                "delta": float(2 * w + spread + offset),
                "theta_max": float(abs(tf) + w),
                "dtheta_max": float(math.sqrt(2 * l)),
            }
    return AppendixELevel(**best)


def __getattr__(name: str):
    """The old addresses of what moved to :mod:`pin_snake.analysis.regions`."""
    if name in ("RegionEstimate", "region_of_attraction", "simulate_closed_loop"):
        from . import regions

        return getattr(regions, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
