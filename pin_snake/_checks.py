"""Argument checks with one message shape (layer 0; DESIGN.md section 6).

Every refusal reads ``"{name} = {value!r} {unit} must be {condition}"``: it names the
argument, the value given and the limit it broke, e.g. ``"k1 = -1 must be > 0"``,
``"thetaf = 3.5 rad must be in [0, pi]"``, ``"Effects.seed = 1.5 must be an integer >= 0"``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .errors import PinSnakeError, RangeError

__all__ = ["number", "angle", "choice", "limit_text", "renamed", "MISSING"]

_NAMED = {math.pi: "pi", 0.5 * math.pi: "pi/2", 2.0 * math.pi: "2 pi", -math.pi: "-pi"}


def _fmt(x: float) -> str:
    """A bound as the reader knows it: pi, pi/2 and 2 pi by name, else ``:g``."""
    return _NAMED.get(x, f"{x:g}")


def limit_text(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> str:
    """The condition a value must meet, as :func:`number` words it.

    ``"> 0"``, ``"<= pi"``, ``"in [0, pi]"``, ``"in (0, 240]"`` (and ``""`` with no bound).
    """
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {_fmt(lo)}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {_fmt(hi)}"
    return ""


def _is_real(value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, (int, float, np.integer, np.floating)):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"


def number(
    name: str,
    value,
    unit: str = "",
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    integer: bool = False,
    finite: bool = True,
    error: type[PinSnakeError] = RangeError,
) -> float:
    """``value`` as a float if it is a real number within the bounds, else ``error``.

    Args:
        name: the argument's name as the caller knows it (``"k1"``, ``"Effects.seed"``,
            ``"--fps"``).
        value: the value given: an int, a float, a NumPy real scalar or 0-d array.  A bool
            is not a number here, nor is a string.  NaN is always refused.
        unit: the value's unit, printed after it (``"s"``, ``"rad"``, ``"Hz"``).
        lo: the lower bound (None: unbounded below).
        hi: the upper bound (None: unbounded above).
        lo_open: exclude ``lo`` itself (``> lo``).
        hi_open: exclude ``hi`` itself (``< hi``).
        integer: the value must be a whole number (returned as an int).
        finite: refuse +-inf (the default); False lets an infinite value through if the
            bounds admit it.
        error: the PinSnakeError subclass raised (RangeError; GeometryError for a spec).

    Returns:
        float(value), or int(value) with ``integer``.
    """
    cond = limit_text(lo, hi, lo_open=lo_open, hi_open=hi_open)
    kind = "an integer" if integer else "a number"
    u = f" {unit}" if unit else ""
    if not _is_real(value):
        raise error(
            f"{name} = {value!r} must be {kind}{' ' + cond if cond else ''}"
            + (f" [{unit}]" if unit else "")
        )
    v = float(value)
    bad = (
        math.isnan(v)
        or (finite and math.isinf(v))
        or (integer and not (math.isfinite(v) and v.is_integer()))
        or (lo is not None and (v <= lo if lo_open else v < lo))
        or (hi is not None and (v >= hi if hi_open else v > hi))
    )
    if bad:
        what = (f"{kind} " if integer else "") + cond
        if math.isinf(v) and not integer and (lo is None or hi is None):
            what = f"{what} and finite" if cond else "finite"
        raise error(f"{name} = {value!r}{u} must be {what.strip() or 'finite'}")
    return int(v) if integer else v


def choice(name: str, value, options, *, error: type[PinSnakeError] = RangeError):
    """``value`` if it is one of ``options``, else ``error`` naming the value and the options."""
    opts = tuple(options)
    try:
        ok = value in opts
    except TypeError:  # an unhashable value against a set or dict
        ok = False
    if not ok:
        listed = ", ".join(repr(o) for o in opts)
        raise error(f"{name} = {value!r} must be one of {listed}")
    return value


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


#: the default of a renamed keyword's old name (None can be a meaningful value)
MISSING = _Missing()


def renamed(owner: str, new: str, new_value, old: str, old_value, *, stacklevel: int = 3):
    """The value of an argument renamed from ``old`` to ``new``.

    ``new_value``, or ``old_value`` with a DeprecationWarning if only the old name was given
    (``owner`` names the function in the warning).  Both given is a TypeError, as is neither
    when ``new_value`` is ``MISSING`` (a required argument).
    """
    if old_value is MISSING:
        if new_value is MISSING:
            raise TypeError(f"{owner}() missing required argument: {new!r}")
        return new_value
    if new_value is not MISSING:
        raise TypeError(f"{owner}() got {new!r} and its old name {old!r}: give {new!r} only")
    warnings.warn(
        f"{owner}: {old}= is deprecated, use {new}= (docs/conventions.md)",
        DeprecationWarning,
        stacklevel=stacklevel,
    )
    return old_value


def angle(
    name: str,
    value,
    *,
    lo: float = 0.0,
    hi: float = math.pi,
    error: type[PinSnakeError] = RangeError,
) -> float:
    """A joint reading [rad] in [lo, hi] ([0, pi] by default: folded to extended) as a float.

    The refusal adds the value in degrees: ``"thetaf = 4.0 rad (229.2 deg) must be in
    [0, pi]"``.
    """
    try:
        return number(name, value, "rad", lo=lo, hi=hi, error=error)
    except PinSnakeError:
        if not _is_real(value) or math.isnan(float(value)):
            raise
        deg = math.degrees(float(value))
        raise error(
            f"{name} = {value!r} rad ({deg:.4g} deg) must be {limit_text(lo, hi)}"
        ) from None
