"""One door from any model to its plant: :func:`plant_of`."""

from __future__ import annotations

import math

from ..approximate import ModulatedDoublePendulum, ModulatedPendulum
from ..errors import RangeError
from ..model import Subsystem
from .base import Plant, check_friction
from .double import DoublePendulumPlant, ExactTwoLinkPlant
from .single import ExactPlant, PendulumPlant

__all__ = ["plant_of"]


def _exact(sub: Subsystem, friction: float, gamma):
    nf = len(sub.free_joints)
    if nf == 1:
        return ExactPlant(sub, friction, gamma)
    if nf == 2 and sub.n_tilt == 2:
        _no_gamma(gamma, "the two-link plant")
        return ExactTwoLinkPlant(sub, friction)
    raise RangeError(
        "a plant needs exactly one free joint (on any tilt), or two free joints on the "
        f"hexapod's two tilt joints; {sub.arm.name}'s subsystem frees {list(sub.free_joints)} "
        f"with tilts {list(sub.tilt_joints)}"
    )


def _double(dp: ModulatedDoublePendulum, friction: float, gamma):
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
        friction: viscous b_v at the free joints [N m s], >= 0.
        gamma: tilt axis [rad] of a one-link plant (default the model's own); None for two.
        n_free: the free links the caller needs (1 or 2; None: any).
        user: the caller's name, for the message when ``n_free`` does not match.

    Returns:
        The plant.

    Raises:
        RangeError: a model of another type, a negative or non-finite friction, a gamma for
            two links, a plant given with a friction or axis other than its own, or a plant
            with other than ``n_free`` free links.
    """
    friction = check_friction(friction)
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


def _make(model, friction: float, gamma) -> Plant:
    for kind, make in _MAKERS:
        if isinstance(model, kind):
            return make(model, friction, gamma)
    raise RangeError(
        "a plant is made of a ModulatedPendulum, a ModulatedDoublePendulum or a Subsystem, "
        f"got {type(model).__name__}"
    )


def _check_own(plant, friction: float, gamma) -> None:
    """A plant carries its friction and axis: another one given with it is an error."""
    if friction and friction != plant.friction:
        raise RangeError(
            f"friction = {friction!r} N m s, but the plant has its own {plant.friction!r}"
        )
    if gamma is not None and not (
        plant.gamma is not None and math.isfinite(gamma) and float(gamma) == plant.gamma
    ):
        raise RangeError(f"gamma = {gamma!r} rad, but the plant's axis is {plant.gamma!r}")
