"""Arms and their braked subsystems, on Pinocchio.

``load(name_or_path)`` gives an :class:`Arm`: the Pinocchio model, data and geometry models of a
nested-channel arm, with its joints sorted into roles (tilt, azimuth, passive).  A brake is a
locked joint: ``arm.subsystem(free=[...], locked={...})`` builds the reduced model
(``pinocchio.buildReducedModel``) in which the tilt joint(s) and the chosen passive joints move
and every other joint is locked at a given angle (0, folded, unless told).

A :class:`Subsystem` gives the exact terms of (3.1) in the thesis's sign convention,
``H qdd + F + G = tau`` (F Coriolis and centrifugal, G gravity, both on the left, as
Pinocchio's ``nonLinearEffects`` and ``computeGeneralizedGravity``), the forward dynamics, the
free-link acceleration under an imposed tilt (3.6), (3.14), and the parameters of the
approximate models, extracted from the model (never typed in).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from .approximate import G0, ModulatedDoublePendulum, ModulatedPendulum
from .errors import JointNameError, ModelError, RangeError

__all__ = [
    "EMBEDDED_MODELS",
    "DEFAULT_MODEL",
    "Arm",
    "Subsystem",
    "load",
    "embedded_models",
    "model_path",
    "double_pendulum_from_pinocchio",
    "tilt_from_gravity",
]

#: Names of the models shipped in ``pin_snake.urdf``.
EMBEDDED_MODELS = ("fixed3", "hexapod4")
#: The model the main job runs on.
DEFAULT_MODEL = "hexapod4"

_TILT_ROLES = (("tilt",), ("tilt_x", "tilt_y"))


def embedded_models() -> tuple[str, ...]:
    """Names of the embedded models."""
    return EMBEDDED_MODELS


def model_path(name: str) -> Path:
    """Path of an embedded model's URDF (inside the installed package)."""
    if name not in EMBEDDED_MODELS:
        raise ModelError(
            f"unknown model {name!r}: embedded models are {', '.join(EMBEDDED_MODELS)}, "
            "or give a path to a .urdf file"
        )
    return Path(str(resources.files("pin_snake.urdf").joinpath(f"{name}.urdf")))


def _floats(text: str | None, n: int, what: str, source: str) -> list[float]:
    try:
        vals = [float(x) for x in (text or "").split()]
    except ValueError:
        vals = []
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ModelError(f"URDF {source}: {what} = {text!r} must be {n} finite number(s)")
    return vals


