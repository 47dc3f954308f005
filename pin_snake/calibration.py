"""Calibration of generated arms against numbers the thesis states.

fixed3 is sized so that, with ``joint3`` locked at 30 deg (the experiment of 6.1.2), link 2's
modulated pendulum computed from the URDF has A = 32.8 s^-2 and alpha = 86.78 deg: the
thesis's alpha = -3.22 deg, in the frame of its figures (the folded arm along the tilt axis;
DESIGN.md section 2), a quarter turn from its printed (3.10).  Two design
values are solved for (``scipy.optimize.root``): the lengths of link 2 and link 3 (A is set
mostly by how far the moving mass reaches, alpha by how far link 3, swung out to 30 deg through
the open side, pulls the centre of mass against the web side); everything else keeps its
nominal value.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import root

from .errors import PinSnakeError
from .model import load
from .models import ArmSpec, build_urdf

__all__ = ["FIXED3_TARGET", "CalibrationResult", "pendulum_of", "calibrate_fixed3"]

#: (A [s^-2], alpha [rad], joint3 lock [rad]) of 6.1.2, alpha in the frame of the figures.
FIXED3_TARGET = (32.8, math.radians(90.0 - 3.22), math.radians(30.0))


def pendulum_of(spec: ArmSpec, free: str = "joint2", locked: dict | None = None):
    """The modulated pendulum of ``free`` computed from the URDF that ``spec`` generates.

    Args:
        spec: the arm description; its URDF is written to a temporary folder and loaded.
        free: the one joint whose brake is released.
        locked: {joint name: lock angle [rad]}; joints not named are locked at 0.

    Returns:
        The :class:`~pin_snake.approximate.ModulatedPendulum` (3.9)-(3.11): A [s^-2],
        alpha [rad], inertia [kg m^2].

    Raises:
        ModelError: the generated URDF does not load.
        GeometryError: the spec's parts do not fit.
        RangeError: a lock angle outside its joint's range.
    """
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{spec.name}.urdf"
        path.write_text(build_urdf(spec))
        arm = load(path)
    return arm.subsystem(free=[free], locked=locked or {}).pendulum()


@dataclass(frozen=True)
class CalibrationResult:
    """The calibrated spec with the solver's report.

    Attributes:
        spec: the spec with the solved lengths of links 2 and 3.
        A: link 2's pendulum A of the calibrated spec [s^-2].
        alpha: link 2's pendulum alpha of the calibrated spec [rad].
        success: the solver converged and A, alpha match the target (relative 1e-6 on A,
            1e-7 rad on alpha).
        message: the solver's message.
        iterations: number of residual evaluations of the solver.
    """

    spec: ArmSpec
    A: float
    alpha: float
    success: bool
    message: str
    iterations: int


def calibrate_fixed3(nominal: ArmSpec, target=FIXED3_TARGET) -> CalibrationResult:
    """Solve the lengths of links 2 and 3 so link 2's (A, alpha) hit ``target``.

    Args:
        nominal: the spec to start from; only the lengths of channels 2 and 3 change.
        target: (A [s^-2], alpha [rad], joint3 lock [rad]), default :data:`FIXED3_TARGET`.

    Returns:
        The :class:`CalibrationResult`; check its ``success``.
    """
    a_t, alpha_t, lock3 = target
    locked = {"joint3": lock3}

    def spec_of(x):
        length2, length3 = x
        return nominal.with_channel(2, length=float(length2)).with_channel(3, length=float(length3))

    def residual(x):
        try:
            p = pendulum_of(spec_of(x), "joint2", locked)
        except PinSnakeError:
            return np.array([1e3, 1e3])
        return np.array([p.A / a_t - 1.0, math.remainder(p.alpha - alpha_t, 2 * math.pi) * 10.0])

    x0 = np.array([nominal.channels[1].length, nominal.channels[2].length])
    sol = root(residual, x0, method="hybr", options={"xtol": 1e-12})
    spec = spec_of(sol.x)
    p = pendulum_of(spec, "joint2", locked)
    err = math.remainder(p.alpha - alpha_t, 2 * math.pi)
    ok = bool(sol.success) and abs(p.A / a_t - 1) < 1e-6 and abs(err) < 1e-7
    return CalibrationResult(spec, p.A, p.alpha, ok, str(sol.message), int(sol.nfev))
