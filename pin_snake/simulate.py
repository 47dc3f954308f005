"""The "actual system" of Fig. 5-6: the exact arm plus brakes, friction, cables, sensors and
actuator limits, on which every plan and controller is judged.

What it simulates
-----------------
* The full arm of a loaded model.  Only the joints that currently move are integrated: the
  tilt joint(s) and every passive joint whose brake is released and which is not stuck.
  Everything else is locked at its current angle (a reduced Pinocchio model per phase).
* The tilt is servoed by the computed-torque law (3.7) with the error feedback of (D.1),
  ``phi_ddot = phi_ddot_d - 2 lam (phi_dot - phi_dot_d) - lam^2 (phi - phi_d)``, computed by a
  digital servo on the *nominal* model from the *measured* state, held constant over each
  control period (zero-order hold) and saturated at the drive's torque and speed (0.64 N m
  motor through a 100:1 harmonic drive: 64 N m; 3000 rpm / 100 = 3.14 rad/s).  For a
  trajectory the feedforward is the period's mean acceleration (dphi_d(t + dt) - dphi_d(t)) / dt,
  which removes the lag a held phiddot_d(t) would cause.
* Passive joints feel viscous friction, Coulomb friction with stiction, and a cable/hose torque
  (a spring and damper about a rest angle).  A brake is the same friction law with the brake's
  rating as its static and kinetic level: a brake engaged on a moving joint stops it at once
  (a plastic, momentum-consistent impulse; the kinetic energy lost is recorded), and a holding
  torque above the rating makes it slip until it sticks again.  The joint limits [0, pi] are
  end stops (plastic impacts).
* The plant may differ from the model the controller uses (masses and centres of mass off by
  a given fraction, seeded).  The controller sees only quantized encoder angles (1000 pulses x 4
  per revolution on the passive joints, 2500 x 4 x 100 on the tilt motors), a noisy tilt sensor,
  and velocities estimated by a low-pass filtered difference of those.

With ``servo="ideal"`` the tilt instead follows the error dynamics of (D.1) exactly and
continuously (the cascade of Appendix D with a perfect inner loop: the tilt is the
pseudo-input of (3.6)); the free links follow (3.14) and the tilt torque (3.7) is recorded
(a torque beyond the drive's rating is reported, not enforced).

Integration
-----------
Fixed-step classical Runge-Kutta (RK4) with one or more steps per control period.  The
dynamics between events are smooth (the servo torque is constant over a period, the Coulomb
direction is fixed while a joint slips), and the links' time scales (1/sqrt(A sin phi) of
seconds, the servo's 1/lam of tens of ms) are far above a 1 ms step, so RK4's global error is
about 1e-10 rad; an adaptive integrator would only add restarts at every control tick.
Events are not stepped over: velocity zero crossings (stick, brake-at-rest), end stops and
breakaways are found inside the step on the cubic Hermite interpolant of the step (brentq,
1e-12 s), the step is redone up to the event, the event is applied, and integration goes on
from there with the same held torque.  Scheduled brake events split the step at their time.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.optimize import brentq

from .approximate import ModulatedPendulum
from .errors import DataError, JointNameError, PinSnakeError, RangeError
from .model import Arm, Subsystem

__all__ = [
    "Effects",
    "BrakeEvent",
    "Measurement",
    "Move",
    "SimulationResult",
    "Simulator",
    "simulate",
    "simulate_sequence",
    "contraction",
]

TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------
# configuration
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Effects:
    """Unmodelled effects of the actual system.  ``Effects()`` has plausible values;
    ``Effects.ideal()`` switches every one off (the nominal model, exact sensors).

    Attributes:
        viscous: viscous friction b_v at each passive joint [N m s] (0.2, 6.1.1).
        coulomb: kinetic Coulomb friction at each passive joint [N m].
        stiction: breakaway torque at each passive joint [N m] (>= coulomb).
        hose_stiffness: cable/hose spring about ``hose_rest`` [N m/rad].

            The defaults of these three are sized against the thesis's experiments: a 1 deg
            tilt gives link 2 of fixed3 (joint 3 at 30 deg) a gravity torque of about
            M g r sin(theta) sin(1 deg) = 0.04 N m at 35 deg, and the thesis's 1.1 deg plans land
            within 1 deg (6.1.1) while its feedback converges in 2.5-6.5 s (6.1.2), so the
            unmodelled torques must be a small fraction of that: here stiction plus hose at
            35 deg is 0.003 N m (8 %).  (Earlier values ten times larger, 78 %, let no
            1 deg plan move the link as far as the thesis's did.)
        hose_damping: cable/hose damping [N m s/rad].
        hose_rest: rest angle of the hose spring [rad].
        mass_error: the plant's masses differ from the nominal model's by up to this fraction
            (seeded, uniform in +-mass_error per body).
        com_error: the plant's centres of mass are scaled by up to 1 +- com_error (seeded).
        encoder_counts: counts per revolution of the passive joints' encoders (None: exact):
            the thesis's 1000 pulses/rev read in quadrature (x4), as the tilt encoders are.
            Read x1 (1000), one count is 0.36 deg, and no correction of 4.1.4 or feedback can
            confirm the 0.1 deg the issues ask for.
        tilt_encoder_counts: counts per revolution of the tilt joints: the 2500-line encoder
            usual on an AC servo of the prototypes' kind, read in quadrature (x4), through the
            100:1 harmonic drive (the thesis gives 1000 pulses/rev only for the joints).
        tilt_noise: standard deviation of the tilt sensor's noise [rad].
        velocity_cutoff: cutoff of the velocity estimator's low-pass filter [Hz] (None: the
            controller is given the exact velocities).
        seed: seed of every random draw (plant perturbation, noise).
    """

    viscous: float = 0.2
    coulomb: float = 0.001
    stiction: float = 0.002
    hose_stiffness: float = 0.002
    hose_damping: float = 0.0
    hose_rest: float = 0.0
    mass_error: float = 0.05
    com_error: float = 0.05
    encoder_counts: int | None = 4000
    tilt_encoder_counts: int | None = 1_000_000
    tilt_noise: float = math.radians(0.01)
    velocity_cutoff: float | None = 20.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in (
            "viscous",
            "coulomb",
            "stiction",
            "hose_stiffness",
            "hose_damping",
            "mass_error",
            "com_error",
            "tilt_noise",
        ):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise RangeError(f"Effects.{name} = {v!r} must be >= 0 and finite")
        if self.stiction < self.coulomb:
            raise RangeError(
                f"Effects.stiction = {self.stiction} N m must be >= coulomb = {self.coulomb} N m"
            )
        if self.mass_error >= 1:
            raise RangeError(f"Effects.mass_error = {self.mass_error} must be < 1")
        for name in ("encoder_counts", "tilt_encoder_counts"):
            v = getattr(self, name)
            if v is not None and not (int(v) == v and v > 0):
                raise RangeError(f"Effects.{name} = {v!r} must be a positive integer or None")
        if self.velocity_cutoff is not None and not self.velocity_cutoff > 0:
            raise RangeError(f"Effects.velocity_cutoff = {self.velocity_cutoff!r} Hz must be > 0")

    @classmethod
    def ideal(cls) -> Effects:
        """The nominal model with exact sensors and no friction."""
        return cls(
            viscous=0.0,
            coulomb=0.0,
            stiction=0.0,
            hose_stiffness=0.0,
            hose_damping=0.0,
            mass_error=0.0,
            com_error=0.0,
            encoder_counts=None,
            tilt_encoder_counts=None,
            tilt_noise=0.0,
            velocity_cutoff=None,
        )


#: the control period's range [s]
DT_RANGE = (1e-5, 0.05)
#: the most control periods one run may take (about 2.8 h at 1 kHz; the record holds them all)
MAX_TICKS = 10_000_000


def _check_ticks(t_final: float, dt: float) -> None:
    n = t_final / dt
    if n > MAX_TICKS:
        raise RangeError(
            f"t_final = {t_final:g} s at dt = {dt:g} s is {n:.3g} control periods; one run takes "
            f"at most {MAX_TICKS:.0e} (split the run, or raise dt)"
        )


@dataclass(frozen=True)
class BrakeEvent:
    """Engage or release a passive joint's brake at a time or on a condition.

    Attributes:
        joint: passive joint name.
        action: ``"engage"`` or ``"release"``.
        at: time [s] (for a scheduled event).
        when: ``"zero_velocity"``: when the joint's velocity crosses zero, once armed.
        after: the condition is armed from this time on [s].
        until: and disarmed from this time on [s] (None: never).
    """

    joint: str
    action: str
    at: float | None = None
    when: str | None = None
    after: float = 0.0
    until: float | None = None

    def __post_init__(self) -> None:
        if self.action not in ("engage", "release"):
            raise RangeError(f"BrakeEvent.action = {self.action!r}: 'engage' or 'release'")
        if (self.at is None) == (self.when is None):
            raise RangeError(
                "a BrakeEvent needs exactly one of at= (a time) or when= (a condition)"
            )
        if self.when is not None and self.when != "zero_velocity":
            raise RangeError(f"BrakeEvent.when = {self.when!r}: only 'zero_velocity' is known")
        if self.at is not None and not (self.at >= 0 and math.isfinite(self.at)):
            raise RangeError(f"BrakeEvent.at = {self.at!r} s must be >= 0")


@dataclass
class Measurement:
    """What a controller sees at time ``t``.  Arrays are over the arm's joints in model order
    (``names``): ``q`` the encoder angles (quantized), ``dq`` the estimated velocities,
    ``tilt_sensor`` the tilt joints' angles read by the (noisy) MEMS tilt sensor.  The tilt
    servo closes its loop on the motor encoders, not on the MEMS sensor."""

    t: float
    q: np.ndarray
    dq: np.ndarray
    names: tuple[str, ...]
    tilt_joints: tuple[str, ...]
    released: tuple[str, ...]
    tilt_sensor: np.ndarray | None = None

    def angle(self, name: str) -> float:
        return float(self.q[self.names.index(name)])

    def velocity(self, name: str) -> float:
        return float(self.dq[self.names.index(name)])

    @property
    def phi(self) -> np.ndarray:
        return self.q[: len(self.tilt_joints)]

    @property
    def dphi(self) -> np.ndarray:
        return self.dq[: len(self.tilt_joints)]


@dataclass(frozen=True)
class Move:
    """One move of a deployment sequence (2.4, 2.5): release the brake of ``joint``, drive the
    tilt with ``driver`` for ``duration`` seconds, engage the brake.

    Attributes:
        joint: the passive joint to move (or a tuple of joints for a concurrent move).
        driver: a tilt trajectory (``phi``, ``dphi``, ``ddphi``) or a controller
            ``f(t, Measurement) -> phi_d`` (or ``(phi_d, dphi_d, ddphi_d)``); time is measured
            from the start of the move.
        duration: how long the move lasts [s].
        target: the target angle(s) [rad], for the result's final error.
        lock: ``"end"`` engages the brake at the end of the move; ``"zero_velocity"`` engages it
            when the joint's velocity crosses zero after ``lock_after`` seconds (4.1.4), or at
            the end at the latest.
        lock_after: see ``lock`` [s].
        settle: time after the move with every brake engaged and the tilt held [s].
    """

    joint: str | tuple[str, ...]
    driver: object
    duration: float
    target: float | tuple[float, ...] | None = None
    lock: str = "end"
    lock_after: float = 0.0
    settle: float = 0.0

    @property
    def joints(self) -> tuple[str, ...]:
        return (self.joint,) if isinstance(self.joint, str) else tuple(self.joint)

    def __post_init__(self) -> None:
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise RangeError(f"Move.duration = {self.duration!r} s must be > 0")
        if self.lock not in ("end", "zero_velocity"):
            raise RangeError(f"Move.lock = {self.lock!r}: 'end' or 'zero_velocity'")
        if self.target is not None:
            for x in np.atleast_1d(self.target):
                if not 0.0 <= float(x) <= math.pi:
                    raise RangeError(
                        f"Move.target = {float(x)!r} rad ({math.degrees(float(x)):.4g} deg) is "
                        "outside [0, pi]"
                    )


# --------------------------------------------------------------------------------------
# result
# --------------------------------------------------------------------------------------
@dataclass
class SimulationResult:
    """Time series of a simulation.  Angles [rad], velocities [rad/s], torques [N m].

    Attributes:
        t: shape (N,).
        q, dq: every joint of the arm, shape (N, n_joints), model order ``names``.
        tau: applied torques, shape (N, n_joints): the servo torque on the tilt joints; on a
            moving passive joint the passive torques (friction, hose); on a locked one the
            torque its brake or stop must supply.
        brake: brake engaged, shape (N, n_passive).
        stuck: joint not moving (brake holding, stiction or end stop), shape (N, n_passive).
        names, tilt_joints, passive_joints: joint names.
        events: list of {t, kind, joint, ...} (brake engage/release/slip, stick, slip,
            end_stop, saturation start/end).
        phases: list of {name, t_start, t_end, joints, target(s), reached, error, max_tilt}
            for deployment sequences.
        meta: what was simulated (model, effects, dt, lam, wall time).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    brake: np.ndarray
    stuck: np.ndarray
    names: tuple[str, ...]
    tilt_joints: tuple[str, ...]
    passive_joints: tuple[str, ...]
    events: list[dict] = field(default_factory=list)
    phases: list[dict] = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    def _cols(self, joints) -> list[int]:
        return [self.names.index(j) for j in joints]

    @property
    def phi(self) -> np.ndarray:
        """Tilt angle(s), shape (N, n_tilt)."""
        return self.q[:, self._cols(self.tilt_joints)]

    @property
    def theta(self) -> np.ndarray:
        """Passive joint angles, shape (N, n_passive)."""
        return self.q[:, self._cols(self.passive_joints)]

    @property
    def dtheta(self) -> np.ndarray:
        return self.dq[:, self._cols(self.passive_joints)]

    @property
    def tau_tilt(self) -> np.ndarray:
        """Applied tilt torque(s), shape (N, n_tilt)."""
        return self.tau[:, self._cols(self.tilt_joints)]

    def joint(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise JointNameError(f"no joint {name!r} in this result; joints are {self.names}")
        return self.q[:, self.names.index(name)]

    @property
    def tilt_magnitude(self) -> np.ndarray:
        """|phi| (fixed axis) or sqrt(phi_x^2 + phi_y^2) (hexapod), shape (N,)."""
        return np.sqrt(np.sum(self.phi**2, axis=1))

    @property
    def max_tilt(self) -> float:
        return float(self.tilt_magnitude.max())

    @property
    def saturated(self) -> bool:
        return any(e["kind"] == "saturation_start" for e in self.events)

    def final_theta(self) -> dict[str, float]:
        return {j: float(self.q[-1, self.names.index(j)]) for j in self.passive_joints}

    def settle_time(self, joint: str, target: float, tol: float = math.radians(0.5)) -> float:
        """First time after which ``joint`` stays within ``tol`` of ``target`` (nan if never)."""
        x = self.joint(joint)
        bad = np.abs(x - target) > tol
        if bad[-1]:
            return math.nan
        idx = np.nonzero(bad)[0]
        return float(self.t[0] if idx.size == 0 else self.t[min(idx[-1] + 1, len(self.t) - 1)])

    def kinetic_energy_lost(self) -> float:
        return float(sum(e.get("energy_lost") or 0.0 for e in self.events))

    # --- files ---------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Save as ``.npz`` (arrays plus JSON for names, events, phases and meta)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise RangeError(f"result files end in .npz, got {path.name!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        side = {
            "names": self.names,
            "tilt_joints": self.tilt_joints,
            "passive_joints": self.passive_joints,
            "events": self.events,
            "phases": self.phases,
            "meta": self.meta,
        }
        np.savez_compressed(
            path,
            t=self.t,
            q=self.q,
            dq=self.dq,
            tau=self.tau,
            brake=self.brake,
            stuck=self.stuck,
            side=np.array(json.dumps(_plain(side))),
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """A result saved by :meth:`save`; any other file raises :class:`DataError`."""
        path = Path(path)
        try:
            return cls._load(path)
        except OSError as exc:
            raise DataError(f"cannot read the result {path}: {exc.strerror or exc}") from exc
        except (ValueError, KeyError, TypeError, EOFError) as exc:
            what = type(exc).__name__
            detail = " ".join(str(exc).split()) or what
            raise DataError(
                f"{path} is not a pin_snake result (.npz written by SimulationResult.save): "
                f"{detail}"
            ) from exc

    @classmethod
    def _load(cls, path: Path) -> SimulationResult:
        import zipfile

        try:
            z = np.load(path, allow_pickle=False)
        except zipfile.BadZipFile as exc:
            raise ValueError(f"a truncated or corrupt archive ({exc})") from exc
        with z:
            side = json.loads(str(z["side"]))
            return cls(
                t=z["t"],
                q=z["q"],
                dq=z["dq"],
                tau=z["tau"],
                brake=z["brake"],
                stuck=z["stuck"],
                names=tuple(side["names"]),
                tilt_joints=tuple(side["tilt_joints"]),
                passive_joints=tuple(side["passive_joints"]),
                events=side["events"],
                phases=side["phases"],
                meta=side["meta"],
            )

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per sample: t, each joint's angle, velocity, torque, brake flags."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(
                ["t_s"]
                + [f"{n}_rad" for n in self.names]
                + [f"{n}_rad_s" for n in self.names]
                + [f"{n}_Nm" for n in self.names]
                + [f"{n}_brake" for n in self.passive_joints]
            )
            for k in range(len(self.t)):
                w.writerow(
                    [repr(float(self.t[k]))]
                    + [repr(float(x)) for x in self.q[k]]
                    + [repr(float(x)) for x in self.dq[k]]
                    + [repr(float(x)) for x in self.tau[k]]
                    + [int(b) for b in self.brake[k]]
                )
        return path

    def summary(self) -> dict:
        """The numbers the CLI prints (degrees in ``_deg`` fields).

        ``events`` lists every event but the ``reverse`` ones (a free link's velocity changing
        sign under friction: hundreds a second while the tilt servo's dither shakes a resting
        link), which ``event_counts`` counts with the others; ``events`` on the result keeps
        them all."""
        counts: dict[str, int] = {}
        for e in self.events:
            counts[e["kind"]] = counts.get(e["kind"], 0) + 1
        out = {
            "final_theta_deg": {j: math.degrees(v) for j, v in self.final_theta().items()},
            "max_tilt_deg": math.degrees(self.max_tilt),
            "max_tilt_torque_Nm": float(np.abs(self.tau_tilt).max()),
            "saturated": self.saturated,
            "kinetic_energy_lost_J": self.kinetic_energy_lost(),
            "events": [_event_deg(e) for e in self.events if e["kind"] != "reverse"],
            "event_counts": counts,
            "phases": [_phase_deg(p) for p in self.phases],
            "duration_s": float(self.t[-1] - self.t[0]),
        }
        settle = {}
        for p in self.phases:
            for j, tgt in zip(p["joints"], p.get("target") or [], strict=False):
                if tgt is not None:
                    settle[j] = self.settle_time(j, tgt)
        out["settle_time_s"] = settle
        return out


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _event_deg(e: dict) -> dict:
    out = dict(e)
    for k in list(out):
        if k in ("angle", "target", "excess"):
            out[f"{k}_deg"] = math.degrees(out.pop(k))
    return out


