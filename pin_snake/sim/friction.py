"""Friction of each passive joint, resolved on an arm.

:class:`~pin_snake.sim.Effects`' numbers and mappings resolved on an arm.  The default
viscous friction, matched to link 2's damping ratio, is computed in
:mod:`pin_snake.model.friction` (below the planners, which plan with it through
``friction="actual"``) and re-exported here.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import JointNameError, RangeError
from ..model import Arm
from ..model import friction as _model_friction
from ..model.friction import (  # noqa: F401  (re-exported: model.friction.__all__)
    DAMPING_NUMBER,
    REFERENCE_LOCK,
    damping_matched_viscous,
    default_viscous,
    pendulum_constants,
)
from .config import Effects

__all__ = [*_model_friction.__all__, "resolve_friction"]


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
