"""Design for a payload (2.2, Ch. 6): brake margins, tilt drive, porthole fit and reach.

The thesis asks for about 18 kg at the end-effector (2.2); the prototypes carry brakes rated
50, 20 and 12 N m (hexapod4, 6.2; fixed3's pneumatic brakes are ours) and drive the tilt
through a 0.64 N m servo on a 100:1 harmonic drive, 64 N m (6.1).

:func:`check_design` checks a model against a payload:

* **Where the payload is.** A point mass ``payload_kg`` at the end-effector, the far end of the
  last link's longest box (:func:`~pin_snake.kinematics.tip_in_link`), added to the loaded model
  as it is (hexapod4 keeps its own 1.5 kg tool box).  :func:`propose_design` instead writes the
  payload into the spec as its :class:`~pin_snake.models.Payload` box, centred on that point.
* **Brakes.** The holding torque of a locked passive joint is its gravity torque,
  Pinocchio's ``computeGeneralizedGravity`` at the locked configuration with the tilt applied.
  Its worst case is searched over the workspace: the passive angles on a grid over [0, pi]
  (``Workspace.passive_steps`` values each), the tilt at its bound, both signs on a fixed axis
  and ``Workspace.directions`` directions (phi_x, phi_y) = bound (cos psi, sin psi) on the
  hexapod (the planners' bound on |(phi_x, phi_y)|), the azimuth at ``Workspace.azimuth``;
  then refined from the grid's worst point by L-BFGS-B over the passive angles (and psi).
  The margin is rating / worst torque.
* **Drive.** The tilt and azimuth joints' gravity torque over the same grid (level and at the
  bounds), and the inverse dynamics (``rnea``, arm locked, the drive's reflected inertia of
  :mod:`pin_snake.sim.drives` added) along a tilt tour: by default the three-segment sigmoid
  (4.9) 0 -> +bound -> -bound -> 0 in 4 s (eta 0.33/0.67, the tf of the convergence study),
  along each of 8 directions on the hexapod.  Against the URDF's effort and velocity on a
  fixed axis; on the hexapod, the six legs' forces and speeds (level-table wrench matrix of
  :func:`~pin_snake.sim.drives.hexapod_drive`, the legs carrying every body and the payload)
  against the :class:`~pin_snake.sim.drives.LegDrive`.
* **Porthole** (:func:`~pin_snake.models.porthole_margin`, <= 1 passes) and **reach**
  (:func:`~pin_snake.models.deployed_reach`); **coverage** of the bay's fasteners: a
  :class:`~pin_snake.task.coverage.CoverageReport`, or a callable of the spec (or arm)
  returning one or a fraction, else it is reported as not computed.

:func:`~pin_snake.task.design.propose_design` sizes brakes and drive from these checks.
"""

from __future__ import annotations

import itertools
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from .._checks import number
from ..errors import ModelError
from ..kinematics import Hexapod, tip_in_link
from ..model import Arm, load
from ..model.arm import EMBEDDED_MODELS, model_path
from ..models import ArmSpec, build_urdf, deployed_reach, porthole_margin
from ..sim.drives import GEAR_RATIO, ROTOR_INERTIA, LegDrive, _leg_wrench_matrix
from ..trajectory import SigmoidTilt

__all__ = [
    "Workspace",
    "BrakeCheck",
    "DriveCheck",
    "LegCheck",
    "DesignReport",
    "payload_model",
    "holding_torques",
    "check_design",
    "resolve",
]

#: gravity [m/s^2] (Pinocchio's default model gravity)
G = 9.81
#: tensile yield of 6061-T6 aluminium [Pa] (handbook value), the channels' material
YIELD_6061_T6 = 276e6
#: the tour's duration [s] and switching fractions: the sigmoid (4.9) of the convergence study
TOUR_TF, TOUR_ETA = 4.0, (0.33, 0.67)


@dataclass(frozen=True)
class Workspace:
    """Where the worst case is searched.

    Attributes:
        passive_steps: grid values of each passive angle over [0, pi] (>= 2).
        directions: tilt directions on the hexapod (>= 4); a fixed axis uses both signs.
        azimuth: the azimuth angle [rad] (the tilt is used with the azimuth still).
        refine: refine the grid's worst point by L-BFGS-B.
        tour_directions: directions of the tilt tour on the hexapod.
    """

    passive_steps: int = 13
    directions: int = 24
    azimuth: float = 0.0
    refine: bool = True
    tour_directions: int = 8


