"""Contacts of the passive joints: brakes, stiction and end stops.

The brakes have an engagement delay, stop a moving link at the rated torque, release, and slip.

A brake commanded to engage applies its torque ``Effects.brake_engage_time`` later.  On a link at
rest it then holds up to its rating.  On a moving link it is the kinetic friction of the link at
its rating (the engine's friction law): the link decelerates over a finite travel and locks
where its velocity reaches zero, if the holding torque there is within the rating (otherwise
it slips on).  Its ``brake_engage`` event records the stop: ``velocity`` [rad/s] at the command,
``t_applied`` [s], ``travel`` [rad] and ``stop_duration_s`` from the command to the lock,
``locked``, and ``energy_lost``, the brake's friction work [J].  The torque is a step at
``t_applied`` (a real brake's rises over some ms): a quick stop's deceleration can make a
locked outboard joint's brake slip for an instant: about 1e-11 rad on hexapod4 with the
outboard joint on its stop, 3.5e-3 deg with joint4 locked at 90 deg (its 12 N m brake sees
14 N m while joint2's brake stops the arm).
"""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .config import BrakeEvent

if TYPE_CHECKING:
    from .engine import _Phase


class ContactMixin:
    """Brakes, stiction and end stops of a run (mixed into the engine's ``_Run``)."""

    def init_contacts(self) -> None:
        """The brakes' engagement state (called once by the run)."""
        npas = len(self.sim.passive)
        self.engage_due = np.full(npas, math.nan)  # when a commanded brake applies [s]
        self.engage_item: list = [None] * npas  # its entry in ``pending``
        self.stop_rec: list = [None] * npas  # the brake_engage event of a stop under way
        self.brake_work = np.zeros(npas)  # the applied brake's friction work so far [J]

    def hold_torques(self, ph: _Phase, qm, vm, am) -> np.ndarray:
        """Torque each locked passive joint's brake, stop or stiction must supply [N m].

        Pinocchio's RNEA on the plant at the phase's state (the locked joints at rest), plus
        the hose spring's torque.

        Args:
            ph: the current phase.
            qm: angles of the phase's moving joints [rad], shape (n_moving,).
            vm: their velocities [rad/s], shape (n_moving,).
            am: their accelerations [rad/s^2], shape (n_moving,).

        Returns:
            The holding torques [N m], shape (n_passive,), over every passive joint.
        """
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

    def start_free(self, tau_t) -> None:
        """Give each free passive joint at rest at t = 0 the direction it starts to slide in.

        A released link without stiction starts free (the run's initial state): nothing holds
        it at rest, so the servo models it free from the first period on, as the plant moves
        it.  (It used to start stuck and break away at t = 0 against the 1e-9 N m floor of
        :meth:`capacity`, after the servo had computed the first period's torque on a model
        with the link locked: 1.3e-10 rad on fixed3's link 2, against MuJoCo.)  The direction
        of its initial acceleration is its slip direction, so its turning points are located
        (``reverse`` events) as after a slip.  Under ``servo="pseudo"`` the links keep no
        direction until they stick or slip (unchanged).

        Args:
            tau_t: the first period's tilt torque [N m], shape (n_tilt,).
        """
        if self.pseudo:
            return
        ph = self.phase
        pidx = self.sim.passive_idx
        todo = [i for i, k in enumerate(ph.pas) if self.direction[k] == 0 and self.v[pidx[k]] == 0]
        if not todo:
            return
        qm, vm = self.q[ph.idx], self.v[ph.idx]
        acc = self.make_rhs(ph, tau_t)(qm, vm, 0, 0.0)
        for i in todo:
            a = float(acc[ph.nt + i])
            if a != 0.0:
                self.direction[ph.pas[i]] = math.copysign(1.0, a)

    def capacity(self, k: int) -> tuple[float, float]:
        """The range of holding torque passive joint k's contact can supply while it is stuck.

        Its brake's rating if the brake is applied, else its stiction (at least 1e-9 N m); on
        an end stop the torque the stop supplies is unbounded (``hi = inf`` on the lower stop,
        ``lo = -inf`` on the upper).

        Args:
            k: index of the joint in the passive joints.

        Returns:
            ``(lo, hi)`` [N m], the bounds of the holding torque of :meth:`hold_torques`.
        """
        static = self.sim.rating[k] if self.brake[k] else self.sim.stiction[k]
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
        """Plastic stop of moving passive joint k; the energy it dissipates [J].

        The stop is an end stop, or a brake applied at a located zero of the velocity.

        With the ideal servo the tilt's motion is held through the impulse: the tilt drive's
        impulse then does work on the links (``self.add_impulse`` records both).

        Args:
            k: index of the joint in the passive joints.

        Returns:
            The kinetic energy the impulse removes [J]: 1/2 v^2 / (M^-1)_jj of the joint.
        """
        ph = self.phase
        name = self.sim.passive[k]
        j = ph.moving.index(name)
        qm = self.q[ph.idx]
        vm = self.v[ph.idx].copy()
        nt = ph.nt
        ideal = self.sim.servo_mode != "digital"
        if ideal:
            # the ideal servo holds the tilt's motion: the impulse acts on the free joints only
            hfull = pin.crba(ph.plant, ph.pdata, qm).copy()
            lo = np.tril_indices(hfull.shape[0], -1)
            hfull[lo] = hfull.T[lo]
            minv = np.zeros((len(vm), len(vm)))
            minv[nt:, nt:] = np.linalg.inv(hfull[nt:, nt:])
        else:
            minv = pin.computeMinverse(ph.plant, ph.pdata, qm).copy()
            lo = np.tril_indices(minv.shape[0], -1)
            minv[lo] = minv.T[lo]
        p = -vm[j] / minv[j, j]
        lost = 0.5 * vm[j] ** 2 / minv[j, j]
        dv = minv[:, j] * p
        # the tilt drive's impulse hfull[:nt] dv (ideal servo) works at the unchanged tilt rate
        tilt_work = float(hfull[:nt] @ dv @ vm[:nt]) if ideal else 0.0
        vm = vm + dv
        vm[j] = 0.0
        self.v[ph.idx] = vm
        self.stuck[k] = True
        self.direction[k] = 0.0
        self.add_impulse(float(lost), tilt_work)
        return float(lost)

    def brake_action(
        self, be_joint: str, action: str, t: float, cause: str, initial: bool = False
    ) -> None:
        """Command a brake to engage or release at time t.

        An engage command on a brake whose engagement is due applies it; one that sets the
        ``initial`` state (at t = 0, before the run) applies at once.

        Args:
            be_joint: the passive joint whose brake is commanded.
            action: ``"engage"`` or ``"release"``.
            t: time [s].
            cause: why, recorded in the event (e.g. ``"scheduled"``, ``"zero_velocity"``,
                ``"fault"``).
            initial: the command sets the state before the run (no engagement time).
        """
        k = self.sim.passive.index(be_joint)
        if action == "engage":
            self._engage(k, t, cause, initial)
        else:
            self._release(k, t, cause)

    def _engage(self, k: int, t: float, cause: str, initial: bool = False) -> None:
        """Command passive joint k's brake to engage at t [s].

        Record the command, and apply the brake now (no engagement time, or the initial
        state) or schedule it.
        """
        sim = self.sim
        if self.brake[k]:
            return
        if not math.isnan(self.engage_due[k]):  # engaging: apply once it is due
            if t >= self.engage_due[k] - 1e-15:
                self._apply(k, t, at_rest=False)
            return
        name = sim.passive[k]
        idx = sim.names.index(name)
        delay = 0.0 if initial else float(sim.effects.brake_engage_time)
        rec = {
            "t": t,
            "kind": "brake_engage",
            "joint": name,
            "cause": cause,
            "angle": float(self.q[idx]),
            "velocity": float(self.v[idx]),
            "t_applied": t + delay,
            "energy_lost": 0.0,
            "travel": None,
            "stop_duration_s": None,
            "locked": None,
        }
        self.events.append(rec)
        self.stop_rec[k] = rec
        if delay > 0:
            self.engage_due[k] = t + delay
            self.engage_item[k] = item = BrakeEvent(name, "engage", at=t + delay)
            bisect.insort(self.pending, item, key=lambda b: b.at)
            return
        # a lock at a located zero of the velocity (4.1.4) holds the link where it turns
        self._apply(k, t, at_rest=cause == "zero_velocity")

    def _apply(self, k: int, t: float, at_rest: bool) -> None:
        """The brake of passive joint k applies its torque at t [s]."""
        idx = self.sim.names.index(self.sim.passive[k])
        self.engage_due[k] = math.nan
        self.engage_item[k] = None
        self.brake[k] = True
        if self.stuck[k] or at_rest or self.v[idx] == 0.0:
            lost = 0.0 if self.stuck[k] else self.impulsive_stop(k)
            self.close_stop(k, t, lost, locked=True)
        else:  # it slides against the rating until its velocity reaches zero
            self.brake_work[k] = 0.0
            self.direction[k] = math.copysign(1.0, self.v[idx])
        self.phase = self.new_phase()

    def close_stop(self, k: int, t: float, lost: float, locked: bool) -> None:
        """Complete the record of passive joint k's brake stop (if one is under way) at t [s].

        Args:
            k: index of the joint in the passive joints.
            t: time [s].
            lost: energy dissipated by an impulse that ended it [J] (added to the brake's
                friction work).
            locked: whether the link came to rest (False: released, or still slipping at the
                end of the run).
        """
        rec = self.stop_rec[k]
        if rec is None:
            return
        idx = self.sim.names.index(self.sim.passive[k])
        rec["travel"] = float(self.q[idx] - rec["angle"])
        rec["stop_duration_s"] = float(t - rec["t"])
        rec["energy_lost"] = float(self.brake_work[k] + lost)
        rec["locked"] = bool(locked)
        self.stop_rec[k] = None
        self.brake_work[k] = 0.0

    def _release(self, k: int, t: float, cause: str) -> None:
        """Release passive joint k's brake at t [s] (at once), or call off its engagement."""
        engaging = not math.isnan(self.engage_due[k])
        if not (self.brake[k] or engaging) or self.fault is not None:
            return
        if engaging:  # released before it applied: the engagement is called off
            item = self.engage_item[k]
            self.pending = [b for b in self.pending if b is not item]
            self.engage_due[k] = math.nan
            self.engage_item[k] = None
        self.brake[k] = False
        self.close_stop(k, t, 0.0, locked=False)
        name = self.sim.passive[k]
        self.events.append(
            {
                "t": t,
                "kind": "brake_release",
                "joint": name,
                "cause": cause,
                "angle": float(self.q[self.sim.names.index(name)]),
            }
        )
        self.phase = self.new_phase()
