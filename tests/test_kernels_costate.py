"""Kernel checks of the optimal-control problem (4.4)-(4.7): the costate equations, the
optimal input and the state equations of ``_OCP`` / ``_PendulumOCP``, each against an
independent Hamiltonian.

H(x, lambda, u) = L(x, u) + lambda^T f(x, u) is built here from Pinocchio's ABA (fixed
axis), from RNEA on the constrained coordinates (hexapod) or from the closed form (3.9)
(pendulum); then, at the optimal u* (dH/du = 0, so the envelope theorem makes the partial
derivative the total one):

* x_dot = dH/dlambda = f(x, u*),
* lambda_dot = -dH/dx (4.5), by central differences of H at fixed u*,
* u* is the minimiser of H over u.

No solve_bvp: every check is a handful of dynamics evaluations (fast, for mutation testing).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.planning.optimal import _OCP, _PendulumOCP

D = math.radians
STATES = [
    # (phi, theta, phi_dot, theta_dot) and an arbitrary costate
    (np.array([D(1.3), D(35.0), 0.02, -0.4]), np.array([0.7, -1.1, 0.35, -0.8])),
    (np.array([D(-2.0), D(120.0), -0.05, 0.6]), np.array([-0.4, 0.9, -0.6, 0.25])),
]


def _fd(fun, x, h=1e-6):
    """Central differences of a scalar function of a vector."""
    g = np.zeros_like(x)
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        g[k] = (fun(x + e) - fun(x - e)) / (2 * h)
    return g


class _FixedAxis:
    """f(x, u) of the fixed-axis subsystem from pin.aba: tau = (u, -b theta_dot)."""

    def __init__(self, sub, b):
        self.m, self.d, self.b = sub.model, sub.model.createData(), b

    def acc(self, x, u):
        tau = np.array([u, -self.b * x[3]])
        return pin.aba(self.m, self.d, x[:2].copy(), x[2:].copy(), tau).copy()


class _Hexapod:
    """f(x, u) of the hexapod tilted along the unit vector ``w``: (phi_x, phi_y) = phi w.

    The reduced equations J^T (M J a + n) = (u, -b theta_dot) are solved from RNEA alone
    (RNEA at a = 0 and at the unit accelerations), not from crba / nonLinearEffects."""

    def __init__(self, sub, w, b):
        self.m, self.d, self.b = sub.model, sub.model.createData(), b
        self.j = np.zeros((3, 2))
        self.j[:2, 0] = w
        self.j[2, 1] = 1.0

    def acc(self, x, u):
        j = self.j
        q, v = j @ x[:2], j @ x[2:]
        r0 = j.T @ pin.rnea(self.m, self.d, q, v, np.zeros(3))
        cols = [j.T @ pin.rnea(self.m, self.d, q, v, j[:, k]) - r0 for k in range(2)]
        mr = np.column_stack(cols)
        tau = np.array([u, -self.b * x[3]])
        return np.linalg.solve(mr, tau - r0)


def _hamiltonian(plant, cost):
    def ham(x, lam, u):
        a = plant.acc(x, u)
        cost_rate = a[0] ** 2 if cost == "ddphi" else u**2
        return cost_rate + lam @ np.r_[x[2:], a]

    return ham


def _check(ocp, plant, cost, x, lam, tol):
    out, u, ddphi = ocp.rhs(x, lam)
    ham = _hamiltonian(plant, cost)
    a = plant.acc(x, u)
    # the state equations: x_dot = f(x, u*)
    np.testing.assert_allclose(out[:2], x[2:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[2:4], a, rtol=1e-7, atol=1e-9)
    assert ddphi == pytest.approx(a[0], rel=1e-7, abs=1e-9)
    # the optimal input: dH/du = 0 and H is smallest there (H is convex in u)
    du = 1e-4 * max(1.0, abs(u))
    dh = (ham(x, lam, u + du) - ham(x, lam, u - du)) / (2 * du)
    scale = abs(ham(x, lam, u + 1.0) - ham(x, lam, u))
    assert abs(dh) < 1e-6 * max(1.0, scale)
    assert ham(x, lam, u + du) > ham(x, lam, u) < ham(x, lam, u - du)
    # the costate equations (4.5): lambda_dot = -dH/dx at fixed u*
    grad = _fd(lambda y: ham(y, lam, u), x)
    np.testing.assert_allclose(out[4:], -grad, rtol=tol, atol=tol * np.max(np.abs(grad)))


@pytest.mark.parametrize("cost", ["ddphi", "torque"])
@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_fixed_axis_costates_are_minus_the_hamiltonian_gradient(sub_fixed3, cost, friction):
    ocp = _OCP(sub_fixed3, cost, friction)
    plant = _FixedAxis(sub_fixed3, friction)
    for x, lam in STATES:
        _check(ocp, plant, cost, x, lam, 1e-6)


@pytest.mark.parametrize("cost", ["ddphi", "torque"])
def test_hexapod_costates_are_minus_the_hamiltonian_gradient(hexapod4, cost):
    sub = hexapod4.subsystem(free=["joint2"])
    gamma = 0.4
    ocp = _OCP(sub, cost, 0.25, gamma)
    plant = _Hexapod(sub, sub.tilt_direction(gamma), 0.25)
    for x, lam in STATES:
        _check(ocp, plant, cost, x, lam, 2e-5)  # the kernel's own central differences


def test_pendulum_costates_against_the_closed_form_3_9():
    """(3.9) with friction: theta'' = A sin(theta_i + alpha - s gamma) sin(phi) - (b/I)
    theta_i', the tilt acceleration as input; H = u^2 + lambda^T f."""
    pend = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297, axis_sign=-1, gamma=D(20.0))
    b = 0.2
    ocp = _PendulumOCP(pend, "ddphi", b)

    class Plant:
        def acc(self, x, u):
            phi, th, _, dth = x
            off = pend.alpha - pend.axis_sign * pend.gamma
            return np.array([u, pend.A * math.sin(th + off) * math.sin(phi) - b / 0.1297 * dth])

    for x, lam in STATES:
        out, u, ddphi = ocp.rhs(x, lam)
        assert ddphi == u
        _check(ocp, Plant(), "ddphi", x, lam, 1e-7)