def _phase_deg(p: dict) -> dict:
    out = {
        "name": p["name"],
        "joints": p["joints"],
        "t_start_s": p["t_start"],
        "t_end_s": p["t_end"],
        "max_tilt_deg": math.degrees(p["max_tilt"]),
    }
    if p.get("target") is not None:
        out["target_deg"] = [None if x is None else math.degrees(x) for x in p["target"]]
        out["reached_deg"] = [math.degrees(x) for x in p["reached"]]
        out["error_deg"] = [None if x is None else math.degrees(x) for x in p["error"]]
    out["brake_events"] = p.get("brake_events", 0)
    return out


# --------------------------------------------------------------------------------------
# the plant
# --------------------------------------------------------------------------------------
def _perturbed(model: pin.Model, mass_error: float, com_error: float, rng) -> pin.Model:
    m = pin.Model(model)
    if mass_error == 0 and com_error == 0:
        return m
    for j in range(1, m.njoints):
        inertia = m.inertias[j]
        if inertia.mass <= 0:
            continue
        fm = 1.0 + mass_error * rng.uniform(-1, 1)
        fc = 1.0 + com_error * rng.uniform(-1, 1)
        m.inertias[j] = pin.Inertia(inertia.mass * fm, inertia.lever * fc, inertia.inertia * fm)
    return m


