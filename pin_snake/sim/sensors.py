"""What the controller sees: quantized encoders, a noisy tilt sensor and filtered velocities."""

from __future__ import annotations

import numpy as np

from .config import Measurement


class SensorMixin:
    """Measurements of a run (mixed into the engine's ``_Run``)."""

    def measure(self, t: float, k_tick: int) -> Measurement:
        """Sample the sensors at tick ``k_tick`` (time ``t`` [s]).

        The controller's velocities are the encoder differences through the first-order
        low-pass of ``Effects.velocity_bandwidth``.  The tilt servo does not close its loop
        through that filter (see :meth:`observe_tilt`).

        Args:
            t: time [s].
            k_tick: index of the control period (picks the tilt sensor's noise sample).

        Returns:
            The :class:`Measurement` the controller sees; ``self.tilt_vel`` [rad/s] is set
            for the servo.
        """
        sim = self.sim
        if self.quantize:
            qm = np.where(self.res > 0, np.round(self.q / self.res_safe) * self.res, self.q)
        else:
            qm = self.q.copy()
        sensor = qm[: sim.n_tilt].copy()
        if self.noise is not None:
            sensor += self.noise[k_tick]
        nt = sim.n_tilt
        if self.alpha_f is None:
            dqm = self.v.copy()
            self.tilt_vel[:] = dqm[:nt]
        else:
            raw = np.zeros_like(qm) if self.prev_meas is None else (qm - self.prev_meas) / sim.dt
            self.vel_est += self.alpha_f * (raw - self.vel_est)
            dqm = self.vel_est.copy()
            self.observe_tilt(qm[:nt])
        self.prev_meas = qm
        return Measurement(t, qm, dqm, sim.names, sim.tilt, self.phase.released, sensor)

    def observe_tilt(self, m: np.ndarray) -> None:
        """Update the servo drive's state observer of the tilt from its motor encoder reading.

        The observer's state is ``self.tilt_pos`` [rad] and ``self.tilt_vel`` [rad/s].
        It predicts with the acceleration the servo held over the last period (the
        computed-torque loop makes the tilt a double integrator on the servo's model) and
        corrects with the encoder, its error poles a double pole at -3 lam [1/s].  Without the
        servo's integral, separation holds and the sampled loop's poles are (D.1)'s held over
        each period (-83.4 and -133.5 1/s at lam = 100, dt = 1 ms) and the observer's (-300,
        -300).  The integral's acceleration is not predicted, so with it the poles do not
        separate: -24.9 +- 29.7j (damping 0.64), -189.7, -251.7, -325.8 1/s (linearised on
        one tilt inertia; an independent review's derivation).
        Closing the loop through the controller's 20 Hz velocity filter instead gave poles
        at -39.5 and -34 +- 175j (damping 0.19), and the lightly damped mode, excited by the
        encoder's quantization, shook a released link loose of its stiction.

        Args:
            m: the tilt joints' encoder angles at this tick [rad], shape (n_tilt,).
        """
        dt = self.sim.dt
        if self.prev_meas is None:
            self.tilt_pos[:] = m
            self.tilt_vel[:] = 0.0
            return
        a = self.servo_acc
        pred = self.tilt_pos + self.tilt_vel * dt + 0.5 * dt * dt * a
        vpred = self.tilt_vel + a * dt
        e = m - pred
        self.tilt_pos[:] = pred + self.obs_l1 * e
        self.tilt_vel[:] = vpred + (self.obs_l2 / dt) * e