def _validate_xml(urdf_text: str, source: str) -> None:
    """Per-link and per-joint checks on the URDF text, naming the link or joint and the value:
    masses, inertias (finite, positive definite, the triangle inequality of the principal
    moments), origins, joint types and limits.  Pinocchio merges the links behind fixed
    joints, so these are checked on the file itself."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ModelError(f"cannot parse URDF {source}: {exc}") from exc
    for link in root.iter("link"):
        name = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass_el = inertial.find("mass")
        (mass,) = _floats(
            None if mass_el is None else mass_el.get("value"), 1, f"link {name!r} mass", source
        )
        if mass < 0:
            raise ModelError(f"URDF {source}: link {name!r} mass = {mass} kg must be >= 0")
        origin = inertial.find("origin")
        if origin is not None:
            _floats(origin.get("xyz", "0 0 0"), 3, f"link {name!r} centre of mass xyz", source)
            _floats(origin.get("rpy", "0 0 0"), 3, f"link {name!r} inertial rpy", source)
        iel = inertial.find("inertia")
        if iel is None:
            raise ModelError(f"URDF {source}: link {name!r} has an <inertial> without <inertia>")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        v = {k: _floats(iel.get(k), 1, f"link {name!r} {k}", source)[0] for k in keys}
        tensor = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
        eig = np.linalg.eigvalsh(tensor)
        scale = max(1e-12, float(np.abs(eig).max()))
        if mass > 0 and eig.min() < -1e-9 * scale:
            raise ModelError(
                f"URDF {source}: link {name!r} inertia is not positive semi-definite "
                f"(principal moments {eig.tolist()} kg m^2)"
            )
        a, b, c = sorted(eig)
        if mass > 0 and c > a + b + 1e-9 * scale:
            raise ModelError(
                f"URDF {source}: link {name!r} inertia breaks the triangle inequality: its "
                f"largest principal moment {c:.6g} exceeds the sum of the others "
                f"{a + b:.6g} kg m^2 (no rigid body has it)"
            )
    for joint in root.iter("joint"):
        name, kind = joint.get("name", "?"), joint.get("type", "?")
        origin = joint.find("origin")
        if origin is not None:
            _floats(origin.get("xyz", "0 0 0"), 3, f"joint {name!r} origin xyz", source)
            _floats(origin.get("rpy", "0 0 0"), 3, f"joint {name!r} origin rpy", source)
        role = name in ("tilt", "tilt_x", "tilt_y", "azimuth") or (
            name.startswith("joint") and name[5:].isdigit()
        )
        if role and kind != "revolute":
            raise ModelError(
                f"URDF {source}: joint {name!r} is {kind!r}; pin_snake's tilt, azimuth and "
                "passive joints are revolute joints with limits"
            )
        lim = joint.find("limit")
        if kind == "revolute" and lim is not None:
            (lo,) = _floats(lim.get("lower", "0"), 1, f"joint {name!r} lower limit", source)
            (hi,) = _floats(lim.get("upper", "0"), 1, f"joint {name!r} upper limit", source)
            if lo > hi:
                raise ModelError(
                    f"URDF {source}: joint {name!r} has reversed limits: lower {lo} > upper "
                    f"{hi} rad"
                )
            if role and lo == hi:
                raise ModelError(
                    f"URDF {source}: joint {name!r} has an empty range: lower = upper = {lo} rad "
                    "(a joint that cannot move)"
                )


def _check_axes(model: pin.Model, tilt, passive, source: str) -> None:
    """Tilt axes horizontal, azimuth and passive axes along the link-plane normal (z)."""
    data = model.createData()
    q = pin.neutral(model)
    for name in (*tilt, "azimuth", *passive):
        j = model.getJointId(name)
        try:
            axis = _joint_axis(model, data, q, j)
        except ModelError as exc:
            raise ModelError(f"URDF {source}: {exc}") from None
        if name in tilt:
            if abs(axis[2]) > 1e-6:
                raise ModelError(
                    f"URDF {source}: tilt joint {name!r} turns about {axis.round(6).tolist()}; "
                    "a tilt axis must be horizontal"
                )
        elif abs(abs(axis[2]) - 1.0) > 1e-6:
            raise ModelError(
                f"URDF {source}: joint {name!r} turns about {axis.round(6).tolist()}; the "
                "azimuth and passive joints must turn about the link plane's normal (z)"
            )


def _parse(urdf_text: str, source: str):
    _validate_xml(urdf_text, source)
    try:
        model = pin.buildModelFromXML(urdf_text)
        visual = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL)
        collision = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.COLLISION)
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError with parser text
        raise ModelError(f"cannot parse URDF {source}: {exc}") from exc
    return model, visual, collision


def _check_inertias(model: pin.Model, visual: pin.GeometryModel, source: str) -> None:
    bodies_with_geometry = {g.parentJoint for g in visual.geometryObjects}
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        name = model.names[j]
        if j in bodies_with_geometry and not inertia.mass > 0:
            raise ModelError(
                f"URDF {source}: the body moved by joint {name!r} has geometry but mass "
                f"{inertia.mass} kg; every link with geometry needs an <inertial> with mass > 0"
            )
        if inertia.mass < 0 or not np.all(np.isfinite(inertia.inertia)):
            raise ModelError(f"URDF {source}: joint {name!r} carries an invalid inertia")
        eig = np.linalg.eigvalsh(inertia.inertia)
        if inertia.mass > 0 and eig.min() < -1e-12 * max(1.0, eig.max()):
            raise ModelError(
                f"URDF {source}: the inertia tensor of the body of {name!r} is not positive "
                f"semi-definite (eigenvalues {eig})"
            )
    data = model.createData()
    pin.centerOfMass(model, data, pin.neutral(model), True)
    for j in range(1, model.njoints):
        if not data.mass[j] > 0:
            raise ModelError(
                f"URDF {source}: nothing with mass moves with joint {model.names[j]!r} "
                f"(subtree mass {data.mass[j]} kg); the URDF lacks inertias"
            )


@dataclass(frozen=True)
class Arm:
    """A loaded arm: Pinocchio model, data and geometry, with joint roles.

    Attributes:
        name: robot name.
        source: where the URDF came from.
        urdf: the URDF text.
        model, data: the full Pinocchio model and a data buffer for it.
        visual_model, collision_model: Pinocchio geometry models.
        tilt_joints: ``("tilt",)`` or ``("tilt_x", "tilt_y")``.
        azimuth: the azimuth joint's name.
        passive_joints: ``("joint2", ..., "jointn")``.
        uphill: unit vector in link 1's frame (azimuth 0, the folded arm) of the direction a
            small positive tilt of the first tilt joint raises: the reference from which gamma
            (:func:`tilt_from_gravity`) and the pendulum angles (``alpha``) are measured.  With
            the folded arm along the tilt axis (the frame of the thesis's figures) it is normal
            to the folded links.
    """

    name: str
    source: str
    urdf: str = field(repr=False)
    model: pin.Model = field(repr=False)
    data: pin.Data = field(repr=False)
    visual_model: pin.GeometryModel = field(repr=False)
    collision_model: pin.GeometryModel = field(repr=False)
    tilt_joints: tuple[str, ...]
    azimuth: str
    passive_joints: tuple[str, ...]
    uphill: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]), repr=False)

    @property
    def n_links(self) -> int:
        return len(self.passive_joints) + 1

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.model.names[1:])

    def joint_id(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise JointNameError(
                f"model {self.name!r} has no joint {name!r}; its joints are "
                f"{', '.join(self.joint_names)}"
            )
        return self.model.getJointId(name)

    def limits(self, name: str) -> tuple[float, float]:
        """Position limits (lower, upper) [rad] of a joint."""
        j = self.joint_id(name)
        i = self.model.joints[j].idx_q
        return float(self.model.lowerPositionLimit[i]), float(self.model.upperPositionLimit[i])

    def check_angle(self, name: str, value: float) -> float:
        """Return ``value`` if it is a finite angle inside the joint's limits, else raise."""
        lo, hi = self.limits(name)
        v = float(value)
        if not math.isfinite(v) or v < lo - 1e-12 or v > hi + 1e-12:
            raise RangeError(
                f"{name} = {v!r} rad ({math.degrees(v) if math.isfinite(v) else v} deg) is "
                f"outside its range [{lo:.6g}, {hi:.6g}] rad "
                f"([{math.degrees(lo):.4g}, {math.degrees(hi):.4g}] deg)"
            )
        return v

    def configuration(self, angles: dict[str, float] | None = None, **kw: float) -> np.ndarray:
        """Full configuration vector q [rad]; joints not named are at 0 (folded, untilted)."""
        q = pin.neutral(self.model)
        for name, value in {**(angles or {}), **kw}.items():
            j = self.joint_id(name)
            q[self.model.joints[j].idx_q] = self.check_angle(name, value)
        return q

    def angles(self, q) -> dict[str, float]:
        """Map a full configuration vector to {joint name: angle [rad]}."""
        q = np.asarray(q, float)
        if q.shape != (self.model.nq,):
            raise RangeError(f"q has shape {q.shape}, expected ({self.model.nq},)")
        return {
            self.model.names[j]: float(q[self.model.joints[j].idx_q])
            for j in range(1, self.model.njoints)
        }

    def subsystem(
        self,
        free: list[str] | tuple[str, ...] = (),
        locked: dict[str, float] | None = None,
    ) -> Subsystem:
        """The braked arm: tilt joint(s) and ``free`` joints move, the rest are locked.

        Args:
            free: passive (or azimuth) joints whose brakes are released.
            locked: lock angles [rad] of locked joints; joints not named are locked at 0.

        Raises:
            JointNameError: a name the model lacks.
            RangeError: a lock angle outside the joint's range, a tilt joint asked to be
                locked, or a joint both free and locked.
        """
        free = (free,) if isinstance(free, str) else tuple(free)
        locked = dict(locked or {})
        for name in (*free, *locked):
            self.joint_id(name)
        for name, value in locked.items():
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                raise RangeError(f"lock angle of {name!r} = {value!r} must be a number [rad]")
        for name in free:
            if name in self.tilt_joints:
                raise RangeError(f"{name!r} is a tilt joint: tilt joints always move")
            if name in locked:
                raise RangeError(f"{name!r} is both free and locked")
        for name in locked:
            if name in self.tilt_joints:
                raise RangeError(f"{name!r} is a tilt joint and cannot be locked")
        if len(set(free)) != len(free):
            raise RangeError(f"free joints repeated: {free}")
        q_ref = self.configuration(locked)
        lock_names = [n for n in self.joint_names if n not in self.tilt_joints and n not in free]
        lock_ids = [self.joint_id(n) for n in lock_names]
        reduced, (rvis, rcol) = pin.buildReducedModel(
            self.model, [self.visual_model, self.collision_model], lock_ids, q_ref
        )
        ordered_free = tuple(n for n in self.joint_names if n in free)
        return Subsystem(
            arm=self,
            model=reduced,
            visual_model=rvis,
            collision_model=rcol,
            tilt_joints=self.tilt_joints,
            free_joints=ordered_free,
            locked={n: float(q_ref[self.model.joints[self.joint_id(n)].idx_q]) for n in lock_names},
        )


def load(name_or_path: str | Path = DEFAULT_MODEL) -> Arm:
    """Load an embedded model by name (``"fixed3"``, ``"hexapod4"``) or a URDF by path.

    Raises:
        ModelError: unknown name, unreadable or malformed URDF, missing inertias, or joints
            without the roles pin_snake needs (``tilt`` or ``tilt_x``/``tilt_y``, ``azimuth``,
            ``joint2`` ... ``jointn``).
    """
    key = str(name_or_path)
    if not key.strip():
        raise ModelError(
            f"the model name is empty: embedded models are {', '.join(EMBEDDED_MODELS)}, or give "
            "a path to a .urdf file"
        )
    if key in EMBEDDED_MODELS:
        path = model_path(key)
    else:
        path = Path(key)
        if path.suffix.lower() != ".urdf" and not path.exists():
            raise ModelError(
                f"unknown model {key!r}: embedded models are {', '.join(EMBEDDED_MODELS)}, "
                "or give a path to a .urdf file"
            )
    try:
        text = path.read_text()
    except OSError as exc:
        raise ModelError(f"cannot read URDF {path}: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ModelError(
            f"URDF {path} is not a text file ({exc.reason} at byte {exc.start})"
        ) from exc
    model, visual, collision = _parse(text, str(path))
    _check_inertias(model, visual, str(path))
    names = tuple(model.names[1:])
    if not names:
        raise ModelError(
            f"URDF {path} has no joints (pin_snake needs a chain from the base: a tilt joint, "
            "'azimuth' and joint2 ...; a cycle or a missing root link also leaves none)"
        )
    tilt = next((t for t in _TILT_ROLES if all(n in names for n in t)), None)
    if tilt is None:
        raise ModelError(
            f"URDF {path} has no tilt joint: expected 'tilt', or 'tilt_x' and 'tilt_y'; "
            f"its joints are {', '.join(names)}"
        )
    if "azimuth" not in names:
        raise ModelError(f"URDF {path} has no 'azimuth' joint; its joints are {', '.join(names)}")
    passive = []
    k = 2
    while f"joint{k}" in names:
        passive.append(f"joint{k}")
        k += 1
    if not passive:
        raise ModelError(f"URDF {path} has no passive joint 'joint2'; its joints are {names}")
    extra = set(names) - set(tilt) - {"azimuth"} - set(passive)
    if extra:
        raise ModelError(f"URDF {path} has joints with no role: {sorted(extra)}")
    for j in range(1, model.njoints):
        if model.joints[j].nq != 1 or model.joints[j].nv != 1:
            raise ModelError(
                f"URDF {path}: joint {model.names[j]!r} is not a revolute joint with limits"
            )
    _check_axes(model, tilt, passive, str(path))
    uphill = _uphill(model, tilt[0], str(path))
    return Arm(
        uphill=uphill,
        name=model.name,
        source=str(path),
        urdf=text,
        model=model,
        data=model.createData(),
        visual_model=visual,
        collision_model=collision,
        tilt_joints=tilt,
        azimuth="azimuth",
        passive_joints=tuple(passive),
    )


def _uphill(model: pin.Model, tilt: str, path: str) -> np.ndarray:
    """Unit direction in link 1's frame (all joints at 0) that a positive ``tilt`` raises."""
    data = model.createData()
    q = pin.neutral(model)
    jid = model.getJointId(tilt)
    fid = model.getFrameId("link1")
    if fid >= model.nframes:
        raise ModelError(f"URDF {path} has no link 'link1'")
    eps = 1e-4
    q[model.joints[jid].idx_q] = eps
    pin.framesForwardKinematics(model, data, q)
    down = data.oMf[fid].rotation.T @ np.array([0.0, 0.0, -1.0])
    planar = np.array([-down[0], -down[1], 0.0])
    n = float(np.linalg.norm(planar))
    if not n > 0.5 * eps:
        raise ModelError(
            f"URDF {path}: a tilt of joint {tilt!r} does not tilt link 1's plane "
            f"(its axis must be horizontal)"
        )
    return planar / n


def tilt_from_gravity(gravity_local: np.ndarray, reference=(0.0, 1.0, 0.0)) -> tuple[float, float]:
    """Exact tilt (phi, gamma) [rad] from gravity expressed in the link-1 frame.

    ``phi`` >= 0 is the angle between the link-1 z axis and the vertical, ``gamma`` the
    orientation of the tilt axis in link 1's x-y plane, so that a point at planar angle psi
    (from ``reference``, about +z; :attr:`Arm.uphill`) and radius r is raised by
    r sin(phi) cos(psi - gamma).
    """
    gx, gy, gz = gravity_local
    phi = math.atan2(math.hypot(gx, gy), -gz)
    if not (gx or gy):
        return phi, 0.0
    rx, ry = float(reference[0]), float(reference[1])
    ux, uy = -gx, -gy  # the uphill direction
    gamma = math.atan2(rx * uy - ry * ux, rx * ux + ry * uy)
    return phi, gamma


def _joint_axis(model: pin.Model, data: pin.Data, q: np.ndarray, j: int) -> np.ndarray:
    """World direction of revolute joint ``j``'s axis at ``q`` (angular part of its Jacobian)."""
    pin.computeJointJacobians(model, data, q)
    col = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.WORLD)[3:, model.joints[j].idx_v]
    norm = float(np.linalg.norm(col))
    if not norm > 1e-9:
        raise ModelError(f"joint {model.names[j]!r} has a zero axis (it turns about nothing)")
    return col / norm