def _driver_kind(driver) -> str:
    if all(hasattr(driver, k) for k in ("phi", "dphi", "ddphi")):
        return "trajectory"
    if callable(driver):
        return "controller"
    raise RangeError(
        f"a driver must be a tilt trajectory (phi, dphi, ddphi) or a callable controller, "
        f"got {type(driver).__name__}"
    )


class _Phase:
    """Reduced models for one set of moving joints (plant) and commanded joints (servo)."""

    def __init__(
        self,
        sim: Simulator,
        q_full: np.ndarray,
        moving: tuple[str, ...],
        commanded: tuple[str, ...],
    ):
        self.moving = moving
        self.commanded = commanded
        full = sim.arm.model
        lock_ids = [full.getJointId(n) for n in sim.names if n not in moving]
        self.plant = pin.buildReducedModel(sim.plant_model, lock_ids, q_full)
        self.pdata = self.plant.createData()
        lock_c = [full.getJointId(n) for n in sim.names if n not in commanded]
        self.ctrl = pin.buildReducedModel(full, lock_c, q_full)
        self.cdata = self.ctrl.createData()
        self.idx = np.array([sim.names.index(n) for n in moving], int)
        self.cidx = np.array([sim.names.index(n) for n in commanded], int)
        self.nt = sim.n_tilt
        self.pas = np.array([sim.passive.index(n) for n in moving[self.nt :]], int)
        self.clower = np.tril_indices(len(commanded), -1)
        self.released = tuple(n for n in commanded[self.nt :])
        self.stage = [self.plant.createData() for _ in range(4)]
        self.tau = np.zeros(len(moving))

    def set_friction(self, sim: Simulator, brake: np.ndarray, direction: np.ndarray) -> None:
        """Constant friction/hose data of this phase: tau_p = bias - cv v - kh q."""
        e = sim.effects
        k = self.pas
        kin = np.where(brake[k], sim.rating[k], e.coulomb)
        self.cv = e.viscous + e.hose_damping
        self.kh = e.hose_stiffness
        self.bias = e.hose_stiffness * e.hose_rest - kin * direction[k]
        self.scalar = len(k) == 1
        self.bias0 = float(self.bias[0]) if self.scalar else 0.0


def _hermite(t0, t1, x0, x1, d0, d1, tt):
    h = t1 - t0
    s = (tt - t0) / h
    s2, s3 = s * s, s * s * s
    return (
        (2 * s3 - 3 * s2 + 1) * x0
        + (s3 - 2 * s2 + s) * h * d0
        + (-2 * s3 + 3 * s2) * x1
        + (s3 - s2) * h * d1
    )


class Simulator:
    """The actual system for one arm (see the module docstring).

    Args:
        arm: the loaded arm (its model is the nominal one the servo uses).
        effects: unmodelled effects (default ``Effects()``, plausible values).
        dt: control period [s]: servo, controller and sensors run at 1/dt.
        lam: servo gain lambda of (D.1) [1/s] (100: a 16 Hz loop, usual for a harmonic
            drive servo at 1 kHz).
        substeps: RK4 steps per control period.
        servo: ``"digital"`` (computed torque on the nominal model from measurements, held
            over each period, saturated) or ``"ideal"`` (the tilt follows (D.1) exactly).
    """

    def __init__(
        self,
        arm: Arm,
        effects: Effects | None = None,
        dt: float = 1e-3,
        lam: float = 100.0,
        substeps: int = 1,
        servo: str = "digital",
    ):
        if servo not in ("digital", "ideal"):
            raise RangeError(f"servo = {servo!r}: 'digital' or 'ideal'")
        self.servo_mode = servo
        if not (dt > 0 and math.isfinite(dt)):
            raise RangeError(f"dt = {dt!r} s must be > 0")
        if not DT_RANGE[0] <= dt <= DT_RANGE[1]:
            raise RangeError(
                f"dt = {dt!r} s: the control period must be in [{DT_RANGE[0]:g}, "
                f"{DT_RANGE[1]:g}] s (the servo of (D.1) runs at 1 kHz; dt = 1e-3 by default)"
            )
        if not (lam > 0 and math.isfinite(lam)):
            raise RangeError(f"lam = {lam!r} 1/s must be > 0")
        if int(substeps) != substeps or substeps < 1:
            raise RangeError(f"substeps = {substeps!r} must be a positive integer")
        self.arm = arm
        self.effects = effects if effects is not None else Effects()
        self.dt = float(dt)
        self.lam = float(lam)
        self.substeps = int(substeps)
        self.names = arm.joint_names
        self.tilt = arm.tilt_joints
        self.n_tilt = len(self.tilt)
        self.passive = arm.passive_joints
        if self.names[: self.n_tilt] != self.tilt:
            raise PinSnakeError(f"the tilt joints must come first in {arm.name}: {self.names}")
        self.rng = np.random.default_rng(self.effects.seed)
        self.plant_model = _perturbed(
            arm.model, self.effects.mass_error, self.effects.com_error, self.rng
        )
        m = arm.model

        def lim(attr, n):
            return getattr(m, attr)[m.joints[m.getJointId(n)].idx_q]

        self.lower = np.array([lim("lowerPositionLimit", n) for n in self.names])
        self.upper = np.array([lim("upperPositionLimit", n) for n in self.names])
        self.effort = np.array([lim("effortLimit", n) for n in self.tilt])
        self.vmax = np.array([lim("velocityLimit", n) for n in self.tilt])
        self.rating = np.array([lim("effortLimit", n) for n in self.passive])
        self.passive_idx = np.array([self.names.index(n) for n in self.passive], int)

    def run(
        self,
        q0: np.ndarray,
        segments: Sequence[tuple[float, float, object]],
        t_final: float,
        released: Sequence[str] = (),
        brake_events: Sequence[BrakeEvent] = (),
        record_every: int = 1,
    ) -> SimulationResult:
        """Simulate from ``q0`` (full configuration, at rest) to ``t_final``.

        Args:
            segments: (t_start, t_end, driver) in time order; a driver's clock starts at its
                t_start; between and after segments the tilt holds its last commanded angle.
            released: passive joints whose brakes are released at t = 0.
            brake_events: scheduled and conditional brake events.
            record_every: record one control period in this many.
        """
        return _Run(self, q0, segments, t_final, released, brake_events, record_every).go()


