"""Generator of nested C-channel arms as URDF (Ch. 2.3, Fig. 1-2 and 2-4).

The lowest layer of pin_snake: pure geometry and mass properties, no Pinocchio.

Geometry (all at the folded configuration, in the frame of the tilting body, z up). It is the
frame of the thesis's figures (DESIGN.md section 2): the folded arm lies along the tilt axis,
so a tilt gives the largest gravity torque at the fold and joint 2's singular angle is near
90 deg.

* The tilt pivot is the origin.  ``tilt`` (fixed axis) turns about -x, so that a positive tilt
  swings link 2 open from the fold (the sign of Fig. 4-3's phi_a); the hexapod table turns
  about +x (``tilt_x``) and then about its own +y (``tilt_y``), the thesis's phi_X and phi_Y.
* The azimuth axis, the mast (``neck``) and the joint-2 pin are one vertical line at
  ``(0, -mast_offset, .)``; ``mast_offset`` is the Denavit-Hartenberg ``a1`` of Appendix A,
  the links open towards the tilt axis.
* Every channel's mid-plane is at height ``arm_height``.  Its web is on the -y side, its open
  side (the leg tips) faces +y, and every pin is at ``y = 0``, ``pin_inset`` inside the leg
  tips, so each link swings out through the open side of the one it is nested in.
* Link 1 extends along +x from the joint-2 pin.  Link 2 is nested in it, pinned at the same
  end and extending along +x; link 3 is pinned at the far end of link 2 and folds back (-x),
  link 4 at the far end of link 3 extends along +x again: a zigzag.  Consecutive passive
  joints turn in opposite senses (axes +z, -z, +z, ...), the convention of (3.20), where the
  absolute angle of link 3 is theta2 - theta3.  theta_i = 0 is folded, theta_i = pi extended.
* Each passive joint carries its brake, encoder and bearing as one coaxial cylinder on the
  parent link spanning the parent's flanges (the pin unit).  An optional payload box sits in
  the open channel of the last link.

The thesis's printed (3.10)/(A.7) use a frame a quarter turn away from its figures: their
theta_2 is ours plus 90 deg (:mod:`pin_snake.appendix_a`).

Every primitive (box or cylinder) is both a visual and a collision shape, and each link's
inertial element is the exact composite of its primitives (parallel-axis theorem), so no
meshes are needed.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from .errors import GeometryError, RangeError

__all__ = [
    "Channel",
    "JointHardware",
    "BaseBody",
    "Payload",
    "ArmSpec",
    "Primitive",
    "MassProperties",
    "link_primitives",
    "link_mass_properties",
    "build_urdf",
    "write_model",
    "folded_footprint",
    "porthole_margin",
    "deployed_reach",
    "PORTHOLE_AXES",
]

#: Full axes of the elliptical access porthole, (major, minor) [m] (2.1).
PORTHOLE_AXES = (0.46, 0.25)


@dataclass(frozen=True)
class Channel:
    """One C-channel link.

    Attributes:
        length: pin-to-pin distance [m]; for link 1, from the joint-2 pin to its far end.
        web: web width, i.e. the channel's outer height [m].
        leg: leg height, i.e. the horizontal depth of the flanges [m].
        wall: wall thickness [m].
    """

    length: float
    web: float
    leg: float
    wall: float


@dataclass(frozen=True)
class JointHardware:
    """Brake, encoder and bearing of one passive joint, lumped in one coaxial cylinder.

    Attributes:
        brake_mass, encoder_mass, bearing_mass: masses [kg].
        radius: radius of the pin unit [m].
        brake_rating: holding torque of the brake [N m] (the joint's effort limit).
    """

    brake_mass: float
    encoder_mass: float
    bearing_mass: float
    radius: float
    brake_rating: float

    @property
    def mass(self) -> float:
        return self.brake_mass + self.encoder_mass + self.bearing_mass


@dataclass(frozen=True)
class BaseBody:
    """The tilting body outside the wing: the fixed-axis cradle or the hexapod table (a box).

    Attributes:
        size: box size (x, y, z) [m].
        center: box centre in the tilting frame [m].
        mass: [kg].
    """

    size: tuple[float, float, float]
    center: tuple[float, float, float]
    mass: float


@dataclass(frozen=True)
class Payload:
    """A payload box in the open channel of the last link.

    Attributes:
        mass: [kg].
        size: box size (x along the link, y across it, z) [m], in the link's frame.
        position: distance of the box centre from the last link's proximal pin along the
            link [m].
    """

    mass: float
    size: tuple[float, float, float]
    position: float


@dataclass(frozen=True)
class ArmSpec:
    """Parameter set of a nested-channel arm.

    Attributes:
        name: robot name.
        tilt: ``"fixed"`` (one joint ``tilt`` about -x) or ``"hexapod"`` (``tilt_x``,
            ``tilt_y`` about +x, +y).
        channels: link 1 .. link n.
        joints: hardware of joint 2 .. joint n.
        density: density of the channels [kg/m^3].
        pin_inset: distance from each pin axis to the open edge (leg tips) [m].
        end_margin: how far each channel extends past its pins [m].
        clearance: minimum gap between a channel and the one it nests in [m].
        arm_height: height of the channels' mid-plane above the tilt pivot [m].
        mast_offset: horizontal offset (along -y, away from the side the links open to) of
            the azimuth/joint-2 axis from the tilt axis [m] (DH a1 of Appendix A).
        mast_radius: radius of the solid mast (neck) [m].
        mast_density: density of the mast [kg/m^3].
        mast_bottom: height of the mast's foot (the azimuth joint) above the pivot [m].
        base: the tilting body outside the wing.
        payload: optional payload in the last link.
        tilt_limit: hardware range of each tilt joint, +- [rad].
        drive_effort: output torque of a tilt/azimuth drive [N m] (0.64 N m x 100).
        drive_velocity: output speed of a tilt/azimuth drive [rad/s] (3000 rpm / 100).
        passive_velocity: velocity limit written for the passive joints [rad/s].
        notes: free text recorded in the parameter file.
    """

    name: str
    tilt: str
    channels: tuple[Channel, ...]
    joints: tuple[JointHardware, ...]
    density: float
    pin_inset: float
    end_margin: float
    clearance: float
    arm_height: float
    mast_offset: float
    mast_radius: float
    mast_density: float
    mast_bottom: float
    base: BaseBody
    payload: Payload | None = None
    tilt_limit: float = math.radians(15.0)
    drive_effort: float = 0.64 * 100.0
    drive_velocity: float = 3000.0 * 2.0 * math.pi / 60.0 / 100.0
    passive_velocity: float = 6.0
    notes: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.tilt not in ("fixed", "hexapod"):
            raise GeometryError(f"tilt must be 'fixed' or 'hexapod', got {self.tilt!r}")
        n = len(self.channels)
        if n < 2:
            raise GeometryError(f"an arm needs at least 2 links, got {n}")
        if len(self.joints) != n - 1:
            raise GeometryError(
                f"{n} links need {n - 1} passive joints' hardware, got {len(self.joints)}"
            )
        self.validate()

    @property
    def n_links(self) -> int:
        return len(self.channels)

    @property
    def tilt_joints(self) -> tuple[str, ...]:
        return ("tilt",) if self.tilt == "fixed" else ("tilt_x", "tilt_y")

    @property
    def passive_joints(self) -> tuple[str, ...]:
        return tuple(f"joint{i}" for i in range(2, self.n_links + 1))

    def validate(self) -> None:
        """Raise :class:`GeometryError` if the channels do not nest or a size is not positive."""
        if not (
            isinstance(self.name, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]*", self.name)
        ):
            raise GeometryError(
                f"name = {self.name!r} must be a plain identifier (letters, digits, '_' or '-'; "
                "it names the output files)"
            )
        for key, low, strict in (
            ("density", 0.0, True),
            ("pin_inset", 0.0, False),
            ("end_margin", 0.0, False),
            ("clearance", 0.0, False),
            ("arm_height", 0.0, True),
            ("mast_offset", 0.0, False),
            ("mast_radius", 0.0, True),
            ("mast_density", 0.0, True),
            ("mast_bottom", 0.0, False),
            ("drive_effort", 0.0, True),
            ("drive_velocity", 0.0, True),
            ("passive_velocity", 0.0, True),
        ):
            v = getattr(self, key)
            ok = (
                isinstance(v, (int, float))
                and math.isfinite(v)
                and (v > low if strict else v >= low)
            )
            if not ok:
                raise GeometryError(
                    f"{key} = {v!r} must be {'>' if strict else '>='} {low:g} and finite"
                )
        b = self.base
        if not (len(b.size) == 3 and all(math.isfinite(x) and x > 0 for x in b.size)):
            raise GeometryError(f"base.size = {b.size!r} m must be three positive sizes")
        if not (len(b.center) == 3 and all(math.isfinite(x) for x in b.center)):
            raise GeometryError(f"base.center = {b.center!r} m must be three finite numbers")
        if not (math.isfinite(b.mass) and b.mass > 0):
            raise GeometryError(f"base.mass = {b.mass!r} kg must be > 0")
        if self.payload is not None:
            p = self.payload
            if not (len(p.size) == 3 and all(math.isfinite(x) and x > 0 for x in p.size)):
                raise GeometryError(f"payload.size = {p.size!r} m must be three positive sizes")
            if not (math.isfinite(p.position) and p.position >= 0):
                raise GeometryError(f"payload.position = {p.position!r} m must be >= 0")
            if not math.isfinite(p.mass):
                raise GeometryError(f"payload.mass = {p.mass!r} kg must be finite")
        for i, c in enumerate(self.channels, start=1):
            for key in ("length", "web", "leg", "wall"):
                v = getattr(c, key)
                if not (v > 0 and math.isfinite(v)):
                    raise GeometryError(f"link{i}.{key} = {v!r} must be positive and finite")
            if 2 * c.wall >= c.web or c.wall >= c.leg:
                raise GeometryError(
                    f"link{i}: wall {c.wall} m too thick for web {c.web} m and leg {c.leg} m"
                )
        for i in range(1, self.n_links):
            p, ch = self.channels[i - 1], self.channels[i]
            max_web = p.web - 2 * p.wall - 2 * self.clearance
            max_leg = p.leg - p.wall - self.clearance
            if ch.web > max_web + 1e-12:
                raise GeometryError(
                    f"link{i + 1} web {ch.web} m does not nest in link{i}: at most {max_web:.4g} m"
                )
            if ch.leg > max_leg + 1e-12:
                raise GeometryError(
                    f"link{i + 1} leg {ch.leg} m does not nest in link{i}: at most {max_leg:.4g} m"
                )
        if self.channels[1].length > self.channels[0].length + 1e-12:
            raise GeometryError(
                f"link2 length {self.channels[1].length} m does not nest in link1: at most "
                f"{self.channels[0].length} m"
            )
        # Along the links: link k+1 (k >= 2) must end short of the pin of joint k, which
        # crosses link k's channel at its proximal end.
        for k in range(2, self.n_links):
            lk, lk1 = self.channels[k - 1].length, self.channels[k].length
            limit = lk - 2 * self.end_margin
            if lk1 > limit + 1e-12:
                raise GeometryError(
                    f"link{k + 1} length {lk1} m hits the joint{k} pin: at most {limit:.4g} m"
                )
        for j, hw in enumerate(self.joints, start=2):
            for key in ("brake_mass", "encoder_mass", "bearing_mass", "radius", "brake_rating"):
                v = getattr(hw, key)
                if not (v >= 0 and math.isfinite(v)):
                    raise GeometryError(f"joint{j}.{key} = {v!r} must be >= 0 and finite")
            if hw.radius <= 0:
                raise GeometryError(f"joint{j}.radius = {hw.radius!r} must be positive")
        if self.payload is not None and self.payload.mass < 0:
            raise GeometryError(f"payload mass {self.payload.mass} kg must be >= 0")
        if not 0 < self.tilt_limit < math.pi / 2:
            raise RangeError(f"tilt_limit {self.tilt_limit} rad must be in (0, pi/2)")

    # --- serialisation -------------------------------------------------------------
    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> ArmSpec:
        d = dict(d)
        d["channels"] = tuple(Channel(**c) for c in d["channels"])
        d["joints"] = tuple(JointHardware(**j) for j in d["joints"])
        b = d["base"]
        d["base"] = BaseBody(size=tuple(b["size"]), center=tuple(b["center"]), mass=b["mass"])
        if d.get("payload") is not None:
            p = d["payload"]
            d["payload"] = Payload(mass=p["mass"], size=tuple(p["size"]), position=p["position"])
        return cls(**d)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"

    @classmethod
    def from_json(cls, text: str) -> ArmSpec:
        return cls.from_dict(json.loads(text))

    def with_channel(self, index: int, **changes) -> ArmSpec:
        """A copy with link ``index`` (1-based) changed."""
        ch = list(self.channels)
        ch[index - 1] = replace(ch[index - 1], **changes)
        return replace(self, channels=tuple(ch))

    def with_joint(self, joint: int, **changes) -> ArmSpec:
        """A copy with the hardware of joint ``joint`` (2-based) changed."""
        js = list(self.joints)
        js[joint - 2] = replace(js[joint - 2], **changes)
        return replace(self, joints=tuple(js))


# --------------------------------------------------------------------------------------
# primitives and mass properties
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Primitive:
    """A box (``size`` = x, y, z) or a z-axis cylinder (``size`` = radius, length)."""

    name: str
    kind: str
    size: tuple[float, ...]
    origin: tuple[float, float, float]
    mass: float
    material: str

    def inertia(self) -> np.ndarray:
        """Centroidal inertia tensor [kg m^2], 3x3."""
        m = self.mass
        if self.kind == "box":
            a, b, c = self.size
            return np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12
        r, h = self.size
        ixx = m * (3 * r * r + h * h) / 12
        return np.diag([ixx, ixx, m * r * r / 2])

    def volume(self) -> float:
        if self.kind == "box":
            return float(np.prod(self.size))
        r, h = self.size
        return math.pi * r * r * h

    def vertices(self, n: int = 16) -> np.ndarray:
        """Points on the primitive's outline, shape (k, 3), in the link frame."""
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
    """Mass [kg], centre of mass [m] and inertia about the centre of mass [kg m^2]."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def combine(prims: list[Primitive]) -> MassProperties:
    """Exact composite of primitives (parallel-axis theorem)."""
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
    """Link-frame point of a channel point ``u`` across the channel (towards the web, from the
    pin), ``v`` along the link: the web is on -y and the links extend along x."""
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
    """x of the pin of joint index+1 in link ``index``'s frame (link 1: the joint-2 pin is at 0)."""
    if index == 1:
        return 0.0
    return _channel_direction(index) * spec.channels[index - 1].length


def link_mass_properties(spec: ArmSpec) -> dict[str, MassProperties]:
    """Exact mass properties of every URDF link, in its own frame."""
    return {name: combine(prims) for name, prims in link_primitives(spec).items()}


# --------------------------------------------------------------------------------------
# URDF text
# --------------------------------------------------------------------------------------
def _f(x: float) -> str:
    x = float(x)
    if x == 0:
        return "0"
    return format(x, ".12g")


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


_COLORS = {
    "base": (0.35, 0.35, 0.38, 1.0),
    "mast": (0.55, 0.55, 0.6, 1.0),
    "channel": (0.95, 0.55, 0.1, 1.0),
    "hardware": (0.15, 0.3, 0.75, 1.0),
    "payload": (0.2, 0.65, 0.3, 1.0),
}


def _link_xml(name: str, prims: list[Primitive], mp: MassProperties | None) -> str:
    lines = [f'  <link name="{name}">']
    if mp is not None and mp.mass > 0:
        inertia = mp.inertia
        lines += [
            "    <inertial>",
            f'      <origin xyz="{_v(mp.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_f(mp.mass)}"/>',
            f'      <inertia ixx="{_f(inertia[0, 0])}" ixy="{_f(inertia[0, 1])}" '
            f'ixz="{_f(inertia[0, 2])}" iyy="{_f(inertia[1, 1])}" iyz="{_f(inertia[1, 2])}" '
            f'izz="{_f(inertia[2, 2])}"/>',
            "    </inertial>",
        ]
    for p in prims:
        if p.kind == "box":
            geom = f'<box size="{_v(p.size)}"/>'
        else:
            geom = f'<cylinder radius="{_f(p.size[0])}" length="{_f(p.size[1])}"/>'
        for tag in ("visual", "collision"):
            extra = ""
            if tag == "visual":
                extra = f'\n      <material name="{p.material}"/>'
            lines += [
                f'    <{tag} name="{p.name}">',
                f'      <origin xyz="{_v(p.origin)}" rpy="0 0 0"/>',
                f"      <geometry>{geom}</geometry>{extra}",
                f"    </{tag}>",
            ]
    lines.append("  </link>")
    return "\n".join(lines)


def _joint_xml(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz,
    axis=None,
    limit=None,
) -> str:
    lines = [
        f'  <joint name="{name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{_v(xyz)}" rpy="0 0 0"/>',
    ]
    if axis is not None:
        lines.append(f'    <axis xyz="{_v(axis)}"/>')
    if limit is not None:
        lo, hi, effort, vel = limit
        lines.append(
            f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(effort)}" '
            f'velocity="{_f(vel)}"/>'
        )
    lines.append("  </joint>")
    return "\n".join(lines)


