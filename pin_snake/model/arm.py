"""The loaded arm: embedded models, :func:`load`, :class:`Arm`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import JointNameError, ModelError, RangeError
from .subsystem import Subsystem
from .validate import _check_axes, _check_inertias, _parse

#: Names of the models shipped in ``pin_snake/models/data``.
EMBEDDED_MODELS = ("fixed3", "hexapod4")


#: The model the main job runs on.
DEFAULT_MODEL = "hexapod4"


_TILT_ROLES = (("tilt",), ("tilt_x", "tilt_y"))


def embedded_models() -> tuple[str, ...]:
    """Names of the models shipped with the package.

    Returns:
        The embedded model names, ``("fixed3", "hexapod4")``, each accepted by :func:`load`.
    """
    return EMBEDDED_MODELS


def model_path(name: str) -> Path:
    """Path of an embedded model's URDF (inside the installed package).

    Args:
        name: an embedded model name, one of :func:`embedded_models`.

    Returns:
        Path of ``pin_snake/models/data/<name>.urdf``.

    Raises:
        ModelError: ``name`` is not an embedded model.
    """
    if name not in EMBEDDED_MODELS:
        raise ModelError(
            f"unknown model {name!r}: embedded models are {', '.join(EMBEDDED_MODELS)}, "
            "or give a path to a .urdf file"
        )
    return Path(str(resources.files("pin_snake.models").joinpath("data", f"{name}.urdf")))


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
        """Number of links n of the snake: the passive joints plus link 1."""
        return len(self.passive_joints) + 1

    @property
    def mass(self) -> float:
        """Total mass [kg] of the bodies the joints move (the table and every link)."""
        return sum(self.model.inertias[j].mass for j in range(1, self.model.njoints))

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of all joints of the full model, in Pinocchio order (the universe excluded)."""
        return tuple(self.model.names[1:])

    def joint_id(self, name: str) -> int:
        """Pinocchio joint index of a named joint.

        Args:
            name: joint name, one of :attr:`joint_names`.

        Returns:
            The index into ``model.joints`` (1-based: 0 is the universe).

        Raises:
            JointNameError: the model has no joint ``name``.
        """
        if not self.model.existJointName(name):
            raise JointNameError(
                f"model {self.name!r} has no joint {name!r}; its joints are "
                f"{', '.join(self.joint_names)}"
            )
        return self.model.getJointId(name)

    def limits(self, name: str) -> tuple[float, float]:
        """Position limits of a joint.

        Args:
            name: joint name.

        Returns:
            (lower, upper) [rad], from the URDF's ``<limit>``.

        Raises:
            JointNameError: the model has no joint ``name``.
        """
        j = self.joint_id(name)
        i = self.model.joints[j].idx_q
        return float(self.model.lowerPositionLimit[i]), float(self.model.upperPositionLimit[i])

    def check_angle(self, name: str, value: float) -> float:
        """Check that an angle is finite and inside a joint's limits (1e-12 rad slack).

        Args:
            name: joint name.
            value: angle [rad].

        Returns:
            ``value`` as a float [rad].

        Raises:
            JointNameError: the model has no joint ``name``.
            RangeError: ``value`` is not finite or lies outside the limits.
        """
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
        """Full configuration vector; joints not named are at 0 (folded, untilted).

        Args:
            angles: {joint name: angle [rad]}.
            **kw: more joint angles [rad] by name; they override ``angles``.

        Returns:
            q [rad], shape (model.nq,).

        Raises:
            JointNameError: a name the model lacks.
            RangeError: an angle outside its joint's limits.
        """
        q = pin.neutral(self.model)
        for name, value in {**(angles or {}), **kw}.items():
            j = self.joint_id(name)
            q[self.model.joints[j].idx_q] = self.check_angle(name, value)
        return q

    def angles(self, q) -> dict[str, float]:
        """Map a full configuration vector to joint angles by name.

        Args:
            q: configuration [rad], shape (model.nq,).

        Returns:
            {joint name: angle [rad]} for every joint.

        Raises:
            RangeError: ``q`` has the wrong shape.
        """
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

        Returns:
            The :class:`Subsystem` on the reduced Pinocchio model whose joints are the tilt
            joint(s) then the free joints (in the arm's order).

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

    Args:
        name_or_path: an embedded model name, or the path of a ``.urdf`` file.

    Returns:
        The :class:`Arm`, with its joint roles and its ``uphill`` direction.

    Raises:
        ModelError: unknown name, unreadable or malformed URDF, missing inertias, or joints
            without the roles pin_snake needs (``tilt`` or ``tilt_x``/``tilt_y``, ``azimuth``,
            ``joint2`` ... ``jointn``).
    """
    path, text = _read_urdf(name_or_path)
    return _arm_from_urdf(text, path)


def _arm_from_urdf(text: str, path, roles=None, cls=None, **extra):
    """The :class:`Arm` of a URDF's text.

    Args:
        text: the URDF text.
        path: where it came from (for the messages and ``Arm.source``).
        cls: the class to build (a subclass of :class:`Arm`; default ``Arm``).
        **extra: ``cls``'s further fields.
        roles: ``(tilt joints, passive joints)``, or None to sort the joints into the roles of
            :func:`load` (then an ``azimuth`` joint is needed; with ``roles`` it is not).
    """
    model, visual, collision = _parse(text, str(path))
    _check_inertias(model, visual, str(path))
    if roles is None:
        tilt, passive = _joint_roles(model, path)
        azimuth = "azimuth"
    else:
        (tilt, passive), azimuth = roles, ""
    _check_axes(model, tilt, passive, str(path), azimuth=azimuth)
    uphill = _uphill(model, tilt[0], str(path))
    return (cls or Arm)(
        **extra,
        uphill=uphill,
        name=model.name,
        source=str(path),
        urdf=text,
        model=model,
        data=model.createData(),
        visual_model=visual,
        collision_model=collision,
        tilt_joints=tuple(tilt),
        azimuth=azimuth,
        passive_joints=tuple(passive),
    )


def _read_urdf(name_or_path) -> tuple[Path, str]:
    """The path and text of an embedded model's URDF or of a URDF file (``load``'s checks)."""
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
    return path, text


def _joint_roles(model: pin.Model, path: Path) -> tuple[tuple[str, ...], list[str]]:
    """The tilt joints and the passive joints of ``model`` (``load``'s checks of the roles)."""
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
    return tilt, passive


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
