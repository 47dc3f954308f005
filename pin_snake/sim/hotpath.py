"""The simulator's hot paths: cached reduced models, memoized tilts, scalar kernels.

Reduced models are cached per phase, the commanded tilt is memoized per instant, and there are
scalar kernels for one tilt joint and one free link.

Each kernel does the floating-point operations of the general code it stands for, in the same
order, so the numbers are the same to the bit (``scripts/golden.py --check``); it only drops
numpy's per-call overhead on arrays of one or two entries.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .servo import INTEGRAL_BAND

if TYPE_CHECKING:
    from .engine import _Phase

#: the reduced models kept per simulator (:func:`reduced_models`), oldest dropped first
PHASE_CACHE_SIZE = 64


def reduced_models(sim, q_full: np.ndarray, moving: tuple[str, ...]) -> tuple:
    """The reduced models of one set of moving joints, built once and then reused.

    ``pin.buildReducedModel`` bakes the locked joints' angles into the placements, so
    the key is the moving joints and the locked joints' angles, bit for bit: a phase
    met again (a link that sticks and slips at one angle, a brake applied to a link at
    rest) reuses its models and data, with the same numbers as a rebuild.  The data
    are work buffers that every Pinocchio call overwrites before it reads.

    Args:
        sim: the simulator (its plant and nominal models, and its cache).
        q_full: the full configuration [rad] (only the locked joints' entries matter).
        moving: the moving joints' names, tilt first.

    Returns:
        ``(plant, pdata, ctrl, cdata, stage, idx, cidx, pas, clower)``: the plant's
        reduced model and data, the servo's nominal one and data, four work data of the
        plant (one per RK4 stage), the moving joints' indices among the joints, those of
        the servo's model, among the passive joints, and the servo's lower triangle.
    """
    names = sim.names
    locked = tuple(float(q_full[k]) for k, n in enumerate(names) if n not in moving)
    key = (moving, locked)
    hit = sim._phase_cache.get(key)
    if hit is not None:
        return hit
    full = sim.arm.model
    lock_ids = [full.getJointId(n) for n in names if n not in moving]
    plant = pin.buildReducedModel(sim.plant_model, lock_ids, q_full)
    ctrl = pin.buildReducedModel(sim.nominal_model, lock_ids, q_full)
    idx = np.array([names.index(n) for n in moving], int)
    pas = np.array([sim.passive.index(n) for n in moving[sim.n_tilt :]], int)
    out = (
        plant,
        plant.createData(),
        ctrl,
        ctrl.createData(),
        [plant.createData() for _ in range(4)],
        idx,
        idx.copy(),
        pas,
        np.tril_indices(len(moving), -1),
    )
    if len(sim._phase_cache) >= PHASE_CACHE_SIZE:  # a run that locks at ever new angles
        sim._phase_cache.pop(next(iter(sim._phase_cache)))
    sim._phase_cache[key] = out
    return out


class HotPathMixin:
    """The fast paths of a run (mixed into the engine's ``_Run``)."""

    def pseudo_tilt(self, t):
        """The commanded tilt (phi, dphi, ddphi) at ``t`` [s].

        That of the active trajectory, or the tick's command (a controller's, held, with zero
        rates under ``servo="pseudo"``).

        A non-finite tilt of a trajectory is noted in ``self.bad_tilt`` (time, value) for
        the fault it causes (engine ``advance``).
        """
        drv = self.active
        if drv is not None and drv[1] == "trajectory" and self.fault is None:
            obj, _, t0 = drv
            key = (t, t0, id(obj))
            hit = self._tilt_memo.get(key)
            if hit is not None:  # a pure function of t: RK4 asks at each instant 2-4 times
                return hit
            out = self._trajectory_tilt(obj, t, t0)
            if self.bad_tilt is None:  # finite: kept (a bad value is noted at every call)
                if len(self._tilt_memo) >= 8:
                    self._tilt_memo.clear()
                self._tilt_memo[key] = out
            return out
        if self.sim.servo_mode == "pseudo":
            zero = np.zeros(self.sim.n_tilt)
            return self.cmd[0], zero, zero
        return self.cmd

    def _trajectory_tilt(self, obj, t: float, t0: float):
        """(phi, dphi, ddphi) of trajectory ``obj`` started at ``t0`` [s], at ``t`` [s].

        Held after its duration; a non-finite tilt is noted in ``self.bad_tilt``.

        Args:
            obj: the trajectory (``evaluate``, or ``phi``/``dphi``/``ddphi``).
            t: time [s].
            t0: its segment's start [s].

        Returns:
            (phi [rad], dphi [rad/s], ddphi [rad/s^2]), each of shape (nt,).
        """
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
        total = float(p[0]) if p.shape == (1,) else float(p.sum())
        if self.bad_tilt is None and not math.isfinite(total):
            self.bad_tilt = (t, total)
        return p, dp, ddp

    def _pseudo_rhs1(self, ph: _Phase, pseudo):
        """The ``servo="pseudo"`` accelerations of a phase with one free link (the pendulum).

        The general pseudo-input rhs on scalars: the free link's acceleration is a ratio,
        -(RNEA at zero link acceleration - passive torque) / H_ll, with the same floating-point
        operations as the general path (the same numbers).

        Args:
            ph: the phase (tilt joints and one moving passive joint).
            pseudo: the commanded tilt ``pseudo(t)`` -> (phi, dphi, ddphi).

        Returns:
            ``rhs(q, v, stage, t)`` -> accelerations [rad/s^2], shape (nt + 1,).
        """
        nt = ph.nt
        model, datas = ph.plant, ph.stage
        b0, cv0, kh = float(ph.bias[0]), float(ph.cv[0]), ph.kh
        rnea, crba, empty = pin.rnea, pin.crba, np.empty
        acc = np.zeros(nt + 1)

        def rhs(qm, vm, stage=0, t=0.0):
            p, dp, a_t = pseudo(t)
            qm, vm = qm.copy(), vm.copy()  # the tilt is prescribed: the command's state
            qm[:nt], vm[:nt] = p, dp
            out = empty(nt + 1)
            out[:nt] = a_t
            acc[:nt] = a_t
            d = datas[stage]
            r = rnea(model, d, qm, vm, acc)[nt] - (b0 - cv0 * vm[nt] - kh * qm[nt])
            out[nt] = -r / crba(model, d, qm)[nt, nt]
            return out

        return rhs

    def servo1(self, meas, cmd, t: float) -> np.ndarray:
        """:meth:`ServoMixin.servo` for one tilt joint, on Python floats (the same numbers).

        Args:
            meas: the measurement of this tick.
            cmd: ``(phi_d, dphi_d, ddphi_d)`` [rad, rad/s, rad/s^2], each shape (1,).
            t: time [s] (for the saturation events).

        Returns:
            The tilt torque [N m], shape (1,), held over the period.
        """
        sim, ph = self.sim, self.phase
        qc, vc = meas.q[ph.cidx], meas.dq[ph.cidx]  # fancy indexing: copies
        err = float(qc[0]) - float(cmd[0][0])  # the encoder's error, for the integral
        if self.alpha_f is not None:  # estimated velocities: the drive's observer (sensors)
            qc[0] = self.tilt_pos[0]
            vc[0] = self.tilt_vel[0]
        lam = sim.lam
        q0, v0 = float(qc[0]), float(vc[0])
        a = (
            float(cmd[2][0])
            - 2 * lam * (v0 - float(cmd[1][0]))
            - lam * lam * (q0 - float(cmd[0][0]))
        )
        over_v = abs(v0) >= self._vmax0 and a * v0 > 0
        if over_v:
            a = 0.0
        m_eff, bias = self.tilt_model(qc, vc)
        tau_i = float(self.tau_i[0])
        tau = m_eff * a + bias + tau_i
        eff = self._effort0
        out = min(max(tau, -eff), eff)
        clipped = out != tau
        if not clipped and not over_v and abs(err) < INTEGRAL_BAND:
            self.tau_i[0] = tau_i - m_eff * ((0.1 * lam**3 * sim.dt) * err)
        self.servo_acc[0] = a + (out - tau) / m_eff
        now = over_v or clipped
        if now != self.sat:  # an event: the general bookkeeping
            self._saturation(t, now, np.array([tau]), vc[:1])
        return np.array([out])
