"""Fastener rows of the three joint types of 2.1, generated from a :class:`BaySpec`.

2.1 (Fig. 2-1) names three joints: *rib flange to spar web*, *rib flange to skin* and *spar
cap to skin*.  Each is a row of fasteners along the middle line of the flange or cap that
carries it, at a pitch (default 25 mm), centred on the row and no nearer than
``spec.edge_distance`` to the row's ends:

* rib flange to spar web: on each rib's two vertical flanges against the spar webs, along z
  between the spar caps (4 rows);
* rib flange to skin: on each rib's flanges against the upper and lower skin, along x between
  the spar caps (4 rows);
* spar cap to skin: on each spar's upper and lower cap, along y between the rib flanges
  (4 rows).

A fastener's ``position`` lies on the exposed face of its flange or cap (the face the tool
touches, inside the bay) and its ``approach`` is that face's unit outward normal, pointing from
the surface into the bay; the tool moves along ``-approach`` onto the fastener.  That reverse is
:attr:`Fastener.tool_direction`, the ``approach`` argument of :func:`pin_snake.task.reach`
(the direction the tool moves along to reach the fastener): pass ``f.tool_direction``, never
``f.approach``, to ``reach``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .._checks import number
from .bay import BaySpec

__all__ = ["Fastener", "fasteners", "JOINT_TYPES", "DEFAULT_FASTENERS_PATH", "row_count"]

#: the three joint types of 2.1
JOINT_TYPES = ("rib_flange_to_spar_web", "rib_flange_to_skin", "spar_cap_to_skin")


@dataclass(frozen=True)
class Fastener:
    """One fastener location.

    Attributes:
        id: unique id, ``"<part>/<k>"``.
        type: one of :data:`JOINT_TYPES`.
        position: on the part's exposed face [m], world frame, shape (3,).
        approach: unit normal of that face, pointing from the surface into the bay, shape (3,).
        part: the :class:`~pin_snake.task.Part` name the fastener lies on.
    """

    id: str
    type: str
    position: tuple[float, float, float]
    approach: tuple[float, float, float]
    part: str

    @property
    def tool_direction(self) -> tuple[float, float, float]:
        """The direction the tool moves along onto the fastener, ``-approach``.

        The ``approach`` argument of :func:`pin_snake.task.reach`.
        """
        return tuple(-float(v) + 0.0 for v in self.approach)

    def to_dict(self) -> dict:
        """Plain values (lists for the vectors)."""
        return {
            "id": self.id,
            "type": self.type,
            "position": list(self.position),
            "approach": list(self.approach),
            "part": self.part,
        }


def row_count(length: float, edge: float, pitch: float) -> int:
    """Fasteners in a row of ``length`` [m] at ``pitch``, none nearer than ``edge`` to its ends."""
    usable = length - 2 * edge
    return 0 if usable < 0 else int(math.floor(usable / pitch + 1e-9)) + 1


def _row(part: str, kind: str, a, b, normal, pitch: float, edge: float) -> list[Fastener]:
    """Fasteners centred on the segment a-b [m] of a part's face."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.linalg.norm(b - a))
    n = row_count(length, edge, pitch)
    u = (b - a) / length
    mid = (a + b) / 2
    out = []
    for k in range(n):
        p = mid + u * (k - (n - 1) / 2) * pitch
        out.append(
            Fastener(
                f"{part}/{k:03d}",
                kind,
                tuple(round(float(v), 12) for v in p),
                tuple(float(v) for v in normal),
                part,
            )
        )
    return out


def fasteners(spec: BaySpec, pitch: float = 0.025) -> list[Fastener]:
    """The fastener rows of the three joint types of 2.1 (the module's docstring).

    Args:
        spec: the bay.
        pitch: distance between neighbouring fasteners of a row [m].

    Returns:
        The fasteners, row by row.

    Raises:
        RangeError: a pitch that is not positive and finite.
    """
    pitch = number("pitch", pitch, "m", lo=0.0, lo_open=True)
    (x0, x1), (y0, y1), (z0, z1) = spec.chord, spec.span, spec.skins_z
    cw, ct = spec.spar_cap_width, spec.spar_cap_thickness
    fw, ft = spec.rib_flange_width, spec.rib_flange_thickness
    e = spec.edge_distance
    out: list[Fastener] = []
    ribs = (("rib_outboard", y0 + fw / 2), ("rib_inboard", y1 - fw / 2))
    for rib, y in ribs:  # rib flange to spar web
        for side, x, nx in (("front", x0 + ft, 1.0), ("rear", x1 - ft, -1.0)):
            a, b = (x, y, z0 + ct), (x, y, z1 - ct)
            out += _row(f"{rib}/flange_{side}", JOINT_TYPES[0], a, b, (nx, 0, 0), pitch, e)
    for rib, y in ribs:  # rib flange to skin
        for side, z, nz in (("lower", z0 + ft, 1.0), ("upper", z1 - ft, -1.0)):
            a, b = (x0 + cw, y, z), (x1 - cw, y, z)
            out += _row(f"{rib}/flange_{side}", JOINT_TYPES[1], a, b, (0, 0, nz), pitch, e)
    for spar, x in (("front_spar", x0 + cw / 2), ("rear_spar", x1 - cw / 2)):  # spar cap to skin
        for side, z, nz in (("lower", z0 + ct, 1.0), ("upper", z1 - ct, -1.0)):
            a, b = (x, y0 + fw, z), (x, y1 - fw, z)
            out += _row(f"{spar}/cap_{side}", JOINT_TYPES[2], a, b, (0, 0, nz), pitch, e)
    return out


#: the default bay's fasteners at 25 mm (package data; scripts/write_default_fasteners.py)
DEFAULT_FASTENERS_PATH = Path(
    str(resources.files("pin_snake.task").joinpath("data", "default_fasteners.json"))
)


def fasteners_to_json(spec: BaySpec, items: list[Fastener], pitch: float) -> str:
    """The JSON text of a bay's fasteners: ``{"pitch_m", "bay", "count", "fasteners"}``."""
    doc = {
        "pitch_m": pitch,
        "bay": spec.to_dict(),
        "count": {t: sum(f.type == t for f in items) for t in JOINT_TYPES},
        "fasteners": [f.to_dict() for f in items],
    }
    return json.dumps(doc, indent=1) + "\n"


def load_fasteners(path: str | Path = DEFAULT_FASTENERS_PATH) -> list[Fastener]:
    """Read fasteners written by :func:`fasteners_to_json` (default: the default bay's)."""
    doc = json.loads(Path(path).read_text())
    return [
        Fastener(d["id"], d["type"], tuple(d["position"]), tuple(d["approach"]), d["part"])
        for d in doc["fasteners"]
    ]
