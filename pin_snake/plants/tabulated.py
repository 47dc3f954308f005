"""The compiled form of a one-link plant: what :mod:`pin_snake._kernels` integrates.

The exact single link (3.6) with a fixed set of locked joints and a table that tilts about one
axis is written as

    theta'' = -(H_ft phi'' + C_pp phi'^2 + C_pt phi' theta' + C_tt theta'^2
                + G_0 + G_c cos(phi) + G_s sin(phi) + b theta') / H_ff

with eight modulating coefficients of theta alone.  Each is a trigonometric polynomial in
theta (the free link and everything it carries rotates rigidly about its axis: the mass matrix
is of degree 2 in cos, sin theta, gravity of degree 1), so its trigonometric interpolant on
``SAMPLES`` equispaced readings over a full turn (from Pinocchio's RNEA and CRBA) is exact up
to rounding; :func:`interpolation_error` measures it against Pinocchio off the samples, and a
table whose error exceeds ``MAX_ERROR`` of the terms is refused (the planner then shoots with
Pinocchio).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

__all__ = ["MAX_ERROR", "SAMPLES", "coefficients", "interpolation_error", "kernel_of"]

#: equispaced readings over a full turn from which the coefficients are interpolated
SAMPLES = 16
#: largest interpolation error accepted, relative to the largest term of (3.6)
MAX_ERROR = 1e-9
NAMES = ("H_ff", "H_ft", "C_pp", "C_pt", "C_tt", "G_0", "G_c", "G_s")


def coefficients(model, data, theta) -> np.ndarray:
    """The eight coefficients of (3.6) at the readings ``theta`` [rad] from Pinocchio.

    Args:
        model: a reduced model q = [phi, theta] (one tilt joint, then the free joint).
        data: its work buffer.
        theta: readings [rad], shape (m,).

    Returns:
        Shape (8, m), rows in the order of :data:`NAMES` (SI units: kg m^2, N m).
    """
    th = np.atleast_1d(np.asarray(theta, float))
    out = np.empty((8, th.size))
    z = np.zeros(2)
    for n, x in enumerate(th):

        def r(phi, dphi, dth, x=x):
            return pin.rnea(model, data, np.array([phi, x]), np.array([dphi, dth]), z)[1]

        m = pin.crba(model, data, np.array([0.0, x]))
        g_up, g_dn, g_s = r(0.0, 0.0, 0.0), r(math.pi, 0.0, 0.0), r(0.5 * math.pi, 0.0, 0.0)
        g0 = 0.5 * (g_up + g_dn)
        cpp, ctt = r(0.0, 1.0, 0.0) - g_up, r(0.0, 0.0, 1.0) - g_up
        cpt = r(0.0, 1.0, 1.0) - g_up - cpp - ctt
        out[:, n] = (m[1, 1], m[0, 1], cpp, cpt, ctt, g0, 0.5 * (g_up - g_dn), g_s - g0)
    return out


def _fit(samples: np.ndarray) -> np.ndarray:
    """Trigonometric interpolation of equispaced samples over [0, 2 pi): (k, 2 K + 1)."""
    n = samples.shape[1]
    spec = np.fft.rfft(samples, axis=1) / n
    k = n // 2 - 1  # drop the Nyquist term: the interpolant stays real and its derivative exact
    out = np.empty((samples.shape[0], 2 * k + 1))
    out[:, 0] = spec[:, 0].real
    out[:, 1::2] = 2.0 * spec[:, 1 : k + 1].real
    out[:, 2::2] = -2.0 * spec[:, 1 : k + 1].imag
    return out


def evaluate(coef: np.ndarray, theta) -> np.ndarray:
    """The interpolated coefficients at ``theta`` [rad] (numpy), shape (8, m)."""
    th = np.atleast_1d(np.asarray(theta, float))
    k = (coef.shape[1] - 1) // 2
    ks = np.arange(1, k + 1)[:, None] * th[None, :]
    return coef[:, :1] + coef[:, 1::2] @ np.cos(ks) + coef[:, 2::2] @ np.sin(ks)


def interpolation_error(model, data, coef, theta) -> float:
    """Largest error of the interpolated coefficients at ``theta`` against Pinocchio.

    Relative to the largest term: the inertial and velocity coefficients (H_ff .. C_tt, all
    kg m^2) over the largest of them, the gravity coefficients (G_0, G_c, G_s, N m) over the
    largest of those; the worst over coefficients and readings.
    """
    ref = coefficients(model, data, theta)
    err = np.abs(evaluate(coef, theta) - ref)
    scale = np.empty(8)
    scale[:5], scale[5:] = np.max(np.abs(ref[:5])), np.max(np.abs(ref[5:]))
    return float(np.max(err / scale[:, None]))


def _exact_table(plant):
    """(coef, error) of an exact plant with one tilt joint, or None (hexapod)."""
    if plant.nt != 1:
        return None
    model = plant.model
    data = model.createData()
    th = 2.0 * math.pi * np.arange(SAMPLES) / SAMPLES
    coef = _fit(coefficients(model, data, th))
    # keep the harmonics up to the last one above rounding (2 on a rigid link: see above)
    size = np.max(np.abs(coef), axis=0)
    keep = np.flatnonzero(size > 1e-12 * size.max())
    k = max(1, (int(keep.max()) + 1) // 2)
    coef = np.ascontiguousarray(coef[:, : 2 * k + 1])
    probe = np.linspace(0.0, 2.0 * math.pi, 37)[:-1] + 0.5 * math.pi / SAMPLES
    return coef, interpolation_error(model, data, coef, probe)


def kernel_of(plant):
    """The compiled model of a one-link plant: (kind, coef, b, lo, hi), or None.

    None when the kernels do not cover the plant: a hexapod (two tilt joints), a table whose
    interpolation error is above :data:`MAX_ERROR`, or a plant of another kind.  Cached on the
    plant.
    """
    cached = plant.__dict__.get("_kernel")
    if cached is not None or "_kernel" in plant.__dict__:
        return cached
    out = None
    if getattr(plant, "n_free", 0) == 1 and not plant.exact and hasattr(plant, "c"):
        out = (0, np.array([[plant.A, plant.offset]]), plant.c, -math.inf, math.inf)
    elif getattr(plant, "n_free", 0) == 1 and plant.exact and hasattr(plant, "nt"):
        sub = plant.sub  # the table depends on the subsystem alone: kept on it
        table = sub.__dict__.get("_kernel_table")
        if table is None:
            table = _exact_table(plant)
            object.__setattr__(sub, "_kernel_table", table)
        if table is not None and table[1] <= MAX_ERROR:
            lo, hi = plant.stops[0]
            out = (1, table[0], float(plant.b), float(lo), float(hi))
            plant.kernel_error = table[1]
    plant._kernel = out
    return out
