"""A read-only mapping view for frozen result dataclasses (layer 0).

The reports of :mod:`pin_snake.reports`, :mod:`pin_snake.analysis`, :mod:`pin_snake.viz`
and :mod:`pin_snake.reproduce` were bare dicts; they are frozen dataclasses now, with
documented fields.  ``Record`` keeps the old access working for existing callers:
``r["field"]``, ``"field" in r``, ``r.get``, ``r.keys()``, ``dict(r)`` and ``{**r}``.  New code
reads the attributes.  A field declared with ``metadata={"omit_none": True}`` is left out of
the mapping while it is None (it was an optional key of the dict).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

__all__ = ["Record", "OMIT_NONE"]

#: field metadata of an optional key: absent from the mapping view while None
OMIT_NONE = {"omit_none": True}


class Record:
    """Mixin for a dataclass: its fields as a read-only mapping (compatibility view)."""

    __slots__ = ()

    def keys(self) -> list[str]:
        """The field names, in declaration order (optional ones only when set)."""
        return [
            f.name
            for f in fields(self)
            if not (f.metadata.get("omit_none") and getattr(self, f.name) is None)
        ]

    def __getitem__(self, key: str) -> Any:
        if key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)

    def __contains__(self, key: object) -> bool:
        return key in self.keys()

    def get(self, key: str, default: Any = None) -> Any:
        """``self[key]`` if present, else ``default``."""
        return self[key] if key in self.keys() else default

    def items(self) -> list[tuple[str, Any]]:
        """(name, value) pairs, as :meth:`keys`."""
        return [(k, getattr(self, k)) for k in self.keys()]

    def values(self) -> list[Any]:
        """The values, as :meth:`keys`."""
        return [getattr(self, k) for k in self.keys()]

    def as_dict(self) -> dict[str, Any]:
        """A plain dict of the fields (shallow), as the function returned before."""
        return dict(self.items())
