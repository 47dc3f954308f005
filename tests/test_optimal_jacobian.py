"""The vectorised optimal-control problems of ``planning.optimal_model`` (4.4)-(4.7).

* the fitted fixed-axis model reproduces ``pinocchio.aba`` and its ABA derivatives;
* its right-hand side over a mesh equals the per-node Pinocchio version ``optimal._OCP``;
* ``fun_jac`` (complex step on the fixed axis, closed form on the pendulum) and ``bc_jac``
  equal central differences of ``fun`` / ``bc`` to 1e-6 relative;
* a model outside the structure (the hexapod) is refused, and the planner falls back.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pin_snake as ps
from pin_snake.planning.optimal import _OCP, _PendulumOCP
from pin_snake.planning.optimal_model import FixedAxisOCP, bc_jacobian

D = math.radians


def _mesh(seed, m=17):
    """States and costates at m nodes, shape (8, m), spread over the joint range."""
    rng = np.random.default_rng(seed)
    y = np.empty((8, m))
    y[0] = rng.uniform(-0.3, 0.3, m)
    y[1] = rng.uniform(0.0, math.pi, m)
    y[2:4] = rng.uniform(-1.0, 1.0, (2, m))
    y[4:] = rng.uniform(-1.0, 1.0, (4, m))
    return y


def _fd_jac(fun, y, h=1e-6):
    """Central differences of fun (8, m) -> (8, m), node by node: shape (8, 8, m)."""
    j = np.zeros((y.shape[0], y.shape[0], y.shape[1]))
    for k in range(y.shape[0]):
        e = np.zeros_like(y)
        e[k] = h
        j[:, k] = (fun(y + e) - fun(y - e)) / (2 * h)
    return j


@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_fit_reproduces_aba_and_its_derivatives(sub_fixed3, friction):
    ocp = FixedAxisOCP.of(sub_fixed3.model, "ddphi", friction)
    assert ocp is not None
    m, d = sub_fixed3.model, sub_fixed3.model.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, v, u = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-3, 3)
        tau = np.array([u, -friction * v[1]])
        dq, dv, _ = pin.computeABADerivatives(m, d, q, v, tau)
        ref = d.ddq.copy()
        (a1, a2), da, gv = ocp.accel(np.r_[q, v], u)
        np.testing.assert_allclose([a1, a2], ref, rtol=1e-9, atol=1e-9)
        minv = pin.computeMinverse(m, d, q)
        minv = np.triu(minv) + np.triu(minv, 1).T
        np.testing.assert_allclose(gv, minv[:, 0], rtol=1e-9)
        dv = dv.copy()
        dv[:, 1] -= friction * minv[:, 1]  # the friction torque's own dependence on theta'
        got = np.array(da).T  # (2, 4): rows a1, a2; columns phi, theta, phi', theta'
        np.testing.assert_allclose(got, np.c_[dq, dv], rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("cost", ["ddphi", "torque"])
@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_fixed_axis_mesh_rhs_equals_pinocchio_per_node(sub_fixed3, cost, friction):
    fast = FixedAxisOCP.of(sub_fixed3.model, cost, friction)
    slow = _OCP(sub_fixed3, cost, friction)
    y = _mesh(1)
    got = fast.rhs_mesh(y)
    ref = slow.rhs_mesh(y)
    np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-9 * np.abs(ref).max())
    u_fast = fast.rhs(y[:4], y[4:])[1]
    u_slow = [slow.rhs(y[:4, k], y[4:, k])[1] for k in range(y.shape[1])]
    np.testing.assert_allclose(u_fast, u_slow, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("cost", ["ddphi", "torque"])
@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_fixed_axis_fun_jac_against_finite_differences(sub_fixed3, cost, friction):
    ocp = FixedAxisOCP.of(sub_fixed3.model, cost, friction)
    y = _mesh(2)
    got = ocp.jac_mesh(y)
    ref = _fd_jac(ocp.rhs_mesh, y)
    assert got.shape == (8, 8, y.shape[1])
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-6 * np.abs(ref).max())
    assert np.abs(ref).max() > 1.0  # a Jacobian with something in it


def test_pendulum_fun_jac_against_finite_differences():
    pend = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297, axis_sign=-1, gamma=D(20.0))
    ocp = _PendulumOCP(pend, "ddphi", 0.2)
    y = _mesh(3)
    got = ocp.jac_mesh(y)
    ref = _fd_jac(ocp.rhs_mesh, y)
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-6 * np.abs(ref).max())
    # and the mesh form equals the node-by-node form
    for k in (0, 5):
        np.testing.assert_allclose(ocp.rhs(y[:4, k], y[4:, k])[0], ocp.rhs_mesh(y)[:, k])


def test_bc_jac_against_finite_differences():
    theta0, thetaf = D(20.0), D(50.0)

    def bc(ya, yb):
        return np.array([ya[0], ya[1] - theta0, ya[2], ya[3], yb[0], yb[1] - thetaf, yb[2], yb[3]])

    rng = np.random.default_rng(5)
    ya, yb = rng.normal(size=8), rng.normal(size=8)
    da, db = bc_jacobian(ya, yb)
    eye = np.eye(8)
    np.testing.assert_allclose(da, np.array([bc(ya + e, yb) - bc(ya, yb) for e in eye]).T)
    np.testing.assert_allclose(db, np.array([bc(ya, yb + e) - bc(ya, yb) for e in eye]).T)


def test_hexapod_is_outside_the_fitted_structure(hexapod4):
    sub = hexapod4.subsystem(free=["joint2"])
    assert FixedAxisOCP.of(sub.model, "ddphi", 0.0) is None


def test_fixed_axis_plan_with_the_jacobian_lands_and_matches_the_old_solver(sub_fixed3):
    """The same optimum as solve_bvp with finite differences on the Pinocchio per-node rhs."""
    from scipy.integrate import solve_bvp

    theta0, thetaf, tf = D(20.0), D(50.0), 4.0
    plan = ps.plan_optimal(sub_fixed3, theta0, thetaf, tf)
    assert plan.success
    slow = _OCP(sub_fixed3, "ddphi", 0.0)
    t = np.linspace(0.0, tf, 21)
    y = np.zeros((8, t.size))
    y[1] = np.linspace(theta0, thetaf, t.size)

    def bc(ya, yb):
        return np.array([ya[0], ya[1] - theta0, ya[2], ya[3], yb[0], yb[1] - thetaf, yb[2], yb[3]])

    ref = solve_bvp(lambda _, yy: slow.rhs_mesh(yy), bc, t, y, tol=1e-6)
    assert ref.status == 0
    tt = np.linspace(0.0, tf, 41)
    phi = np.array([plan.trajectory.evaluate(x)[0][0] for x in tt])
    scale = np.abs(ref.sol(tt)[0]).max()
    np.testing.assert_allclose(phi, ref.sol(tt)[0], atol=2e-3 * scale)