@dataclass(frozen=True)
class BrakeCheck:
    """One brake: its worst holding torque and the margin.

    Attributes:
        joint: the passive joint.
        rating: brake rating [N m] (the URDF's effort).
        holding: worst static holding torque over the workspace [N m].
        where_deg: the configuration of the worst case {joint: angle [deg]}.
        dynamic: peak torque on the locked joint along the tilt tour [N m].
        margin: rating / max(holding, dynamic).
    """

    joint: str
    rating: float
    holding: float
    where_deg: dict
    dynamic: float
    margin: float


@dataclass(frozen=True)
class DriveCheck:
    """One driven joint (tilt or azimuth): torque and speed needed against its drive.

    Attributes:
        joint: the joint.
        holding: worst gravity torque over the workspace, level and at the bounds [N m].
        where_deg: its configuration {joint: angle [deg]}.
        tour_torque: peak torque along the tilt tour [N m] (None for the azimuth).
        tour_rate: peak speed along the tour [rad/s] (None for the azimuth).
        effort, velocity: the URDF's limits [N m], [rad/s].
        margin: effort / max(holding, tour_torque).
    """

    joint: str
    holding: float
    where_deg: dict
    tour_torque: float | None
    tour_rate: float | None
    effort: float
    velocity: float
    margin: float


@dataclass(frozen=True)
class LegCheck:
    """The hexapod's legs along the workspace and the tour.

    Attributes:
        force: peak leg force [N]; force_limit: the leg's at rated torque [N].
        speed: peak leg speed [m/s]; speed_limit: the leg's at rated speed [m/s].
        leg: the leg drive checked.
    """

    force: float
    force_limit: float
    speed: float
    speed_limit: float
    leg: LegDrive

    @property
    def margin(self) -> float:
        """min(force_limit / force, speed_limit / speed)."""
        return min(self.force_limit / self.force, self.speed_limit / max(self.speed, 1e-12))


@dataclass(frozen=True)
class DesignReport:
    """What :func:`check_design` found.

    Attributes:
        model: the robot's name.
        payload_kg, placement: the payload added [kg] and where.
        margin: the margin asked for.
        tilt_bound: the tilt bound [rad].
        brakes, drives: one check per passive joint, per driven joint.
        legs: the hexapod's legs, or None on a fixed axis.
        tour: the tilt tour used.
        porthole_fit: max (x/a)^2 + (y/b)^2 of the folded arm (<= 1 passes), None without spec.
        reach_m: deployed reach [m], None without a spec.
        coverage: fraction of the bay's fasteners reached, None when not computed.
        mass_kg: mass of the moving bodies with the payload [kg].
    """

    model: str
    payload_kg: float
    placement: str
    margin: float
    tilt_bound: float
    brakes: tuple[BrakeCheck, ...]
    drives: tuple[DriveCheck, ...]
    legs: LegCheck | None
    tour: str
    porthole_fit: float | None
    reach_m: float | None
    coverage: float | None
    mass_kg: float

    @property
    def passes(self) -> bool:
        """Every brake, drive and leg meets the margin and the folded arm passes the porthole."""
        ok = all(b.margin >= self.margin for b in self.brakes)
        ok &= all(d.margin >= self.margin for d in self.drives)
        if self.legs is not None:
            ok &= self.legs.margin >= self.margin
        else:
            ok &= all(
                d.tour_rate is None or d.velocity >= self.margin * d.tour_rate for d in self.drives
            )
        return bool(ok and (self.porthole_fit is None or self.porthole_fit <= 1.0))

    def to_dict(self) -> dict:
        """JSON-able fields (angles in degrees)."""
        legs = None
        if self.legs is not None:
            lg = self.legs
            legs = {
                "force_N": lg.force,
                "force_limit_N": lg.force_limit,
                "speed_m_s": lg.speed,
                "speed_limit_m_s": lg.speed_limit,
                "rated_torque_Nm": lg.leg.rated_torque,
                "rated_speed_rpm": lg.leg.rated_speed,
                "margin": lg.margin,
            }
        return {
            "model": self.model,
            "payload_kg": self.payload_kg,
            "placement": self.placement,
            "margin": self.margin,
            "tilt_bound_deg": math.degrees(self.tilt_bound),
            "brakes": [_brake_dict(b) for b in self.brakes],
            "drives": [_drive_dict(d) for d in self.drives],
            "legs": legs,
            "tour": self.tour,
            "porthole_fit": self.porthole_fit,
            "reach_m": self.reach_m,
            "coverage": self.coverage,
            "coverage_computed": self.coverage is not None,
            "mass_kg": self.mass_kg,
            "passes": self.passes,
        }