def _planar_angle(v: np.ndarray, axis: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """(radius, angle) of v projected on the plane normal to ``axis``; angle from ``ref``."""
    e = ref - axis * (ref @ axis)
    e /= np.linalg.norm(e)
    f = np.cross(axis, e)
    x, y = v @ e, v @ f
    return math.hypot(x, y), math.atan2(y, x)


def double_pendulum_from_pinocchio(
    model: pin.Model,
    joint_a: int,
    joint_b: int,
    q: np.ndarray | None = None,
    reference: np.ndarray | None = None,
    g: float = G0,
) -> ModulatedDoublePendulum:
    """Parameters of (3.20)-(3.22) for two consecutive parallel revolute joints of ``model``.

    Link "2" is the body of ``joint_a``; link "3" is everything in the subtree of ``joint_b``.
    Masses and centres of mass come from Pinocchio's subtree sums, the centroidal moments of
    inertia about the joint-axis direction from the joint-space inertia matrix (``crba``).

    Args:
        model: a model in which ``joint_b``'s parent is ``joint_a``, both revolute, axes parallel.
        q: configuration at which joint readings are zero-referenced (default neutral).
        reference: world direction from which planar angles are measured (default: from
            joint a to joint b, so that beta = 0).
    """
    if model.parents[joint_b] != joint_a:
        raise ModelError(
            f"joint {model.names[joint_b]!r} is not a child of {model.names[joint_a]!r}"
        )
    q = pin.neutral(model) if q is None else np.asarray(q, float)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.centerOfMass(model, data, q, True)
    h = pin.crba(model, data, q)
    ma, mb = data.oMi[joint_a], data.oMi[joint_b]

    za, zb = _joint_axis(model, data, q, joint_a), _joint_axis(model, data, q, joint_b)
    dot = float(za @ zb)
    if abs(abs(dot) - 1) > 1e-9:
        raise ModelError(
            f"axes of {model.names[joint_a]!r} and {model.names[joint_b]!r} are not parallel"
        )
    s = 1 if dot > 0 else -1
    o2, o3 = ma.translation, mb.translation
    ref = (o3 - o2) if reference is None else np.asarray(reference, float)
    m3 = float(data.mass[joint_b])
    c3 = mb.act(data.com[joint_b])
    inertia_a = model.inertias[joint_a]
    m2 = float(inertia_a.mass)
    c2 = ma.act(inertia_a.lever)
    l2, beta = _planar_angle(o3 - o2, za, ref)
    r2, alpha2 = _planar_angle(c2 - o2, za, ref)
    r3, alpha3 = _planar_angle(o3 - c3, za, ref)
    ia, ib = model.joints[joint_a].idx_v, model.joints[joint_b].idx_v
    i3 = float(h[ib, ib]) - m3 * r3 * r3
    rho3, _ = _planar_angle(c3 - o2, za, ref)
    i2 = float(h[ia, ia]) - m2 * r2 * r2 - i3 - m3 * rho3 * rho3
    return ModulatedDoublePendulum(
        m2=m2,
        m3=m3,
        r2=r2,
        r3=r3,
        l2=l2,
        alpha2=alpha2,
        alpha3=alpha3,
        I2=i2,
        I3=i3,
        s=s,
        beta=beta,
        g=g,
    )


@dataclass(frozen=True)
class Subsystem:
    """A braked arm: the reduced model in which the tilt joint(s) and the free joints move.

    The reduced configuration is ``q = [tilt joint(s) ..., free joints ...]`` in kinematic order
    (``[phi, theta_i]`` for the fixed axis, ``[phi_x, phi_y, theta_i, ...]`` for the hexapod).

    Attributes:
        arm: the full arm.
        model: the reduced Pinocchio model (immutable description; make work buffers with
            ``model.createData()`` or use :meth:`new_data`).
        visual_model, collision_model: reduced geometry models.
        tilt_joints, free_joints: names in the order of q.
        locked: {joint: lock angle [rad]} of every locked joint.
    """

    arm: Arm = field(repr=False)
    model: pin.Model = field(repr=False)
    visual_model: pin.GeometryModel = field(repr=False)
    collision_model: pin.GeometryModel = field(repr=False)
    tilt_joints: tuple[str, ...]
    free_joints: tuple[str, ...]
    locked: dict[str, float]
    data: pin.Data = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "data", self.model.createData())
        object.__setattr__(self, "_lower", np.tril_indices(self.model.nv, -1))
        names = tuple(self.model.names[1:])
        if names != (*self.tilt_joints, *self.free_joints):
            raise ModelError(f"reduced model joints {names} are not tilt then free joints")

    # --- sizes and indices ------------------------------------------------------------
    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def n_tilt(self) -> int:
        return len(self.tilt_joints)

    @property
    def tilt_index(self) -> slice:
        return slice(0, self.n_tilt)

    @property
    def free_index(self) -> slice:
        return slice(self.n_tilt, self.nq)

    def new_data(self) -> pin.Data:
        """A fresh work buffer (for use from another thread)."""
        return self.model.createData()

    def _vec(self, x, name: str) -> np.ndarray:
        try:
            a = np.asarray(x, dtype=float)
        except (TypeError, ValueError) as exc:
            raise RangeError(f"{name} = {x!r} must be numbers: {exc}") from None
        if a.shape != (self.nq,):
            raise RangeError(
                f"{name} has shape {a.shape}; this subsystem ({', '.join(self.model.names[1:])}) "
                f"needs shape ({self.nq},)"
            )
        if not np.all(np.isfinite(a)):
            raise RangeError(f"{name} = {a.tolist()} has non-finite values")
        return a

    def configuration(self, **angles: float) -> np.ndarray:
        """Reduced q from named angles [rad]; joints not named are 0."""
        q = np.zeros(self.nq)
        names = list(self.model.names[1:])
        for n, v in angles.items():
            if n not in names:
                raise JointNameError(
                    f"joint {n!r} does not move in this subsystem; "
                    f"its joints are {', '.join(names)}"
                )
            q[names.index(n)] = self.arm.check_angle(n, v)
        return q

    def full_configuration(self, q) -> np.ndarray:
        """The arm's full configuration for a reduced q."""
        q = self._vec(q, "q")
        angles = dict(self.locked)
        angles.update(zip(self.model.names[1:], q, strict=True))
        full = pin.neutral(self.arm.model)
        for n, v in angles.items():
            full[self.arm.model.joints[self.arm.model.getJointId(n)].idx_q] = v
        return full

    # --- exact dynamics (3.1) -------------------------------------------------------
    def _crba(self, q: np.ndarray) -> np.ndarray:
        """crba with its lower triangle filled (Pinocchio fills the upper one), a copy."""
        h = pin.crba(self.model, self.data, q).copy()
        lo = self._lower
        h[lo] = h.T[lo]
        return h

    def mass_matrix(self, q) -> np.ndarray:
        """H(q), shape (nq, nq) [kg m^2], symmetric (3.1)."""
        return self._crba(self._vec(q, "q"))

    def gravity(self, q) -> np.ndarray:
        """G(q), shape (nq,) [N m] (3.1), (3.4)."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._vec(q, "q")).copy()

    def terms(self, q, dq) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact (H, F, G) of ``H qdd + F + G = tau`` (3.1) [kg m^2, N m, N m]."""
        q = self._vec(q, "q")
        dq = self._vec(dq, "dq")
        h = self._crba(q)
        g = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        f = pin.nonLinearEffects(self.model, self.data, q, dq) - g
        return h, f, g

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """qdd [rad/s^2] from joint torques tau [N m] (free joints' torque is friction etc.)."""
        return pin.aba(
            self.model, self.data, self._vec(q, "q"), self._vec(dq, "dq"), self._vec(tau, "tau")
        ).copy()

    def free_acceleration(self, q, dq, ddphi, tau_free=None) -> np.ndarray:
        """Free-joint accelerations when the tilt acceleration is imposed, (3.6), (3.14).

        ``qdd_f = -H_ff^-1 (H_ft ddphi + F_f + G_f - tau_f)``.

        Args:
            q, dq: reduced state.
            ddphi: tilt acceleration(s), shape (n_tilt,) [rad/s^2].
            tau_free: torques on the free joints (friction, cables), default 0.
        """
        q = self._vec(q, "q")
        dq = self._vec(dq, "dq")
        nt = self.n_tilt
        acc = np.zeros(self.nq)
        acc[:nt] = ddphi
        # rnea with the free accelerations at 0 gives H_ft ddphi + F_f + G_f in its free rows
        rhs = pin.rnea(self.model, self.data, q, dq, acc)[nt:]
        if tau_free is not None:
            rhs = rhs - np.asarray(tau_free, float)
        m = pin.crba(self.model, self.data, q)  # upper triangle
        nf = self.nq - nt
        if nf == 1:
            return -rhs / m[nt, nt]
        if nf == 2:
            a, b, d = m[nt, nt], m[nt, nt + 1], m[nt + 1, nt + 1]
            det = a * d - b * b
            return -np.array([d * rhs[0] - b * rhs[1], a * rhs[1] - b * rhs[0]]) / det
        hff = m[nt:, nt:].copy()
        lo = np.tril_indices(nf, -1)
        hff[lo] = hff.T[lo]
        return -np.linalg.solve(hff, rhs)

    def tilt_torque(self, q, dq, ddphi, tau_free=None) -> np.ndarray:
        """Tilt torque(s) [N m] that realise the tilt acceleration ``ddphi``, (3.7)."""
        h, f, g = self.terms(q, dq)
        t, fr = self.tilt_index, self.free_index
        ddphi = np.atleast_1d(np.asarray(ddphi, float))
        ddf = self.free_acceleration(q, dq, ddphi, tau_free)
        return h[t, t] @ ddphi + h[t, fr] @ ddf + f[t] + g[t]

    # --- tilt geometry -----------------------------------------------------------------
    def link1_rotation(self, q) -> np.ndarray:
        """World orientation of link 1 (3x3)."""
        pin.forwardKinematics(self.model, self.data, self._vec(q, "q"))
        fid = self.model.getFrameId("link1")
        pin.updateFramePlacement(self.model, self.data, fid)
        return self.data.oMf[fid].rotation.copy()

    def tilt_state(self, q) -> tuple[float, float]:
        """Exact (phi, gamma) [rad] of link 1 (see :func:`tilt_from_gravity`)."""
        r = self.link1_rotation(q)
        return tilt_from_gravity(r.T @ np.array([0.0, 0.0, -1.0]), self.arm.uphill)

    @property
    def tilt_limit(self) -> float:
        """The tilt joints' range from the URDF, +- [rad] (the smallest of their limits)."""
        return min(min(abs(x) for x in self.arm.limits(j)) for j in self.tilt_joints)

    @property
    def azimuth_angle(self) -> float:
        """The locked azimuth [rad] (0 if the azimuth moves)."""
        return float(self.locked.get(self.arm.azimuth, 0.0))

    @property
    def gamma(self) -> float:
        """The subsystem's own tilt axis relative to the arm [rad], used when a call gives none.

        Fixed axis: ``-azimuth``, the only axis there is ((3.18) with gamma = -a for the arm
        turned by the azimuth a).  Hexapod: 0 (the table tilts about the axis that is
        ``tilt_x`` at azimuth 0, turned with the arm).
        """
        if self.n_tilt == 1:
            return float(math.remainder(-self.azimuth_angle, 2 * math.pi))
        return 0.0

    def resolve_gamma(self, gamma: float | None) -> float:
        """``gamma`` [rad], or the subsystem's own axis (:attr:`gamma`) when None."""
        if gamma is None:
            return self.gamma
        g = float(gamma)
        if not math.isfinite(g):
            raise RangeError(f"gamma = {gamma!r} must be finite")
        return g

    def tilt_direction(self, gamma: float | None = None) -> np.ndarray:
        """Unit tilt-joint velocity that tilts link 1 about the axis at ``gamma``, at phi = 0.

        Fixed axis: only gamma = -azimuth (or that plus pi) is reachable; returns [1] (or [-1]).
        Hexapod: [cos(gamma'), sin(gamma')] with gamma' = gamma + the locked azimuth.
        ``gamma`` None: the subsystem's own axis (:attr:`gamma`).
        """
        gamma = self.resolve_gamma(gamma)
        az = self.azimuth_angle
        g_table = gamma + az
        if self.n_tilt == 1:
            c = math.cos(g_table)
            if abs(abs(c) - 1) > 1e-9:
                raise RangeError(
                    f"the fixed tilt axis cannot be turned to gamma = "
                    f"{math.degrees(gamma):.4g} deg: with the azimuth locked at "
                    f"{math.degrees(az):.4g} deg it tilts about gamma = "
                    f"{math.degrees(self.gamma):.4g} deg (or that + 180 deg)"
                )
            return np.array([math.copysign(1.0, c)])
        return np.array([math.cos(g_table), math.sin(g_table)])

    # --- single free link: modulating coefficients and the pendulum --------------------
    def _single_free(self) -> int:
        if len(self.free_joints) != 1:
            raise RangeError(
                f"this needs exactly one free joint; the subsystem frees {list(self.free_joints)}"
            )
        return self.n_tilt

    def modulating_coefficients(self, theta, gamma: float | None = None) -> dict[str, np.ndarray]:
        """The modulating coefficients of (3.6) over free-joint readings ``theta`` [rad].

        With the tilt about the axis at ``gamma`` (default the subsystem's own): H12/H22 (inertial,
        dimensionless), f2/H22 (centrifugal, dimensionless; F2 = f2 phidot^2, (3.3)),
        g2/H22 (gravity [1/m]; G2 = g2 g sin(phi), (3.4)) and g*g2/H22 [s^-2].
        """
        k = self._single_free()
        u = self.tilt_direction(gamma)
        th = np.atleast_1d(np.asarray(theta, float))
        out = {name: np.empty_like(th) for name in ("inertial", "centrifugal", "gravity")}
        t = self.tilt_index
        for n, x in enumerate(th):
            q = np.zeros(self.nq)
            q[k] = x
            dq = np.zeros(self.nq)
            dq[t] = u
            h, f, _ = self.terms(q, dq)
            dg = pin.computeGeneralizedGravityDerivatives(self.model, self.data, q)
            h22 = h[k, k]
            out["inertial"][n] = (h[k, t] @ u) / h22
            out["centrifugal"][n] = f[k] / h22
            out["gravity"][n] = (dg[k, t] @ u) / (G0 * h22)
        out["gravity_accel"] = G0 * out["gravity"]
        return out

    def pendulum(self) -> ModulatedPendulum:
        """The modulated pendulum (3.9)-(3.11), (3.18) of the single free link.

        A = M g r / H_ii and alpha from the centre of mass of everything the free joint moves
        (mass M at distance r from its axis), angles measured from link 1's uphill direction
        (:attr:`Arm.uphill`) about the joint's own axis; H_ii from ``crba``.  The pendulum's
        ``gamma`` is the subsystem's own axis (:attr:`gamma`, -azimuth), so that a fixed axis
        at any azimuth is (3.18) with gamma = -a.
        """
        k = self._single_free()
        j = k + 1  # joint id in the reduced model
        q = np.zeros(self.nq)
        data = self.data
        pin.forwardKinematics(self.model, data, q)
        pin.centerOfMass(self.model, data, q, True)
        m = float(data.mass[j])
        oj = data.oMi[j]
        com = oj.act(data.com[j])
        axis = _joint_axis(self.model, data, q, j)
        ref = self.link1_rotation(q) @ self.arm.uphill
        r, alpha = _planar_angle(com - oj.translation, axis, ref)
        h = self.mass_matrix(q)[k, k]
        z1 = self.link1_rotation(q)[:, 2]
        sign = 1 if axis @ z1 > 0 else -1
        return ModulatedPendulum(
            A=float(m * G0 * r / h),
            alpha=float(alpha),
            inertia=float(h),
            mass=m,
            radius=float(r),
            axis_sign=sign,
            gamma=self.gamma,
        )

    def singular_angles(self, gamma: float | None = None) -> np.ndarray:
        """Free-joint readings in [0, pi] where g_i = 0, tilt axis at ``gamma`` [rad] (3.29)."""
        return self.pendulum().singular_theta(gamma)

    # --- two free links: the double pendulum --------------------------------------------
    def double_pendulum(self) -> ModulatedDoublePendulum:
        """The modulated double pendulum (3.20)-(3.22) of two consecutive free links."""
        if len(self.free_joints) != 2:
            raise RangeError(
                f"the double pendulum needs two free joints; the subsystem frees "
                f"{list(self.free_joints)}"
            )
        ja, jb = self.n_tilt + 1, self.n_tilt + 2
        q = np.zeros(self.nq)
        ref = self.link1_rotation(q) @ self.arm.uphill
        return double_pendulum_from_pinocchio(self.model, ja, jb, q, reference=ref)
