"""The optimal-control problem (4.4)-(4.7) on the fixed axis, vectorised over solve_bvp's mesh.

On the fixed axis the exact subsystem with one free link has two joints, q = (phi, theta),
and its Lagrangian dynamics M(theta) a + c(theta, v) + g(phi, theta) = tau have a structure
that a rigid chain cannot leave:

* the tilt is the root joint, so M depends on theta alone, and every entry is a combination
  of (1, cos theta, sin theta, cos 2 theta, sin 2 theta) (a rigid body turned about one axis);
* c follows from M by the Christoffel symbols, c1 = (m11' phi' + m12' theta') theta',
  c2 = -m11' phi'^2 / 2 + m22' theta'^2 / 2 (' = d / d theta on the m's);
* the gravity torques are combinations of (1, cos phi, sin phi) x (1, cos theta, sin theta)
  (a point mass turned about two fixed axes).

:class:`FixedAxisOCP` fits these coefficients to Pinocchio (``crba``,
``computeGeneralizedGravity``) once, checks the result against ``pinocchio.aba`` at random
states (or refuses, and the caller keeps Pinocchio per node), and then evaluates the BVP's
right-hand side with numpy over all nodes at once.  Its first derivatives (the costate
equations) are by hand; the Jacobian of the right-hand side (``fun_jac``), which needs the
dynamics' second derivatives, is by complex step on the same vectorised code (exact to
rounding, no step-size error), all 8 directions in one call.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["FixedAxisOCP", "PendulumOCP", "bc_jacobian"]

_H = 1e-30  # the complex step: any tiny value, there is no cancellation


def _basis(th):
    """(B, B', B'') of (1, cos th, sin th, cos 2th, sin 2th), each shape (5, ...)."""
    c, s, c2, s2 = np.cos(th), np.sin(th), np.cos(2 * th), np.sin(2 * th)
    one, zero = np.ones_like(c), np.zeros_like(c)
    b = np.array([one, c, s, c2, s2])
    db = np.array([zero, -s, c, -2 * s2, 2 * c2])
    ddb = np.array([zero, -c, -s, -4 * c2, -4 * s2])
    return b, db, ddb


def _gbasis(phi, th):
    """(P, dP/dphi, dP/dtheta) of (1, cos phi, sin phi) x (1, cos th, sin th), stacked (27, ...)."""
    cp, sp, ct, st = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th)
    one, zero = np.ones_like(cp * ct), np.zeros_like(cp * ct)
    a, da = np.array([one, cp + zero, sp + zero]), np.array([zero, -sp + zero, cp + zero])
    b, db = np.array([one, ct + zero, st + zero]), np.array([zero, -st + zero, ct + zero])
    left, right = np.array([a, da, a]), np.array([b, b, db])
    return (left[:, :, None] * right[:, None, :]).reshape(27, *one.shape)


def _fit(model):
    """The coefficients (of M (3, 5) and of g (2, 9)) on a fixed-axis two-joint model."""
    data = model.createData()
    ths = np.linspace(0.0, 2 * np.pi, 8)[:-1]
    rows = []
    for th in ths:
        mm = pin.crba(model, data, np.array([0.3, th]))
        rows.append([mm[0, 0], max(mm[0, 1], mm[1, 0], key=abs), mm[1, 1]])
    cm = np.linalg.lstsq(_basis(ths)[0].T, np.array(rows), rcond=None)[0].T
    phis, thg = np.meshgrid(np.linspace(-1.2, 1.2, 4), np.linspace(0.0, 2 * np.pi, 6)[:-1])
    phis, thg = phis.ravel(), thg.ravel()
    grav = [
        pin.computeGeneralizedGravity(model, data, np.array([a, b]))
        for a, b in zip(phis, thg, strict=True)
    ]
    cg = np.linalg.lstsq(_gbasis(phis, thg)[:9].T, np.array(grav), rcond=None)[0].T
    return cm, cg


def _solve2(m11, m12, m22, r1, r2):
    """M^-1 r for the symmetric 2 x 2 M, elementwise over the nodes."""
    det = m11 * m22 - m12 * m12
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