def _fields(check, names: str) -> dict:
    """A check's fields as JSON: ``names`` lists attributes, ``attr:unit`` keyed ``attr_unit``."""
    out = {}
    for name in names.split():
        attr, _, unit = name.partition(":")
        out[f"{attr}_{unit}" if unit else attr] = getattr(check, attr)
    return out


def _brake_dict(b: BrakeCheck) -> dict:
    return _fields(b, "joint rating:Nm holding:Nm dynamic:Nm margin where_deg")


def _drive_dict(d: DriveCheck) -> dict:
    return _fields(
        d,
        "joint holding:Nm tour_torque:Nm tour_rate:rad_s effort:Nm velocity:rad_s margin where_deg",
    )


# --------------------------------------------------------------------------------------
# the model with its payload, and its gravity torques
# --------------------------------------------------------------------------------------
def resolve(spec_or_arm) -> tuple[ArmSpec | None, Arm]:
    """The spec (None if unknown) and the loaded arm of a spec, an arm, a name or a path.

    Args:
        spec_or_arm: an :class:`ArmSpec`, an :class:`Arm`, an embedded model's name, the path
            of a spec (``.json``) or of a URDF (``.urdf``).

    Raises:
        ModelError: an unknown name or a file that is neither.
    """
    if isinstance(spec_or_arm, ArmSpec):
        return spec_or_arm, _load_spec(spec_or_arm)
    if isinstance(spec_or_arm, Arm):
        return None, spec_or_arm
    key = str(spec_or_arm)
    if key in EMBEDDED_MODELS:
        return ArmSpec.from_json(model_path(key).with_suffix(".json").read_text()), load(key)
    path = Path(key)
    if path.suffix.lower() == ".json":
        if not path.is_file():
            raise ModelError(f"spec {key!r} is not a file")
        spec = ArmSpec.from_json(path.read_text())
        return spec, _load_spec(spec)
    return None, load(key)


def _load_spec(spec: ArmSpec) -> Arm:
    """The :class:`Arm` built from ``spec`` (its URDF written to a temporary folder)."""
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / f"{spec.name}.urdf"
        p.write_text(build_urdf(spec))
        return load(p)


def payload_model(arm: Arm, payload_kg: float) -> pin.Model:
    """A copy of the arm's model with a point mass at the end-effector.

    Args:
        arm: the loaded arm.
        payload_kg: the point mass [kg], at :func:`~pin_snake.kinematics.tip_in_link`.

    Returns:
        The Pinocchio model (the arm's own is unchanged).
    """
    model = pin.Model(arm.model)
    if payload_kg > 0:
        j, tip = tip_in_link(arm)
        model.inertias[j] = model.inertias[j] + pin.Inertia(
            float(payload_kg), np.asarray(tip, float), np.zeros((3, 3))
        )
    return model


class _Gravity:
    """The gravity torques of a model at named angles (one data buffer)."""

    def __init__(self, model: pin.Model):
        self.model, self.data = model, model.createData()
        self.idx = {model.names[j]: model.joints[j].idx_q for j in range(1, model.njoints)}

    def q(self, angles: dict) -> np.ndarray:
        q = pin.neutral(self.model)
        for name, v in angles.items():
            q[self.idx[name]] = v
        return q

    def __call__(self, angles: dict) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, self.q(angles)).copy()


