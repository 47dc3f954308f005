"""The parameter set of a nested C-channel arm (:class:`ArmSpec`) and its checks."""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict, dataclass, field, replace

from .._checks import number
from ..errors import GeometryError, RangeError

#: Full axes of the elliptical access porthole, (major, minor) [m] (2.1).
PORTHOLE_AXES = (0.46, 0.25)

#: the spec's scalar sizes and ratings that must be > 0 ...
_POSITIVE = (
    "density",
    "arm_height",
    "mast_radius",
    "mast_density",
    "drive_effort",
    "drive_velocity",
    "passive_velocity",
)
#: ... and those that may be 0 (none)
_NON_NEGATIVE = ("pin_inset", "end_margin", "clearance", "mast_offset", "mast_bottom")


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
        """Total mass of brake, encoder and bearing [kg]."""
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

    Raises:
        GeometryError: an unknown ``tilt``, fewer than 2 links, joint hardware that does not
            match the links, or a failed :meth:`validate`.
        RangeError: ``tilt_limit`` outside (0, pi/2).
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
        """The number of links n."""
        return len(self.channels)

    @property
    def tilt_joints(self) -> tuple[str, ...]:
        """The tilt joints' names: ``("tilt",)`` or ``("tilt_x", "tilt_y")``."""
        return ("tilt",) if self.tilt == "fixed" else ("tilt_x", "tilt_y")

    @property
    def passive_joints(self) -> tuple[str, ...]:
        """The passive joints' names, ``joint2`` .. ``jointn``."""
        return tuple(f"joint{i}" for i in range(2, self.n_links + 1))

    def validate(self) -> None:
        """Check the name, the sizes, masses and ratings, and that the channels nest.

        Raises:
            GeometryError: the name is not a plain identifier, a size, mass or rating is out
                of range, or a channel does not nest in the previous one.
            RangeError: ``tilt_limit`` is outside (0, pi/2).
        """
        if not (
            isinstance(self.name, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]*", self.name)
        ):
            raise GeometryError(
                f"name = {self.name!r} must be a plain identifier (letters, digits, '_' or '-'; "
                "it names the output files)"
            )
        self._check_scalars()
        self._check_base_and_payload()
        self._check_channels()
        self._check_nesting()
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

    def _check_scalars(self) -> None:
        """The spec's scalar sizes and ratings: finite, and > 0 (>= 0 where zero means none)."""
        for keys, strict in ((_POSITIVE, True), (_NON_NEGATIVE, False)):
            for key in keys:
                number(key, getattr(self, key), lo=0.0, lo_open=strict, error=GeometryError)

    def _check_base_and_payload(self) -> None:
        """The base body's and the payload's sizes [m], position [m] and masses [kg]."""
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

    def _check_channels(self) -> None:
        """Each channel's sizes [m]: positive, finite, walls thinner than web and leg."""
        for i, c in enumerate(self.channels, start=1):
            for key in ("length", "web", "leg", "wall"):
                v = getattr(c, key)
                if not (v > 0 and math.isfinite(v)):
                    raise GeometryError(f"link{i}.{key} = {v!r} must be positive and finite")
            if 2 * c.wall >= c.web or c.wall >= c.leg:
                raise GeometryError(
                    f"link{i}: wall {c.wall} m too thick for web {c.web} m and leg {c.leg} m"
                )

    def _check_nesting(self) -> None:
        """Each channel fits inside the previous one, in section and along the links."""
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

    # --- serialisation -------------------------------------------------------------
    def to_dict(self) -> dict:
        """The spec as plain nested dicts (SI units, radians), the inverse of :meth:`from_dict`."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> ArmSpec:
        """The spec of the plain dict ``d`` of :meth:`to_dict`.

        Args:
            d: the fields of :class:`ArmSpec`, with ``channels``, ``joints``, ``base`` and
                ``payload`` as dicts.

        Returns:
            The validated spec.

        Raises:
            GeometryError: the spec fails its checks.
            RangeError: ``tilt_limit`` is outside (0, pi/2).
        """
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
        """The spec as JSON text (:meth:`to_dict`, keys sorted)."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"

    @classmethod
    def from_json(cls, text: str) -> ArmSpec:
        """The spec of the JSON ``text`` of :meth:`to_json` (checked as :meth:`from_dict`)."""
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
