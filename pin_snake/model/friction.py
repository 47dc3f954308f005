"""The default viscous friction of each passive joint, matched to link 2's damping ratio.

The actual system's defaults (:class:`~pin_snake.sim.Effects` ``viscous=None``), here below
the planners and the simulator so that both use the same numbers: a plan made with
``friction="actual"`` (:func:`pin_snake.plants.plant_of`) knows the simulated arm's friction.

The damping ratio of a passive link at rest in the tilted gravity field: with the links
beyond it locked, the link is a pendulum of inertia H [kg m^2] about its joint whose gravity
torque is tau_g sin(phi) sin(theta + alpha) (3.4), tau_g = H A [N m] (3.9).  Its stiffness
at the stable equilibrium is tau_g sin(phi) [N m/rad], so a viscous b [N m s] damps it with

    zeta = b / (2 sqrt(H tau_g sin(phi))) = D / sqrt(sin(phi)),  D = b / (2 sqrt(H tau_g)),

D a dimensionless damping number of the joint, independent of the tilt.
"""

from __future__ import annotations

import math

from ..errors import RangeError
from .arm import Arm
from .subsystem import Subsystem

__all__ = [
    "DAMPING_NUMBER",
    "REFERENCE_LOCK",
    "damping_matched_viscous",
    "default_viscous",
    "pendulum_constants",
]

#: D of fixed3's link 2 with the thesis's b_v = 0.2 N m s (6.1.1), joint 3 locked at 30 deg
#: (the configuration of its identification, 6.1.2): H = 0.12966 kg m^2, tau_g = 4.2530 N m.
#: zeta = D / sqrt(sin(phi)): 1.019 at a 1 deg tilt, 0.72 at 2 deg.
DAMPING_NUMBER = 0.1346623529
#: the lock angle of the joints beyond a joint when its H and tau_g are taken [rad].  The
#: damping ratio depends on it: with the defaults, outer links folded (0 deg) / at 90 / 180 deg
#: give hexapod4's link 2 zeta = 1.25 / 0.47 / 0.30 and fixed3's link 2 1.01 / 0.89 / 0.72
#: (independent review); 30 deg is fixed3's identification set-up (6.1.2).
REFERENCE_LOCK = math.radians(30.0)


def pendulum_constants(arm: Arm, joint: str) -> tuple[float, float]:
    """The pendulum constants H and tau_g = H A (3.9) of one passive joint.

    ``joint`` free, the joints beyond it locked at :data:`REFERENCE_LOCK` (those before it and
    the azimuth change neither).

    Args:
        arm: the loaded arm (its nominal model).
        joint: a passive joint of ``arm``.

    Returns:
        ``(H, tau_g)``: the link's inertia about its joint [kg m^2] and its gravity torque
        scale [N m].
    """
    k = arm.passive_joints.index(joint)
    locked = {n: REFERENCE_LOCK for n in arm.passive_joints[k + 1 :]}
    pend = arm.subsystem(free=[joint], locked=locked).pendulum()
    return float(pend.inertia), float(pend.A * pend.inertia)


def _matched(arm: Arm, joint: str) -> float:
    h, tau_g = pendulum_constants(arm, joint)
    return 2.0 * DAMPING_NUMBER * math.sqrt(h * tau_g)


def damping_matched_viscous(arm: Arm) -> dict[str, float]:
    """The default viscous friction of every passive joint [N m s].

    The b that gives the joint the damping number :data:`DAMPING_NUMBER` of fixed3's link 2
    with b_v = 0.2 N m s, so every link is as damped as the thesis's link 2,
    b = 2 D sqrt(H tau_g).

    One b_v for every joint made fixed3's light link 3 ten times overdamped (zeta = 10 at a
    1 deg tilt) and hexapod4's heavy link 2 underdamped (0.31).  Defaults: fixed3 0.200 and
    0.0203; hexapod4 0.657, 0.266, 0.147 N m s (joints 2, 3, 4).

    Args:
        arm: the loaded arm.

    Returns:
        {joint name: b [N m s]} over ``arm.passive_joints``.
    """
    return {j: _matched(arm, j) for j in arm.passive_joints}


def default_viscous(model) -> dict[str, float]:
    """The simulator's default viscous friction of a model's free joints [N m s].

    What :class:`~pin_snake.sim.Effects` ``viscous=None`` gives the actual system, for a
    planning model: pass it as the ``friction`` of a plan (``plan_concurrent(sub, ...,
    friction=default_viscous(sub))``, or ``friction="actual"`` on a subsystem).

    Args:
        model: a ``Subsystem`` (its free passive joints) or an ``Arm`` (every passive joint).

    Returns:
        {joint name: b [N m s]}, in the order of the subsystem's free joints (the arm's
        passive joints).

    Raises:
        RangeError: ``model`` is neither a Subsystem nor an Arm.
    """
    if isinstance(model, Arm):
        return damping_matched_viscous(model)
    if isinstance(model, Subsystem):
        passive = model.arm.passive_joints
        return {j: _matched(model.arm, j) for j in model.free_joints if j in passive}
    raise RangeError(
        "default_viscous needs a Subsystem or an Arm (the simulated arm's joints), got "
        f"{type(model).__name__}"
    )
