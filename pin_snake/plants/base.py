"""The :class:`Plant` protocol: what every planner and controller needs of a model.

A plant is a model of the free links with the tilt as pseudo-input (3.6): floats in, floats
out in the inner loops (``accel``, ``shoot``), arrays in the checks (``acceleration``).  The
approximate models (the modulated pendulum (3.9), the double pendulum (3.22)) and the exact
subsystem (3.6), (3.14) each have one, so every algorithm runs on both kinds of model through
this one interface (DESIGN.md section 4).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import JointNameError, RangeError

__all__ = ["Plant", "check_friction", "joint_friction"]


def check_friction(friction) -> float:
    """``friction`` b_v [N m s] as a float, finite and >= 0, or raise RangeError.

    Args:
        friction: viscous friction coefficient at the free joints [N m s].

    Returns:
        float(friction).
    """
    if not (
        isinstance(friction, (int, float, np.number))
        and not isinstance(friction, bool)
        and math.isfinite(friction)
        and friction >= 0
    ):
        raise RangeError(f"friction = {friction!r} N m s must be >= 0 and finite")
    return float(friction)


def joint_friction(friction, joints) -> float | tuple[float, ...]:
    """``friction`` checked: one b_v [N m s] for every joint, or one per joint of ``joints``.

    Args:
        friction: a number (every joint), a sequence of one number per joint in the order of
            ``joints``, or a mapping {joint name: b_v} naming every joint.
        joints: the free joints' names.

    Returns:
        A float for a number (or a sequence or mapping whose values are all equal, which is
        the same friction), else a tuple of floats in the order of ``joints``.

    Raises:
        RangeError: a value negative or not finite, or a sequence of another length.
        JointNameError: a mapping that names a joint not in ``joints``, or leaves one out.
    """
    joints = tuple(joints)
    if isinstance(friction, Mapping):
        unknown = [j for j in friction if j not in joints]
        missing = [j for j in joints if j not in friction]
        if unknown or missing:
            what = f"names {unknown}" if unknown else f"leaves out {missing}"
            raise JointNameError(
                f"friction {what}: it must name the free joints {', '.join(joints)}"
            )
        values = [friction[j] for j in joints]
    elif isinstance(friction, (list, tuple, np.ndarray)):
        values = list(np.asarray(friction, dtype=object).ravel())
        if len(values) != len(joints):
            raise RangeError(
                f"friction = {friction!r} N m s: {len(values)} values for the "
                f"{len(joints)} free joints {', '.join(joints)}"
            )
    else:
        return check_friction(friction)
    out = tuple(check_friction(v) for v in values)
    return out[0] if len(set(out)) == 1 else out


@runtime_checkable
class Plant(Protocol):
    """A model of the free links driven by the tilt, as planners and controllers see it.

    Attributes:
        n_free: free links: 1 (one pendulum-like link) or 2 (concurrent deployment, 4.2).
        n_tilt: tilt joints of the model: 1 (a fixed axis, or the pendulum's pseudo-input) or
            2 (the hexapod table's (phi_x, phi_y)).
        n_input: tilt values the kernels take per derivative: 1 for one free link (phi along
            :attr:`direction`), 2 for two free links (phi_x, phi_y, combined by (4.17)-(4.18)
            on the double pendulum).
        direction: unit tilt-joint vector (n_tilt,) along which a one-link plant's scalar tilt
            moves the table, or None when a trajectory's tilt is the plant's input itself.
        tilt_vector: the tilt joints' values per unit phi, shape (n_tilt,) ([1] for a fixed
            axis and the pendulum); None for two free links.
        gamma: the tilt axis in link 1's plane [rad] (one free link; None for two).
        friction: viscous friction b_v at the free joints [N m s]: a float (every joint), or
            on a two-link plant a tuple of one per free joint (``joints``' order).
        joints: names of the free joints, shape (n_free,) (``("theta",)`` on the pendulum).
        description: one line naming the model, for a plan's ``model`` field.
        exact: True for the exact subsystem (Pinocchio: inertial coupling, exact gravity).
        subsystem: the exact :class:`~pin_snake.model.Subsystem`, or None.
        approximation: the approximate model of the same links (a ``ModulatedPendulum`` or a
            ``ModulatedDoublePendulum``), which the linear initial guesses use.
        stops: the free joints' end stops, one (low, high) [rad] per free joint, or None
            (approximate models: a path that leaves [0, pi] fails instead).
        tilt_limit: the tilt joints' range +- [rad] (None: no joint, the pseudo-input).
        default_steps: RK4 steps of a planner's shooting grid.
    """

    n_free: int
    n_tilt: int
    direction: np.ndarray | None
    tilt_vector: np.ndarray | None
    gamma: float | None
    friction: float | tuple[float, ...]
    joints: tuple[str, ...]
    description: str
    exact: bool
    subsystem: object | None
    approximation: object
    stops: tuple | None
    tilt_limit: float | None
    default_steps: int

    def accel(self, *state_and_tilt: float):
        """Free-link acceleration(s) [rad/s^2] from floats (the inner-loop kernel).

        Args:
            state_and_tilt: one link: (theta, theta', phi, phi', phi''); two links: (q2, q3,
                q2', q3', phi_x, phi_y, phi_x', phi_y', phi_x'', phi_y'') [rad, rad/s, rad/s^2].

        Returns:
            theta'' (float) for one link, (q2'', q3'') for two.
        """
        ...

    def shoot(self, tilt, grid, q0, dq0=None) -> tuple[np.ndarray, np.ndarray]:
        """Fixed-step RK4 of the free links over ``grid`` (the planners' shooting).

        Args:
            tilt: tilt rows at the grid points and the step midpoints (2 N - 1 rows for N grid
                points), each (phi, phi', phi'') for one link or (phi_x, phi_y, phi_x',
                phi_y', phi_x'', phi_y'') for two [rad, rad/s, rad/s^2].
            grid: times [s], shape (N,).
            q0: initial joint reading(s) [rad], a float or shape (n_free,).
            dq0: initial rate(s) [rad/s] (default rest).

        Returns:
            (q, dq), each of shape (N, n_free) [rad, rad/s].
        """
        ...

    @property
    def n_input(self) -> int:
        """Tilt values per derivative in the kernels: 1 (one link) or 2 (two links)."""
        return 1 if self.n_free == 1 else 2

    @property
    def describe(self) -> str:
        """The old name of :attr:`description`."""
        return self.description

    def acceleration(self, q, dq, phi, dphi, ddphi) -> np.ndarray:
        """Free-link accelerations [rad/s^2], shape (n_free,), in array form.

        Args:
            q: joint readings [rad], shape (n_free,).
            dq: joint rates [rad/s], shape (n_free,).
            phi: the kernel's tilt input [rad], shape (n_input,).
            dphi: its rate [rad/s], shape (n_input,).
            ddphi: its acceleration [rad/s^2], shape (n_input,).

        Returns:
            The accelerations of (3.6) / (3.9) / (3.14) / (3.22), shape (n_free,).
        """
        args = [_vector(name, x, n) for name, x, n in _shapes(self, q, dq, phi, dphi, ddphi)]
        flat = [v for a in args for v in a]
        return np.atleast_1d(np.asarray(self.accel(*flat), float))


def _shapes(plant, q, dq, phi, dphi, ddphi):
    nf, ni = plant.n_free, plant.n_input
    return (
        ("q", q, nf),
        ("dq", dq, nf),
        ("phi", phi, ni),
        ("dphi", dphi, ni),
        ("ddphi", ddphi, ni),
    )


def _vector(name: str, x, n: int) -> list[float]:
    """``x`` as n finite floats, or raise RangeError naming it and the shape."""
    try:
        a = np.atleast_1d(np.asarray(x, dtype=float))
    except (TypeError, ValueError):
        raise RangeError(f"{name} = {x!r} must be numbers") from None
    if a.shape != (n,):
        raise RangeError(f"{name} has shape {a.shape}; this plant needs shape ({n},)")
    if not np.all(np.isfinite(a)):
        raise RangeError(f"{name} = {a.tolist()} has non-finite values")
    return [float(v) for v in a]