class _Run:
    """State and steps of one simulation run."""

    def __init__(self, sim: Simulator, q0, segments, t_final, released, brake_events, record_every):
        if not (t_final > 0 and math.isfinite(t_final)):
            raise RangeError(f"t_final = {t_final!r} s must be > 0")
        _check_ticks(t_final, sim.dt)
        self.sim = sim
        names, passive = sim.names, sim.passive
        for j in (*released, *(b.joint for b in brake_events)):
            if j not in passive:
                raise JointNameError(
                    f"{j!r} is not a passive joint of {sim.arm.name}; they are {', '.join(passive)}"
                )
        q = np.array(q0, float)
        if q.shape != (len(names),):
            raise RangeError(f"q0 has shape {q.shape}, expected ({len(names)},)")
        for k, n in enumerate(names):
            sim.arm.check_angle(n, q[k])
        if int(record_every) != record_every or record_every < 1:
            raise RangeError(f"record_every = {record_every!r} must be a positive integer")
        self.q = q
        self.v = np.zeros(len(names))
        self.t_final = float(t_final)
        self.segments = [(float(a), float(b), d, _driver_kind(d)) for a, b, d in segments]
        npas = len(passive)
        self.brake = np.array([n not in released for n in passive])
        self.stuck = np.ones(npas, bool)
        self.direction = np.zeros(npas)
        self.at_stop = np.zeros(npas)
        self.events: list[dict] = []
        self.pending = sorted([b for b in brake_events if b.at is not None], key=lambda b: b.at)
        self.conditional = [[b, False] for b in brake_events if b.when is not None]
        self.fault: tuple[float, np.ndarray] | None = None  # (time, tilt then) once faulted
        self.at_tilt_limit = False
        self.record_every = int(record_every)
        e = sim.effects
        self.n_ticks = int(math.ceil(self.t_final / sim.dt - 1e-9))
        self.res = np.zeros(len(names))
        if e.tilt_encoder_counts:
            self.res[: sim.n_tilt] = TWO_PI / e.tilt_encoder_counts
        if e.encoder_counts:
            self.res[sim.passive_idx] = TWO_PI / e.encoder_counts
        self.res_safe = np.where(self.res > 0, self.res, 1.0)
        self.quantize = bool(self.res.any())
        self.alpha_f = (
            1.0 - math.exp(-TWO_PI * e.velocity_cutoff * sim.dt) if e.velocity_cutoff else None
        )
        self.prev_meas = None
        self.vel_est = np.zeros(len(names))
        self.noise = (
            sim.rng.normal(0.0, e.tilt_noise, size=(self.n_ticks + 1, sim.n_tilt))
            if e.tilt_noise
            else None
        )
        self.sat = False
        self.last_cmd = None
        self.active = None
        self.cmd = (np.zeros(sim.n_tilt),) * 3
        self.tau_rec = np.zeros(len(names))
        self.fdata = sim.plant_model.createData()
        self.hq, self.hv, self.ha = (np.zeros(len(names)) for _ in range(3))
        self.tau1 = np.zeros(1)
        self.phase = self.new_phase()

    # --- phases ------------------------------------------------------------------------
    def new_phase(self) -> _Phase:
        sim = self.sim
        moving = (*sim.tilt, *(n for k, n in enumerate(sim.passive) if not self.stuck[k]))
        commanded = (*sim.tilt, *(n for k, n in enumerate(sim.passive) if not self.brake[k]))
        ph = _Phase(sim, self.q, moving, commanded)
        ph.set_friction(sim, self.brake, self.direction)
        ph.stuck_k = np.nonzero(self.stuck)[0]
        caps = np.array([self.capacity(int(k)) for k in ph.stuck_k]).reshape(-1, 2)
        ph.cap_lo, ph.cap_hi = caps[:, 0], caps[:, 1]
        ph.any_stuck = bool(ph.stuck_k.size)
        ph.rhs = self.make_rhs(ph)
        ph.events = []
        for j in range(ph.nt, len(moving)):
            k = int(ph.pas[j - ph.nt])
            ii = int(sim.passive_idx[k])
            ph.events.append((j, k, moving[j], float(sim.lower[ii]), float(sim.upper[ii])))
        return ph

    def make_rhs(self, ph: _Phase, tau_t=None):
        """f(q, v, stage) -> accelerations of the moving joints with the servo torque held in
        ``ph.tau[:nt]`` (set here if ``tau_t`` is given).

        ``stage`` picks one of four work buffers, so RK4's stage results need no copies; the
        returned array is only valid until that buffer is used again.
        """
        nt = ph.nt
        model, datas = ph.plant, ph.stage
        tau = ph.tau
        if tau_t is not None:
            tau[:nt] = tau_t
        aba = pin.aba
        bias, cv, kh = ph.bias, ph.cv, ph.kh
        if self.sim.servo_mode == "ideal":
            n = len(ph.moving)
            acc = np.zeros(n)
            rnea, crba = pin.rnea, pin.crba
            lower = np.tril_indices(n - nt, -1)
            tilt_acc = self.tilt_acceleration

            def rhs(qm, vm, stage=0, t=0.0):
                a_t = tilt_acc(t, qm[:nt], vm[:nt])
                out = np.empty(n)
                out[:nt] = a_t
                if n == nt:
                    return out
                acc[:nt] = a_t
                acc[nt:] = 0.0
                d = datas[stage]
                r = rnea(model, d, qm, vm, acc)[nt:] - (bias - cv * vm[nt:] - kh * qm[nt:])
                m = crba(model, d, qm)[nt:, nt:].copy()
                m[lower] = m.T[lower]
                out[nt:] = -np.linalg.solve(m, r)
                return out

            return rhs
        if ph.scalar:
            b0 = ph.bias0

            def rhs(qm, vm, stage=0, t=0.0):
                tau[nt] = b0 - cv * vm[nt] - kh * qm[nt]
                return aba(model, datas[stage], qm, vm, tau)
        else:

            def rhs(qm, vm, stage=0, t=0.0):
                tau[nt:] = bias - cv * vm[nt:] - kh * qm[nt:]
                return aba(model, datas[stage], qm, vm, tau)

        return rhs

    def tilt_acceleration(self, t, phi, dphi):
        """Ideal servo: (D.1) evaluated continuously against the active command."""
        lam = self.sim.lam
        drv = self.active
        if drv is not None and drv[1] == "trajectory":
            obj, _, t0 = drv
            dur = getattr(obj, "duration", math.inf)
            tl = min(t - t0, dur)
            if hasattr(obj, "evaluate"):
                p, dp, ddp = obj.evaluate(tl)
            else:
                p, dp, ddp = (
                    np.atleast_1d(np.asarray(f(tl), float)) for f in (obj.phi, obj.dphi, obj.ddphi)
                )
            if t - t0 > dur:
                dp, ddp = np.zeros_like(dp), np.zeros_like(ddp)
        else:
            p, dp, ddp = self.cmd
        return ddp - 2 * lam * (dphi - dp) - lam * lam * (phi - p)

    @staticmethod
    def rk4(rhs, qm, vm, h, a1=None, t=0.0):
        """One classical Runge-Kutta step of (q, v) with accelerations rhs(q, v, stage).

        Written on Python floats: for the 2 to 5 coordinates of a phase that is twice as fast
        as numpy on tiny arrays, and gives the same numbers.
        """
        if a1 is None:
            a1 = rhs(qm, vm, 0, t)
        arr = np.array
        hh = 0.5 * h
        h6 = h / 6.0
        tm, te = t + hh, t + h
        if len(qm) == 2:
            q0, q1 = qm.tolist()
            v0, v1 = vm.tolist()
            k0, k1 = a1.tolist()
            b0, b1 = v0 + hh * k0, v1 + hh * k1
            c0, c1 = rhs(arr((q0 + hh * v0, q1 + hh * v1)), arr((b0, b1)), 1, tm).tolist()
            d0, d1 = v0 + hh * c0, v1 + hh * c1
            e0, e1 = rhs(arr((q0 + hh * b0, q1 + hh * b1)), arr((d0, d1)), 2, tm).tolist()
            f0, f1 = v0 + h * e0, v1 + h * e1
            g0, g1 = rhs(arr((q0 + h * d0, q1 + h * d1)), arr((f0, f1)), 3, te).tolist()
            return (
                arr((q0 + h6 * (v0 + 2 * (b0 + d0) + f0), q1 + h6 * (v1 + 2 * (b1 + d1) + f1))),
                arr((v0 + h6 * (k0 + 2 * (c0 + e0) + g0), v1 + h6 * (k1 + 2 * (c1 + e1) + g1))),
            )
        q, v, k1 = qm.tolist(), vm.tolist(), a1.tolist()
        r = range(len(q))
        v2 = [v[i] + hh * k1[i] for i in r]
        a2 = rhs(arr([q[i] + hh * v[i] for i in r]), arr(v2), 1, tm).tolist()
        v3 = [v[i] + hh * a2[i] for i in r]
        a3 = rhs(arr([q[i] + hh * v2[i] for i in r]), arr(v3), 2, tm).tolist()
        v4 = [v[i] + h * a3[i] for i in r]
        a4 = rhs(arr([q[i] + h * v3[i] for i in r]), arr(v4), 3, te).tolist()
        return (
            arr([q[i] + h6 * (v[i] + 2 * (v2[i] + v3[i]) + v4[i]) for i in r]),
            arr([v[i] + h6 * (k1[i] + 2 * (a2[i] + a3[i]) + a4[i]) for i in r]),
        )

    # --- sensing and commanding ---------------------------------------------------------
    def measure(self, t: float, k_tick: int) -> Measurement:
        sim = self.sim
        if self.quantize:
            qm = np.where(self.res > 0, np.round(self.q / self.res_safe) * self.res, self.q)
        else:
            qm = self.q.copy()
        sensor = qm[: sim.n_tilt].copy()
        if self.noise is not None:
            sensor += self.noise[k_tick]
        if self.alpha_f is None:
            dqm = self.v.copy()
        else:
            raw = np.zeros_like(qm) if self.prev_meas is None else (qm - self.prev_meas) / sim.dt
            self.vel_est += self.alpha_f * (raw - self.vel_est)
            dqm = self.vel_est.copy()
        self.prev_meas = qm
        return Measurement(t, qm, dqm, sim.names, sim.tilt, self.phase.released, sensor)

    def command(self, t: float, meas: Measurement):
        c = self._command(t, meas)
        # the tilt joints' range (URDF) is hardware: a command beyond it is held at the limit
        nt = self.sim.n_tilt
        lo, hi = self.sim.lower[:nt], self.sim.upper[:nt]
        out = (c[0] < lo) | (c[0] > hi)
        if out.any():
            c = (
                np.clip(c[0], lo, hi),
                np.where(out, 0.0, c[1]),
                np.where(out, 0.0, c[2]),
            )
            if not self.at_tilt_limit:
                self.events.append(
                    {
                        "t": t,
                        "kind": "tilt_limit_start",
                        "joint": ",".join(n for n, o in zip(self.sim.tilt, out, strict=True) if o),
                        "limit_deg": [math.degrees(x) for x in hi],
                    }
                )
            self.at_tilt_limit = True
        elif self.at_tilt_limit:
            self.events.append({"t": t, "kind": "tilt_limit_end", "joint": ",".join(self.sim.tilt)})
            self.at_tilt_limit = False
        self.cmd = c
        return c

    #: the safe state levels the tilt over this time [s] (a quintic from the tilt at the fault)
    SAFE_RAMP = 0.5

    def _safe_command(self, t: float):
        """Level tilt, reached by a quintic from the tilt at the fault (the safe state)."""
        t0, phi0 = self.fault
        r = self.SAFE_RAMP
        s = min(max((t - t0) / r, 0.0), 1.0)
        p = s * s * s * (10 + s * (-15 + 6 * s))
        dp = 30 * s * s * (1 - s) ** 2
        ddp = 60 * s * (1 - s) * (1 - 2 * s)
        return (phi0 * (1.0 - p), -phi0 * dp / r, -phi0 * ddp / (r * r))

    def enter_safe_state(self, t: float, reason: str) -> None:
        """A non-finite or failed command: engage every brake, level the tilt, record it."""
        if self.fault is not None:
            return
        nt = self.sim.n_tilt
        self.fault = (t, self.q[:nt].copy())
        self.events.append(
            {
                "t": t,
                "kind": "fault",
                "reason": reason,
                "action": "brakes engaged, tilt levelled over "
                f"{self.SAFE_RAMP:g} s; later commands ignored",
            }
        )
        self.pending = [b for b in self.pending if b.action == "engage"]
        self.conditional = [c for c in self.conditional if c[0].action == "engage"]
        for j in self.sim.passive:
            self.brake_action(j, "engage", t, "fault")

    def _command(self, t: float, meas: Measurement):
        nt = self.sim.n_tilt
        zero = np.zeros(nt)
        self.active = None
        if self.fault is not None:
            return self._safe_command(t)
        for a, b, drv, kind in self.segments:
            if a - 1e-12 <= t < b - 1e-12:
                self.active = (drv, kind, a)
                tl = t - a
                if kind == "trajectory":
                    dur = getattr(drv, "duration", math.inf)
                    tl = min(tl, dur)
                    if hasattr(drv, "evaluate"):
                        c = drv.evaluate(tl)
                        v_next = drv.evaluate(min(tl + self.sim.dt, dur))[1]
                    else:
                        c = (
                            np.atleast_1d(np.asarray(drv.phi(tl), float)),
                            np.atleast_1d(np.asarray(drv.dphi(tl), float)),
                            np.atleast_1d(np.asarray(drv.ddphi(tl), float)),
                        )
                        v_next = np.atleast_1d(
                            np.asarray(drv.dphi(min(tl + self.sim.dt, dur)), float)
                        )
                    # the torque is held over the period: feed forward the period's mean
                    # acceleration, (dphi(t + dt) - dphi(t)) / dt, not phiddot(t)
                    c = (c[0], c[1], (v_next - c[1]) / self.sim.dt)
                else:
                    try:
                        out = drv(tl, meas)
                    except PinSnakeError as exc:  # the controller refused its data
                        self.enter_safe_state(t, f"the controller failed: {exc}")
                        return self._safe_command(t)
                    if isinstance(out, tuple) and len(out) == 3:
                        c = tuple(np.atleast_1d(np.asarray(x, float)) for x in out)
                    else:
                        c = (np.atleast_1d(np.asarray(out, float)), zero, zero)
                for x in c:
                    if x.shape != (nt,):
                        raise RangeError(
                            f"the driver returned shape {x.shape}; {self.sim.arm.name} has "
                            f"{nt} tilt joint(s)"
                        )
                    if not math.isfinite(float(x.sum())):
                        self.enter_safe_state(
                            t, f"the driver returned a non-finite command {x.tolist()}"
                        )
                        return self._safe_command(t)
                self.last_cmd = c
                return c
        if self.last_cmd is None:
            return (self.q[:nt].copy(), zero, zero)
        return (self.last_cmd[0], zero, zero)

    def ideal_torque(self, t: float) -> np.ndarray:
        """Ideal servo: the tilt torque (3.7) that realises (D.1) on the plant, for the record."""
        sim, ph = self.sim, self.phase
        nt = ph.nt
        qm, vm = self.q[ph.idx], self.v[ph.idx]
        am = ph.rhs(qm, vm, 0, t).copy()
        tau = pin.rnea(ph.plant, ph.pdata, qm, vm, am)[:nt].copy()
        over = bool((np.abs(tau) > sim.effort).any() or (np.abs(vm[:nt]) > sim.vmax).any())
        if over and not self.sat:
            self.events.append(
                {
                    "t": t,
                    "kind": "saturation_start",
                    "joint": ",".join(sim.tilt),
                    "torque_Nm": float(np.abs(tau).max()),
                    "speed_rad_s": float(np.abs(vm[:nt]).max()),
                    "enforced": False,
                }
            )
        elif self.sat and not over:
            self.events.append({"t": t, "kind": "saturation_end", "joint": ",".join(sim.tilt)})
        self.sat = over
        return tau

    def servo(self, meas: Measurement, cmd, t: float) -> np.ndarray:
        """Computed torque (3.7) with the feedback of (D.1), nominal model, measured state."""
        sim, ph = self.sim, self.phase
        nt = ph.nt
        qc, vc = meas.q[ph.cidx], meas.dq[ph.cidx]
        phi_d, dphi_d, ddphi_d = cmd
        lam = sim.lam
        mm = pin.crba(ph.ctrl, ph.cdata, qc)
        nle = pin.nonLinearEffects(ph.ctrl, ph.cdata, qc, vc)
        nc = mm.shape[0]
        if nt == 1:  # fixed axis: floats
            a = (
                float(ddphi_d[0])
                - 2 * lam * (float(vc[0]) - float(dphi_d[0]))
                - lam * lam * (float(qc[0]) - float(phi_d[0]))
            )
            vt = float(self.v[0])
            over = abs(vt) >= sim.vmax[0] and a * vt > 0
            if over:
                a = 0.0
            if nc == 2:
                m01 = mm[0, 1]
                tau = mm[0, 0] * a + m01 * (-(m01 * a + nle[1]) / mm[1, 1]) + nle[0]
            elif nc == 1:
                tau = mm[0, 0] * a + nle[0]
            else:
                m = mm.copy()
                m[ph.clower] = m.T[ph.clower]
                aff = -np.linalg.solve(m[1:, 1:], m[1:, 0] * a + nle[1:])
                tau = m[0, 0] * a + m[0, 1:] @ aff + nle[0]
            lim = sim.effort[0]
            clipped = min(max(tau, -lim), lim)
            now = over or clipped != tau
            out = self.tau1
            out[0] = clipped
            peak_tau, peak_v = abs(tau), abs(vt)
        else:
            a_t = ddphi_d - 2 * lam * (vc[:nt] - dphi_d) - lam * lam * (qc[:nt] - phi_d)
            vt = self.v[:nt]
            over_v = (np.abs(vt) >= sim.vmax) & (a_t * vt > 0)
            over = bool(over_v.any())
            if over:
                a_t = np.where(over_v, 0.0, a_t)
            m = mm.copy()
            m[ph.clower] = m.T[ph.clower]
            if nc > nt:
                aff = -np.linalg.solve(m[nt:, nt:], m[nt:, :nt] @ a_t + nle[nt:])
                tau = m[:nt, :nt] @ a_t + m[:nt, nt:] @ aff + nle[:nt]
            else:
                tau = m[:nt, :nt] @ a_t + nle[:nt]
            out = np.minimum(np.maximum(tau, -sim.effort), sim.effort)
            now = over or bool((out != tau).any())
            peak_tau, peak_v = float(np.abs(tau).max()), float(np.abs(vt).max())
        if now and not self.sat:
            self.events.append(
                {
                    "t": t,
                    "kind": "saturation_start",
                    "joint": ",".join(sim.tilt),
                    "torque_Nm": peak_tau,
                    "speed_rad_s": peak_v,
                }
            )
        elif self.sat and not now:
            self.events.append({"t": t, "kind": "saturation_end", "joint": ",".join(sim.tilt)})
        self.sat = now
        return out

    # --- holding torques, stops ------------------------------------------------------------
    def hold_torques(self, ph: _Phase, qm, vm, am) -> np.ndarray:
        """Torque each locked passive joint's brake, stop or stiction must supply [N m]."""
        sim = self.sim
        qf, vf, af = self.hq, self.hv, self.ha
        qf[:] = self.q
        qf[ph.idx] = qm
        vf[:] = 0.0
        vf[ph.idx] = vm
        af[:] = 0.0
        af[ph.idx] = am
        tau = pin.rnea(sim.plant_model, self.fdata, qf, vf, af)
        e = sim.effects
        pidx = sim.passive_idx
        return tau[pidx] + e.hose_stiffness * (qf[pidx] - e.hose_rest)

    def capacity(self, k: int) -> tuple[float, float]:
        e = self.sim.effects
        static = self.sim.rating[k] if self.brake[k] else e.stiction
        # a floor of 1e-9 N m: without stiction, a link at rest (or at an end stop) whose
        # holding torque is round-off would break away and stop again forever at one instant
        static = max(static, 1e-9)
        lo, hi = -static, static
        if self.at_stop[k] < 0:
            hi = math.inf
        elif self.at_stop[k] > 0:
            lo = -math.inf
        return lo, hi

    def impulsive_stop(self, k: int) -> float:
        """Plastic stop of moving passive joint k (brake or end stop); energy lost [J]."""
        ph = self.phase
        name = self.sim.passive[k]
        j = ph.moving.index(name)
        qm = self.q[ph.idx]
        vm = self.v[ph.idx].copy()
        if self.sim.servo_mode == "ideal":
            # the ideal servo holds the tilt's motion: the impulse acts on the free joints only
            nt = ph.nt
            h = pin.crba(ph.plant, ph.pdata, qm)[nt:, nt:].copy()
            lo = np.tril_indices(h.shape[0], -1)
            h[lo] = h.T[lo]
            minv = np.zeros((len(vm), len(vm)))
            minv[nt:, nt:] = np.linalg.inv(h)
        else:
            minv = pin.computeMinverse(ph.plant, ph.pdata, qm).copy()
            lo = np.tril_indices(minv.shape[0], -1)
            minv[lo] = minv.T[lo]
        p = -vm[j] / minv[j, j]
        lost = 0.5 * vm[j] ** 2 / minv[j, j]
        vm = vm + minv[:, j] * p
        vm[j] = 0.0
        self.v[ph.idx] = vm
        self.stuck[k] = True
        self.direction[k] = 0.0
        return float(lost)

    def brake_action(self, be_joint: str, action: str, t: float, cause: str) -> None:
        sim = self.sim
        k = sim.passive.index(be_joint)
        idx = sim.names.index(be_joint)
        if action == "engage":
            if self.brake[k]:
                return
            lost = self.impulsive_stop(k) if not self.stuck[k] else 0.0
            self.brake[k] = True
            self.at_stop[k] = 0.0 if self.at_stop[k] == 0 else self.at_stop[k]
            self.events.append(
                {
                    "t": t,
                    "kind": "brake_engage",
                    "joint": be_joint,
                    "cause": cause,
                    "angle": float(self.q[idx]),
                    "energy_lost": lost,
                }
            )
        else:
            if not self.brake[k] or self.fault is not None:
                return
            self.brake[k] = False
            self.events.append(
                {
                    "t": t,
                    "kind": "brake_release",
                    "joint": be_joint,
                    "cause": cause,
                    "angle": float(self.q[idx]),
                }
            )
        self.phase = self.new_phase()

    # --- events inside a step ---------------------------------------------------------------
    def find_event(self, rhs, t0, t1, qa, va, aa, qb, vb, ab_fn, ht1):
        """Earliest event in (t0, t1] as (time, kind, passive index, extra), or None.

        Cheap sign tests at the step's ends come first; the Hermite interpolant of the step and
        brentq locate an event only where a test fires.  ``ab_fn()`` gives the accelerations at
        t1 (computed once), ``ht1`` the holding torques at t1 (None if nothing is stuck).
        """
        ph = self.phase
        best = None

        def consider(tt, kind, k, extra=None):
            nonlocal best
            if best is None or tt < best[0]:
                best = (tt, kind, k, extra)

        for j, k, name, lo_l, hi_l in ph.events:
            s = self.direction[k]
            vaj, vbj, qbj = va[j], vb[j], qb[j]
            crosses = vaj * vbj < 0 or (s != 0 and vbj * s < 0)
            stop = qbj < lo_l or qbj > hi_l
            if not (crosses or stop or vaj * vbj == 0):
                continue
            cond = [
                c
                for c in self.conditional
                if not c[1]
                and c[0].joint == name
                and t1 >= c[0].after
                and (c[0].until is None or t0 < c[0].until)
            ]
            if not (crosses or stop or cond):
                continue
            ab = ab_fn()

            def vel(tt, j=j, ab=ab):
                return _hermite(t0, t1, va[j], vb[j], aa[j], ab[j], tt)

            def pos(tt, j=j, ab=ab):
                return _hermite(t0, t1, qa[j], qb[j], va[j], vb[j], tt)

            for c in cond:
                be = c[0]
                lo_t = max(t0, be.after)
                hi_t = t1 if be.until is None else min(t1, be.until)
                if hi_t > lo_t and vel(lo_t) * vel(hi_t) < 0:
                    consider(brentq(vel, lo_t, hi_t, xtol=1e-13), "conditional", k, c)
            if s != 0 and vb[j] * s < 0:
                if va[j] * s > 0:
                    consider(brentq(vel, t0, t1, xtol=1e-13), "zero_velocity", k)
                else:  # slipping began at t0 with zero speed: the crossing comes after it
                    grid = np.linspace(t0, t1, 17)[1:]
                    ahead = [g for g in grid if vel(g) * s > 0]
                    if ahead:
                        consider(brentq(vel, ahead[0], t1, xtol=1e-13), "zero_velocity", k)
            if qb[j] < lo_l <= qa[j]:
                consider(
                    brentq(lambda x, lo_l=lo_l: pos(x) - lo_l, t0, t1, xtol=1e-13),
                    "end_stop",
                    k,
                    -1.0,
                )
            elif qb[j] > hi_l >= qa[j]:
                consider(
                    brentq(lambda x, hi_l=hi_l: pos(x) - hi_l, t0, t1, xtol=1e-13),
                    "end_stop",
                    k,
                    1.0,
                )
        if ht1 is not None:
            stuck_k, cap_lo, cap_hi = ph.stuck_k, ph.cap_lo, ph.cap_hi

            def worst(ht):
                hs = ht[stuck_k]
                ex = np.maximum(hs - cap_hi, cap_lo - hs)
                i = int(np.argmax(ex))
                return float(ex[i]), int(stuck_k[i])

            ex1, _ = worst(ht1)
            if ex1 > 0:
                ab = ab_fn()

                def excess(tt):
                    qm = _hermite(t0, t1, qa, qb, va, vb, tt)
                    vm = _hermite(t0, t1, va, vb, aa, ab, tt)
                    return worst(self.hold_torques(ph, qm, vm, rhs(qm, vm, 1, tt)))

                ex0, k0 = worst(self.hold_torques(ph, qa, va, aa))
                if ex0 > 0:
                    consider(t0, "breakaway", k0)
                else:
                    tt = brentq(lambda x: excess(x)[0], t0, t1, xtol=1e-13)
                    consider(tt, "breakaway", excess(min(t1, tt + 1e-12))[1])
        return best

    def apply_event(self, ev, tau_t) -> None:
        t, kind, k, extra = ev
        sim = self.sim
        name = sim.passive[k]
        idx = sim.names.index(name)
        if kind == "conditional":
            extra[1] = True
            self.brake_action(name, extra[0].action, t, "zero_velocity")
            return
        if kind == "zero_velocity":
            self.v[idx] = 0.0
            self.stuck[k] = True
            self.direction[k] = 0.0
            self.phase = self.new_phase()
            ph = self.phase
            rhs = self.make_rhs(ph, tau_t)
            qm, vm = self.q[ph.idx], self.v[ph.idx]
            ht = self.hold_torques(ph, qm, vm, rhs(qm, vm, 0, t))[k]
            lo, hi = self.capacity(k)
            if lo <= ht <= hi:
                self.events.append(
                    {
                        "t": t,
                        "kind": "stick",
                        "joint": name,
                        "angle": float(self.q[idx]),
                        "brake": bool(self.brake[k]),
                    }
                )
                return
            self.stuck[k] = False
            self.direction[k] = -math.copysign(1.0, ht)
            self.events.append(
                {"t": t, "kind": "reverse", "joint": name, "angle": float(self.q[idx])}
            )
        elif kind == "end_stop":
            lost = self.impulsive_stop(k)
            self.at_stop[k] = extra
            self.q[idx] = sim.lower[idx] if extra < 0 else sim.upper[idx]
            self.events.append(
                {
                    "t": t,
                    "kind": "end_stop",
                    "joint": name,
                    "angle": float(self.q[idx]),
                    "energy_lost": lost,
                }
            )
        elif kind == "breakaway":
            ph = self.phase
            rhs = self.make_rhs(ph, tau_t)
            qm, vm = self.q[ph.idx], self.v[ph.idx]
            ht = self.hold_torques(ph, qm, vm, rhs(qm, vm, 0, t))[k]
            lo, hi = self.capacity(k)
            self.stuck[k] = False
            self.at_stop[k] = 0.0
            self.direction[k] = -math.copysign(1.0, ht)
            self.events.append(
                {
                    "t": t,
                    "kind": "brake_slip" if self.brake[k] else "slip",
                    "joint": name,
                    "angle": float(self.q[idx]),
                    "holding_torque_Nm": float(ht),
                    "limit_Nm": float(hi if ht > 0 else -lo),
                }
            )
        self.phase = self.new_phase()

    # --- the loop ---------------------------------------------------------------------------
    def advance(self, t_cur: float, t_end: float, tau_t) -> None:
        """Integrate [t_cur, t_end] with the held torque, stopping at every event.

        Leaves ``self.acc_end`` (moving joints' accelerations) and ``self.hold_end`` (holding
        torques of the passive joints, or None) at t_end, for the record.
        """
        sim = self.sim
        guard = 0
        while True:
            guard += 1
            if guard > 1000:
                raise PinSnakeError(f"more than 1000 events in one step at t = {t_cur} s")
            ph = self.phase
            rhs = ph.rhs
            ph.tau[: ph.nt] = tau_t
            qa, va = self.q[ph.idx], self.v[ph.idx]
            aa = rhs(qa, va, 0, t_cur).copy()
            if t_cur >= t_end - 1e-15:
                self.acc_end = aa
                self.hold_end = self.hold_torques(ph, qa, va, aa) if ph.any_stuck else None
                return
            t_stop = t_end
            if self.pending and self.pending[0].at < t_end - 1e-15:
                t_stop = max(self.pending[0].at, t_cur)
            if t_stop <= t_cur:
                be = self.pending.pop(0)
                self.brake_action(be.joint, be.action, t_cur, "scheduled")
                continue
            h = (t_stop - t_cur) / sim.substeps
            qb, vb, a1 = qa, va, aa
            for i_s in range(sim.substeps):
                qb, vb = self.rk4(rhs, qb, vb, h, a1, t_cur + i_s * h)
                a1 = None
            cache = []

            def ab_fn(qb=qb, vb=vb, rhs=rhs, cache=cache, t1=t_stop):
                if not cache:
                    cache.append(rhs(qb, vb, 0, t1).copy())
                return cache[0]

            ht1 = self.hold_torques(ph, qb, vb, ab_fn()) if ph.any_stuck else None
            ev = self.find_event(rhs, t_cur, t_stop, qa, va, aa, qb, vb, ab_fn, ht1)
            if ev is None:
                self.q[ph.idx], self.v[ph.idx] = qb, vb
                t_cur = t_stop
                if t_stop < t_end - 1e-15 or (
                    self.pending
                    and self.pending[0].at <= t_cur + 1e-15
                    and t_cur < self.t_final - 1e-15
                ):
                    while self.pending and self.pending[0].at <= t_cur + 1e-15:
                        be = self.pending.pop(0)
                        self.brake_action(be.joint, be.action, t_cur, "scheduled")
                    continue
                self.acc_end = ab_fn()
                self.hold_end = ht1
                return
            t_ev = ev[0]
            if t_ev > t_cur:
                h = (t_ev - t_cur) / sim.substeps
                qe, ve, a1 = qa, va, aa
                for i_s in range(sim.substeps):
                    qe, ve = self.rk4(rhs, qe, ve, h, a1, t_cur + i_s * h)
                    a1 = None
                self.q[ph.idx], self.v[ph.idx] = qe, ve
            t_cur = t_ev
            self.apply_event(ev, tau_t)

    def record_torques(self, tau_t) -> None:
        """tau of the record: servo torque, passive torques of moving joints, holding torques."""
        sim, ph = self.sim, self.phase
        nt = ph.nt
        self.tau_rec[:] = 0.0
        self.tau_rec[:nt] = tau_t
        qm, vm = self.q[ph.idx[nt:]], self.v[ph.idx[nt:]]
        self.tau_rec[ph.idx[nt:]] = ph.bias - ph.cv * vm - ph.kh * qm
        if self.hold_end is not None:
            sk = ph.stuck_k
            self.tau_rec[sim.passive_idx[sk]] = self.hold_end[sk]

    def go(self) -> SimulationResult:
        sim = self.sim
        t0_wall = time.perf_counter()
        n_rec = self.n_ticks // self.record_every + 1
        nj, npas = len(sim.names), len(sim.passive)
        out_t = np.empty(n_rec)
        out_q = np.empty((n_rec, nj))
        out_v = np.empty((n_rec, nj))
        out_tau = np.empty((n_rec, nj))
        out_b = np.empty((n_rec, npas), bool)
        out_s = np.empty((n_rec, npas), bool)
        i = 0
        # brake events scheduled at t = 0 act before the first step
        while self.pending and self.pending[0].at <= 1e-15:
            be = self.pending.pop(0)
            self.brake_action(be.joint, be.action, 0.0, "scheduled")
        self.hold_end = None
        for k_tick in range(self.n_ticks + 1):
            t = k_tick * sim.dt
            meas = self.measure(t, k_tick)
            cmd = self.command(t, meas)
            if sim.servo_mode == "ideal":
                tau_t = self.ideal_torque(t)
            else:
                tau_t = self.servo(meas, cmd, t)
            if k_tick == 0 and self.phase.any_stuck:
                ph = self.phase
                qa, va = self.q[ph.idx], self.v[ph.idx]
                self.hold_end = self.hold_torques(
                    ph, qa, va, self.make_rhs(ph, tau_t)(qa, va, 0, t)
                )
            self.record_torques(tau_t)
            if k_tick % self.record_every == 0 or k_tick == self.n_ticks:
                out_t[i], out_q[i], out_v[i], out_tau[i] = t, self.q, self.v, self.tau_rec
                out_b[i], out_s[i] = self.brake, self.stuck
                i += 1
            if k_tick == self.n_ticks:
                break
            self.advance(t, min((k_tick + 1) * sim.dt, self.t_final), tau_t)
        wall = time.perf_counter() - t0_wall
        return SimulationResult(
            t=out_t[:i],
            q=out_q[:i],
            dq=out_v[:i],
            tau=out_tau[:i],
            brake=out_b[:i],
            stuck=out_s[:i],
            names=sim.names,
            tilt_joints=sim.tilt,
            passive_joints=sim.passive,
            events=self.events,
            meta={
                "model": sim.arm.name,
                "effects": asdict(sim.effects),
                "dt": sim.dt,
                "lam": sim.lam,
                "substeps": sim.substeps,
                "servo": sim.servo_mode,
                "wall_time_s": wall,
                "t_final": self.t_final,
                "integrator": "RK4, fixed step, Hermite event location",
            },
        )