def holding_torques(model: pin.Model, angles: dict) -> dict[str, float]:
    """Gravity torque of every joint of ``model`` at ``angles`` (the torque a lock must hold).

    Args:
        model: a Pinocchio model (for example :func:`payload_model`).
        angles: {joint name: angle [rad]}; joints not named at 0.

    Returns:
        {joint name: torque [N m]} (the generalized gravity, sign as Pinocchio's).
    """
    gr = _Gravity(model)
    g = gr(angles)
    return {name: float(g[i]) for name, i in gr.idx.items()}


def _tilt_of(arm: Arm, bound: float, psi: float) -> dict:
    """Tilt angles at ``bound`` along psi (a fixed axis: the sign of cos psi)."""
    if len(arm.tilt_joints) == 1:
        return {arm.tilt_joints[0]: math.copysign(bound, math.cos(psi))}
    return {arm.tilt_joints[0]: bound * math.cos(psi), arm.tilt_joints[1]: bound * math.sin(psi)}


def _psis(arm: Arm, ws: Workspace) -> np.ndarray:
    if len(arm.tilt_joints) == 1:
        return np.array([0.0, math.pi])
    return np.linspace(0.0, 2 * math.pi, ws.directions, endpoint=False)


# --------------------------------------------------------------------------------------
# the worst case over the workspace
# --------------------------------------------------------------------------------------
def _scan(arm: Arm, gr: _Gravity, ws: Workspace, bound: float, keep: int = 4) -> dict:
    """Grid search: {joint: the ``keep`` largest (|torque|, passive angles, psi or None)}.

    psi None is the level arm; the candidates are distinct grid points, largest first.
    """
    grid = np.linspace(0.0, math.pi, ws.passive_steps)
    tilts = [(None, {k: 0.0 for k in arm.tilt_joints})]
    tilts += [(psi, _tilt_of(arm, bound, psi)) for psi in _psis(arm, ws)]
    joints = (*arm.tilt_joints, arm.azimuth, *arm.passive_joints)
    cols = [gr.idx[j] for j in joints]
    points, values = [], []
    for th in itertools.product(grid, repeat=len(arm.passive_joints)):
        angles = dict(zip(arm.passive_joints, th, strict=True))
        angles[arm.azimuth] = ws.azimuth
        for psi, tilt in tilts:
            values.append(np.abs(gr({**angles, **tilt}))[cols])
            points.append((th, psi))
    values = np.array(values)
    out = {}
    for k, j in enumerate(joints):
        top = np.argsort(-values[:, k], kind="stable")[:keep]
        out[j] = [(float(values[i, k]), *points[i]) for i in top]
    return out


def _refine(arm, gr, ws, bound, joint, starts) -> tuple[float, dict]:
    """Refine one joint's worst case from each grid candidate by L-BFGS-B; (|torque|, angles)."""
    return max((_refine_one(arm, gr, ws, bound, joint, s) for s in starts), key=lambda r: r[0])


def _refine_one(arm, gr, ws, bound, joint, start) -> tuple[float, dict]:
    value, th, psi = start
    passive = arm.passive_joints
    moving_psi = psi is not None and len(arm.tilt_joints) == 2
    fixed_psi = psi

    def angles_of(x):
        a = dict(zip(passive, x[: len(passive)], strict=True))
        a[arm.azimuth] = ws.azimuth
        if psi is None:
            a.update({k: 0.0 for k in arm.tilt_joints})
        else:
            a.update(_tilt_of(arm, bound, x[-1] if moving_psi else fixed_psi))
        return a

    x0 = np.array([*th, *([psi] if moving_psi else [])], float)
    i = gr.idx[joint]
    if ws.refine:
        bounds = [(0.0, math.pi)] * len(passive) + ([(None, None)] if moving_psi else [])
        res = minimize(lambda x: -abs(gr(angles_of(x))[i]), x0, method="L-BFGS-B", bounds=bounds)
        if -res.fun > value:
            value, x0 = float(-res.fun), res.x
    return value, angles_of(x0)


def _deg(angles: dict) -> dict:
    return {k: round(math.degrees(v), 3) for k, v in angles.items()}


