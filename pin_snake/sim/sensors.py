"""What the controller sees: quantized encoders, a noisy tilt sensor and filtered velocities."""

from __future__ import annotations

import numpy as np

from .config import Measurement


class SensorMixin:
    """Measurements of a run (mixed into the engine's ``_Run``)."""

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
