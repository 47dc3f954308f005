"""Tilt trajectories: the quintic sigmoid (4.8) and a ramp-hold-return profile.

Pure numpy, below the planners and the simulator.  A trajectory has ``phi(t)``, ``dphi(t)``,
``ddphi(t)`` (arrays of shape (n_tilt,) for the hexapod, floats for the fixed axis) and a
``duration`` [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import RangeError

__all__ = ["smoothstep", "RampHoldTilt"]


def _smooth(s: float) -> tuple[float, float, float]:
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    return (
        s * s * s * (10 + s * (-15 + 6 * s)),
        30 * s * s * (1 - s) ** 2,
        60 * s * (1 - s) * (1 - 2 * s),
    )


def smoothstep(s):
    """The quintic sigmoid 10 s^3 - 15 s^4 + 6 s^5 of (4.8), its first and second derivative
    with respect to s, for s clipped to [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    p = s * s * s * (10 + s * (-15 + 6 * s))
    dp = 30 * s * s * (1 - s) ** 2
    ddp = 60 * s * (1 - s) * (1 - 2 * s)
    return p, dp, ddp


@dataclass(frozen=True)
class RampHoldTilt:
    """Tilt to ``phi0`` along ``gamma`` with a quintic ramp, hold, and return (4.1.4).

    phi_x = phi(t) cos(gamma), phi_y = phi(t) sin(gamma) for the hexapod; the fixed axis uses
    phi(t) (``gamma`` must then be 0 or pi).

    Attributes:
        phi0: tilt [rad]; ramp: ramp duration [s]; hold: time at phi0 [s]; gamma: axis [rad];
        n_tilt: 1 (fixed axis) or 2 (hexapod).
    """

    phi0: float
    ramp: float
    hold: float
    gamma: float = 0.0
    n_tilt: int = 1

    def __post_init__(self) -> None:
        if not (self.ramp > 0 and math.isfinite(self.ramp)):
            raise RangeError(f"ramp = {self.ramp!r} s must be > 0")
        if not (self.hold >= 0 and math.isfinite(self.hold)):
            raise RangeError(f"hold = {self.hold!r} s must be >= 0")
        if self.n_tilt not in (1, 2):
            raise RangeError(f"n_tilt = {self.n_tilt!r} must be 1 or 2")
        if self.n_tilt == 1 and abs(math.sin(self.gamma)) > 1e-12:
            raise RangeError(f"a fixed tilt axis needs gamma = 0 or pi, got {self.gamma!r} rad")

    @property
    def duration(self) -> float:
        return 2 * self.ramp + self.hold

    def _scalar(self, t):
        t = float(t)
        r, h = self.ramp, self.hold
        if t <= r:
            p, dp, ddp = _smooth(t / r)
            return self.phi0 * p, self.phi0 * dp / r, self.phi0 * ddp / r**2
        if t <= r + h:
            return self.phi0, 0.0, 0.0
        p, dp, ddp = _smooth((self.duration - t) / r)
        return self.phi0 * p, -self.phi0 * dp / r, self.phi0 * ddp / r**2

    def evaluate(self, t):
        """(phi, dphi, ddphi) at t in one call, each of shape (n_tilt,)."""
        p, dp, ddp = self._scalar(t)
        if self.n_tilt == 1:
            c = math.copysign(1.0, math.cos(self.gamma))
            return np.array([p * c]), np.array([dp * c]), np.array([ddp * c])
        u = np.array([math.cos(self.gamma), math.sin(self.gamma)])
        return p * u, dp * u, ddp * u

    def _dir(self, x):
        if self.n_tilt == 1:
            return x * math.copysign(1.0, math.cos(self.gamma))
        return np.array([x * math.cos(self.gamma), x * math.sin(self.gamma)])

    def phi(self, t):
        return self._dir(self._scalar(t)[0])

    def dphi(self, t):
        return self._dir(self._scalar(t)[1])

    def ddphi(self, t):
        return self._dir(self._scalar(t)[2])
