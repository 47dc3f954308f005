"""One home for turning results into JSON (layer 0: imports nothing from pin_snake).

Two conversions exist because two outputs were pinned before they met, and both are kept to
the digit:

- :func:`to_plain` is the CLI's and the saved result's: NumPy arrays and scalars become Python
  lists and numbers, dict keys strings, and non-finite floats ``None`` (JSON has no inf).
- :func:`float_default` is ``reproduce``'s: ``json.dumps(..., default=float)``, which keeps
  NaN (the report's "never") and turns anything else it cannot write into a float.

``pin_snake.sim.result`` saves its results through :func:`to_plain` too.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["to_plain", "float_default", "dumps_line"]


def to_plain(x: Any) -> Any:
    """``x`` with every NumPy value made a Python one, recursively (JSON-safe).

    Args:
        x: dicts, lists, tuples, NumPy arrays and scalars, Python numbers, strings, None.

    Returns:
        The same structure with lists for tuples and arrays, ``str`` keys, Python numbers for
        NumPy scalars and ``None`` for inf and NaN.
    """
    if isinstance(x, dict):
        return {str(k): to_plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_plain(x.tolist())
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def dumps_line(obj: Any) -> str:
    """One line of JSON for ``obj`` (through :func:`to_plain`), newline-terminated.

    Args:
        obj: anything :func:`to_plain` takes.

    Returns:
        ``json.dumps(to_plain(obj))`` and a newline, keys in insertion order.
    """
    return json.dumps(to_plain(obj), sort_keys=False) + "\n"


def float_default(x: Any) -> Any:
    """``x`` as ``json.loads(json.dumps(x, default=float))`` (reproduce's report).

    NaN is kept; other values that JSON cannot write are made floats.

    Args:
        x: a JSON-like structure, possibly holding NumPy scalars.

    Returns:
        The plain structure (tuples as lists, NumPy scalars as floats).
    """
    return json.loads(json.dumps(x, default=float))
