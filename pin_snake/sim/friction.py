"""Friction of each passive joint, resolved on an arm.

:class:`~pin_snake.sim.Effects`' numbers and mappings resolved on an arm, and the default
viscous friction, matched to link 2's damping ratio.

The damping ratio of a passive link at rest in the tilted gravity field: with the links
beyond it locked, the link is a pendulum of inertia H [kg m^2] about its joint whose gravity
torque is tau_g sin(phi) sin(theta + alpha) (3.4), tau_g = H A [N m] (3.9).  Its stiffness
at the stable equilibrium is tau_g sin(phi) [N m/rad], so a viscous b [N m s] damps it with

    zeta = b / (2 sqrt(H tau_g sin(phi))) = D / sqrt(sin(phi)),  D = b / (2 sqrt(H tau_g)),

D a dimensionless damping number of the joint, independent of the tilt.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import JointNameError, RangeError
from ..model import Arm
from .config import Effects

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
    out = {}
    for j in arm.passive_joints:
        h, tau_g = pendulum_constants(arm, j)
        out[j] = 2.0 * DAMPING_NUMBER * math.sqrt(h * tau_g)
    return out


def _per_joint(arm: Arm, name: str, value, default) -> np.ndarray:
    """``value`` (a number, a mapping joint -> number, or None) over the passive joints.

    Joints a mapping does not name, and every joint for None, take ``default(joint)``.
    """
    passive = arm.passive_joints
    if value is None:
        return np.array([default(j) for j in passive], float)
    if isinstance(value, Mapping):
        unknown = [j for j in value if j not in passive]
        if unknown:
            raise JointNameError(
                f"Effects.{name} names {unknown}, not passive joints of {arm.name} "
                f"({', '.join(passive)})"
            )
        return np.array([float(value[j]) if j in value else default(j) for j in passive])
    return np.full(len(passive), float(value))


def resolve_friction(effects, arm: Arm) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Viscous [N m s], Coulomb [N m] and stiction [N m] of each passive joint of ``arm``.

    Args:
        effects: the :class:`~pin_snake.sim.Effects` of the run.
        arm: the loaded arm.

    Returns:
        Three arrays over ``arm.passive_joints``, each shape (n_passive,).

    Raises:
        JointNameError: a mapping names a joint that is not a passive joint of the arm.
        RangeError: a joint's stiction is below its Coulomb friction.
    """
    matched = {}

    def viscous_default(j):
        if not matched:
            matched.update(damping_matched_viscous(arm))
        return matched[j]

    visc = _per_joint(arm, "viscous", effects.viscous, viscous_default)
    coul = _per_joint(arm, "coulomb", effects.coulomb, lambda j: Effects.coulomb)
    stic = _per_joint(arm, "stiction", effects.stiction, lambda j: Effects.stiction)
    for j, c, s in zip(arm.passive_joints, coul, stic, strict=True):
        if s < c:
            raise RangeError(
                f"Effects.stiction at {j} = {s:g} N m must be >= its coulomb = {c:g} N m"
            )
    return visc, coul, stic
