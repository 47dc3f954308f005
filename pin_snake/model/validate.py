"""Validation of a URDF on load: the XML's numbers, inertias, joint types, axes and limits."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import ModelError


def _floats(text: str | None, n: int, what: str, source: str) -> list[float]:
    try:
        vals = [float(x) for x in (text or "").split()]
    except ValueError:
        vals = []
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ModelError(f"URDF {source}: {what} = {text!r} must be {n} finite number(s)")
    return vals


def _validate_xml(urdf_text: str, source: str) -> None:
    """Per-link and per-joint checks on the URDF text, naming the link or joint and the value.

    Masses, inertias (finite, positive definite, the triangle inequality of the principal
    moments), origins, joint types and limits.  Pinocchio merges the links behind fixed
    joints, so these are checked on the file itself.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ModelError(f"cannot parse URDF {source}: {exc}") from exc
    for link in root.iter("link"):
        _check_link(link, source)
    for joint in root.iter("joint"):
        _check_joint(joint, source)


def _check_link(link, source: str) -> None:
    """The mass, centre of mass and inertia of one ``<link>`` element (``_validate_xml``)."""
    name = link.get("name", "?")
    inertial = link.find("inertial")
    if inertial is None:
        return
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


def _check_joint(joint, source: str) -> None:
    """The origin, type and limits of one ``<joint>`` element (``_validate_xml``)."""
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
                f"URDF {source}: joint {name!r} has reversed limits: lower {lo} > upper {hi} rad"
            )
        if role and lo == hi:
            raise ModelError(
                f"URDF {source}: joint {name!r} has an empty range: lower = upper = {lo} rad "
                "(a joint that cannot move)"
            )


def _check_axes(model: pin.Model, tilt, passive, source: str, azimuth: str = "azimuth") -> None:
    """Tilt axes horizontal, azimuth and passive axes along the link-plane normal (z).

    No azimuth joint is checked if ``azimuth`` is empty.
    """
    data = model.createData()
    q = pin.neutral(model)
    for name in (*tilt, *((azimuth,) if azimuth else ()), *passive):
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
    _restore_inertias(model, urdf_text)
    return model, visual, collision


def _restore_inertias(model: pin.Model, urdf_text: str) -> None:
    """The bodies' inertias as if the URDF had no massless leaf links on fixed joints.

    Pinocchio's parser appends even a massless link (the ``tool`` frame) to its parent body,
    and that sum rounds the parent's centre of mass in its last bit (``c m / m``); the
    frames stay, the inertias are taken from the file without those links, bit for bit.
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(urdf_text)
    parents = {
        j.find("parent").get("link") for j in root.iter("joint") if j.find("parent") is not None
    }
    leaves = set()
    for link in root.findall("link"):
        name = link.get("name")
        bare = not any(link.find(t) is not None for t in ("inertial", "visual", "collision"))
        if bare and name not in parents:
            leaves.add(name)
    fixed = [
        j
        for j in root.findall("joint")
        if j.get("type") == "fixed"
        and j.find("child") is not None
        and j.find("child").get("link") in leaves
    ]
    if not fixed:
        return
    for j in fixed:
        root.remove(j)
    for link in root.findall("link"):
        if link.get("name") in {j.find("child").get("link") for j in fixed}:
            root.remove(link)
    plain = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    if plain.njoints == model.njoints:
        for j in range(model.njoints):
            model.inertias[j] = plain.inertias[j]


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


def _joint_axis(model: pin.Model, data: pin.Data, q: np.ndarray, j: int) -> np.ndarray:
    """World direction of revolute joint ``j``'s axis at ``q`` (angular part of its Jacobian)."""
    pin.computeJointJacobians(model, data, q)
    col = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.WORLD)[3:, model.joints[j].idx_v]
    norm = float(np.linalg.norm(col))
    if not norm > 1e-9:
        raise ModelError(f"joint {model.names[j]!r} has a zero axis (it turns about nothing)")
    return col / norm
