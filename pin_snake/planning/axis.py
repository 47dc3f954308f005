"""Arbitrary axis of tilt (4.1.4): links i..n swing as a pendulum whose stable equilibrium is
the midpoint of the move, so they arrive at the target with zero velocity.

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
from scipy.optimize import root

from ..approximate import ModulatedPendulum
from ..errors import RangeError
from ..model import Subsystem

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

    @property
    def realized(self) -> tuple[float, float]:
        return float(abs(self.phi0)), float(self.gamma)


def _half_period(a_eff: float, amplitude: float) -> float:
    """Half period [s] of theta'' = -a_eff sin(theta) from amplitude ``amplitude`` at rest."""
    k = math.sin(abs(amplitude) / 2)
    if k >= 1.0:
        return math.inf
    from scipy.special import ellipk

    return 2.0 * float(ellipk(k * k)) / math.sqrt(a_eff)


def plan_axis(
    sub: Subsystem,
    theta0: float,
    thetaf: float,
    phi0: float = math.radians(1.0),
    *,
    exact: bool = True,
) -> AxisPlan:
    """Tilt axis and tilt for a move of the subsystem's single free joint (4.1.4), (4.12).

    Args:
        sub: a hexapod subsystem (two tilt joints) with one free joint, or the approximate
            pendulum (a ``ModulatedPendulum``: gamma from its alpha and axis sign, the table
            tilts by (4.17)-(4.18), azimuth 0).
        theta0, thetaf: joint readings [rad] in [0, pi].
        phi0: tilt magnitude [rad] (> 0; the sign is chosen by the rule above).
        exact: invert the exact two-axis rotation for (phi_x, phi_y); else (4.17)-(4.18)
            (the pendulum always uses (4.17)-(4.18)).
    """
    t0 = time.perf_counter()
    approx = isinstance(sub, ModulatedPendulum)
    if not approx and not isinstance(sub, Subsystem):
        raise RangeError(
            f"plan_axis takes a hexapod Subsystem or a ModulatedPendulum, got {type(sub).__name__}"
        )
    if not approx and sub.n_tilt != 2:
        raise RangeError(
            f"an arbitrary tilt axis needs the hexapod's two tilt joints; {sub.arm.name} has "
            f"{list(sub.tilt_joints)}"
        )
    for name, x in (("theta0", theta0), ("thetaf", thetaf)):
        if not 0.0 <= float(x) <= math.pi:
            raise RangeError(f"{name} = {x!r} rad ({math.degrees(x):.4g} deg) is outside [0, pi]")
    if not (0 < phi0 < math.radians(15)):
        raise RangeError(f"phi0 = {phi0!r} rad must be in (0, 15 deg)")
    pend = sub if approx else sub.pendulum()
    s = pend.axis_sign
    mid = 0.5 * (theta0 + thetaf)
    gamma = math.atan2(math.sin(s * (mid + pend.alpha)), math.cos(s * (mid + pend.alpha)))
    phi = -abs(phi0)
    az = 0.0 if approx else sub.locked.get(sub.arm.azimuth, 0.0)
    g_table = gamma + az + math.pi  # phi < 0 about gamma = |phi| about gamma + pi
    small = np.array([abs(phi) * math.cos(g_table), abs(phi) * math.sin(g_table)])
    phi_xy = small
    exact = bool(exact) and not approx
    if exact:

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
        phi_xy = sol.x
    amp = 0.5 * abs(thetaf - theta0)
    swing = _half_period(pend.A * math.sin(abs(phi)), amp)
    return AxisPlan(
        joint="theta" if approx else sub.free_joints[0],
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
        solve_time=time.perf_counter() - t0,
    )
