"""The one-link planners' compiled path: Newton on :mod:`pin_snake._kernels` (issue 14).

A pendulum plant, or an exact plant that tilts about one axis (its coefficients tabulated,
:mod:`pin_snake.plants.tabulated`), is shot by the compiled RK4 with its sensitivities, and
Newton takes the exact Jacobian of the shooting map on the grid.  A move the kernels do not
cover (the link pressed into or reaching an end stop, Newton not converging, a hexapod) takes
the Python path (Broyden from the linear model, MINPACK's hybrid method), unchanged.
"""

from __future__ import annotations

import numpy as np

from .. import _kernels
from ..plants.tabulated import kernel_of

__all__ = ["GUESS_POINTS", "MAX_ITER", "guess_basis", "newton_attempt"]

#: Newton iterations of a compiled attempt before the Python path takes over
MAX_ITER = 20
#: samples of the linear model's moments (as :func:`pin_snake.planning.sigmoid._linear_guess`)
GUESS_POINTS = 81


def guess_basis(traj_of, tf: float):
    """(t, a(t), b(t)) at the samples of :func:`pin_snake._kernels.linear_guess`."""
    t = np.linspace(0.0, tf, GUESS_POINTS)
    basis = traj_of((1.0, 1.0)).basis_array(t)
    return t, np.ascontiguousarray(basis[0]), np.ascontiguousarray(basis[3])


def newton_attempt(prob, grid, table, guess, tol: float, x0):
    """A compiled solve of ``prob`` on ``grid``: (x, theta, theta_dot, message, shoots) or None.

    None: the kernels do not cover the plant, or this move left them (an end stop, no
    convergence); the caller then takes the Python path.

    Args:
        prob: the planner's problem (plant, traj_of, knots, theta0, thetaf).
        grid: times [s], shape (N,).
        table: the basis at the grid points and midpoints, shape (2 N - 1, 6).
        guess: (t, a, b) of :func:`guess_basis`.
        tol: the residuals' tolerance.
        x0: the initial (phi_a, phi_b) [rad], or None: the linear model's guess.
    """
    model = kernel_of(prob.plant)
    if model is None:
        return None
    kind, coef, b, lo, hi = model
    th0, thf = prob.theta0, prob.thetaf
    if x0 is None:
        t, ga, gb = guess
        plant = prob.plant
        pa, pb, _ = _kernels.linear_guess(plant.A, plant.offset, th0, thf, t, ga, gb)
    else:
        pa, pb = float(x0[0]), float(x0[1])
    out = _kernels.newton(kind, coef, b, th0, thf, pa, pb, grid, table, lo, hi, tol, MAX_ITER)
    if out[5] != _kernels.OK:
        return None
    x = np.array(out[:2])
    ths, dths = np.empty(grid.size), np.empty(grid.size)
    _kernels.shoot(kind, coef, b, th0, 0.0, x[0], x[1], grid, table, lo, hi, ths, dths)
    return x, ths, dths, "Newton converged (compiled, exact Jacobian)", out[4] + 1