# --------------------------------------------------------------------------------------
# the approximate model: the modulated pendulum with the tilt as pseudo-input
# --------------------------------------------------------------------------------------
def _simulate_pendulum(
    pend: ModulatedPendulum,
    driver,
    t_final,
    theta0,
    effects,
    dt,
    lock_at_rest,
    lock_after,
    substeps,
    record_every,
):
    e = effects
    if e.coulomb or e.stiction or e.hose_stiffness or e.hose_damping or e.mass_error or e.com_error:
        raise RangeError(
            "the modulated pendulum takes viscous friction and sensor effects only; "
            "use Effects.ideal() with viscous=..., encoder_counts=..., or simulate an arm"
        )
    if e.viscous and pend.inertia is None:
        raise RangeError(
            f"viscous friction {e.viscous} N m s needs the pendulum's inertia [kg m^2]: "
            "ModulatedPendulum(A, alpha, inertia=...)"
        )
    kind = _driver_kind(driver)
    th0 = float(np.atleast_1d(theta0)[0]) if theta0 is not None else 0.0
    if not 0.0 <= th0 <= math.pi:
        raise RangeError(f"theta0 = {th0!r} rad is outside [0, pi]")
    if not (t_final > 0 and math.isfinite(t_final)):
        raise RangeError(f"t_final = {t_final!r} s must be > 0")
    if not (dt > 0 and DT_RANGE[0] <= dt <= DT_RANGE[1]):
        raise RangeError(f"dt = {dt!r} s must be in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s")
    _check_ticks(t_final, dt)
    n = int(math.ceil(t_final / dt - 1e-9))
    names = ("phi", "theta")
    rng = np.random.default_rng(e.seed)
    res_t = TWO_PI / e.tilt_encoder_counts if e.tilt_encoder_counts else 0.0
    res_p = TWO_PI / e.encoder_counts if e.encoder_counts else 0.0
    noise = rng.normal(0, e.tilt_noise, n + 1) if e.tilt_noise else np.zeros(n + 1)
    alpha_f = 1.0 - math.exp(-TWO_PI * e.velocity_cutoff * dt) if e.velocity_cutoff else None
    th, dth = th0, 0.0
    phi_hold = 0.0
    locked = False
    rec = np.zeros((n + 1, 6))
    events: list[dict] = []
    prev = None
    vest = np.zeros(2)
    fault = None  # (time, tilt then) once the controller has failed

    def quant(x, r):
        return round(x / r) * r if r else x

    def phi_of(tt, held):
        if kind == "trajectory":
            tl = min(tt, getattr(driver, "duration", math.inf))
            return float(np.atleast_1d(driver.phi(tl))[0])
        return held

    def acc(x, v, phi):
        if locked:
            return 0.0
        return float(pend.acceleration(x, v, phi, friction=e.viscous))

    t0 = time.perf_counter()
    for k in range(n + 1):
        t = k * dt
        qm = np.array([quant(phi_of(t, phi_hold), res_t) + noise[k], quant(th, res_p)])
        if alpha_f is None:
            dqm = np.array([0.0, dth])
        else:
            raw = np.zeros(2) if prev is None else (qm - prev) / dt
            vest += alpha_f * (raw - vest)
            dqm = vest.copy()
        prev = qm
        if kind == "controller" and fault is None:
            reason = None
            try:
                out = driver(
                    t, Measurement(t, qm, dqm, names, ("phi",), () if locked else ("theta",))
                )
                cmd = float(np.atleast_1d(out[0] if isinstance(out, tuple) else out)[0])
                if not math.isfinite(cmd):
                    reason = f"the controller returned phi = {cmd}"
            except PinSnakeError as exc:
                reason = f"the controller failed: {exc}"
            if reason is None:
                phi_hold = cmd
            else:  # the safe state: lock the link, level the tilt
                fault = (t, phi_hold)
                if not locked:
                    events.append(
                        {
                            "t": t,
                            "kind": "brake_engage",
                            "joint": "theta",
                            "cause": "fault",
                            "angle": th,
                            "energy_lost": 0.5 * (pend.inertia or 0.0) * dth * dth,
                        }
                    )
                locked, dth = True, 0.0
                events.append({"t": t, "kind": "fault", "reason": reason})
        if fault is not None:
            s_ = min(max((t - fault[0]) / _Run.SAFE_RAMP, 0.0), 1.0)
            phi_hold = fault[1] * (1.0 - s_ * s_ * s_ * (10 + s_ * (-15 + 6 * s_)))
        phi_now = phi_of(t, phi_hold)
        rec[k] = (t, phi_now, th, dth, 0.0, float(locked))
        if k == n:
            break
        h = dt / substeps
        for s_ in range(substeps):
            ta = t + s_ * h

            def f(tt, x, v, held=phi_hold):
                return v, acc(x, v, phi_of(tt, held))

            k1 = f(ta, th, dth)
            if not locked and dth == 0.0 and (th == 0.0 or th == math.pi):
                # resting on an end stop: it holds the link while gravity presses it in (one
                # end_stop event on arrival, none per step while it rests there)
                if k1[1] * (1.0 if th == math.pi else -1.0) >= 0.0:
                    continue
            k2 = f(ta + h / 2, th + h / 2 * k1[0], dth + h / 2 * k1[1])
            k3 = f(ta + h / 2, th + h / 2 * k2[0], dth + h / 2 * k2[1])
            k4 = f(ta + h, th + h * k3[0], dth + h * k3[1])
            nth = th + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            ndth = dth + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            if lock_at_rest and not locked and ta >= lock_after and dth * ndth < 0:
                # locate the zero of the velocity on the Hermite interpolant and lock there
                a0, a1 = k1[1], acc(nth, ndth, phi_of(ta + h, phi_hold))

                def vel(tt, ta=ta, a0=a0, a1=a1, d0=dth, d1=ndth, h=h):
                    return _hermite(ta, ta + h, d0, d1, a0, a1, tt)

                te = brentq(vel, ta, ta + h, xtol=1e-13)
                he = te - ta
                kk1 = k1
                kk2 = f(ta + he / 2, th + he / 2 * kk1[0], dth + he / 2 * kk1[1])
                kk3 = f(ta + he / 2, th + he / 2 * kk2[0], dth + he / 2 * kk2[1])
                kk4 = f(ta + he, th + he * kk3[0], dth + he * kk3[1])
                th = th + he / 6 * (kk1[0] + 2 * kk2[0] + 2 * kk3[0] + kk4[0])
                dth = 0.0
                locked = True
                events.append(
                    {
                        "t": te,
                        "kind": "brake_engage",
                        "joint": "theta",
                        "cause": "zero_velocity",
                        "angle": th,
                        "energy_lost": 0.0,
                    }
                )
                continue
            if not locked and (nth < 0.0 or nth > math.pi):
                # end stop (joint readings stay in [0, pi]): a plastic impact, located in time
                lim = 0.0 if nth < 0.0 else math.pi

                def pos(tt, ta=ta, d0=dth, d1=ndth, x0=th, x1=nth, lim=lim, h=h):
                    return _hermite(ta, ta + h, x0, x1, d0, d1, tt) - lim

                te = brentq(pos, ta, ta + h, xtol=1e-13)
                events.append(
                    {
                        "t": te,
                        "kind": "end_stop",
                        "joint": "theta",
                        "angle": lim,
                        "energy_lost": (
                            0.5 * pend.inertia * dth**2 if pend.inertia is not None else None
                        ),
                    }
                )
                th, dth = lim, 0.0
                continue
            th, dth = (nth, ndth) if not locked else (th, 0.0)
    wall = time.perf_counter() - t0
    keep = np.arange(0, n + 1, record_every)
    if keep[-1] != n:
        keep = np.r_[keep, n]
    r = rec[keep]
    return SimulationResult(
        t=r[:, 0],
        q=r[:, [1, 2]],
        dq=np.c_[np.gradient(r[:, 1], r[:, 0]) if len(r) > 1 else np.zeros(len(r)), r[:, 3]],
        tau=np.zeros((len(r), 2)),
        brake=r[:, [5]].astype(bool),
        stuck=r[:, [5]].astype(bool),
        names=names,
        tilt_joints=("phi",),
        passive_joints=("theta",),
        events=events,
        meta={
            "model": f"ModulatedPendulum(A={pend.A:.6g}, alpha={pend.alpha:.6g})",
            "effects": asdict(effects),
            "dt": dt,
            "substeps": substeps,
            "wall_time_s": wall,
            "t_final": t_final,
            "integrator": "RK4, fixed step, Hermite event location",
        },
    )


