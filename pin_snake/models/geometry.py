"""Each link as boxes and cylinders, and their exact composite mass properties."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError
from .spec import ArmSpec


# --------------------------------------------------------------------------------------
# primitives and mass properties
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Primitive:
    """A box (``size`` = x, y, z) or a z-axis cylinder (``size`` = radius, length).

    Attributes:
        name: the primitive's name (also the URDF visual and collision names).
        kind: ``"box"`` or ``"cylinder"``.
        size: box edge lengths (x, y, z) [m], or cylinder (radius, length) [m].
        origin: centre in the link frame [m]; the primitive is axis-aligned.
        mass: mass [kg], uniform density.
        material: name of the URDF material.
    """

    name: str
    kind: str
    size: tuple[float, ...]
    origin: tuple[float, float, float]
    mass: float
    material: str

    def inertia(self) -> np.ndarray:
        """Centroidal inertia tensor of the uniform solid, in the link frame's axes.

        Returns:
            Inertia [kg m^2], shape (3, 3), diagonal.
        """
        m = self.mass
        if self.kind == "box":
            a, b, c = self.size
            return np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12
        r, h = self.size
        ixx = m * (3 * r * r + h * h) / 12
        return np.diag([ixx, ixx, m * r * r / 2])

    def volume(self) -> float:
        """Volume of the solid.

        Returns:
            The volume [m^3]: x y z for a box, pi r^2 length for a cylinder.
        """
        if self.kind == "box":
            return float(np.prod(self.size))
        r, h = self.size
        return math.pi * r * r * h

    def vertices(self, n: int = 16) -> np.ndarray:
        """Points on the primitive's outline, in the link frame.

        Args:
            n: number of points on each end circle of a cylinder (unused for a box).

        Returns:
            Points [m], shape (k, 3): a box's 8 corners, or 2 n points on a cylinder's end
            circles.
        """
        o = np.asarray(self.origin)
        if self.kind == "box":
            s = np.asarray(self.size) / 2
            corners = np.array(
                [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float
            )
            return o + corners * s
        r, h = self.size
        a = np.linspace(0, 2 * np.pi, n, endpoint=False)
        ring = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)], axis=1)
        return np.concatenate([o + ring + [0, 0, h / 2], o + ring - [0, 0, h / 2]])


@dataclass(frozen=True)
class MassProperties:
    """Mass [kg], centre of mass [m] and inertia about the centre of mass [kg m^2].

    Attributes:
        mass: total mass [kg].
        com: centre of mass [m], shape (3,).
        inertia: inertia tensor about the centre of mass [kg m^2], shape (3, 3).
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def combine(prims: list[Primitive]) -> MassProperties:
    """Exact composite of primitives (parallel-axis theorem).

    Args:
        prims: primitives in one frame.

    Returns:
        Their :class:`MassProperties` in that frame; zero mass, com and inertia if the total
        mass is not positive.
    """
    m = sum(p.mass for p in prims)
    if m <= 0:
        return MassProperties(0.0, np.zeros(3), np.zeros((3, 3)))
    com = sum(p.mass * np.asarray(p.origin) for p in prims) / m
    inertia = np.zeros((3, 3))
    for p in prims:
        d = np.asarray(p.origin) - com
        inertia += p.inertia() + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return MassProperties(m, com, inertia)


def _channel_direction(index: int) -> float:
    """+1 if link ``index`` extends along +x from its proximal pin, -1 if it folds back."""
    return 1.0 if index in (1, 2) or index % 2 == 0 else -1.0


def _across(u: float, v: float, z: float) -> tuple[float, float, float]:
    """Link-frame point of the channel point (u across, v along, z up).

    ``u`` is across the channel (towards the web, from the pin), ``v`` along the link: the web
    is on -y and the links extend along x.
    """
    return (v, -u, z)


