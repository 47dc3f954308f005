"""The result of a simulation.

The recorded motion, torques, brakes and events, saved as ``.npz`` and exported as CSV.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._checks import angle
from .._json import to_plain as _plain
from ..errors import DataError, JointNameError, RangeError
from .config import _angles


def _columns(series: str, joints: str, doc: str) -> property:
    """A read-only property: some columns of the time series ``series``.

    The columns of ``series`` (shape (N, n_joints)) of the joints named in the field
    ``joints``, shape (N, len(joints)).
    """

    def get(self) -> np.ndarray:
        cols = [self.names.index(j) for j in getattr(self, joints)]
        return getattr(self, series)[:, cols]

    return property(get, doc=doc)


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
            end_stop, saturation start/end).  A ``brake_engage`` event also holds the stop it
            commands: ``velocity`` [rad/s], ``t_applied`` [s], ``travel`` [rad],
            ``stop_duration_s``, ``locked`` and ``energy_lost`` [J] (sim.contacts).
        phases: list of {name, t_start, t_end, joints, target(s), reached, error, max_tilt}
            for deployment sequences.
        meta: what was simulated (model, effects, dt, lam, wall time).
        energy: the run's energy flows [J] (``sim.energy``): ``tilt_work_J`` (the integral of
            tau_tilt . dphi, with ``tilt_impulse_work_J`` the part done by the ideal servo's
            impulses at plastic stops), ``hose_spring_work_J``, and ``dissipated_J``, the
            work against friction and brakes (``friction_J``) plus the plastic stops' loss
            (``impulsive_J``).  E(end) - E(0) = tilt_work + hose_spring_work - dissipated, with
            E the kinetic (with the tilt rotor's 1/2 J_r dphi^2) plus gravitational potential
            energy of the plant (its perturbed masses).  Empty for the pendulum.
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
    energy: dict = field(default_factory=dict)

    phi = _columns("q", "tilt_joints", "Tilt angle(s) [rad], shape (N, n_tilt).")
    theta = _columns("q", "passive_joints", "Passive joint angles [rad], shape (N, n_passive).")
    dtheta = _columns("dq", "passive_joints", "Passive joint rates [rad/s], shape (N, n_passive).")
    tau_tilt = _columns("tau", "tilt_joints", "Applied tilt torque(s) [N m], shape (N, n_tilt).")

    def joint(self, name: str) -> np.ndarray:
        """The angle of one joint over time.

        Args:
            name: a joint of ``names``.

        Returns:
            Its angle [rad], shape (N,).

        Raises:
            JointNameError: ``name`` is not a joint of the result.
        """
        if name not in self.names:
            raise JointNameError(f"no joint {name!r} in this result; joints are {self.names}")
        return self.q[:, self.names.index(name)]

    @property
    def tilt_magnitude(self) -> np.ndarray:
        """|phi| (fixed axis) or sqrt(phi_x^2 + phi_y^2) (hexapod), shape (N,)."""
        return np.sqrt(np.sum(self.phi**2, axis=1))

    @property
    def max_tilt(self) -> float:
        """The largest :attr:`tilt_magnitude` of the run [rad]."""
        return float(self.tilt_magnitude.max())

    @property
    def saturated(self) -> bool:
        """Whether the tilt drive saturated (a ``saturation_start`` event) during the run."""
        return any(e["kind"] == "saturation_start" for e in self.events)

    def final_theta(self) -> dict[str, float]:
        """The passive joints' angles at the last sample {joint: angle [rad]}."""
        return {j: float(self.q[-1, self.names.index(j)]) for j in self.passive_joints}

    def settle_time(self, joint: str, target: float, tol: float = math.radians(0.5)) -> float:
        """First time after which ``joint`` stays within ``tol`` of ``target`` (nan if never).

        Args:
            joint: a joint of ``names``.
            target: the angle it settles at [rad].
            tol: the band about ``target`` [rad] (default 0.5 deg).

        Returns:
            The time [s] of the first sample from which every sample is within ``tol``
            (the first sample's time if all are; nan if the last one is not).

        Raises:
            JointNameError: ``joint`` is not a joint of the result.
        """
        x = self.joint(joint)
        bad = np.abs(x - target) > tol
        if bad[-1]:
            return math.nan
        idx = np.nonzero(bad)[0]
        return float(self.t[0] if idx.size == 0 else self.t[min(idx[-1] + 1, len(self.t) - 1)])

    def joint_at(self, name: str, t: float) -> float:
        """``name``'s angle [rad] at the first sample at or after ``t`` [s].

        A sample within 1e-9 s before ``t`` counts; a ``t`` after the end gives the last
        sample.
        """
        x = self.joint(name)
        k = int(np.searchsorted(self.t, t - 1e-9))
        return float(x[min(k, len(x) - 1)])

    def settle_times(self, joints, targets=None, tol: float = math.radians(0.5)) -> dict:
        """:meth:`settle_time` of each of ``joints``, keyed by joint.

        Args:
            joints: joint names.
            targets: one target angle per joint [rad]; None: each joint's final angle.
            tol: the band about each target [rad] (default 0.5 deg).

        Returns:
            {joint: settle time [s] (nan if never)}.
        """
        if targets is None:
            return {j: self.settle_time(j, float(self.joint(j)[-1]), tol) for j in joints}
        return {j: self.settle_time(j, g, tol) for j, g in zip(joints, targets, strict=True)}

    def kinetic_energy_lost(self) -> float:
        """Energy dissipated at events [J].

        The brakes' friction work while they stop moving links, and the plastic stops' loss
        (the sum of the events' ``energy_lost``; the whole dissipation, friction of the free
        links included, is ``energy["dissipated_J"]``).
        """
        return float(sum(e.get("energy_lost") or 0.0 for e in self.events))

    # --- files ---------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Save as ``.npz`` (arrays plus JSON for names, events, phases, meta and energy).

        Args:
            path: the file, ending in ``.npz`` (its folder is created).

        Returns:
            The path written.

        Raises:
            RangeError: ``path`` does not end in ``.npz``.
        """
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
            "energy": self.energy,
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
        """A result saved by :meth:`save`.

        Args:
            path: the ``.npz`` file.

        Returns:
            The :class:`SimulationResult`.

        Raises:
            DataError: the file cannot be read, or is not a result written by :meth:`save`
                (missing arrays, wrong shapes, joint roles not among its names).
        """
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
            res = cls(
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
                energy=side.get("energy", {}),
            )
        n, nj, npas = res.t.size, len(res.names), len(res.passive_joints)
        shapes = {
            "t": (res.t.shape, (n,)),
            "q": (res.q.shape, (n, nj)),
            "dq": (res.dq.shape, (n, nj)),
            "tau": (res.tau.shape, (n, nj)),
            "brake": (res.brake.shape, (n, npas)),
            "stuck": (res.stuck.shape, (n, npas)),
        }
        for key, (got, want) in shapes.items():
            if got != want:
                raise ValueError(
                    f"its {key} has shape {got}, not {want} for {n} samples of the joints "
                    f"{list(res.names)}"
                )
        if n < 1 or not set(res.tilt_joints) | set(res.passive_joints) <= set(res.names):
            raise ValueError(f"no samples, or joint roles not among its names {list(res.names)}")
        return res

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per sample: t, each joint's angle, velocity, torque, brake flags.

        The header names the units (``t_s``, ``<joint>_rad``, ``<joint>_rad_s``,
        ``<joint>_Nm``, ``<passive joint>_brake`` as 0 or 1).

        Args:
            path: the CSV file (its folder is created).

        Returns:
            The path written.
        """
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
        """The numbers the CLI prints, as a JSON-ready dict (degrees in ``_deg`` fields).

        Like :meth:`pin_snake.planning.Plan.summary` it stays a plain dict: it is the CLI's
        output format (unit-suffixed, nested event and phase records), and the result itself
        is the typed object.

        ``events`` lists every event but the ``reverse`` ones (a free link's velocity changing
        sign under friction: hundreds a second while the tilt servo's dither shakes a resting
        link), which ``event_counts`` counts with the others; ``events`` on the result keeps
        them all.

        Returns:
            A dict with ``final_theta_deg``, ``max_tilt_deg``, ``max_tilt_torque_Nm``,
            ``saturated``, ``kinetic_energy_lost_J``, ``energy_J``, ``brake_stops``,
            ``events``, ``event_counts``, ``phases``, ``duration_s`` and ``settle_time_s``
            (0.5 deg bands about the phases' targets).
        """
        counts: dict[str, int] = {}
        for e in self.events:
            counts[e["kind"]] = counts.get(e["kind"], 0) + 1
        out = {
            "final_theta_deg": {j: math.degrees(v) for j, v in self.final_theta().items()},
            "max_tilt_deg": math.degrees(self.max_tilt),
            "max_tilt_torque_Nm": float(np.abs(self.tau_tilt).max()),
            "saturated": self.saturated,
            "kinetic_energy_lost_J": self.kinetic_energy_lost(),
            "energy_J": dict(self.energy),
            "brake_stops": [_stop_deg(e) for e in self.events if e["kind"] == "brake_engage"],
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


def _event_deg(e: dict) -> dict:
    out = dict(e)
    for k in list(out):
        if k in ("angle", "target", "excess", "travel") and out[k] is not None:
            out[f"{k}_deg"] = math.degrees(out.pop(k))
        elif k == "velocity":
            out["velocity_deg_s"] = math.degrees(out.pop(k))
    return out


def _stop_deg(e: dict) -> dict:
    """A brake_engage event as a stop, in degrees.

    The link's speed at the command, its travel and time to rest, the brake's friction work.
    """
    travel = e.get("travel")
    return {
        "t": e["t"],
        "joint": e["joint"],
        "velocity_deg_s": math.degrees(e.get("velocity", 0.0)),
        "travel_deg": None if travel is None else math.degrees(travel),
        "stop_duration_s": e.get("stop_duration_s"),
        "locked": e.get("locked"),
        "energy_lost_J": e.get("energy_lost"),
    }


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


def _add_phase(res: SimulationResult, name, joints, a, b, target) -> None:
    """Append the record of one move (target, reached, error, max tilt) to ``res.phases``."""
    tgt = None
    if target is not None:
        tgt = [float(x) for x in _angles(joints, target, "target").values()]
        for j, x in zip(joints, tgt, strict=True):
            angle(f"target[{j!r}]", x)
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