# --------------------------------------------------------------------------------------
# public entry points
# --------------------------------------------------------------------------------------
def _angles(joints, values, what) -> dict[str, float]:
    if values is None:
        return {}
    if isinstance(values, dict):
        return {k: float(v) for k, v in values.items()}
    vals = np.atleast_1d(np.asarray(values, float))
    if vals.size != len(joints):
        raise RangeError(
            f"{what} has {vals.size} value(s) for {len(joints)} joint(s) {list(joints)}"
        )
    return dict(zip(joints, vals.tolist(), strict=True))


def simulate(
    model,
    driver,
    t_final: float,
    theta0=None,
    *,
    free: Sequence[str] | None = None,
    locked: dict[str, float] | None = None,
    effects: Effects | None = None,
    dt: float = 1e-3,
    lam: float = 100.0,
    substeps: int = 1,
    servo: str = "digital",
    lock_at_rest: bool = False,
    lock_after: float = 0.0,
    brake_events: Sequence[BrakeEvent] = (),
    record_every: int = 1,
    target=None,
) -> SimulationResult:
    """Simulate one move on the actual system (DESIGN.md section 5).

    Args:
        model: a :class:`~pin_snake.model.Subsystem` (its free joints are released, its locked
            joints start at their lock angles), an :class:`~pin_snake.model.Arm` (release
            ``free``, lock the rest at ``locked``), or a
            :class:`~pin_snake.approximate.ModulatedPendulum` (the approximate model, tilt as
            pseudo-input; default effects ideal).
        driver: a tilt trajectory (``phi``, ``dphi``, ``ddphi``, ``duration``) or a controller
            ``f(t, Measurement) -> phi_d`` (or ``(phi_d, dphi_d, ddphi_d)``).
        t_final: simulated time [s].
        theta0: initial angle(s) of the free joint(s) [rad] (a number, a sequence in the order
            of the free joints, or a dict).
        effects: unmodelled effects; default ``Effects()`` for arms, ideal for the pendulum.
        dt: control period [s]; lam: servo gain [1/s]; substeps: RK4 steps per period;
        servo: ``"digital"`` or ``"ideal"`` (see :class:`Simulator`).  On the pendulum the
            tilt is a pseudo-input: ``servo``, ``lam``, ``brake_events``, ``free`` and
            ``locked`` do not apply and are refused.  A driver with a ``reset()`` method (a
            controller) is reset first, so a controller reused for another run starts fresh.
        lock_at_rest: engage each free joint's brake when its velocity crosses zero after
            ``lock_after`` seconds (the lock of 4.1.4).
        brake_events: further scheduled or conditional brake events.
        target: target angle(s) of the free joint(s) [rad]; ``result.phases`` then holds the
            move with its final error.
    """
    if callable(getattr(driver, "reset", None)):
        driver.reset()  # a controller reused for another run starts fresh
    if isinstance(model, ModulatedPendulum):
        unused = [
            name
            for name, given in (
                ("servo", servo != "digital"),
                ("lam", lam != 100.0),
                ("brake_events", bool(brake_events)),
                ("free", free is not None),
                ("locked", bool(locked)),
            )
            if given
        ]
        if unused:
            raise RangeError(
                f"simulate() on the modulated pendulum has no servo, brakes or joints to name: "
                f"{', '.join(unused)} would be ignored (the tilt is a pseudo-input)"
            )
        res = _simulate_pendulum(
            model,
            driver,
            t_final,
            theta0,
            effects if effects is not None else Effects.ideal(),
            dt,
            lock_at_rest,
            lock_after,
            substeps,
            record_every,
        )
        _add_phase(res, "move", ("theta",), 0.0, float(t_final), target)
        return res
    if isinstance(model, Subsystem):
        arm = model.arm
        if free is not None and tuple(free) != model.free_joints:
            raise RangeError(
                f"free={list(free)} conflicts with the subsystem's {list(model.free_joints)}"
            )
        free = model.free_joints
        lock = {**model.locked, **(locked or {})}
    elif isinstance(model, Arm):
        arm = model
        free = tuple(free or ())
        lock = dict(locked or {})
    else:
        raise RangeError(
            "simulate() takes a Subsystem, an Arm or a ModulatedPendulum, got "
            f"{type(model).__name__}"
        )
    angles = {**lock, **_angles(free, theta0, "theta0")}
    q0 = arm.configuration(angles)
    events = list(brake_events)
    if lock_at_rest:
        events += [BrakeEvent(j, "engage", when="zero_velocity", after=lock_after) for j in free]
    sim = Simulator(arm, effects, dt=dt, lam=lam, substeps=substeps, servo=servo)
    res = sim.run(
        q0,
        [(0.0, float(t_final), driver)],
        t_final,
        released=free,
        brake_events=events,
        record_every=record_every,
    )
    res.meta["free"] = list(free)
    _add_phase(res, "move", free, 0.0, float(t_final), target)
    return res


