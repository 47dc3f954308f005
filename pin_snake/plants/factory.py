"""One door from any model to its plant: :func:`plant_of`."""

from __future__ import annotations

import math

from ..approximate import ModulatedDoublePendulum, ModulatedPendulum
from ..errors import RangeError
from ..model import Subsystem
from ..model.friction import default_viscous
from .base import Plant, joint_friction
from .double import DoublePendulumPlant, ExactTwoLinkPlant
from .single import ExactPlant, PendulumPlant

__all__ = ["plant_of"]


#: ``friction="actual"``: the simulator's default viscous friction of each free joint
ACTUAL = "actual"


def _exact(sub: Subsystem, friction, gamma):
    nf = len(sub.free_joints)
    if nf == 1:
        return ExactPlant(sub, joint_friction(friction, sub.free_joints), gamma)
    if nf == 2 and sub.n_tilt == 2:
        _no_gamma(gamma, "the two-link plant")
        return ExactTwoLinkPlant(sub, friction)
    raise RangeError(
        "a plant needs exactly one free joint (on any tilt), or two free joints on the "
        f"hexapod's two tilt joints; {sub.arm.name}'s subsystem frees {list(sub.free_joints)} "
        f"with tilts {list(sub.tilt_joints)}"
    )


def _double(dp: ModulatedDoublePendulum, friction, gamma):
    _no_gamma(gamma, "the double pendulum")
    return DoublePendulumPlant(dp, friction)


def _no_gamma(gamma, what: str) -> None:
    if gamma is not None:
        raise RangeError(
            f"gamma = {gamma!r}: {what} takes both table tilts (phi_x, phi_y), not one axis"
        )


#: the model types and how each becomes a plant (the one place that knows them)
_MAKERS = (
    (ModulatedPendulum, PendulumPlant),
    (ModulatedDoublePendulum, _double),
    (Subsystem, _exact),
)


def plant_of(
    model, friction: float = 0.0, gamma: float | None = None, *, n_free=None, user: str = ""
) -> Plant:
    """The plant of any model: the planners' and controllers' one entry point.

    Args:
        model: a ``ModulatedPendulum`` (-> :class:`PendulumPlant`), a
            ``ModulatedDoublePendulum`` (-> :class:`DoublePendulumPlant`), a ``Subsystem``
            with one free joint (-> :class:`ExactPlant`) or with two on the hexapod (->
            :class:`ExactTwoLinkPlant`), or a plant (returned as it is).
        friction: viscous friction at the free joints [N m s], >= 0: one b_v for every free
            joint; on two links a pair (b2, b3) or {joint name: b}
            (:func:`~pin_snake.plants.joint_friction`); or ``"actual"``, the simulator's
            defaults of the subsystem's free joints
            (:func:`~pin_snake.model.friction.default_viscous`: hexapod4 0.657, 0.266 N m s
            at joints 2, 3), on a ``Subsystem`` or its plant.
        gamma: tilt axis [rad] of a one-link plant (default the model's own); None for two.
        n_free: the free links the caller needs (1 or 2; None: any).
        user: the caller's name, for the message when ``n_free`` does not match.

    Returns:
        The plant.

    Raises:
        RangeError: a model of another type, a negative or non-finite friction, ``"actual"``
            on an approximate model (it has no arm), a gamma for two links, a plant given
            with a friction or axis other than its own, or a plant with other than ``n_free``
            free links.
        JointNameError: a friction mapping naming a joint that is not free.
    """
    friction = _actual(model, friction)
    if isinstance(model, Plant):
        _check_own(model, friction, gamma)
        plant = model
    else:
        plant = _make(model, friction, gamma)
    if n_free is not None and plant.n_free != n_free:
        need = "exactly one free joint" if n_free == 1 else "two free joints"
        raise RangeError(
            f"{user or 'this'} needs a model with {need}; {plant.description} frees "
            f"{list(plant.joints)}"
        )
    return plant


def _actual(model, friction):
    """``friction``, or for ``"actual"`` the simulator's defaults of the model's free joints."""
    if not (isinstance(friction, str) and friction == ACTUAL):
        return friction
    sub = model.subsystem if isinstance(model, Plant) else model
    if not isinstance(sub, Subsystem):
        raise RangeError(
            f"friction = {ACTUAL!r} needs the arm, which a {type(model).__name__} has not: "
            "plan on the Subsystem, or give friction=default_viscous(sub) "
            "(pin_snake.model.friction)"
        )
    return default_viscous(sub)


def _make(model, friction, gamma) -> Plant:
    for kind, make in _MAKERS:
        if isinstance(model, kind):
            return make(model, friction, gamma)
    raise RangeError(
        "a plant is made of a ModulatedPendulum, a ModulatedDoublePendulum or a Subsystem, "
        f"got {type(model).__name__}"
    )


def _check_own(plant, friction, gamma) -> None:
    """A plant carries its friction and axis: another one given with it is an error."""
    friction = joint_friction(friction, plant.joints)
    if friction and friction != plant.friction:
        raise RangeError(
            f"friction = {friction!r} N m s, but the plant has its own {plant.friction!r}"
        )
    if gamma is not None and not (
        plant.gamma is not None and math.isfinite(gamma) and float(gamma) == plant.gamma
    ):
        raise RangeError(f"gamma = {gamma!r} rad, but the plant's axis is {plant.gamma!r}")
