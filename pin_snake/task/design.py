"""Design for a payload (2.2, Ch. 6): the smallest brakes and drive for a payload and a margin.

The checks are :mod:`pin_snake.task.design_check` (re-exported here); :func:`propose_design`
sizes the smallest brakes and drive that meet a margin on them. No brake catalogue could be
verified here, so the brake rating is continuous (rounded up to a whole N m) and the pin unit
scales from hexapod4's 50 N m unit (1.2 kg, radius 30 mm): brake mass ~ T^0.66 (the least-
squares fit through hexapod4's three pin units, 50/20/12 N m at 1.2/0.7/0.45 kg) and radius ~
T^(1/3) (a friction disc's torque at a fixed pressure grows as r^3): :class:`BrakeScaling`,
values ours. The heavier brakes load the joints inboard, so the sizing is repeated to a fixed
point. The channels are checked in bending (the moment of everything outboard of each link's
proximal pin, arm horizontal, against 6061-T6's 276 MPa yield divided by the margin); a wall
that fails grows in 0.5 mm steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from .._checks import number
from ..errors import ModelError, RangeError
from ..kinematics import Hexapod
from ..models import ArmSpec, Payload, deployed_reach, porthole_margin
from ..sim.drives import GEAR_RATIO, LegDrive
from . import design_check as _design_check
from .design_check import (  # noqa: F401  (the checks, re-exported: design_check.__all__)
    YIELD_6061_T6,
    BrakeCheck,
    DesignReport,
    DriveCheck,
    G,
    LegCheck,
    Workspace,
    _load_spec,
    check_design,
    holding_torques,
    payload_model,
    resolve,
)

#: the checks' names, re-exported, and the proposal's
__all__ = [
    *_design_check.__all__,
    "BrakeScaling",
    "Proposal",
    "propose_design",
    "payload_at_tip",
    "bending_stress",
]


# --------------------------------------------------------------------------------------
# the proposal
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BrakeScaling:
    """Pin unit (brake, encoder, bearing) of a brake rating: a scaling of hexapod4's (ours).

    Continuous, no catalogue: mass = ref_mass (T / ref_torque)^mass_exponent and radius =
    ref_radius (T / ref_torque)^radius_exponent; ratings rounded up to ``step``.

    Attributes:
        ref_torque: [N m]; ref_mass: brake mass at it [kg]; ref_radius: [m].
        mass_exponent, radius_exponent: dimensionless.
        step: rating increment [N m].
    """

    ref_torque: float = 50.0
    ref_mass: float = 1.2
    mass_exponent: float = 0.66
    ref_radius: float = 0.03
    radius_exponent: float = 1.0 / 3.0
    step: float = 1.0

    def rating(self, need: float) -> float:
        """The smallest rating [N m] >= ``need`` on the ``step`` grid."""
        return self.step * math.ceil(need / self.step - 1e-9)

    def mass(self, rating: float) -> float:
        """Brake mass [kg] of ``rating`` [N m]."""
        return self.ref_mass * (rating / self.ref_torque) ** self.mass_exponent

    def radius(self, rating: float) -> float:
        """Pin-unit radius [m] of ``rating`` [N m]."""
        return self.ref_radius * (rating / self.ref_torque) ** self.radius_exponent


@dataclass(frozen=True)
class Proposal:
    """What :func:`propose_design` proposes.

    Attributes:
        spec: the proposed spec (the payload as its Payload box at the end-effector).
        original: the spec it started from.
        payload_kg, margin: as asked.
        leg: the hexapod's proposed leg drive, None on a fixed axis.
        check: :func:`check_design` of the proposal while sizing.
        recheck: :func:`check_design` of the URDF generated from the spec's JSON, loaded, on a
            finer workspace (19 values per passive angle, 36 directions).
        stress: {link: (bending stress [Pa], allowable [Pa] = yield / margin)}, arm extended.
        iterations: sizing rounds to the fixed point.
    """

    spec: ArmSpec
    original: ArmSpec
    payload_kg: float
    margin: float
    leg: LegDrive | None
    check: DesignReport
    recheck: DesignReport
    stress: dict = field(default_factory=dict)
    iterations: int = 0

    def to_dict(self) -> dict:
        """JSON-able summary: the changes, their cost in mass and fit, and both checks."""
        from ..models import link_mass_properties

        def masses(spec):
            mp = link_mass_properties(spec)
            return {f"link{i}": mp[f"link{i}"].mass for i in range(1, spec.n_links + 1)}

        before, after = masses(_without_payload(self.original)), masses(_without_payload(self.spec))
        joints = []
        for j, (a, b) in enumerate(zip(self.original.joints, self.spec.joints, strict=True), 2):
            joints.append(
                {
                    "joint": f"joint{j}",
                    "rating_Nm": [a.brake_rating, b.brake_rating],
                    "brake_mass_kg": [a.brake_mass, b.brake_mass],
                    "radius_m": [a.radius, b.radius],
                }
            )
        return {
            "name": self.spec.name,
            "payload_kg": self.payload_kg,
            "margin": self.margin,
            "iterations": self.iterations,
            "brakes": joints,
            "walls_m": [
                [a.wall, b.wall]
                for a, b in zip(self.original.channels, self.spec.channels, strict=True)
            ],
            "drive_effort_Nm": [self.original.drive_effort, self.spec.drive_effort],
            "drive_velocity_rad_s": [self.original.drive_velocity, self.spec.drive_velocity],
            "motor_torque_Nm": self.spec.drive_effort / GEAR_RATIO,
            "leg_rated_torque_Nm": None if self.leg is None else self.leg.rated_torque,
            "leg_rated_speed_rpm": None if self.leg is None else self.leg.rated_speed,
            "link_mass_kg": {k: [before[k], after[k]] for k in before},
            "arm_mass_kg": [sum(before.values()), sum(after.values())],
            "porthole_fit": [porthole_margin(self.original), porthole_margin(self.spec)],
            "stress_MPa": {k: [s / 1e6, a / 1e6] for k, (s, a) in self.stress.items()},
            "check": self.check.to_dict(),
            "recheck": self.recheck.to_dict(),
            "passes": self.recheck.passes,
        }


def _without_payload(spec: ArmSpec) -> ArmSpec:
    return replace(spec, payload=None)


def payload_at_tip(spec: ArmSpec, payload_kg: float) -> ArmSpec:
    """``spec`` with its payload box replaced by ``payload_kg`` centred on the end-effector.

    The box keeps the spec's payload size (else 0.08 x 0.05 x 0.05 m); its centre is at the
    last channel's far end, ``length + end_margin`` from the last pin (the x of
    :func:`~pin_snake.kinematics.tip_in_link`), so half of it overhangs the tip as a tool does.
    """
    size = spec.payload.size if spec.payload is not None else (0.08, 0.05, 0.05)
    pos = spec.channels[-1].length + spec.end_margin
    return replace(spec, payload=Payload(mass=float(payload_kg), size=tuple(size), position=pos))


def _section_modulus(c) -> float:
    """Elastic section modulus [m^3] of a C-channel about its horizontal axis (web vertical)."""
    h, b, t = c.web, c.leg, c.wall
    flange = (b - t) * t**3 / 12 + (b - t) * t * (h / 2 - t / 2) ** 2
    return (t * h**3 / 12 + 2 * flange) / (h / 2)


def bending_stress(spec: ArmSpec) -> dict[str, float]:
    """Bending stress [Pa] at each link's proximal pin, the arm extended and level.

    The moment is g times the mass outboard of the pin times the horizontal distance of its
    centre of mass (Pinocchio's subtree centres of mass); link 1's is taken about the mast.
    """
    arm = _load_spec(spec)
    model, data = arm.model, arm.model.createData()
    q = arm.configuration({p: math.pi for p in arm.passive_joints})
    pin.centerOfMass(model, data, q, True)
    pin.forwardKinematics(model, data, q)
    out = {}
    roots = [arm.azimuth, *arm.passive_joints]
    for i, name in enumerate(roots, start=1):
        j = arm.joint_id(name)
        lever = (data.com[j] - data.oMi[j].translation)[:2]
        moment = G * data.mass[j] * float(np.linalg.norm(lever))
        out[f"link{i}"] = moment / _section_modulus(spec.channels[i - 1])
    return out


def _resize(spec, report, margin, scaling, leg):
    """One sizing round: brakes, drive and (hexapod) legs for ``report``'s needs."""
    joints = list(spec.joints)
    for k, b in enumerate(report.brakes):
        r = scaling.rating(margin * max(b.holding, b.dynamic))
        joints[k] = replace(
            joints[k], brake_rating=r, brake_mass=scaling.mass(r), radius=scaling.radius(r)
        )
    need = max(max(d.holding, d.tour_torque or 0.0) for d in report.drives)
    rate = max(d.tour_rate or 0.0 for d in report.drives)
    spec = replace(
        spec,
        joints=tuple(joints),
        drive_effort=scaling.rating(margin * need),
        drive_velocity=max(spec.drive_velocity, margin * rate),
    )
    if report.legs is not None:
        leg = _size_legs(report, margin, leg)
    return spec, leg


def _size_legs(report: DesignReport, margin: float, leg: LegDrive) -> LegDrive:
    """The smallest leg motor (0.01 N m steps) whose legs and per-axis limits meet ``margin``.

    The combined leg force (:class:`LegCheck`) and each tilt axis' torque limit of
    :func:`~pin_snake.sim.drives.hexapod_drive` (the one the simulator clips at).
    """
    from ..sim.drives import hexapod_drive

    lg = report.legs
    torque = margin * lg.force * leg.lead / (2 * math.pi * leg.efficiency)
    speed = margin * lg.speed / leg.lead * 60.0
    leg = replace(
        leg, rated_torque=math.ceil(torque * 100) / 100, rated_speed=max(leg.rated_speed, speed)
    )
    need = np.array([margin * max(d.holding, d.tour_torque) for d in report.drives[:2]])
    while np.any(hexapod_drive(Hexapod(), leg, report.mass_kg).effort < need):
        leg = replace(leg, rated_torque=round(leg.rated_torque + 0.01, 2))
    return leg


def _grow_walls(spec: ArmSpec, margin: float) -> tuple[ArmSpec, dict]:
    """Thicken each channel whose bending stress exceeds yield / margin (0.5 mm steps)."""
    allow = YIELD_6061_T6 / margin
    for _ in range(40):
        stress = bending_stress(spec)
        bad = [int(k[4:]) for k, s in stress.items() if s > allow]
        if not bad:
            return spec, {k: (s, allow) for k, s in stress.items()}
        for i in bad:
            spec = spec.with_channel(i, wall=spec.channels[i - 1].wall + 0.0005)
    raise RangeError(
        f"the channels cannot carry the payload at margin {margin}: walls grow past 20 mm"
    )


def propose_design(
    spec,
    payload_kg: float,
    margin: float = 1.5,
    *,
    scaling: BrakeScaling | None = None,
    workspace: Workspace | None = None,
    max_iter: int = 10,
) -> Proposal:
    """The smallest brakes and drive that carry ``payload_kg`` at the end-effector with ``margin``.

    Args:
        spec: an :class:`ArmSpec`, an embedded model's name or a spec's path.
        payload_kg: the payload [kg] (>= 0), written as the spec's Payload box at the tip.
        margin: capacity / need of every brake, drive and leg (>= 1).
        scaling: the brakes' pin units (:class:`BrakeScaling`).
        workspace: the sizing's workspace (the re-check uses a finer one).
        max_iter: sizing rounds at most.

    Returns:
        The :class:`Proposal`, re-checked on the URDF generated from its JSON.

    Raises:
        RangeError: a negative payload, a margin < 1, or channels that cannot be made strong
            enough.
        ModelError: a model without a spec.
    """
    original, _ = resolve(spec)
    if original is None:
        raise ModelError(f"{spec!r}: a proposal needs the arm's spec (.json), not only a URDF")
    payload_kg = number("payload_kg", payload_kg, "kg", lo=0.0)
    margin = number("margin", margin, lo=1.0)
    scaling = scaling or BrakeScaling()
    ws = workspace or Workspace()
    leg = LegDrive() if original.tilt == "hexapod" else None
    design = payload_at_tip(original, payload_kg)
    it = 0
    while it < max_iter:
        it += 1
        design, stress = _grow_walls(design, margin)
        report = check_design(design, 0.0, margin=margin, workspace=ws, leg=leg)
        new, leg = _resize(design, report, margin, scaling, leg or LegDrive())
        leg = leg if original.tilt == "hexapod" else None
        if new == design:
            break
        design = new
    report = check_design(design, 0.0, margin=margin, workspace=ws, leg=leg)
    fine = replace(ws, passive_steps=19, directions=36)
    generated = ArmSpec.from_json(design.to_json())
    recheck = check_design(
        _load_spec(generated),
        0.0,
        margin=margin,
        workspace=fine,
        leg=leg,
        tilt_bound=generated.tilt_limit,
    )
    recheck = replace(
        recheck, porthole_fit=porthole_margin(generated), reach_m=deployed_reach(generated)
    )
    return Proposal(design, original, payload_kg, margin, leg, report, recheck, stress, it)