# --------------------------------------------------------------------------------------
# the tilt tour and the legs
# --------------------------------------------------------------------------------------
def _tours(arm: Arm, bound: float, ws: Workspace, tour) -> list:
    if tour is not None:
        return [tour]
    if len(arm.tilt_joints) == 1:
        return [SigmoidTilt(bound, -bound, TOUR_TF, *TOUR_ETA)]
    psis = np.linspace(0.0, 2 * math.pi, ws.tour_directions, endpoint=False)
    return [
        SigmoidTilt(bound, -bound, TOUR_TF, *TOUR_ETA, direction=(math.cos(p), math.sin(p)))
        for p in psis
    ]


def _tour_samples(arm, model, configs, tours, armature, n=201):
    """(joint torques (k, nv), tilt rates (k, n_tilt)) along every tour at every configuration.

    The arm is locked (rnea with the passive and azimuth joints at rest), the tilt joints
    follow the tour, their torque includes the drive's reflected inertia ``armature``.
    """
    data = model.createData()
    gr = _Gravity(model)
    tilt_idx = [gr.idx[t] for t in arm.tilt_joints]
    taus, rates = [], []
    for tour in tours:
        for t in np.linspace(0.0, tour.duration, n):
            phi, dphi, ddphi = (np.atleast_1d(x) for x in tour.evaluate(t))
            v, a = np.zeros(model.nv), np.zeros(model.nv)
            v[tilt_idx], a[tilt_idx] = dphi, ddphi
            for angles in configs:
                q = gr.q({**angles, **dict(zip(arm.tilt_joints, phi, strict=True))})
                tau = pin.rnea(model, data, q, v, a).copy()
                tau[tilt_idx] += armature * ddphi
                taus.append(tau)
            rates.append(dphi)
    return np.array(taus), np.array(rates)


def _leg_peaks(hexapod, weight, tilt_torques, tilt_rates) -> tuple[float, float]:
    """Peak leg force [N] (weight at the pivot plus the tilt moments) and leg speed [m/s]."""
    a, jac = _leg_wrench_matrix(hexapod)
    w = np.zeros((len(tilt_torques), 6))
    w[:, 2] = weight
    w[:, 3:5] = tilt_torques
    forces = np.linalg.solve(a, w.T)
    speeds = jac @ np.asarray(tilt_rates).T
    return float(np.abs(forces).max()), float(np.abs(speeds).max())


def _check_inputs(payload_kg, margin, tilt_bound, spec_bound) -> tuple[float, float, float]:
    payload_kg = number("payload_kg", payload_kg, "kg", lo=0.0)
    margin = number("margin", margin, lo=1.0)
    bound = spec_bound if tilt_bound is None else tilt_bound
    bound = number("tilt_bound", bound, "rad", lo=0.0, hi=math.pi / 2, lo_open=True, hi_open=True)
    return payload_kg, margin, bound


