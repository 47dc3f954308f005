"""Contacts of the passive joints: brakes (engage, release, slip), stiction and end stops."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from .engine import _Phase


class ContactMixin:
    """Brakes, stiction and end stops of a run (mixed into the engine's ``_Run``)."""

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
