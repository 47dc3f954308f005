"""Arbitrary axis of tilt (4.1.4): one constant tilt swings a link to its target at rest.

Links i..n swing as a pendulum whose stable equilibrium is the midpoint of the move, so they
arrive at the target with zero velocity.

In pin_snake's angle convention (DESIGN.md section 2, (3.18)), the free link obeys
theta_ddot = A sin(theta + alpha - s gamma) sin(phi) under a constant tilt phi about the axis at
gamma (s the joint's axis sign).  With gamma = s (theta_m + alpha), theta_m = (theta0 +
thetaf) / 2 (this is (4.12)) and phi0 < 0 the equilibrium theta_m is stable, and the swing from
theta0 at rest turns back at 2 theta_m - theta0 = thetaf.  (The thesis's sign rule under
(4.14) belongs to its own angle reference; here the sign is always negative, or positive with
gamma + pi.)  The algorithm: tilt about the axis with the brake on, release, lock when the
velocity crosses zero, tilt back.

Because the brake is released only at constant tilt, the exact model's free-link dynamics are
then exactly this pendulum (no Coriolis or inertial terms, the gravity term is exact for a rigid
body).  What (4.14) neglects is therefore the table's tilt mapping: (4.17)-(4.18) treat the
two table rotations as commuting; :func:`plan_axis` can instead invert the exact rotation.  On
the actual system friction, the hose, the plant's error and the sensors add their own error,
which :func:`pin_snake.deploy.deploy_axis` corrects with further, smaller moves from the
measured angle.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

from .._checks import angle
from ..errors import RangeError
from ..model import Subsystem
from ..plants import plant_of
from .certify import LANDING_TOL, check_tolerance

__all__ = ["AxisPlan", "plan_axis"]


@dataclass(frozen=True)
class AxisPlan:
    """A constant-tilt move of one link (4.1.4).

    Attributes:
        joint: the free joint; theta0, thetaf: joint readings [rad]; gamma: tilt axis in link
        1's plane [rad]; phi0: tilt [rad] (negative); phi_xy: the table tilts that realise it
        [rad]; exact: whether phi_xy inverts the exact rotation (else (4.17)-(4.18));
        swing_time: predicted time from release to lock [s] (the pendulum's half period);
        A, alpha, axis_sign: the link's pendulum parameters; solve_time [s].
        success, status, message: as every plan: certified (0) when an independent replay of
            the swing under the constant tilt (scipy DOP853, rtol 1e-10, from theta0 at rest
            to the first zero of the velocity, where the brake locks) lands within
            ``tolerance``; 3 when it misses.
        landing_error: the replay's theta(lock) - thetaf [rad] and its rate there [rad/s];
        tolerance: (angle [rad], velocity [rad/s]); replay_time [s].
    """

    joint: str
    theta0: float
    thetaf: float
    gamma: float
    phi0: float
    phi_xy: np.ndarray
    exact: bool
    swing_time: float
    A: float
    alpha: float
    axis_sign: int
    solve_time: float
    success: bool = False
    status: int = 4
    message: str = "not replayed"
    landing_error: np.ndarray | None = None
    tolerance: tuple = LANDING_TOL
    replay_time: float = 0.0

    @property
    def realized(self) -> tuple[float, float]:
        """The tilt as (magnitude |phi0| [rad], axis gamma [rad])."""
        return float(abs(self.phi0)), float(self.gamma)

    @property
    def max_tilt(self) -> float:
        """The largest |phi| [rad]: |phi0| (the tilt is constant), as :attr:`Plan.max_tilt`."""
        return abs(self.phi0)

    def summary(self) -> dict:
        """The plan as a JSON-ready dict (what ``pin-snake plan axis --json`` prints).

        As :meth:`Plan.summary`: degrees in ``_deg`` fields, milliseconds in ``_ms``.

        Returns:
            ``success``, ``status``, ``message``, ``landing_error_deg`` (angle [deg], rate
            [deg/s]), ``gamma_deg``, ``phi0_deg``, ``phi_x_deg``, ``phi_y_deg``,
            ``max_tilt_deg``, ``swing_time_s`` and ``solve_ms``.
        """
        return {
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "landing_error_deg": None
            if self.landing_error is None
            else [math.degrees(float(x)) for x in self.landing_error],
            "gamma_deg": math.degrees(self.gamma),
            "phi0_deg": math.degrees(self.phi0),
            "phi_x_deg": math.degrees(self.phi_xy[0]),
            "phi_y_deg": math.degrees(self.phi_xy[1]),
            "max_tilt_deg": math.degrees(self.max_tilt),
            "swing_time_s": self.swing_time,
            "solve_ms": 1e3 * self.solve_time,
        }


def _half_period(a_eff: float, amplitude: float) -> float:
    """Half period [s] of theta'' = -a_eff sin(theta) from amplitude ``amplitude`` at rest."""
    k = math.sin(abs(amplitude) / 2)
    if k >= 1.0:
        return math.inf
    from scipy.special import ellipk

    return 2.0 * float(ellipk(k * k)) / math.sqrt(a_eff)


def _table_tilts(sub, phi: float, gamma: float, exact: bool) -> tuple[np.ndarray, bool]:
    """The table tilts (phi_x, phi_y) [rad] that tilt link 1 by |phi| about gamma + pi.

    (phi < 0 about gamma is |phi| about gamma + pi.)  Also returns whether they invert the exact
    rotation (only on an exact subsystem ``sub``) or are (4.17)-(4.18).
    """
    az = 0.0 if sub is None else sub.locked.get(sub.arm.azimuth, 0.0)
    g_table = gamma + az + math.pi  # phi < 0 about gamma = |phi| about gamma + pi
    small = np.array([abs(phi) * math.cos(g_table), abs(phi) * math.sin(g_table)])
    exact = bool(exact) and sub is not None
    if not exact:
        return small, False

    def resid(x):
        q = np.zeros(sub.nq)
        q[:2] = x
        p, g = sub.tilt_state(q)
        return [
            p - abs(phi),
            math.atan2(math.sin(g - (gamma + math.pi)), math.cos(g - (gamma + math.pi))),
        ]

    sol = root(resid, small, method="hybr", options={"xtol": 1e-13})
    if np.max(np.abs(resid(sol.x))) > 1e-12:
        raise RangeError(f"could not invert the table rotation: {sol.message}")
    return sol.x, True


def _axis_plant(model):
    """The one-link plant of ``model``; on the exact model, the hexapod's (two tilt joints)."""
    plant = plant_of(model, n_free=1, user="plan_axis")
    sub = plant.subsystem
    if sub is not None and sub.n_tilt != 2:
        raise RangeError(
            f"an arbitrary tilt axis needs the hexapod's two tilt joints; {sub.arm.name} has "
            f"{list(sub.tilt_joints)}"
        )
    return plant


def plan_axis(
    sub: Subsystem,
    theta0: float,
    thetaf: float,
    phi0: float = math.radians(1.0),
    *,
    exact: bool = True,
    landing_tol=LANDING_TOL,
) -> AxisPlan:
    """Tilt axis and tilt for a move of the subsystem's single free joint (4.1.4), (4.12).

    Args:
        sub: a hexapod subsystem (two tilt joints) with one free joint, or the approximate
            pendulum (a ``ModulatedPendulum``: gamma from its alpha and axis sign, the table
            tilts by (4.17)-(4.18), azimuth 0), or a one-link plant of either.
        theta0: joint reading at the start [rad], in [0, pi].
        thetaf: target joint reading [rad], in [0, pi].
        phi0: tilt magnitude [rad] (> 0; the sign is chosen by the rule above).
        exact: invert the exact two-axis rotation for (phi_x, phi_y); else (4.17)-(4.18)
            (the pendulum always uses (4.17)-(4.18)).
        landing_tol: the replay's landing tolerance (angle [rad], velocity [rad/s]).

    Returns:
        An :class:`AxisPlan`, certified (status 0) when the replayed swing locks within
        ``landing_tol`` of thetaf.

    Raises:
        RangeError: the model has no hexapod table or not one free joint, theta0 or thetaf is
            outside [0, pi], phi0 is outside (0, 15 deg), ``landing_tol`` is not a valid
            tolerance, or the exact table rotation cannot be inverted.
    """
    landing_tol = check_tolerance(landing_tol)
    t0 = time.perf_counter()
    plant = _axis_plant(sub)
    for name, x in (("theta0", theta0), ("thetaf", thetaf)):
        angle(name, x)
    if not (0 < phi0 < math.radians(15)):
        raise RangeError(f"phi0 = {phi0!r} rad must be in (0, 15 deg)")
    pend = plant.approximation
    s = pend.axis_sign
    mid = 0.5 * (theta0 + thetaf)
    gamma = math.atan2(math.sin(s * (mid + pend.alpha)), math.cos(s * (mid + pend.alpha)))
    phi = -abs(phi0)
    phi_xy, exact = _table_tilts(plant.subsystem, phi, gamma, exact)
    amp = 0.5 * abs(thetaf - theta0)
    swing = _half_period(pend.A * math.sin(abs(phi)), amp)
    solve_time = time.perf_counter() - t0
    acc = plant.swing_acceleration(phi_xy, phi, gamma)
    err, replay_time = _replay_swing(acc, float(theta0), float(thetaf), swing)
    ok = abs(err[0]) <= landing_tol[0] and abs(err[1]) <= landing_tol[1]
    text = (
        f"replay (DOP853, rtol 1e-10) locks {math.degrees(abs(err[0])):.3g} deg off at zero "
        f"velocity (tolerance {math.degrees(landing_tol[0]):.3g} deg)"
    )
    if theta0 == thetaf:
        ok, text = True, "no motion: theta0 = thetaf"
    return AxisPlan(
        joint=plant.joints[0],
        theta0=float(theta0),
        thetaf=float(thetaf),
        gamma=float(gamma),
        phi0=float(phi),
        phi_xy=np.asarray(phi_xy, float),
        exact=bool(exact),
        swing_time=swing,
        A=pend.A,
        alpha=pend.alpha,
        axis_sign=s,
        solve_time=solve_time,
        success=ok,
        status=0 if ok else 3,
        message=("certified: " if ok else "the swing misses: ") + text,
        landing_error=np.asarray(err, float),
        tolerance=landing_tol,
        replay_time=replay_time,
    )


def _replay_swing(acc, theta0: float, thetaf: float, swing: float):
    """Replay the swing: ([theta(lock) - thetaf, theta_dot(lock)], wall time [s]).

    DOP853 from theta0 at rest to the first zero of the velocity (the brake's lock), for at most
    three predicted swings.
    """
    t_wall = time.perf_counter()
    if theta0 == thetaf:
        return [0.0, 0.0], 0.0
    way = 1.0 if thetaf > theta0 else -1.0

    def turn(t, y):
        return y[1]

    turn.terminal, turn.direction = True, -way
    sol = solve_ivp(
        lambda t, y: (y[1], acc(y[0], y[1])),
        (0.0, 3.0 * swing + 1.0),
        [theta0, 0.0],
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        events=turn,
    )
    if sol.status != 1:  # never turned back: a miss by the whole way
        return [float(sol.y[0, -1]) - thetaf, float(sol.y[1, -1])], time.perf_counter() - t_wall
    th, dth = sol.y_events[0][0]
    return [float(th) - thetaf, float(dth)], time.perf_counter() - t_wall