# --------------------------------------------------------------------------------------
# the check
# --------------------------------------------------------------------------------------
def check_design(
    spec_or_arm,
    payload_kg: float,
    *,
    tilt_bound: float | None = None,
    margin: float = 1.0,
    workspace: Workspace | None = None,
    tour=None,
    leg: LegDrive | None = None,
    coverage=None,
) -> DesignReport:
    """Check a model against a payload: brakes, drive, porthole fit, reach (module docstring).

    Args:
        spec_or_arm: an :class:`ArmSpec`, an :class:`Arm`, an embedded model's name or the
            path of a spec (.json) or URDF (.urdf).
        payload_kg: point mass at the end-effector [kg], >= 0 (0: the model as it is).
        tilt_bound: the tilt bound [rad] (default: the model's tilt limit).
        margin: the margin asked for (>= 1): a check passes when capacity / need >= margin.
        workspace: where the worst case is searched (:class:`Workspace`).
        tour: a tilt trajectory (``evaluate(t)``, ``duration``), default the sigmoid tour.
        leg: the hexapod's leg drive (default :class:`~pin_snake.sim.drives.LegDrive`).
        coverage: a :class:`~pin_snake.task.coverage.CoverageReport`, or ``coverage(spec or
            arm)`` returning one or the fraction reached; None: not computed (reported so).

    Returns:
        The :class:`DesignReport`.

    Raises:
        RangeError: a negative payload, a margin < 1, a tilt bound outside (0, pi/2).
        ModelError: an unknown model.
    """
    spec, arm = resolve(spec_or_arm)
    lo, hi = arm.limits(arm.tilt_joints[0])
    own = min(-lo, hi) if spec is None else spec.tilt_limit
    payload_kg, margin, bound = _check_inputs(payload_kg, margin, tilt_bound, own)
    ws = workspace or Workspace()
    model = payload_model(arm, payload_kg)
    gr = _Gravity(model)
    best = _scan(arm, gr, ws, bound)
    worst = {j: _refine(arm, gr, ws, bound, j, best[j]) for j in best}
    mass = sum(model.inertias[j].mass for j in range(1, model.njoints))
    hexapod = len(arm.tilt_joints) == 2
    leg = leg or LegDrive()
    if hexapod:
        from ..sim.drives import hexapod_drive

        drive = hexapod_drive(Hexapod(), leg, mass)
        armature, t_eff, t_vel = drive.armature, drive.effort, drive.velocity
    else:
        i = gr.idx[arm.tilt_joints[0]]
        armature = np.array([GEAR_RATIO**2 * ROTOR_INERTIA])
        t_eff, t_vel = model.effortLimit[[i]], model.velocityLimit[[i]]
    tours = _tours(arm, bound, ws, tour)
    configs = [worst[j][1] for j in worst]
    configs = [{k: v for k, v in c.items() if k not in arm.tilt_joints} for c in configs]
    taus, rates = _tour_samples(arm, model, configs, tours, armature)
    brakes = _brake_checks(arm, model, gr, worst, taus, configs)
    drives = _drive_checks(arm, model, gr, worst, taus, rates, t_eff, t_vel)
    legs = None
    if hexapod:
        static = [gr(worst[t][1])[[gr.idx[k] for k in arm.tilt_joints]] for t in arm.tilt_joints]
        tilt_tau = np.vstack([taus[:, [gr.idx[k] for k in arm.tilt_joints]], *static])
        force, speed = _leg_peaks(Hexapod(), mass * G, tilt_tau, rates)
        legs = LegCheck(force, leg.force_limit, speed, leg.speed_limit, leg)
    cov = coverage(spec if spec is not None else arm) if callable(coverage) else coverage
    name = "sigmoid (4.9) 0 -> +bound -> -bound -> 0 in 4 s, eta 0.33/0.67"
    if hexapod:
        name += f", along {ws.tour_directions} directions"
    return DesignReport(
        model=arm.name,
        payload_kg=payload_kg,
        placement="point mass at the end-effector (kinematics.tip_in_link)",
        margin=margin,
        tilt_bound=bound,
        brakes=brakes,
        drives=drives,
        legs=legs,
        tour=name if tour is None else type(tour).__name__,
        porthole_fit=None if spec is None else porthole_margin(spec),
        reach_m=None if spec is None else deployed_reach(spec),
        coverage=None if cov is None else float(getattr(cov, "fraction", cov)),
        mass_kg=float(mass),
    )


def _brake_checks(arm, model, gr, worst, taus, configs) -> tuple[BrakeCheck, ...]:
    out = []
    for j in arm.passive_joints:
        value, where = worst[j]
        dyn = float(np.abs(taus[:, gr.idx[j]]).max())
        rating = float(model.effortLimit[gr.idx[j]])
        need = max(value, dyn)
        out.append(BrakeCheck(j, rating, value, _deg(where), dyn, rating / need))
    return tuple(out)


def _drive_checks(arm, model, gr, worst, taus, rates, t_eff, t_vel) -> tuple[DriveCheck, ...]:
    out = []
    for k, j in enumerate(arm.tilt_joints):
        value, where = worst[j]
        peak = float(np.abs(taus[:, gr.idx[j]]).max())
        rate = float(np.abs(rates[:, k]).max())
        e, v = float(t_eff[k]), float(t_vel[k])
        m = min(e / max(value, peak), v / max(rate, 1e-12))
        out.append(DriveCheck(j, value, _deg(where), peak, rate, e, v, m))
    value, where = worst[arm.azimuth]
    i = gr.idx[arm.azimuth]
    e, v = float(model.effortLimit[i]), float(model.velocityLimit[i])
    out.append(DriveCheck(arm.azimuth, value, _deg(where), None, None, e, v, e / max(value, 1e-12)))
    return tuple(out)
