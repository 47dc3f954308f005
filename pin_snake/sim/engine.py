"""The simulator: reduced Pinocchio models per phase, and the RK4 loop between events.

The run ties the sensors, the servo, the contacts and the events together.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import asdict

import numpy as np
import pinocchio as pin

from ..errors import JointNameError, PinSnakeError, RangeError
from ..integrate import rk4_vector
from ..model import Arm
from .config import DT_RANGE, TWO_PI, BrakeEvent, Effects, _check_ticks
from .contacts import ContactMixin
from .drives import tilt_drive
from .energy import EnergyMixin
from .events import EventMixin
from .friction import resolve_friction
from .hotpath import HotPathMixin, reduced_models
from .result import SimulationResult
from .sensors import SensorMixin
from .servo import ServoMixin

#: the largest lam * dt the digital servo takes: its sampled loop (D.1 with the tilt observer
#: and the integral) is unstable from 1 (|z| = 1.000 at lam = 100 1/s, dt = 10 ms; 4.2 at
#: 20 ms), so half of that keeps a margin
LAM_DT_MAX = 0.5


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
    """Reduced models for one set of moving joints: the plant's, and the servo's nominal one.

    The servo models the same contact state as the plant: a joint held by its brake, by
    stiction or at an end stop is locked in the servo's model too, until it breaks away (a
    released joint that stiction holds is not free; modelling it as free made the servo's
    torque off by H12 G2 / H22 and broke the stiction, audit-ch3-sim 5(c)).
    """

    def __init__(
        self,
        sim: Simulator,
        q_full: np.ndarray,
        moving: tuple[str, ...],
        released: tuple[str, ...],
    ):
        self.moving = moving
        self.commanded = moving
        shared = reduced_models(sim, q_full, moving)
        (self.plant, self.pdata, self.ctrl, self.cdata, self.stage) = shared[:5]
        self.idx, self.cidx, self.pas, self.clower = shared[5:]
        self.nt = sim.n_tilt
        self.released = released  # passive joints whose brakes are off (the controller's view)
        self.tau = np.zeros(len(moving))

    def set_friction(self, sim: Simulator, brake: np.ndarray, direction: np.ndarray) -> None:
        """Constant friction/hose data of this phase: tau_p = bias - cv v - kh q (per joint)."""
        e = sim.effects
        k = self.pas
        kin = np.where(brake[k], sim.rating[k], sim.coulomb[k])
        self.cv = sim.viscous[k] + e.hose_damping
        self.kh = e.hose_stiffness
        self.bias = e.hose_stiffness * e.hose_rest - kin * direction[k]
        self.scalar = len(k) == 1
        self.bias0 = float(self.bias[0]) if self.scalar else 0.0
        self.cv0 = float(self.cv[0]) if self.scalar else 0.0


class Simulator:
    """The actual system for one arm (see the module docstring).

    Args:
        arm: the loaded arm (its model, with the tilt drive's reflected inertia as armature
            (drives.py), is the nominal one the servo uses; the plant has the armature too,
            and the hexapod's tilt limits are its legs', not the URDF's).
        effects: unmodelled effects (default ``Effects()``, plausible values).
        dt: control period [s]: servo, controller and sensors run at 1/dt.
        lam: servo gain lambda of (D.1) [1/s] (100: a 16 Hz loop, usual for a harmonic
            drive servo at 1 kHz).
        substeps: RK4 steps per control period.
        servo: ``"digital"`` (computed torque on the nominal model from measurements, held
            over each period, saturated), ``"ideal"`` (the tilt follows (D.1) exactly) or
            ``"pseudo"`` (the tilt is a pseudo-input: it follows a trajectory exactly, or
            steps to a controller's command at each tick and holds it; no tilt torque is
            recorded, and ``lam`` does not apply).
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
        if servo not in ("digital", "ideal", "pseudo"):
            raise RangeError(f"servo = {servo!r}: 'digital', 'ideal' or 'pseudo'")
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
        if servo == "digital" and lam * dt > LAM_DT_MAX:
            # the sampled loop of (D.1) with its observer is unstable from lam * dt = 1
            raise RangeError(
                f"lam * dt = {lam * dt:g} (lam = {lam:g} 1/s, dt = {dt:g} s): the digital "
                f"servo's sampled loop needs lam * dt <= {LAM_DT_MAX:g} (unstable from 1); "
                "shorten dt or lower lam"
            )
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
        # the tilt drive (drives.py): its reflected inertia on the plant and on the servo's
        # nominal model (the servo knows its drive), and its limits
        self.drive = tilt_drive(
            arm,
            np.array([lim("effortLimit", n) for n in self.tilt]),
            np.array([lim("velocityLimit", n) for n in self.tilt]),
        )
        self.effort, self.vmax = self.drive.effort.copy(), self.drive.velocity.copy()
        self.nominal_model = pin.Model(arm.model)
        for n, j_drive in zip(self.tilt, self.drive.armature, strict=True):
            iv = m.joints[m.getJointId(n)].idx_v
            self.plant_model.armature[iv] = j_drive
            self.nominal_model.armature[iv] = j_drive
        self.rating = np.array([lim("effortLimit", n) for n in self.passive])
        # friction of each passive joint: viscous [N m s], Coulomb and stiction [N m]
        self.viscous, self.coulomb, self.stiction = resolve_friction(self.effects, arm)
        self.passive_idx = np.array([self.names.index(n) for n in self.passive], int)
        self._phase_cache: dict = {}  # (moving joints, locked angles) -> reduced models (hotpath)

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
            q0: the full Pinocchio configuration at t = 0 [rad], shape (model.nq,), at rest.
            segments: (t_start, t_end, driver) in time order; a driver's clock starts at its
                t_start; between and after segments the tilt holds its last commanded angle.
            released: passive joints whose brakes are released at t = 0.
            brake_events: scheduled and conditional brake events.
            record_every: record one control period in this many.
            t_final: simulated time [s], > 0.

        Returns:
            The run's :class:`SimulationResult`.

        Raises:
            RangeError: ``t_final`` not a positive finite time, or not a whole number of
                control periods.
        """
        return _Run(self, q0, segments, t_final, released, brake_events, record_every).go()


class _Run(HotPathMixin, SensorMixin, ServoMixin, ContactMixin, EventMixin, EnergyMixin):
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
        # a released link without stiction starts free (ContactMixin.start_free)
        self.stuck = self.brake | (sim.stiction > 0)
        self.direction = np.zeros(npas)
        self.at_stop = np.zeros(npas)
        self.events: list[dict] = []
        self.pending = sorted([b for b in brake_events if b.at is not None], key=lambda b: b.at)
        self.conditional = [[b, False] for b in brake_events if b.when is not None]
        self.fault: tuple[float, np.ndarray] | None = None  # (time, tilt then) once faulted
        self.at_tilt_limit = False
        self.record_every = int(record_every)
        self.pseudo = sim.servo_mode == "pseudo"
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
            1.0 - math.exp(-e.velocity_bandwidth * sim.dt) if e.velocity_bandwidth else None
        )
        self.prev_meas = None
        self.vel_est = np.zeros(len(names))
        self.tilt_pos = np.zeros(sim.n_tilt)  # the servo's tilt observer [rad] ...
        self.tilt_vel = np.zeros(sim.n_tilt)  # ... and [rad/s] (sensors.observe_tilt)
        pole = math.exp(-3.0 * sim.lam * sim.dt)  # its double pole at -3 lam
        self.obs_l1, self.obs_l2 = 1.0 - pole * pole, (1.0 - pole) ** 2
        self.servo_acc = np.zeros(sim.n_tilt)  # the tilt acceleration it held [rad/s^2]
        # the servo's integral torque [N m]: it has held the arm at q0, brakes engaged, before
        # the run, so its integral has settled to the plant's gravity less the model's
        g_plant = pin.computeGeneralizedGravity(sim.plant_model, sim.plant_model.createData(), q)
        g_model = pin.computeGeneralizedGravity(sim.arm.model, sim.arm.model.createData(), q)
        self.tau_i = (g_plant - g_model)[: sim.n_tilt].copy()
        self.noise = (
            sim.rng.normal(0.0, e.tilt_noise, size=(self.n_ticks + 1, sim.n_tilt))
            if e.tilt_noise
            else None
        )
        self.sat = False
        self.last_cmd = None
        self.active = None
        self.bad_tilt = None  # (t, phi) of a non-finite tilt met within a step (pseudo_tilt)
        self._tilt_memo: dict = {}  # (t, t0, id(trajectory)) -> pseudo_tilt's answer
        self.cmd = (np.zeros(sim.n_tilt),) * 3
        self.tau_rec = np.zeros(len(names))
        self.fdata = sim.plant_model.createData()
        self.hq, self.hv, self.ha = (np.zeros(len(names)) for _ in range(3))
        self.init_contacts()
        self.init_energy()
        self.phase = self.new_phase()

    def new_phase(self) -> _Phase:
        sim = self.sim
        moving = (*sim.tilt, *(n for k, n in enumerate(sim.passive) if not self.stuck[k]))
        released = tuple(n for k, n in enumerate(sim.passive) if not self.brake[k])
        ph = _Phase(sim, self.q, moving, released)
        ph.set_friction(sim, self.brake, self.direction)
        ph.stuck_k = np.nonzero(self.stuck)[0]
        caps = np.array([self.capacity(int(k)) for k in ph.stuck_k]).reshape(-1, 2)
        ph.cap_lo, ph.cap_hi = caps[:, 0], caps[:, 1]
        ph.cap_lo_l, ph.cap_hi_l = ph.cap_lo.tolist(), ph.cap_hi.tolist()
        ph.any_stuck = bool(ph.stuck_k.size)
        ph.rhs = self.make_rhs(ph)
        ph.events = []
        for j in range(ph.nt, len(moving)):
            k = int(ph.pas[j - ph.nt])
            ii = int(sim.passive_idx[k])
            ph.events.append((j, k, moving[j], float(sim.lower[ii]), float(sim.upper[ii])))
        return ph

    def make_rhs(self, ph: _Phase, tau_t=None):
        """The phase's right-hand side f(q, v, stage) -> accelerations of its moving joints.

        The servo torque is held in ``ph.tau[:nt]`` (set here if ``tau_t`` is given).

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
        if self.sim.servo_mode != "digital":
            n = len(ph.moving)
            acc = np.zeros(n)
            rnea, crba = pin.rnea, pin.crba
            lower = np.tril_indices(n - nt, -1)
            tilt_acc = self.tilt_acceleration
            pseudo = self.pseudo_tilt if self.sim.servo_mode == "pseudo" else None

            if pseudo is not None and n == nt + 1:  # one free link (the pendulum)
                return self._pseudo_rhs1(ph, pseudo)

            def rhs(qm, vm, stage=0, t=0.0):
                if pseudo is None:
                    a_t = tilt_acc(t, qm[:nt], vm[:nt])
                else:  # the tilt is prescribed: its state is the command's, not integrated
                    p, dp, a_t = pseudo(t)
                    qm, vm = qm.copy(), vm.copy()
                    qm[:nt], vm[:nt] = p, dp
                out = np.empty(n)
                out[:nt] = a_t
                if n == nt:
                    return out
                acc[:nt] = a_t
                acc[nt:] = 0.0
                d = datas[stage]
                r = rnea(model, d, qm, vm, acc)[nt:] - (bias - cv * vm[nt:] - kh * qm[nt:])
                if pseudo is not None and n == nt + 1:  # one free link (the pendulum): a ratio
                    out[nt] = -r[0] / crba(model, d, qm)[nt, nt]
                    return out
                m = crba(model, d, qm)[nt:, nt:].copy()
                m[lower] = m.T[lower]
                out[nt:] = -np.linalg.solve(m, r)
                return out

            return rhs
        if ph.scalar:
            b0, cv = ph.bias0, ph.cv0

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
        p, dp, ddp = self.pseudo_tilt(t)
        lam = self.sim.lam
        return ddp - 2 * lam * (dphi - dp) - lam * lam * (phi - p)

    #: one classical Runge-Kutta step of (q, v) with accelerations rhs(q, v, stage, t)
    #: (:func:`pin_snake.integrate.rk4_vector`)
    rk4 = staticmethod(rk4_vector)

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
            if self.pseudo and self.prescribe(qb, vb, t_cur, t_stop):
                continue  # a non-finite tilt within the step: dropped, the safe state from t_cur
            ab = rhs(qb, vb, 0, t_stop).copy()
            ht1 = self.hold_torques(ph, qb, vb, ab) if ph.any_stuck else None
            ev = self.find_event(rhs, t_cur, t_stop, qa, va, aa, qb, vb, ab, ht1)
            if ev is None:
                self.q[ph.idx], self.v[ph.idx] = qb, vb
                self.account(ph, t_cur, t_stop, (qa, va, aa), (qb, vb, ab), tau_t)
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
                self.acc_end = ab
                self.hold_end = ht1
                return
            t_ev = ev[0]
            if t_ev > t_cur:
                h = (t_ev - t_cur) / sim.substeps
                qe, ve, a1 = qa, va, aa
                for i_s in range(sim.substeps):
                    qe, ve = self.rk4(rhs, qe, ve, h, a1, t_cur + i_s * h)
                    a1 = None
                if self.pseudo:
                    self.prescribe(qe, ve, t_cur, t_ev)
                self.q[ph.idx], self.v[ph.idx] = qe, ve
                ae = rhs(qe, ve, 0, t_ev).copy()
                self.account(ph, t_cur, t_ev, (qa, va, aa), (qe, ve, ae), tau_t)
            t_cur = t_ev
            self.apply_event(ev, tau_t)

    def prescribe(self, qb, vb, t0: float, t1: float) -> bool:
        """``servo="pseudo"``: the tilt of the step's end state is the command's at ``t1``.

        Sets the tilt entries of ``qb``, ``vb`` (changed in place; RK4 integrated its
        acceleration).  A non-finite tilt met within [t0, t1] instead puts the arm in its safe
        state at t0 (the step is dropped).

        Args:
            qb: the step's end configuration (reduced), changed in place.
            vb: the step's end velocities (reduced), changed in place.
            t0: the step's start [s].
            t1: its end [s].

        Returns:
            True if the arm went to its safe state (the step is dropped).
        """
        nt = self.sim.n_tilt
        p, dp, _ = self.pseudo_tilt(t1)
        if self.bad_tilt is None and np.isfinite(qb).all() and np.isfinite(vb).all():
            qb[:nt], vb[:nt] = p, dp
            return False
        tb, val = self.bad_tilt if self.bad_tilt is not None else (t1, math.nan)
        self.bad_tilt = None
        self.enter_safe_state(t0, f"the trajectory gave phi = {val!r} at t = {tb:.6g} s")
        return True

    def record_torques(self, tau_t) -> None:
        """The torques recorded: servo, passive torques of moving joints, holding torques."""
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
        # brake events scheduled at t = 0 set the initial state: they act before the first step,
        # their engagement time elapsed before the run
        while self.pending and self.pending[0].at <= 1e-15:
            be = self.pending.pop(0)
            self.brake_action(be.joint, be.action, 0.0, "scheduled", initial=True)
        self.hold_end = None
        nt = sim.n_tilt
        servo = self.servo1 if nt == 1 else self.servo  # one tilt joint: on floats
        if nt == 1:
            self._vmax0, self._effort0 = float(sim.vmax[0]), float(sim.effort[0])
        for k_tick in range(self.n_ticks + 1):
            t = k_tick * sim.dt
            meas = self.measure(t, k_tick)
            cmd = self.command(t, meas)
            if self.pseudo:  # the tilt is the command's (prescribe); no torque drives it
                p, dp, _ = self.pseudo_tilt(t)
                self.q[:nt], self.v[:nt] = p, dp
                tau_t = np.zeros(nt)
            elif sim.servo_mode == "ideal":
                tau_t = self.ideal_torque(t)
            else:
                tau_t = servo(meas, cmd, t)
            if k_tick == 0:
                self.start_free(tau_t)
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
        for k in range(npas):  # a brake still slipping at the end: its stop so far
            self.close_stop(k, self.t_final, 0.0, locked=False)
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
            energy=self.energy_report(),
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
