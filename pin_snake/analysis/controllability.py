"""Controllability of Ch. 3.3 and Appendix B, on the exact model.

* Linearised (3.24)-(3.29): at the equilibria (phi = 0, velocities 0, tilt torque holding the
  arm) the controllability matrix of one free link is rank 4 except where g_i(theta_i) = 0.
* Nonlinear at such a singular state x* (3.30)-(3.32): the brackets g, [f, g], [g, [f, g]],
  [f, [g, [f, g]]] and the Lie algebra rank condition, Sussmann's bad-bracket condition and
  the Hermes condition.  First-order brackets use Pinocchio's analytic ABA derivatives; the
  one bracket that needs a derivative of a bracket, [g, [f, g]], differentiates [f, g] by
  central differences.  At x*, f(x*) = 0, so [f, [f, g]] = -Df [f, g] and
  [f, [g, [f, g]]] = -Df [g, [f, g]] need no further differencing.
* Concurrent (3.33)-(3.41): the rank of (3.40) for two free links with the table tilts as
  pseudo-inputs, and the singular set where O2C23 and O3C3 are parallel or antiparallel.

State order here is x = (q, v) = (phi, theta_i, phidot, theta_idot); the thesis writes
(phidot, theta_idot, phi, theta_i).  Ranks do not depend on the order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import brentq

from .._record import Record
from ..approximate import concurrent_controllability_matrix
from ..errors import RangeError
from ..model import Subsystem

__all__ = [
    "LinearControllability",
    "ControlAffine",
    "linearization",
    "linear_controllability",
    "singular_free_angles",
    "BracketReport",
    "lie_bracket_report",
    "concurrent_input_matrix",
    "concurrent_rank",
    "concurrent_singular_set",
    "com_cross",
]


def _span_residual(v: np.ndarray, basis: list[np.ndarray]) -> float:
    """||v - P v|| / ||v|| with P the projection on span(basis) (0 if v = 0)."""
    nv = np.linalg.norm(v)
    if nv == 0:
        return 0.0
    cols = [b for b in basis if np.linalg.norm(b) > 0]
    if not cols:
        return 1.0
    m = np.stack(cols, axis=1)
    coef, *_ = np.linalg.lstsq(m, v, rcond=None)
    return float(np.linalg.norm(v - m @ coef) / nv)


def _normalized_singular_values(cols: list[np.ndarray]) -> np.ndarray:
    m = np.stack([c / np.linalg.norm(c) for c in cols], axis=1)
    return np.linalg.svd(m, compute_uv=False)


class ControlAffine:
    """x_dot = f(x) + g(x) u of (3.30) for a subsystem, u the tilt torque minus its hold value.

    ``tau_star`` is the torque that holds the reference state x* (3.30): G at x*.  States are
    x = (q, v) of the subsystem, shape (2 nq,): joint angles [rad], then rates [rad/s].

    Args:
        sub: a subsystem with one tilt joint (the fixed axis).
        x_star: the reference state x*, shape (2 nq,).

    Raises:
        RangeError: the subsystem has more than one tilt joint.
    """

    def __init__(self, sub: Subsystem, x_star: np.ndarray):
        if sub.n_tilt != 1:
            raise RangeError(
                f"the single-input analysis needs one tilt joint; {sub.arm.name} has {sub.n_tilt}"
            )
        self.sub = sub
        self.n = sub.nq
        self.data = sub.new_data()
        self.x_star = np.asarray(x_star, float)
        q = self.x_star[: self.n]
        tau = np.zeros(self.n)
        tau[0] = pin.computeGeneralizedGravity(sub.model, self.data, q)[0]
        self.tau_star = tau
        self.e = np.zeros(self.n)
        self.e[0] = 1.0

    def _split(self, x):
        x = np.asarray(x, float)
        return x[: self.n], x[self.n :]

    def f(self, x) -> np.ndarray:
        """The drift at x: (v, ABA(q, v, tau*)) [rad/s, rad/s^2], shape (2 nq,)."""
        q, v = self._split(x)
        a = pin.aba(self.sub.model, self.data, q, v, self.tau_star)
        return np.concatenate([v, a])

    def g(self, x) -> np.ndarray:
        """The input field at x: (0, H^-1 e_1), per unit tilt torque [N m], shape (2 nq,)."""
        q, _ = self._split(x)
        minv = pin.computeMinverse(self.sub.model, self.data, q)
        minv = np.triu(minv) + np.triu(minv, 1).T
        return np.concatenate([np.zeros(self.n), minv @ self.e])

    def df(self, x) -> np.ndarray:
        """Jacobian of f, analytic (Pinocchio's ABA derivatives)."""
        q, v = self._split(x)
        da_dq, da_dv, _ = pin.computeABADerivatives(self.sub.model, self.data, q, v, self.tau_star)
        n = self.n
        j = np.zeros((2 * n, 2 * n))
        j[:n, n:] = np.eye(n)
        j[n:, :n] = da_dq
        j[n:, n:] = da_dv
        return j

    def dg(self, x) -> np.ndarray:
        """Jacobian of g: d(Minv e)/dq from ABA derivatives (aba is affine in tau)."""
        q, v = self._split(x)
        m, d = self.sub.model, self.data
        a1 = pin.computeABADerivatives(m, d, q, v, self.tau_star + self.e)[0].copy()
        a0 = pin.computeABADerivatives(m, d, q, v, self.tau_star)[0].copy()
        n = self.n
        j = np.zeros((2 * n, 2 * n))
        j[n:, :n] = a1 - a0
        return j

    def bracket_fg(self, x) -> np.ndarray:
        """[f, g] = Dg f - Df g."""
        return self.dg(x) @ self.f(x) - self.df(x) @ self.g(x)

    def jacobian_fd(self, fun, x, h: float = 1e-5) -> np.ndarray:
        """Central-difference Jacobian of ``fun`` at x."""
        x = np.asarray(x, float)
        cols = []
        for k in range(x.size):
            dx = np.zeros_like(x)
            dx[k] = h
            cols.append((fun(x + dx) - fun(x - dx)) / (2 * h))
        return np.stack(cols, axis=1)


def linearization(sub: Subsystem, theta) -> tuple[np.ndarray, np.ndarray]:
    """The linearisation (A, B) of (3.24) at rest, phi = 0, with the holding torque applied.

    Args:
        sub: a fixed-axis subsystem (one tilt joint); the joint analysed is its first free one.
        theta: the free joint's reading theta_i [rad].

    Returns:
        (A, shape (2 nq, 2 nq); B, shape (2 nq,)), the state x = (q, v).
    """
    x = np.zeros(2 * sub.nq)
    x[sub.n_tilt] = theta
    sys = ControlAffine(sub, x)
    return sys.df(x), sys.g(x)


@dataclass(frozen=True)
class LinearControllability(Record):
    """The controllability matrix (3.29) of the linearised link over free angles.

    Attributes:
        theta: the free angles [rad], shape (n,).
        rank: its numerical rank at each angle, shape (n,).
        det: its determinant, shape (n,).
        sigma_min: its smallest normalised singular value, shape (n,).
    """

    theta: np.ndarray
    rank: np.ndarray
    det: np.ndarray
    sigma_min: np.ndarray


def linear_controllability(sub: Subsystem, thetas) -> LinearControllability:
    """Rank, determinant and smallest normalised singular value of (3.29) over ``thetas``.

    Args:
        sub: a fixed-axis subsystem (one tilt joint); the joint analysed is its first free one.
        thetas: free-joint readings [rad], scalar or shape (n,).

    Returns:
        A :class:`LinearControllability` of arrays of shape (n,); ``det`` changes sign where
        g_i(theta_i) = 0.
    """
    thetas = np.atleast_1d(np.asarray(thetas, float))
    rank = np.empty(thetas.size, int)
    det = np.empty(thetas.size)
    smin = np.empty(thetas.size)
    for k, th in enumerate(thetas):
        a, b = linearization(sub, th)
        cols = [b]
        for _ in range(a.shape[0] - 1):
            cols.append(a @ cols[-1])
        lam = np.stack(cols, axis=1)
        sv = _normalized_singular_values(cols)
        smin[k] = sv.min() / sv.max()
        rank[k] = int(np.sum(sv > 1e-9 * sv.max()))
        det[k] = np.linalg.det(lam)
    return LinearControllability(theta=thetas, rank=rank, det=det, sigma_min=smin)


def singular_free_angles(sub: Subsystem, n: int = 721) -> np.ndarray:
    """Roots in [0, pi] of the exact gravity coefficient g_i(theta_i) (fixed axis) [rad].

    Found by bracketing sign changes of dG_i/dphi on a grid and refining with brentq, from
    the exact model alone (no closed form).

    Args:
        sub: a fixed-axis subsystem (one tilt joint); the joint analysed is its first free one.
        n: grid points over [0, pi].

    Returns:
        The roots [rad], shape (k,), ascending.
    """
    k = sub.n_tilt
    data = sub.new_data()

    def gi(th):
        q = np.zeros(sub.nq)
        q[k] = th
        return pin.computeGeneralizedGravityDerivatives(sub.model, data, q)[k, 0]

    grid = np.linspace(0.0, math.pi, n)
    vals = np.array([gi(t) for t in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa == 0:
            roots.append(a)
        elif fa * fb < 0:
            roots.append(brentq(gi, a, b, xtol=1e-14))
    if vals[-1] == 0:
        roots.append(grid[-1])
    return np.array(roots)


@dataclass(frozen=True)
class BracketReport:
    """Lie brackets at x* and the conditions of 3.3.1.

    Attributes:
        x_star: the state (phi, theta_i, phidot, theta_idot).
        brackets: {name: vector} for ``g``, ``[f,g]``, ``[g,[f,g]]``, ``[f,[g,[f,g]]]``,
            ``[f,[f,g]]`` and ``f``.
        larc_singular_values: normalised singular values of [g, [f,g], [g,[f,g]], [f,[g,[f,g]]]].
        larc: the Lie algebra rank condition holds (rank 4).
        sussmann_residual: relative residual of the bad bracket [g,[f,g]] in span{g, [f,g]}.
        sussmann: every bad bracket (f = 0 and [g,[f,g]]) is spanned by good brackets of lower
            degree (Sussmann's sufficient condition, with LARC).
        hermes_residual: relative residual of [g,[f,g]] in span{f, g, [f,[f,g]]} (3.32).
        hermes: the condition (3.32) as the thesis states it holds.
        hermes_adf_residual: relative residual of [g,[f,g]] in span{ad_f^k g, k = 0..2n-1},
            the usual statement of the necessary condition (Sussmann 1983), which also
            contains [f, g] and higher ad_f^k g that (3.32) leaves out.
        hermes_adf: that condition holds (if not, the system is not STLC at x*).
        fd_check: largest relative difference between the analytic Df, Dg and central
            differences of f, g at x*.
    """

    x_star: np.ndarray
    brackets: dict[str, np.ndarray]
    larc_singular_values: np.ndarray
    larc: bool
    sussmann_residual: float
    sussmann: bool
    hermes_residual: float
    hermes: bool
    hermes_adf_residual: float
    hermes_adf: bool
    fd_check: float


def lie_bracket_report(sub: Subsystem, theta_star: float, tol: float = 1e-6) -> BracketReport:
    """Lie brackets and the STLC conditions at x* = (0, theta_star, 0, 0) (Appendix B).

    Args:
        sub: a fixed-axis subsystem (one tilt joint); the joint analysed is its first free one.
        theta_star: the free joint's reading at x* [rad].
        tol: the tolerance of the rank and span tests (relative singular value, residual).

    Returns:
        A :class:`BracketReport`.
    """
    x = np.zeros(2 * sub.nq)
    x[sub.n_tilt] = theta_star
    s = ControlAffine(sub, x)
    f0, g0, df0 = s.f(x), s.g(x), s.df(x)
    b1 = s.bracket_fg(x)
    jb1 = s.jacobian_fd(s.bracket_fg, x, h=1e-5)
    b2 = jb1 @ g0 - s.dg(x) @ b1  # [g, [f, g]]
    # f(x*) = 0: [f, b] = Db f - Df b = -Df b at x*
    b3 = -df0 @ b2  # [f, [g, [f, g]]]
    ffg = -df0 @ b1  # [f, [f, g]]
    sv = _normalized_singular_values([g0, b1, b2, b3])
    larc = bool(sv.min() / sv.max() > tol)
    sus = _span_residual(b2, [g0, b1])
    her = _span_residual(b2, [f0, g0, ffg])
    adf = [g0]
    for _ in range(x.size - 1):
        adf.append(-df0 @ adf[-1])  # ad_f^{k+1} g = [f, ad_f^k g] = -Df ad_f^k g at x*
    her_adf = _span_residual(b2, adf)
    fd_f = s.jacobian_fd(s.f, x, h=1e-6)
    fd_g = s.jacobian_fd(s.g, x, h=1e-6)
    check = max(
        np.abs(fd_f - df0).max() / max(np.abs(df0).max(), 1e-300),
        np.abs(fd_g - s.dg(x)).max() / max(np.abs(s.dg(x)).max(), 1e-300),
    )
    return BracketReport(
        x_star=x,
        brackets={
            "g": g0,
            "[f,g]": b1,
            "[g,[f,g]]": b2,
            "[f,[g,[f,g]]]": b3,
            "[f,[f,g]]": ffg,
            "f": f0,
        },
        larc_singular_values=sv,
        larc=larc,
        sussmann_residual=sus,
        sussmann=bool(np.linalg.norm(f0) <= tol * np.linalg.norm(g0) and sus < tol),
        hermes_residual=her,
        hermes=bool(her < tol),
        hermes_adf_residual=her_adf,
        hermes_adf=bool(her_adf < tol),
        fd_check=float(check),
    )


# --------------------------------------------------------------------------------------
# concurrent deployment (3.33)-(3.41)
# --------------------------------------------------------------------------------------
def _two_free(sub: Subsystem, q_free):
    """The configuration (tilts 0, free joints ``q_free``) and a fresh data of a concurrent pair.

    Raises RangeError unless the subsystem has two tilts and two free joints.
    """
    if sub.n_tilt != 2 or len(sub.free_joints) != 2:
        raise RangeError(
            "concurrent analysis needs the hexapod's two tilts and two free joints; got tilts "
            f"{list(sub.tilt_joints)} and free {list(sub.free_joints)}"
        )
    q = np.zeros(sub.nq)
    q[2:] = q_free
    return q, sub.new_data()


def concurrent_input_matrix(sub: Subsystem, q_free) -> np.ndarray:
    """Exact B of (3.34): d(free accelerations)/d(phi_x, phi_y) at rest, tilt 0, (2, 2).

    The table tilts are the pseudo-input; B = -H_ff^-1 dG_f/dphi from Pinocchio.

    Args:
        sub: a hexapod subsystem with two tilt joints and two free joints.
        q_free: (theta2, theta3) [rad].

    Returns:
        B [rad/s^2 per rad], shape (2, 2).

    Raises:
        RangeError: the subsystem lacks the two tilts or the two free joints.
    """
    q, data = _two_free(sub, q_free)
    h = pin.crba(sub.model, data, q)
    h = np.triu(h) + np.triu(h, 1).T
    dg = pin.computeGeneralizedGravityDerivatives(sub.model, data, q)
    return -np.linalg.solve(h[2:, 2:], dg[2:, :2])


def concurrent_rank(b: np.ndarray) -> tuple[int, float]:
    """Rank of P = [B, AB, A^2 B, A^3 B] (3.40) and its smallest normalised singular value.

    Args:
        b: the input matrix B of (3.34) [rad/s^2 per rad], shape (2, 2).

    Returns:
        (rank, smallest singular value over the largest).
    """
    p = concurrent_controllability_matrix(b)
    sv = np.linalg.svd(p, compute_uv=False)
    return int(np.sum(sv > 1e-10 * sv.max())), float(sv.min() / sv.max())


def com_cross(sub: Subsystem, q_free) -> float:
    """The z component of O2C23 x O3C3 in link 1's plane [m^2], from the kinematics (3.41).

    C23 is the centre of mass of everything joint 2 moves, C3 of everything joint 3 moves.

    Args:
        sub: a hexapod subsystem with two tilt joints and two free joints.
        q_free: (theta2, theta3) [rad].

    Returns:
        The cross product's z component [m^2]; zero on the singular set (3.41).

    Raises:
        RangeError: the subsystem lacks the two tilts or the two free joints.
    """
    q, data = _two_free(sub, q_free)
    pin.forwardKinematics(sub.model, data, q)
    pin.centerOfMass(sub.model, data, q, True)
    j2, j3 = 3, 4
    o2, o3 = data.oMi[j2].translation, data.oMi[j3].translation
    c23 = data.oMi[j2].act(data.com[j2])
    c3 = data.oMi[j3].act(data.com[j3])
    u, w = c23 - o2, c3 - o3
    return float(u[0] * w[1] - u[1] * w[0])


def concurrent_singular_set(sub: Subsystem, theta2s, n: int = 361) -> np.ndarray:
    """Points (theta2, theta3) [rad] where O2C23 and O3C3 are parallel or antiparallel (3.41).

    For each theta2, the roots in [0, pi] of :func:`com_cross` over theta3 (grid + brentq).

    Args:
        sub: a hexapod subsystem with two tilt joints and two free joints.
        theta2s: theta2 values [rad], scalar or shape (m,).
        n: grid points of theta3 over [0, pi].

    Returns:
        The points (theta2, theta3) [rad], shape (k, 2).
    """
    pts = []
    grid = np.linspace(0.0, math.pi, n)
    for t2 in np.atleast_1d(theta2s):

        def cross(t3, t2=t2):
            return com_cross(sub, [t2, t3])

        vals = np.array([cross(t) for t in grid])
        for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
            if fa == 0:
                pts.append((t2, a))
            elif fa * fb < 0:
                pts.append((t2, brentq(cross, a, b, xtol=1e-14)))
    return np.array(pts, float).reshape(-1, 2)