def build_urdf(spec: ArmSpec) -> str:
    """The URDF text of ``spec`` (deterministic: the same spec gives the same bytes)."""
    prims = link_primitives(spec)
    mps = {k: combine(v) for k, v in prims.items()}
    drive = (spec.drive_effort, spec.drive_velocity)
    tl = spec.tilt_limit
    parts = [
        '<?xml version="1.0"?>',
        f"<!-- Generated by pin_snake.generator from {spec.name}.json; do not edit. -->",
        f'<robot name="{spec.name}">',
    ]
    for mat, rgba in _COLORS.items():
        parts.append(f'  <material name="{mat}"><color rgba="{_v(rgba)}"/></material>')
    parts.append('  <link name="base"/>')
    if spec.tilt == "fixed":
        parts.append(
            _joint_xml(
                "tilt", "revolute", "base", "table", (0, 0, 0), (-1, 0, 0), (-tl, tl, *drive)
            )
        )
    else:
        parts.append(
            _joint_xml(
                "tilt_x", "revolute", "base", "gimbal", (0, 0, 0), (1, 0, 0), (-tl, tl, *drive)
            )
        )
        parts.append('  <link name="gimbal"/>')
        parts.append(
            _joint_xml(
                "tilt_y", "revolute", "gimbal", "table", (0, 0, 0), (0, 1, 0), (-tl, tl, *drive)
            )
        )
    parts.append(_link_xml("table", prims["table"], mps["table"]))
    parts.append(
        _joint_xml(
            "azimuth",
            "revolute",
            "table",
            "neck",
            (0, -spec.mast_offset, spec.mast_bottom),
            (0, 0, 1),
            (-math.pi, math.pi, *drive),
        )
    )
    parts.append(_link_xml("neck", prims["neck"], mps["neck"]))
    parts.append(
        _joint_xml(
            "neck_to_link1", "fixed", "neck", "link1", (0, 0, spec.arm_height - spec.mast_bottom)
        )
    )
    for i in range(1, spec.n_links + 1):
        parts.append(_link_xml(f"link{i}", prims[f"link{i}"], mps[f"link{i}"]))
        if i < spec.n_links:
            j = i + 1
            hw = spec.joints[i - 1]
            axis_sign = 1.0 if j % 2 == 0 else -1.0
            parts.append(
                _joint_xml(
                    f"joint{j}",
                    "revolute",
                    f"link{i}",
                    f"link{j}",
                    (_distal_pin_x(spec, i), 0, 0),
                    (0, 0, axis_sign),
                    (0.0, math.pi, hw.brake_rating, spec.passive_velocity),
                )
            )
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write_model(spec: ArmSpec, folder: str | Path) -> tuple[Path, Path]:
    """Write ``<name>.json`` (parameters) and ``<name>.urdf`` into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    pj = folder / f"{spec.name}.json"
    pu = folder / f"{spec.name}.urdf"
    pj.write_text(spec.to_json())
    pu.write_text(build_urdf(spec))
    return pj, pu


# --------------------------------------------------------------------------------------
# fit checks: porthole and reach
# --------------------------------------------------------------------------------------
def _link_frames_folded(spec: ArmSpec) -> dict[str, np.ndarray]:
    """Origins of the link frames in the table frame at the folded configuration."""
    o = {"neck": np.array([0.0, -spec.mast_offset, spec.mast_bottom])}
    o["link1"] = np.array([0.0, -spec.mast_offset, spec.arm_height])
    for i in range(2, spec.n_links + 1):
        o[f"link{i}"] = o[f"link{i - 1}"] + [_distal_pin_x(spec, i - 1), 0.0, 0.0]
    return o


def folded_footprint(spec: ArmSpec) -> np.ndarray:
    """Horizontal outline points (k, 2) [m] of everything that passes the porthole, folded."""
    prims = link_primitives(spec)
    origins = _link_frames_folded(spec)
    pts = []
    for name, o in origins.items():
        for p in prims[name]:
            pts.append(p.vertices() + o)
    return np.concatenate(pts)[:, :2]


def porthole_margin(spec: ArmSpec, axes: tuple[float, float] = PORTHOLE_AXES) -> float:
    """Largest value of (x/a)^2 + (y/b)^2 over the folded footprint centred in the porthole.

    The porthole's major axis is along the folded links (x). A value <= 1 means the folded
    arm passes; the footprint is centred on its bounding box.
    """
    pts = folded_footprint(spec)
    c = (pts.max(axis=0) + pts.min(axis=0)) / 2
    a, b = axes[0] / 2, axes[1] / 2
    d = pts - c
    return float(np.max((d[:, 0] / a) ** 2 + (d[:, 1] / b) ** 2))


def deployed_reach(spec: ArmSpec) -> float:
    """Horizontal distance [m] from the azimuth axis to the tip of the last link, all links
    extended (theta_i = pi): the radius the arm sweeps with the azimuth."""
    m = spec.end_margin
    return sum(c.length for c in spec.channels[1:]) + m