class FixedAxisOCP:
    """J0 = int phi''^2 (4.1) or J0' = int tau^2 on the fixed axis, the tilt torque as input.

    The same problem as the per-node Pinocchio version (``optimal._OCP``), H = L + lambda^T
    (f + g u), in closed form over the mesh.  Build it with :meth:`of`, which returns None when
    the model has not this structure (the fit misses ``aba``).

    Args:
        cm: coefficients of (m11, m12, m22) on :func:`_basis`, shape (3, 5).
        cg: coefficients of the gravity torques on :func:`_gbasis`, shape (2, 9).
        cost: ``"ddphi"`` or ``"torque"``.
        friction: viscous b_v [N m s] at the free joint.
    """

    def __init__(self, cm, cg, cost: str, friction: float):
        self.cm, self.cg, self.cost, self.b = cm, cg, cost, float(friction)
        self._cm3 = np.kron(np.eye(3), cm)  # (M, M', M'') from the stacked bases
        self._cg3 = np.kron(np.eye(3), cg)

    @classmethod
    def of(cls, model, cost: str, friction: float, tol: float = 1e-9):
        """The fitted problem, or None when it misses ``pinocchio.aba`` by more than ``tol``."""
        if model.nq != 2 or model.nv != 2:
            return None
        ocp = cls(*_fit(model), cost, friction)
        data, rng = model.createData(), np.random.default_rng(4)
        for _ in range(6):
            q, v = rng.uniform([-1.0, -3.0], [1.0, 6.0]), rng.uniform(-3.0, 3.0, 2)
            tau = np.array([rng.uniform(-5.0, 5.0), -ocp.b * v[1]])
            ref = pin.aba(model, data, q, v, tau)
            got = np.array(ocp.accel(np.r_[q, v], tau[0])[0])
            if not np.all(np.abs(got - ref) <= tol * (1.0 + np.abs(ref))):
                return None
        return ocp

    def _terms(self, x):
        """M, M', M'' (each (m11, m12, m22)), g, dg/dphi, dg/dtheta, c at states x (4, ...)."""
        phi, th, dp, dt = x
        mm = self._cm3 @ np.concatenate(_basis(th))  # (m, m', m'') in one product
        gg = self._cg3 @ _gbasis(phi, th)
        m, d, e = mm[:3], mm[3:6], mm[6:]
        g, gp, gt = gg[:2], gg[2:4], gg[4:]
        c1 = (d[0] * dp + d[1] * dt) * dt
        c2 = 0.5 * (d[2] * dt * dt - d[0] * dp * dp)
        return m, d, e, g, gp, gt, (c1, c2)

    def accel(self, x, u):
        """(a, derivatives, input column) at states x (4, ...) with tilt torque u (...).

        Returns ``(a1, a2)``, the columns ``da[k] = (da1/dx_k, da2/dx_k)`` for x_k in (phi,
        theta, phi', theta') at fixed u, and ``(g1, g2)`` = M^-1 e_1 (the input's column).
        """
        return self._accel(x, self._terms(x), u)

    def _accel(self, x, terms, u):
        _, _, dp, dt = x
        (m11, m12, m22), (d11, d12, d22), (e11, e12, e22), g, gp, gt, c = terms
        a1, a2 = _solve2(m11, m12, m22, u - c[0] - g[0], -self.b * dt - c[1] - g[1])
        # M da/dx_k = dr/dx_k - (dM/dx_k) a, with r = tau - c - g
        rt1 = -(e11 * dp + e12 * dt) * dt - gt[0] - (d11 * a1 + d12 * a2)
        rt2 = -0.5 * (e22 * dt * dt - e11 * dp * dp) - gt[1] - (d12 * a1 + d22 * a2)
        cols = [
            (-gp[0], -gp[1]),
            (rt1, rt2),
            (-d11 * dt, d11 * dp),
            (-(d11 * dp + 2 * d12 * dt), -d22 * dt - self.b),
        ]
        da = [_solve2(m11, m12, m22, *r) for r in cols]
        return (a1, a2), da, _solve2(m11, m12, m22, 1.0, 0.0)

    def control(self, x, lam, terms):
        """The optimal tilt torque u at x, lam (dH/du = 0)."""
        m, _, _, g, _, _, c = terms
        gv = _solve2(*m, 1.0, 0.0)
        lg = lam[2] * gv[0] + lam[3] * gv[1]
        if self.cost != "ddphi":
            return -0.5 * lg
        a01 = _solve2(*m, -c[0] - g[0], -self.b * x[3] - c[1] - g[1])[0]  # the drift's phi''
        return (-lg / (2.0 * gv[0]) - a01) / gv[0]

    def rhs(self, x, lam):
        """(y', u, phi'') at states x (4, ...) and costates lam (4, ...); y' shape (8, ...)."""
        terms = self._terms(x)
        u = self.control(x, lam, terms)
        (a1, a2), da, _ = self._accel(x, terms, u)
        w = 2.0 * a1 if self.cost == "ddphi" else 0.0 * a1  # dL/dx = 2 phi'' da1/dx (J0)
        adj = [w * d1 + lam[2] * d1 + lam[3] * d2 for d1, d2 in da]
        adj[2] = adj[2] + lam[0]
        adj[3] = adj[3] + lam[1]
        return np.array([x[2], x[3], a1, a2, -adj[0], -adj[1], -adj[2], -adj[3]]), u, a1

    def rhs_mesh(self, y):
        """solve_bvp's fun: y' (8, m) at y (8, m)."""
        return self.rhs(y[:4], y[4:])[0]

    def jac_mesh(self, y):
        """solve_bvp's fun_jac: d y' / d y, shape (8, 8, m), by complex step (all 8 at once)."""
        n, m = y.shape
        yc = np.repeat(y[:, None, :], n, axis=1).astype(complex)
        yc[np.arange(n), np.arange(n), :] += 1j * _H
        out = self.rhs_mesh(yc.reshape(n, n * m)).imag / _H
        return out.reshape(n, n, m)


