"""Errors raised by pin_snake (DESIGN.md section 6).

Every error names the offending value and the limit it broke.
"""

from __future__ import annotations

__all__ = [
    "PinSnakeError",
    "ModelError",
    "JointNameError",
    "RangeError",
    "GeometryError",
    "DataError",
]


class PinSnakeError(Exception):
    """Base class of every error pin_snake raises on purpose."""


class ModelError(PinSnakeError, ValueError):
    """A model cannot be loaded: unknown name, malformed URDF, missing inertias or roles."""


class JointNameError(PinSnakeError, KeyError):
    """A joint name the model does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class RangeError(PinSnakeError, ValueError):
    """A number outside the range the model or the algorithm accepts."""


class GeometryError(PinSnakeError, ValueError):
    """An arm specification whose parts do not fit (channels that do not nest, ...)."""


class DataError(PinSnakeError, ValueError):
    """A file that cannot be read as what it should be (a result, an output folder)."""