def _channel_boxes(spec: ArmSpec, index: int) -> list[Primitive]:
    c = spec.channels[index - 1]
    e, m, t = spec.pin_inset, spec.end_margin, c.wall
    d = _channel_direction(index)
    v_lo, v_hi = -m, c.length + m
    span = v_hi - v_lo
    vc = d * (v_lo + v_hi) / 2
    mat = "channel"
    web_u = c.leg - e - t / 2
    flange_len = c.leg - t
    flange_u = -e + flange_len / 2
    dens = spec.density
    web = Primitive(
        f"link{index}_web",
        "box",
        (span, t, c.web),
        _across(web_u, vc, 0.0),
        dens * t * span * c.web,
        mat,
    )
    fz = c.web / 2 - t / 2
    fl_mass = dens * flange_len * span * t
    top = Primitive(
        f"link{index}_flange_top",
        "box",
        (span, flange_len, t),
        _across(flange_u, vc, fz),
        fl_mass,
        mat,
    )
    bot = Primitive(
        f"link{index}_flange_bottom",
        "box",
        (span, flange_len, t),
        _across(flange_u, vc, -fz),
        fl_mass,
        mat,
    )
    return [web, top, bot]


def link_primitives(spec: ArmSpec) -> dict[str, list[Primitive]]:
    """Primitives of every URDF link, in each link's own frame.

    Link frames: ``table`` is the tilting frame (origin at the pivot); ``neck`` has its origin
    on the azimuth axis at ``mast_bottom``; ``link1`` .. ``linkn`` have their origin on their
    proximal pin at the arm mid-plane, axes parallel to the table's at the folded
    configuration.

    Args:
        spec: the arm description.

    Returns:
        {link name: its primitives}, for ``table``, ``neck`` and ``link1`` .. ``linkn``.

    Raises:
        GeometryError: the mast would have no length (``arm_height`` too small).
    """
    out: dict[str, list[Primitive]] = {}
    b = spec.base
    out["table"] = [Primitive("table_body", "box", tuple(b.size), tuple(b.center), b.mass, "base")]
    mast_len = spec.arm_height - spec.channels[0].web / 2 - spec.mast_bottom
    if mast_len <= 0:
        raise GeometryError(
            f"mast length {mast_len:.4g} m: arm_height {spec.arm_height} m must exceed "
            f"mast_bottom {spec.mast_bottom} m plus half the link-1 web"
        )
    r = spec.mast_radius
    out["neck"] = [
        Primitive(
            "neck_mast",
            "cylinder",
            (r, mast_len),
            (0.0, 0.0, mast_len / 2),
            spec.mast_density * math.pi * r * r * mast_len,
            "mast",
        )
    ]
    for i in range(1, spec.n_links + 1):
        prims = _channel_boxes(spec, i)
        if i < spec.n_links:
            # pin unit of joint i+1, carried by link i at its distal pin
            hw = spec.joints[i - 1]
            x = _distal_pin_x(spec, i)
            prims.append(
                Primitive(
                    f"joint{i + 1}_unit",
                    "cylinder",
                    (hw.radius, spec.channels[i - 1].web),
                    (x, 0.0, 0.0),
                    hw.mass,
                    "hardware",
                )
            )
        if i == spec.n_links and spec.payload is not None:
            p = spec.payload
            c = spec.channels[i - 1]
            u = -spec.pin_inset + (c.leg - c.wall) / 2
            prims.append(
                Primitive(
                    "payload",
                    "box",
                    tuple(p.size),
                    _across(u, _channel_direction(i) * p.position, 0.0),
                    p.mass,
                    "payload",
                )
            )
        out[f"link{i}"] = prims
    return out


def _distal_pin_x(spec: ArmSpec, index: int) -> float:
    """The x [m] of joint index+1's pin in link ``index``'s frame (link 1: joint 2's pin is 0)."""
    if index == 1:
        return 0.0
    return _channel_direction(index) * spec.channels[index - 1].length


def link_mass_properties(spec: ArmSpec) -> dict[str, MassProperties]:
    """Exact mass properties of every URDF link, in its own frame.

    Args:
        spec: the arm description.

    Returns:
        {link name: :class:`MassProperties`}, the links of :func:`link_primitives`.

    Raises:
        GeometryError: as :func:`link_primitives`.
    """
    return {name: combine(prims) for name, prims in link_primitives(spec).items()}