def _add_phase(res: SimulationResult, name, joints, a, b, target) -> None:
    """Append the record of one move (target, reached, error, max tilt) to ``res.phases``."""
    tgt = None
    if target is not None:
        tgt = [float(x) for x in _angles(joints, target, "target").values()]
        for x in tgt:
            if not 0.0 <= x <= math.pi:
                raise RangeError(f"target {x!r} rad ({math.degrees(x):.4g} deg) is outside [0, pi]")
    sel = (res.t >= a - 1e-12) & (res.t <= b + 1e-12)
    k_end = int(np.nonzero(sel)[0][-1])
    reached = [float(res.joint(j)[k_end]) for j in joints]
    n_brake = sum(
        1 for e in res.events if e["kind"].startswith("brake") and a - 1e-12 <= e["t"] <= b + 1e-12
    )
    res.phases.append(
        {
            "name": name,
            "joints": list(joints),
            "t_start": a,
            "t_end": b,
            "target": tgt,
            "reached": reached,
            "error": None if tgt is None else [r - g for r, g in zip(reached, tgt, strict=True)],
            "max_tilt": float(res.tilt_magnitude[sel].max()),
            "brake_events": n_brake,
        }
    )


class _Reversed:
    """phi'(t) = phi(T - t): the retraction of a trajectory (4.1.2)."""

    def __init__(self, traj):
        self.traj = traj
        self.duration = float(traj.duration)

    def phi(self, t):
        return self.traj.phi(self.duration - t)

    def dphi(self, t):
        return -np.asarray(self.traj.dphi(self.duration - t))

    def ddphi(self, t):
        return self.traj.ddphi(self.duration - t)