class PendulumOCP:
    """J0 on the modulated pendulum (3.9), the tilt as pseudo-input, vectorised over the mesh.

    x = (phi, theta, phi', theta'), u = phi'' = -lambda_3 / 2, theta'' = A sin(theta + off)
    sin(phi) - c theta'; its ``fun_jac`` in closed form.

    Args:
        A: the pendulum's gain [rad/s^2]; off: alpha - axis_sign gamma [rad]; c: b / I [1/s].
    """

    def __init__(self, A: float, off: float, c: float):
        self.A, self.off, self.c = float(A), float(off), float(c)

    def rhs(self, x, lam):
        """(y', u, phi'') at x (4, ...) and lam (4, ...)."""
        phi, th, dphi, dth = x
        u = -0.5 * lam[2]
        sth, cth = np.sin(th + self.off), np.cos(th + self.off)
        sp, cp = np.sin(phi), np.cos(phi)
        acc = self.A * sth * sp - self.c * dth
        a = self.A * lam[3]
        dy = [dphi, dth, u, acc, -a * sth * cp, -a * cth * sp, -lam[0], -lam[1] + self.c * lam[3]]
        return np.array(dy), u, u

    def rhs_mesh(self, y):
        """solve_bvp's fun: y' (8, m) at y (8, m)."""
        return self.rhs(y[:4], y[4:])[0]

    def jac_mesh(self, y):
        """solve_bvp's fun_jac: d y' / d y, shape (8, 8, m), in closed form."""
        phi, th, lam4 = y[0], y[1] + self.off, y[7]
        sth, cth, sp, cp = np.sin(th), np.cos(th), np.sin(phi), np.cos(phi)
        j = np.zeros((8, 8, y.shape[1]))
        j[0, 2] = j[1, 3] = 1.0
        j[2, 6] = -0.5
        j[3, 0], j[3, 1], j[3, 3] = self.A * sth * cp, self.A * cth * sp, -self.c
        a = self.A * lam4
        j[4, 0], j[4, 1], j[4, 7] = a * sth * sp, -a * cth * cp, -self.A * sth * cp
        j[5, 0], j[5, 1], j[5, 7] = -a * cth * cp, a * sth * sp, -self.A * cth * sp
        j[6, 4] = j[7, 5] = -1.0
        j[7, 7] = self.c
        return j


def bc_jacobian(ya, yb):
    """solve_bvp's bc_jac for the rest-to-rest conditions: (d bc / d ya, d bc / d yb), (8, 8)."""
    da, db = np.zeros((8, 8)), np.zeros((8, 8))
    da[:4, :4] = np.eye(4)
    db[4:, :4] = np.eye(4)
    return da, db
