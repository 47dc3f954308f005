"""Optimal control of one free link (4.1.1), solved with scipy's ``solve_bvp``.

The 8th-order two-point boundary value problem (4.4)-(4.7) on the exact subsystem.

State x = (phi, theta, phi_dot, theta_dot) (the thesis orders it (phi_dot, theta_dot, phi,
theta)), input u = tau_1.  The dynamics are affine in u, x_dot = f(x) + g(x) u, both from
Pinocchio's ABA.  With the Hamiltonian H = L + lambda^T (f + g u):

* J0 = int phi_ddot^2 (4.1): phi_ddot = f_1 + g_1 u, dH/du = 0 gives
  phi_ddot = -lambda^T g / (2 g_1), with g_1 = N11 the tilt row of g;
* J0' = int tau_1^2: u = -lambda^T g / 2.

The costate equations lambda_dot = -(dL/dx + (dF/dx)^T lambda) (4.5) use Pinocchio's ABA
derivatives at the current torque (which include dN/dq (tau - nle) and the viscous friction).
On the fixed axis the problem is evaluated over the whole mesh at once, with analytic Jacobians
for solve_bvp (:mod:`.optimal_model`); on the hexapod node by node, solve_bvp differencing.
The initial guess is the pendulum's sigmoid plan of 4.1.2 (fixed axis; its tilt and the free
link's motion, costates zero), and if that does not end in a certified plan, the plant's own
sigmoid plan or, failing that, the quintic (4.8) for the free link with no tilt.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_bvp

from .._checks import angle
from ..approximate import ModulatedPendulum
from ..errors import RangeError
from ..model import Subsystem
from ..plants import plant_of
from ..trajectory import TiltTrajectory
from .certify import LANDING_TOL, check_tolerance, replay_single, verdict
from .optimal_model import FixedAxisOCP, PendulumOCP, bc_jacobian
from .plan import Outcome, Plan, conclude, tilt_bound_message
from .sigmoid import plan_sigmoid

__all__ = ["plan_optimal", "BVPTilt"]


class BVPTilt(TiltTrajectory):
    """The tilt of an optimal-control solution (4.1.1).

    phi and phi_dot come from the BVP's interpolant, phi_ddot from the optimal input.

    Args:
        sol: ``solve_bvp``'s solution; ``sol.sol(t)`` is the state and costate, shape (8,),
            rows (phi [rad], theta [rad], phi_dot [rad/s], theta_dot [rad/s], lambda).
        ddphi_of: y -> phi_ddot [rad/s^2] under the optimal input, y of shape (8,).
        tf: duration [s].
        direction: the hexapod's tilt direction (cos gamma, sin gamma), shape (2,), or None
            for the fixed axis.
    """

    def __init__(self, sol, ddphi_of, tf: float, direction=None):
        self.sol = sol
        self.ddphi_of = ddphi_of
        self.tf = float(tf)
        self.direction = None if direction is None else np.asarray(direction, float)

    @property
    def duration(self) -> float:
        """Duration tf [s]."""
        return self.tf

    def evaluate(self, t):
        """Tilt, rate and acceleration at t.

        Args:
            t: time [s], clamped to [0, tf].

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (1,), or (2,) = the
            profile times ``direction`` on the hexapod.
        """
        t = min(max(float(t), 0.0), self.tf)
        y = self.sol.sol(t)
        if self.direction is None:
            return np.array([y[0]]), np.array([y[2]]), np.array([self.ddphi_of(y)])
        u = self.direction
        return y[0] * u, y[2] * u, self.ddphi_of(y) * u

    def max_abs(self) -> float:
        """Largest tilt magnitude max |phi| [rad], at 801 samples of the interpolant."""
        t = np.linspace(0.0, self.tf, 801)
        return float(np.max(np.abs(self.sol.sol(t)[0])))


class _OCP:
    """The optimal-control problem on (phi, theta), the tilt torque as input (4.4)-(4.7).

    On the fixed axis phi is the tilt joint; on the hexapod the table is constrained to tilt
    along u = tilt_direction(gamma), (phi_x, phi_y) = phi u, and the reduced Lagrangian system
    has M' = J^T M J and bias J^T n (J maps (phi_dot, theta_dot) to the joint rates), input tau
    along u.
    """

    def __init__(self, sub: Subsystem, cost: str, friction: float, gamma: float | None = None):
        if sub.n_tilt not in (1, 2) or len(sub.free_joints) != 1:
            raise RangeError(
                "the optimal-control planner takes a subsystem with one free joint; "
                f"got tilts {list(sub.tilt_joints)}, free {list(sub.free_joints)}"
            )
        if cost not in ("ddphi", "torque"):
            raise RangeError(f"cost = {cost!r}: 'ddphi' (J0 of 4.1) or 'torque' (J0')")
        self.m = sub.model
        self.d = sub.model.createData()
        self.cost = cost
        self.b = float(friction)
        self.nt = sub.n_tilt
        u = sub.tilt_direction(gamma)  # raises for an axis a fixed tilt cannot reach
        self.jac = np.zeros((self.nt + 1, 2))
        self.jac[: self.nt, 0] = u
        self.jac[self.nt, 1] = 1.0

    # --- the reduced dynamics (hexapod) ---------------------------------------------------
    def _full(self, x):
        j = self.jac
        return j @ x[:2], j @ x[2:]

    def _reduced(self, x, u):
        """(M'^-1, acceleration) of the constrained system at x with tilt torque u."""
        q, v = self._full(x)
        j = self.jac
        mm = pin.crba(self.m, self.d, q)
        mm = np.triu(mm) + np.triu(mm, 1).T
        nle = pin.nonLinearEffects(self.m, self.d, q, v)
        mr = j.T @ mm @ j
        minv = np.linalg.inv(mr)
        tau = np.array([u, -self.b * x[3]])
        return minv, minv @ (tau - j.T @ nle)

    def parts(self, x):
        """Minv, the drift acceleration a0 (u = 0) at x."""
        if self.nt == 2:
            return self._reduced(x, 0.0)
        q, v = x[:2], x[2:]
        tau = np.array([0.0, -self.b * v[1]])
        a0 = pin.aba(self.m, self.d, q, v, tau).copy()
        minv = pin.computeMinverse(self.m, self.d, q)
        minv = np.triu(minv) + np.triu(minv, 1).T
        return minv, a0

    def control(self, x, lam, minv, a0):
        gvec = minv[:, 0]  # acceleration per unit tilt torque
        lg = lam[2:] @ gvec
        if self.cost == "ddphi":
            g1 = gvec[0]
            ddphi = -lg / (2.0 * g1)
            return (ddphi - a0[0]) / g1
        return -0.5 * lg

    def _derivatives(self, x, u, minv):
        """(acceleration, d acc / d q, d acc / d v) at x with tilt torque u."""
        if self.nt == 1:
            q, v = x[:2], x[2:]
            tau = np.array([u, -self.b * v[1]])
            da_dq, da_dv, _ = pin.computeABADerivatives(self.m, self.d, q, v, tau)
            da_dv = da_dv.copy()
            da_dv[:, 1] += minv[:, 1] * (-self.b)  # friction torque depends on theta_dot
            return self.d.ddq.copy(), da_dq.copy(), da_dv
        # the constrained hexapod: central differences of the reduced dynamics
        acc = self._reduced(x, u)[1]
        h = 1e-7
        jq, jv = np.zeros((2, 2)), np.zeros((2, 2))
        for k in range(4):
            e = np.zeros(4)
            e[k] = h
            col = (self._reduced(x + e, u)[1] - self._reduced(x - e, u)[1]) / (2 * h)
            (jq if k < 2 else jv)[:, k % 2] = col
        return acc, jq, jv

    def rhs(self, x, lam):
        minv, a0 = self.parts(x)
        u = self.control(x, lam, minv, a0)
        acc, da_dq, da_dv = self._derivatives(x, u, minv)
        jf = np.zeros((4, 4))
        jf[:2, 2:] = np.eye(2)
        jf[2:, :2] = da_dq
        jf[2:, 2:] = da_dv
        dl = np.zeros(4)
        if self.cost == "ddphi":
            dl = 2.0 * acc[0] * jf[2]  # L = phi_ddot^2, phi_ddot = acc[0]
        lam_dot = -(dl + jf.T @ lam)
        return np.r_[x[2:], acc, lam_dot], u, acc[0]

    def rhs_mesh(self, y):
        """solve_bvp's fun: y' (8, m) at y (8, m), node by node."""
        out = np.empty_like(y)
        for k in range(y.shape[1]):
            out[:, k] = self.rhs(y[:4, k], y[4:, k])[0]
        return out

    jac_mesh = None  # solve_bvp's finite differences (the hexapod's reduced dynamics)


class _PendulumOCP(PendulumOCP):
    """J0 = int phi_ddot^2 on the modulated pendulum (3.9), the tilt as pseudo-input.

    x = (phi, theta, phi_dot, theta_dot), u = phi_ddot, theta_ddot = A sin(theta + alpha)
    sin(phi) - (b / I) theta_dot.  H = u^2 + lambda^T f gives u = -lambda_3 / 2
    (:class:`~pin_snake.planning.optimal_model.PendulumOCP`, vectorised, its Jacobian in
    closed form).
    """

    def __init__(self, pend: ModulatedPendulum, cost: str, friction: float):
        if cost != "ddphi":
            raise RangeError(
                f"cost = {cost!r}: on the pendulum only 'ddphi' (J0 of 4.1); the tilt torque of "
                "J0' needs the exact model"
            )
        if friction and pend.inertia is None:
            raise RangeError(f"friction {friction} N m s needs the pendulum's inertia")
        c = float(friction / pend.inertia) if friction else 0.0
        super().__init__(float(pend.A), float(pend.alpha - pend.axis_sign * pend.gamma), c)


def _ocp_of(plant, cost: str):
    """The optimal-control problem of a one-link plant.

    On the exact model the tilt torque is the input (J0 or J0'); on the pendulum the tilt
    itself, J0 only, about its own axis.
    """
    if plant.exact:
        ocp = _OCP(plant.subsystem, cost, plant.friction, plant.gamma)  # checks the arguments
        if ocp.nt == 1:  # the fixed axis: in closed form over the mesh, if the fit holds
            return FixedAxisOCP.of(ocp.m, cost, plant.friction) or ocp
        return ocp
    pend = plant.approximation
    if abs(math.remainder(plant.gamma - pend.gamma, 2 * math.pi)) > 1e-12:
        raise RangeError(
            f"on the pendulum the axis is its own: gamma = {plant.gamma!r} rad, the pendulum's "
            f"is {pend.gamma!r} rad"
        )
    return _PendulumOCP(pend, cost, plant.friction)


def _initial_guess(plant, theta0, thetaf, tf, nodes, cheap=False):
    """The initial guess: (mesh, y (8, nodes), whether the sigmoid plan converged).

    The converged sigmoid plan of 4.1.2 (its tilt and the link's motion, costates zero) or the
    quintic (4.8) without tilt.  ``cheap``: the sigmoid plan of the plant's pendulum (3.9)
    instead of its own (a few ms instead of tens on the exact model).
    """
    t = np.linspace(0.0, tf, nodes)
    src = plant
    if cheap:
        src = plant_of(plant.approximation, plant.friction, None, n_free=1, user="plan_optimal")
    guess = plan_sigmoid(src, theta0, thetaf, tf, _certify=False)
    y = np.zeros((8, nodes))
    ok = guess.status in (0, 4)  # converged on its grid (a guess needs no certificate)
    if ok:
        tr = guess.trajectory
        u = src.tilt_vector
        y[0] = [float(np.asarray(tr.phi(x)) @ u) for x in t]
        y[2] = [float(np.asarray(tr.dphi(x)) @ u) for x in t]
        y[1] = np.interp(t, guess.t, guess.theta)
        y[3] = np.interp(t, guess.t, guess.dtheta)
    else:
        mu = t / tf
        y[1] = theta0 + (10 * mu**3 - 15 * mu**4 + 6 * mu**5) * (thetaf - theta0)
        y[3] = (30 * mu**2 - 60 * mu**3 + 30 * mu**4) * (thetaf - theta0) / tf
    return t, y, ok


def _leaves_range(sol, tf):
    """(2, message) if the solution's path leaves [0, pi], else None."""
    path = sol.sol(np.linspace(0.0, tf, 2001))[1]
    if path.min() < -1e-9 or path.max() > math.pi + 1e-9:
        ext = path.min() if path.min() < -1e-9 else path.max()
        return 2, (
            f"the planned path leaves the joint range [0, 180] deg: it reaches "
            f"{math.degrees(ext):.4g} deg (the arm's end stop would change the motion)"
        )
    return None


class _Collocation(NamedTuple):
    """What the collocation found: solve_bvp's last solution and its certifying replay.

    Also its tilt, the states on the output grid ``tt`` (8, 201), the residual, status and
    message.
    """

    sol: object
    traj: BVPTilt
    ys: np.ndarray
    res: np.ndarray
    status: int
    message: str
    rep: object
    replay_time: float


def _collocate(plant, ocp, theta0, thetaf, tf, guess, bvp, max_tilt, landing_tol):
    """Collocate with solve_bvp, check the bounds, replay.

    A miss tightens the collocation twice from the solution (tol / 100).  ``guess`` = (mesh,
    y); ``bvp`` = (tol, max_nodes).
    """

    def fun(ts, ys):
        return ocp.rhs_mesh(ys)

    fun_jac = None if ocp.jac_mesh is None else (lambda ts, ys: ocp.jac_mesh(ys))

    def bc(ya, yb):
        return np.array([ya[0], ya[1] - theta0, ya[2], ya[3], yb[0], yb[1] - thetaf, yb[2], yb[3]])

    def ddphi_of(yy):
        return ocp.rhs(yy[:4], yy[4:])[2]

    tt = np.linspace(0.0, tf, 201)
    replay_time, rep = 0.0, None
    (mesh, guess_y), (sol_tol, max_nodes) = guess, bvp
    for refine in range(3):
        sol = solve_bvp(
            fun,
            bc,
            mesh,
            guess_y,
            tol=sol_tol,
            max_nodes=max_nodes,
            fun_jac=fun_jac,
            bc_jac=bc_jacobian,
        )
        traj = BVPTilt(sol, ddphi_of, tf, plant.direction)
        ys = sol.sol(tt)
        res = np.array([ys[1, -1] - thetaf, ys[3, -1]])
        if sol.status != 0:
            status = 1
            message = f"solve_bvp did not converge: {sol.message} ({sol.x.size} nodes)"
            break
        message = (
            f"solve_bvp: {sol.message} ({sol.x.size} nodes, tol {sol_tol:g}, max rms "
            f"residual {float(np.max(sol.rms_residuals)):.2e})"
        )
        broken = _leaves_range(sol, tf) or tilt_bound_message(traj, max_tilt, plant.tilt_limit)
        if broken is not None:
            status, message = broken
            break
        rep = replay_single(plant, traj, theta0, tf, thetaf)
        replay_time += rep.seconds
        res = np.r_[rep.error, rep.velocity]
        ok, text = verdict(rep, landing_tol)
        if ok:
            status, message = 0, message + f"; certified: {text}"
            break
        status, message = 3, message + f"; but its {text}"
        if refine < 2:  # tighten the collocation from this solution
            sol_tol, mesh, guess_y = sol_tol / 100.0, sol.x, sol.y
    return _Collocation(sol, traj, ys, res, status, message, rep, replay_time)


def plan_optimal(
    sub: Subsystem,
    theta0: float,
    thetaf: float,
    tf: float,
    *,
    cost: str = "ddphi",
    friction: float = 0.0,
    nodes: int = 21,
    tol: float = 1e-4,
    max_nodes: int = 2000,
    max_tilt: float | None = None,
    strict: bool = False,
    gamma: float | None = None,
    landing_tol=LANDING_TOL,
) -> Plan:
    """Optimal tilt (4.1.1) taking the free link from theta0 to thetaf at rest in tf.

    Args:
        sub: subsystem with one free joint (exact model): the fixed axis, or the hexapod tilted
            about the horizontal axis at ``gamma`` ((phi_x, phi_y) = phi tilt_direction(gamma);
            the trajectory then returns both); or the modulated pendulum (3.9), the tilt as
            pseudo-input, cost J0 only (``peak_torque_Nm`` then reports phi_ddot [rad/s^2]);
            or a one-link plant (:func:`pin_snake.plants.plant_of`).
        theta0: initial joint reading [rad], in [0, pi].
        thetaf: target joint reading [rad], in [0, pi].
        tf: duration [s], > 0.
        cost: ``"ddphi"`` for J0 = int phi_ddot^2 (4.1), ``"torque"`` for J0' = int tau^2.
        friction: viscous b_v [N m s] at the free joint.
        nodes: initial mesh of solve_bvp (number of nodes).
        tol: solve_bvp's tolerance (1e-4 lands Fig. 4-1's move within 0.001 deg on the
            nominal arm; 1e-6 costs five times as long).
        max_nodes: solve_bvp's mesh limit.
        max_tilt: bound on max |phi| [rad]; a solution beyond it fails (status 2).
        strict: raise PlanningError instead of returning a failed plan.
        gamma: the hexapod's tilt axis [rad] (default the model's own).
        landing_tol: (angle [rad], velocity [rad/s]) within which the plan must land in the
            independent replay (:mod:`pin_snake.planning.certify`; default 0.01 deg, 0.01
            deg/s); a miss solves again from the solution with ``tol`` / 100, twice, then
            fails with status 3.

    Returns:
        A :class:`Plan`; ``success`` means certified: solve_bvp converged, the path stays in
        the joint range and the tilt within every bound (the tilt joint's limit,
        ``max_tilt``), and the plan lands in an independent replay.  The residual is the
        replay's landing error (the collocation solution meets its boundary conditions by
        construction).  ``extra["torque"]`` holds the input on the 201-point output grid.

    Raises:
        RangeError: theta0, thetaf outside [0, pi], tf not > 0, an unknown ``cost`` (or
            "torque" on the pendulum), friction on a pendulum without inertia, a model
            without one free joint, or an axis the model cannot tilt about.
        PlanningError: ``strict`` and the plan did not succeed.
    """
    landing_tol = check_tolerance(landing_tol)
    t_start = time.perf_counter()
    plant = _one_link_plant(sub, theta0, thetaf, tf, friction, gamma)
    ocp = _ocp_of(plant, cost)
    bvp, spent = (tol, max_nodes), 0.0
    c = None
    if isinstance(ocp, FixedAxisOCP) and plant.approximation is not None:
        # warm start from the pendulum's sigmoid plan; anything short of a certified plan
        # solves again from the exact sigmoid plan's guess below
        mesh, y, sigmoid_ok = _initial_guess(plant, theta0, thetaf, tf, nodes, cheap=True)
        c = _collocate(plant, ocp, theta0, thetaf, tf, (mesh, y), bvp, max_tilt, landing_tol)
        if c.status != 0:
            c, spent = None, c.replay_time
    if c is None:
        mesh, y, sigmoid_ok = _initial_guess(plant, theta0, thetaf, tf, nodes)
        c = _collocate(plant, ocp, theta0, thetaf, tf, (mesh, y), bvp, max_tilt, landing_tol)
        c = c._replace(replay_time=c.replay_time + spent)
    ys, tt = c.ys, np.linspace(0.0, tf, 201)
    if isinstance(ocp, _OCP):
        torques = np.array([ocp.rhs(ys[:4, k], ys[4:, k])[1] for k in range(tt.size)], float)
    else:  # vectorised over the output grid
        torques = np.asarray(ocp.rhs(ys[:4], ys[4:])[1], float) * np.ones(tt.size)
    params = _params(plant, cost, theta0, thetaf, tf, c, torques, sigmoid_ok)
    outcome = Outcome(c.status, c.message, c.res, int(c.sol.niter), tt, ys[1], ys[3])
    certificate = (c.rep, landing_tol, c.replay_time)
    plan = conclude(t_start, c.traj, params, outcome, plant.description, certificate, strict)
    plan.extra["torque"] = torques
    return plan


def _one_link_plant(model, theta0, thetaf, tf, friction, gamma):
    """The one-link plant of ``model`` for the move, checked (RangeError names the value)."""
    for name, x in (("theta0", theta0), ("thetaf", thetaf)):
        angle(name, x)
    if not (tf > 0 and math.isfinite(tf)):
        raise RangeError(f"tf = {tf!r} s must be > 0")
    return plant_of(model, friction, gamma, n_free=1, user="plan_optimal")


def _params(plant, cost, theta0, thetaf, tf, c: _Collocation, torques, sigmoid_ok) -> dict:
    """The optimal plan's parameters, with its peak and mean |torque| and its overshoot [rad].

    The torques [N m] (on the pendulum |phi''| [rad/s^2]) are over the 201-point output grid.
    """
    tt, ys = np.linspace(0.0, tf, 201), c.ys
    return {
        "cost": cost,
        "tf": float(tf),
        "theta0": float(theta0),
        "thetaf": float(thetaf),
        "friction": float(plant.friction),
        "nodes": int(c.sol.x.size),
        "peak_torque_Nm": float(np.abs(torques).max()),
        "mean_abs_torque_Nm": float(np.trapezoid(np.abs(torques), tt) / tf),
        "theta_overshoot": max(
            0.0, float(np.max((ys[1] - thetaf) * math.copysign(1.0, thetaf - theta0)))
        ),
        "sigmoid_guess": bool(sigmoid_ok),
        "gamma": float(plant.gamma),
    }