def contraction(moves: Sequence[Move], start: dict[str, float] | None = None) -> list[Move]:
    """The reverse of a deployment sequence (2.4): moves in reverse order, each trajectory run
    backwards in time (phi'(t) = phi(T - t)), each target the joint's angle before its move
    (``start``, default 0: folded).  Controllers cannot be reversed: give their moves
    explicitly."""
    out = []
    start = start or {}
    for m in reversed(list(moves)):
        if _driver_kind(m.driver) != "trajectory":
            raise RangeError(
                f"the move of {m.joint} is driven by a controller, which has no time reverse; "
                "give the contraction's moves explicitly"
            )
        tgt = tuple(start.get(j, 0.0) for j in m.joints)
        out.append(
            replace(
                m, driver=_Reversed(m.driver), target=tgt[0] if isinstance(m.joint, str) else tgt
            )
        )
    return out


def simulate_sequence(
    arm: Arm,
    moves: Sequence[Move],
    q0: dict[str, float] | None = None,
    *,
    effects: Effects | None = None,
    dt: float = 1e-3,
    lam: float = 100.0,
    substeps: int = 1,
    servo: str = "digital",
    record_every: int = 1,
    names: Sequence[str] | None = None,
) -> SimulationResult:
    """Run moves one after another on one continuous simulation (2.4, 2.5).

    Each move releases its joints' brakes at its start, drives the tilt for its duration,
    engages the brakes (at the end, or at zero velocity with the end as backstop), then waits
    ``settle`` seconds.  ``result.phases`` has one entry per move: joints, times, target,
    reached, error, max tilt, brake events.
    """
    if not moves:
        raise RangeError("a sequence needs at least one move")
    for m in moves:
        for j in m.joints:
            if j not in arm.passive_joints:
                raise JointNameError(
                    f"move of {j!r}: not a passive joint of {arm.name} {arm.passive_joints}"
                )
    segs, events, windows = [], [], []
    t = 0.0
    for m in moves:
        t_end = t + m.duration
        segs.append((t, t_end, m.driver))
        for j in m.joints:
            events.append(BrakeEvent(j, "release", at=t))
            if m.lock == "zero_velocity":
                events.append(
                    BrakeEvent(
                        j, "engage", when="zero_velocity", after=t + m.lock_after, until=t_end
                    )
                )
            events.append(BrakeEvent(j, "engage", at=t_end))
        windows.append((t, t_end + m.settle))
        t = t_end + m.settle
    sim = Simulator(arm, effects, dt=dt, lam=lam, substeps=substeps, servo=servo)
    res = sim.run(
        arm.configuration(q0 or {}),
        segs,
        t,
        released=(),
        brake_events=events,
        record_every=record_every,
    )
    labels = list(names) if names is not None else [f"move {i + 1}" for i in range(len(moves))]
    if len(labels) != len(moves):
        raise RangeError(f"{len(labels)} names for {len(moves)} moves")
    for m, (a, b), label in zip(moves, windows, labels, strict=True):
        _add_phase(res, label, m.joints, a, b, m.target)
    return res
