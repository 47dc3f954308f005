"""The tilt's command path, from the controller's call to the servo's torque.

The controller's call (with the safe state on a fault), and the servo of Appendix D
(digital computed torque (3.7) with the error feedback (D.1) on the nominal model from
measurements, or the ideal servo) that turns it into a torque.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import PinSnakeError, RangeError
from .config import SAFE_RAMP, Measurement

#: the tilt error [rad] beyond which the servo's integral stops: a 5 % mass error leaves
#: (D.1) alone about 3e-4 rad off, a move that outruns the drive far more
INTEGRAL_BAND = 1e-3


class ServoMixin:
    """The command path of a run (mixed into the engine's ``_Run``)."""

    SAFE_RAMP = SAFE_RAMP

    def command(self, t: float, meas: Measurement):
        """The tilt command of this tick, held within the tilt joints' range.

        The active segment's driver gives it (a trajectory, its feedforward the period's mean
        acceleration; a controller called with ``meas``); outside every segment the last
        commanded angle (or, before any, the current tilt) is held.  A non-finite command or
        a controller's error enters the safe state, whose ramp is then followed.  A command
        beyond the tilt joints' range (URDF) is clipped to it with zero rate and acceleration,
        and ``tilt_limit_start`` / ``tilt_limit_end`` events record it.

        Args:
            t: time [s].
            meas: the measurement of this tick (given to a controller).

        Returns:
            ``(phi_d, dphi_d, ddphi_d)`` [rad, rad/s, rad/s^2], each shape (n_tilt,); also
            kept as ``self.cmd``.

        Raises:
            RangeError: the driver returned an array of the wrong shape.
        """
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
        """A non-finite or failed command: engage every brake, level the tilt, record it.

        Pending release events are dropped and later commands ignored; the tilt follows a
        quintic to level over ``SAFE_RAMP`` seconds.  A second fault changes nothing.

        Args:
            t: time of the fault [s].
            reason: what went wrong, recorded in the ``fault`` event.
        """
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
        """Ideal servo: the tilt torque (3.7) that realises (D.1) on the plant, for the record.

        A torque or speed beyond the drive's rating is recorded as a saturation event (with
        ``enforced=False``), not enforced.

        Args:
            t: time [s].

        Returns:
            The tilt torque [N m], shape (n_tilt,).
        """
        sim, ph = self.sim, self.phase
        nt = ph.nt
        qm, vm = self.q[ph.idx], self.v[ph.idx]
        am = ph.rhs(qm, vm, 0, t).copy()
        tau = pin.rnea(ph.plant, ph.pdata, qm, vm, am)[:nt].copy()
        over = bool((np.abs(tau) > sim.effort).any() or (np.abs(vm[:nt]) > sim.vmax).any())
        self._saturation(t, over, tau, vm[:nt], enforced=False)
        return tau

    def _saturation(self, t: float, now: bool, tau, speed, **extra) -> None:
        """Record a saturation_start or a saturation_end event where the saturation changes.

        A saturation_start holds the peak torque [N m] and speed [rad/s], and ``extra``.
        """
        joint = ",".join(self.sim.tilt)
        if now and not self.sat:
            peaks = {
                "torque_Nm": float(np.abs(tau).max()),
                "speed_rad_s": float(np.abs(speed).max()),
            }
            self.events.append(
                {"t": t, "kind": "saturation_start", "joint": joint, **peaks, **extra}
            )
        elif self.sat and not now:
            self.events.append({"t": t, "kind": "saturation_end", "joint": joint})
        self.sat = now

    def tilt_model(self, qc: np.ndarray, vc: np.ndarray):
        """The servo's model of the tilt, tau = m_eff a + bias (3.7).

        On the phase's reduced nominal model at the measured state: the joints the plant moves
        are free (no torque), the others locked.

        Args:
            qc: the servo's model coordinates [rad], shape (nc,), the tilt joints first.
            vc: the servo's model velocities [rad/s], shape (nc,).

        Returns:
            ``(m_eff, bias)``: the tilt's effective inertia [kg m^2] and the torque at zero
            tilt acceleration [N m]; floats on a fixed axis, else an (nt, nt) and an (nt,)
            array.
        """
        ph = self.phase
        nt = ph.nt
        mm = pin.crba(ph.ctrl, ph.cdata, qc)
        nle = pin.nonLinearEffects(ph.ctrl, ph.cdata, qc, vc)
        nc = mm.shape[0]
        if nt == 1 and nc == 2:  # fixed axis, one free link: floats
            m01 = mm[0, 1]
            return mm[0, 0] - m01 * m01 / mm[1, 1], nle[0] - m01 * nle[1] / mm[1, 1]
        if nt == 1 and nc == 1:
            return mm[0, 0], nle[0]
        m = mm.copy()
        m[ph.clower] = m.T[ph.clower]
        if nc > nt:
            sol = np.linalg.solve(m[nt:, nt:], np.column_stack((m[nt:, :nt], nle[nt:])))
            m_eff = m[:nt, :nt] - m[:nt, nt:] @ sol[:, :nt]
            bias = nle[:nt] - m[:nt, nt:] @ sol[:, nt]
        else:
            m_eff, bias = m[:nt, :nt], nle[:nt]
        if nt == 1:
            return float(m_eff[0, 0]), float(bias[0])
        return m_eff, bias

    def servo(self, meas: Measurement, cmd, t: float) -> np.ndarray:
        """The digital servo's tilt torque: computed torque (3.7) with the feedback of (D.1).

        On the nominal model from the measured state, with a slow integral of the encoder's
        tilt error kept as a torque.  The integral, k_i = lam^3 / 10, takes up the nominal model's
        error (a 5 % mass error is a bias of 0.1-1 N m in the tilt's gravity torque) as a
        torque, not as the steady tilt error and fictitious acceleration lam^2 e of (D.1)
        alone; that acceleration times the change of m_eff when a link sticks or slips made
        the torque jump at every contact change, a relay that shook links out of their
        stiction.  It does not integrate while the drive saturates in torque or in speed, nor
        while the tilt error exceeds ``INTEGRAL_BAND`` (it wound up at the speed limit and
        carried the tilt past its command and its limit).  The sampled loop with the
        tilt observer (sensors.observe_tilt), linearised on one tilt inertia, has its poles
        at -24.9 +- 29.7j (damping 0.64), -189.7, -251.7 and -325.8 1/s at lam = 100,
        dt = 1 ms (an independent review's derivation, which reproduces the simulator's
        step response to 1e-4): the observer does not predict the integral's acceleration,
        so the two do not separate.  A tilt step overshoots by about 29 % with default
        sensors (0 % without the integral); plans, which are smooth, do not see it.

        Args:
            meas: the measurement of this tick.
            cmd: ``(phi_d, dphi_d, ddphi_d)`` [rad, rad/s, rad/s^2], each shape (nt,).
            t: time [s] (for the saturation events).

        Returns:
            The tilt torque [N m], shape (nt,), held over the period.
        """
        sim, ph = self.sim, self.phase
        nt = ph.nt
        qc, vc = meas.q[ph.cidx].copy(), meas.dq[ph.cidx].copy()
        err_i = qc[:nt] - cmd[0]  # the encoder's error, for the integral
        if self.alpha_f is not None:  # estimated velocities: the drive's observer (sensors)
            qc[:nt] = self.tilt_pos
            vc[:nt] = self.tilt_vel
        phi_d, dphi_d, ddphi_d = cmd
        lam = sim.lam
        a = ddphi_d - 2 * lam * (vc[:nt] - dphi_d) - lam * lam * (qc[:nt] - phi_d)
        vt = vc[:nt]
        over_v = (np.abs(vt) >= sim.vmax) & (a * vt > 0)
        if over_v.any():
            a = np.where(over_v, 0.0, a)
        m_eff, bias = self.tilt_model(qc, vc)
        if nt == 1:
            tau = np.array([m_eff * float(a[0]) + bias]) + self.tau_i
        else:
            tau = m_eff @ a + bias + self.tau_i
        out = np.minimum(np.maximum(tau, -sim.effort), sim.effort)
        clipped = bool((out != tau).any())
        # no wind-up: the integral takes up the model's slow bias (a tilt error of a few 1e-4
        # rad), so it runs only off the torque and speed limits and within INTEGRAL_BAND
        if not clipped and not over_v.any() and bool((np.abs(err_i) < INTEGRAL_BAND).all()):
            step = (0.1 * lam**3 * sim.dt) * err_i
            self.tau_i -= m_eff * step if nt == 1 else m_eff @ step
        # the acceleration the observer predicts: (D.1)'s, less what saturation cut off (the
        # integral torque is taken to cancel the model's error)
        d = out - tau
        self.servo_acc[:] = a + (d / m_eff if nt == 1 else np.linalg.solve(m_eff, d))
        self._saturation(t, bool(over_v.any()) or clipped, tau, vt)
        return out
