"""Regions of attraction of the closed loop (5.3) on a grid (5.1.2, Appendix E).

* :func:`simulate_closed_loop`: (5.3) integrated from many initial states at once.
* :func:`region_of_attraction`: the three estimates (Appendix E, direct level-set search,
  Hamiltonian) on a grid, the true basin by simulating (5.3) from every grid point, and how
  much of the basin each estimate covers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..errors import RangeError
from ..integrate import rk4_step
from .lyapunov import ClosedLoop, appendix_e_level

__all__ = ["RegionEstimate", "region_of_attraction", "simulate_closed_loop"]


def simulate_closed_loop(
    loop: ClosedLoop, theta0, dtheta0, tau_final: float = 150.0, h: float = 0.02
):
    """Integrate (5.3) by fixed-step RK4 from many initial states at once.

    Args:
        loop: the closed loop.
        theta0: initial pendulum angles [rad], any shape.
        dtheta0: initial rates theta' (non-dimensional), of the shape of ``theta0``.
        tau_final: non-dimensional duration tau.
        h: RK4 step in tau.

    Returns:
        (theta, theta') at tau_final, each of the shape of ``theta0``.
    """
    x = np.array(theta0, float)
    v = np.array(dtheta0, float)
    n = int(math.ceil(tau_final / h))
    k1, k2, tf = loop.k1, loop.k2, loop.theta_f

    def acc(x, v):
        return np.sin(k1 * (tf - x) - k2 * v) * np.sin(x) ** 2

    for _ in range(n):
        x, v = rk4_step(acc, x, v, h)
    return x, v


@dataclass
class RegionEstimate:
    """The estimates of the domain of attraction on one grid (theta, theta' non-dimensional).

    Masks have shape (len(theta), len(dtheta)); ``levels`` holds l of each estimate.
    """

    loop: ClosedLoop
    theta: np.ndarray
    dtheta: np.ndarray
    V: np.ndarray
    H: np.ndarray
    omega: np.ndarray
    masks: dict
    levels: dict
    basin: np.ndarray | None
    report: dict


def _component(mask: np.ndarray, seed: tuple[int, int]) -> np.ndarray:
    lab, _ = ndimage.label(mask)
    k = lab[seed]
    return lab == k if k else np.zeros_like(mask)


def _largest_level(fun, domain, seed, cap, lo=0.0, hi=None, iters=50):
    """Largest l <= cap whose component of {fun < l} holding ``seed`` stays in ``domain``.

    The component must also stay off the grid's edge; l is found by bisection.
    """
    inner = ndimage.binary_erosion(domain, border_value=0)

    def ok(l):
        comp = _component(fun < l, seed)
        return comp.any() and not (comp & ~inner).any()

    hi = cap if hi is None else hi
    if ok(hi):
        return hi
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def region_of_attraction(
    loop: ClosedLoop,
    theta_range=(-math.pi, math.pi),
    dtheta_range=(-2.0, 2.0),
    n: int = 241,
    basin: bool = True,
    tau_final: float = 150.0,
    tol: float = 1e-2,
) -> RegionEstimate:
    """Estimates of the domain of attraction of (5.3) and its true basin on an n x n grid.

    The estimates are Appendix E's, the direct level-set search and the Hamiltonian's; with
    ``basin`` the true basin is found by simulating (5.3) from every grid point for
    ``tau_final``: a point converges if it ends within ``tol`` of (theta_f, 0).

    The direct estimate is the largest l for which the connected component of {V < l} that
    holds (theta_f, 0) lies inside Omega, and l <= V(0, 0) so that the unstable equilibrium is
    outside; by Appendix C, V-dot <= 0 there, and the report gives the largest V-dot found on
    it.  The Hamiltonian's estimate is the same construction with H on the set where it is a
    Lyapunov function (:meth:`ClosedLoop.in_omega_hamiltonian`).  ``numerical_omega`` drops the
    cap l <= V(0, 0): the largest level set inside Omega, which may hold the unstable
    equilibrium (0, 0); by LaSalle, its points converge to (theta_f, 0) except those on the
    stable manifold of (0, 0), the reading of the proof's last sentence.

    Args:
        loop: the closed loop.
        theta_range: (low, high) of the pendulum angle [rad].
        dtheta_range: (low, high) of the non-dimensional rate theta'.
        n: grid points on each axis.
        basin: also simulate the true basin (n^2 RK4 runs).
        tau_final: non-dimensional duration of each simulation.
        tol: convergence tolerance on theta [rad] and on theta'.

    Returns:
        A :class:`RegionEstimate` with the masks (``numerical``, ``numerical_omega``,
        ``hamiltonian``, ``appendix_e`` when k1 != 2), their levels and a report (areas,
        coverage of the basin).
    """
    th = np.linspace(*theta_range, n)
    dth = np.linspace(*dtheta_range, n)
    T, D = np.meshgrid(th, dth, indexing="ij")
    V = loop.V(T, D)
    H = loop.hamiltonian(T, D)
    omega = loop.in_omega(T, D)
    omega_h = loop.in_omega_hamiltonian(T, D)
    seed = (int(np.argmin(np.abs(th - loop.theta_f))), int(np.argmin(np.abs(dth))))
    v00 = float(loop.V(0.0, 0.0)) if loop.in_omega(0.0, 0.0) else math.inf
    h00 = float(loop.hamiltonian(0.0, 0.0)) if loop.in_omega_hamiltonian(0.0, 0.0) else math.inf
    vmax = float(V[omega].max())
    hmax = float(H[omega_h].max()) if omega_h.any() else 0.0
    l_num = _largest_level(V, omega, seed, min(v00, vmax))
    l_omega = _largest_level(V, omega, seed, vmax)
    l_ham = _largest_level(H, omega_h, seed, min(h00, hmax))
    masks = {
        "numerical": _component(V < l_num, seed) & omega,
        "numerical_omega": _component(V < l_omega, seed) & omega,
        "hamiltonian": _component(H < l_ham, seed) & omega_h,
    }
    levels = {"numerical": l_num, "numerical_omega": l_omega, "hamiltonian": l_ham}
    try:
        e = appendix_e_level(loop)
        levels["appendix_e"] = e.l
        masks["appendix_e"] = _component(V < e.l, seed) & omega if e.l > 0 else np.zeros_like(omega)
        e = e.as_dict()  # the region report stays plain data
    except RangeError:
        e = None
    vd = loop.Vdot(T, D)
    report = {
        "levels": dict(levels),
        "V_origin": v00,
        "H_origin": h00,
        "appendix_e": e,
        "max_vdot_in_numerical": float(vd[masks["numerical"]].max()),
        "appendix_e_inside_omega": bool(
            "appendix_e" not in masks or not (masks["appendix_e"] & ~omega).any()
        ),
        "area": {k: float(m.sum()) * (th[1] - th[0]) * (dth[1] - dth[0]) for k, m in masks.items()},
    }
    conv = None
    if basin:
        xf, vf = simulate_closed_loop(loop, T.ravel(), D.ravel(), tau_final)
        conv = ((np.abs(xf - loop.theta_f) < tol) & (np.abs(vf) < tol)).reshape(T.shape)
        nb = int(conv.sum())
        report["basin_area"] = nb * (th[1] - th[0]) * (dth[1] - dth[0])
        report["coverage"] = {
            k: float((m & conv).sum()) / nb if nb else 0.0 for k, m in masks.items()
        }
        report["estimate_converges"] = {
            k: float((m & conv).sum()) / m.sum() if m.any() else float("nan")
            for k, m in masks.items()
        }
    return RegionEstimate(loop, th, dth, V, H, omega, masks, levels, conv, report)
