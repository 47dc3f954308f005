"""The simulator on the modulated pendulum (3.9): the same sensors, safe state, brake at
rest and end stops, on one free link."""

from __future__ import annotations

import math
import time
from dataclasses import asdict

import numpy as np
from scipy.optimize import brentq

from ..approximate import ModulatedPendulum
from ..errors import PinSnakeError, RangeError
from .config import DT_RANGE, SAFE_RAMP, TWO_PI, Measurement, _check_ticks
from .engine import _driver_kind
from .events import _hermite
from .result import SimulationResult


def _check_pendulum_run(pend, driver, t_final, theta0, e, dt) -> float:
    """The checks of ``_simulate_pendulum``'s arguments; the start angle theta0 [rad]."""
    if e.coulomb or e.stiction or e.hose_stiffness or e.hose_damping or e.mass_error or e.com_error:
        raise RangeError(
            "the modulated pendulum takes viscous friction and sensor effects only; "
            "use Effects.ideal() with viscous=..., encoder_counts=..., or simulate an arm"
        )
    if isinstance(e.viscous, bool) or not isinstance(e.viscous, (int, float, np.number)):
        raise RangeError(
            f"Effects.viscous = {e.viscous!r}: the modulated pendulum has one joint, give its "
            "viscous friction as a number [N m s]"
        )
    if e.viscous and pend.inertia is None:
        raise RangeError(
            f"viscous friction {e.viscous} N m s needs the pendulum's inertia [kg m^2]: "
            "ModulatedPendulum(A, alpha, inertia=...)"
        )
    _driver_kind(driver)
    th0 = float(np.atleast_1d(theta0)[0]) if theta0 is not None else 0.0
    if not 0.0 <= th0 <= math.pi:
        raise RangeError(f"theta0 = {th0!r} rad is outside [0, pi]")
    if not (t_final > 0 and math.isfinite(t_final)):
        raise RangeError(f"t_final = {t_final!r} s must be > 0")
    if not (dt > 0 and DT_RANGE[0] <= dt <= DT_RANGE[1]):
        raise RangeError(f"dt = {dt!r} s must be in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s")
    _check_ticks(t_final, dt)
    return th0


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
    """The pendulum's run: checks, then :class:`_PendulumRun` tick by tick."""
    th0 = _check_pendulum_run(pend, driver, t_final, theta0, effects, dt)
    run = _PendulumRun(pend, driver, t_final, th0, effects, dt, lock_at_rest, lock_after, substeps)
    t0 = time.perf_counter()
    for k in range(run.n + 1):
        t = k * dt
        run.tick(k, t)
        if k == run.n:
            break
        run.advance(t)
    wall = time.perf_counter() - t0
    return run.result(record_every, wall)


class _PendulumRun:
    """State and steps of one run on the modulated pendulum (3.9)."""

    names = ("phi", "theta")

    def __init__(self, pend, driver, t_final, th0, e, dt, lock_at_rest, lock_after, substeps):
        self.pend, self.driver, self.t_final, self.e, self.dt = pend, driver, t_final, e, dt
        self.lock_at_rest, self.lock_after, self.substeps = lock_at_rest, lock_after, substeps
        self.kind = _driver_kind(driver)
        n = self.n = int(math.ceil(t_final / dt - 1e-9))
        rng = np.random.default_rng(e.seed)
        self.res_t = TWO_PI / e.tilt_encoder_counts if e.tilt_encoder_counts else 0.0
        self.res_p = TWO_PI / e.encoder_counts if e.encoder_counts else 0.0
        self.noise = rng.normal(0, e.tilt_noise, n + 1) if e.tilt_noise else np.zeros(n + 1)
        self.alpha_f = (
            1.0 - math.exp(-TWO_PI * e.velocity_cutoff * dt) if e.velocity_cutoff else None
        )
        self.th, self.dth = th0, 0.0
        self.phi_hold = 0.0
        self.locked = False
        self.rec = np.zeros((n + 1, 6))
        self.events: list[dict] = []
        self.prev = None
        self.vest = np.zeros(2)
        self.fault = None  # (time, tilt then) once the controller has failed
        self.next_phi = 0.0  # a trajectory's tilt at the next tick (checked one tick ahead)

    @staticmethod
    def quant(x, r):
        """``x`` read by a sensor of resolution ``r`` (0: exact)."""
        return round(x / r) * r if r else x

    def phi_of(self, tt, held):
        """The tilt at time ``tt`` [rad]: the trajectory's, or ``held`` (a controller's)."""
        if self.kind == "trajectory" and self.fault is None:
            tl = min(tt, getattr(self.driver, "duration", math.inf))
            return float(np.atleast_1d(self.driver.phi(tl))[0])
        return held

    def acc(self, x, v, phi):
        """theta'' of (3.9) with viscous friction [rad/s^2]; 0 while the link is locked."""
        if self.locked:
            return 0.0
        return float(self.pend.acceleration(x, v, phi, friction=self.e.viscous))

    def go_safe(self, t, reason):
        """The safe state: brake the link, level the tilt from where it is (recorded)."""
        self.fault = (t, self.phi_hold)
        if not self.locked:
            self.events.append(
                {
                    "t": t,
                    "kind": "brake_engage",
                    "joint": "theta",
                    "cause": "fault",
                    "angle": self.th,
                    "energy_lost": 0.5 * (self.pend.inertia or 0.0) * self.dth * self.dth,
                }
            )
        self.locked, self.dth = True, 0.0
        self.events.append({"t": t, "kind": "fault", "reason": reason})

    def check_trajectory(self, k, t):
        """A non-finite tilt (now or at the end of this period) never reaches the link: the
        safe state from the last finite tilt, as for a failing controller."""
        dt = self.dt
        ends = (t, t + dt) if k == 0 else (t + dt,)  # t itself was checked a tick ago
        vals = [(x, self.phi_of(x, 0.0)) for x in ends]
        now = vals[0][1] if k == 0 else self.next_phi
        bad = [(x, p) for x, p in vals if not math.isfinite(p)]
        if math.isfinite(now):
            self.phi_hold = now  # the safe state levels from the tilt at this tick
        if bad:
            reason = f"the trajectory gave phi = {bad[0][1]!r} at t = {bad[0][0]:.6g} s"
            self.go_safe(t, reason)
        else:
            self.next_phi = vals[-1][1]

    def measure(self, k, t):
        """The sensors' reading at tick ``k``: (positions, velocity estimates)."""
        qm = np.array(
            [
                self.quant(self.phi_of(t, self.phi_hold), self.res_t) + self.noise[k],
                self.quant(self.th, self.res_p),
            ]
        )
        if self.alpha_f is None:
            dqm = np.array([0.0, self.dth])
        else:
            raw = np.zeros(2) if self.prev is None else (qm - self.prev) / self.dt
            self.vest += self.alpha_f * (raw - self.vest)
            dqm = self.vest.copy()
        self.prev = qm
        return qm, dqm

    def control(self, t, qm, dqm):
        """A controller's command for this tick, or the safe state if it fails."""
        reason = None
        try:
            out = self.driver(
                t,
                Measurement(t, qm, dqm, self.names, ("phi",), () if self.locked else ("theta",)),
            )
            cmd = float(np.atleast_1d(out[0] if isinstance(out, tuple) else out)[0])
            if not math.isfinite(cmd):
                reason = f"the controller returned phi = {cmd}"
        except PinSnakeError as exc:
            reason = f"the controller failed: {exc}"
        if reason is None:
            self.phi_hold = cmd
        else:  # the safe state: lock the link, level the tilt
            self.go_safe(t, reason)

    def tick(self, k, t):
        """Tick ``k`` at time ``t``: check the tilt, read the sensors, command, record."""
        if self.kind == "trajectory" and self.fault is None:
            self.check_trajectory(k, t)
        qm, dqm = self.measure(k, t)
        if self.kind == "controller" and self.fault is None:
            self.control(t, qm, dqm)
        if self.fault is not None:
            s_ = min(max((t - self.fault[0]) / SAFE_RAMP, 0.0), 1.0)
            self.phi_hold = self.fault[1] * (1.0 - s_ * s_ * s_ * (10 + s_ * (-15 + 6 * s_)))
        phi_now = self.phi_of(t, self.phi_hold)
        self.rec[k] = (t, phi_now, self.th, self.dth, 0.0, float(self.locked))

    def advance(self, t):
        """One control period from ``t``: ``substeps`` RK4 steps with their events."""
        h = self.dt / self.substeps
        for s_ in range(self.substeps):
            ta = t + s_ * h

            def f(tt, x, v, held=self.phi_hold):
                return v, self.acc(x, v, self.phi_of(tt, held))

            th, dth = self.th, self.dth
            k1 = f(ta, th, dth)
            if not self.locked and dth == 0.0 and (th == 0.0 or th == math.pi):
                # resting on an end stop: it holds the link while gravity presses it in (one
                # end_stop event on arrival, none per step while it rests there)
                if k1[1] * (1.0 if th == math.pi else -1.0) >= 0.0:
                    continue
            k2 = f(ta + h / 2, th + h / 2 * k1[0], dth + h / 2 * k1[1])
            k3 = f(ta + h / 2, th + h / 2 * k2[0], dth + h / 2 * k2[1])
            k4 = f(ta + h, th + h * k3[0], dth + h * k3[1])
            nth = th + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            ndth = dth + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            if not (math.isfinite(nth) and math.isfinite(ndth)) and self.fault is None:
                # a non-finite tilt between the ticks (the RK4 stages): the step is dropped
                self.go_safe(
                    ta, f"the trajectory gave a non-finite tilt within [{ta:.6g}, {ta + h:.6g}] s"
                )
                break
            if self.lock_at_rest and not self.locked and ta >= self.lock_after and dth * ndth < 0:
                self._lock_at_zero(f, ta, h, k1, nth, ndth)
                continue
            if not self.locked and (nth < 0.0 or nth > math.pi):
                self._end_stop(ta, h, nth, ndth)
                continue
            self.th, self.dth = (nth, ndth) if not self.locked else (th, 0.0)

    def _lock_at_zero(self, f, ta, h, k1, nth, ndth):
        """Locate the zero of the velocity on the Hermite interpolant and lock there."""
        th, dth = self.th, self.dth
        a0, a1 = k1[1], self.acc(nth, ndth, self.phi_of(ta + h, self.phi_hold))

        def vel(tt, ta=ta, a0=a0, a1=a1, d0=dth, d1=ndth, h=h):
            return _hermite(ta, ta + h, d0, d1, a0, a1, tt)

        te = brentq(vel, ta, ta + h, xtol=1e-13)
        he = te - ta
        kk1 = k1
        kk2 = f(ta + he / 2, th + he / 2 * kk1[0], dth + he / 2 * kk1[1])
        kk3 = f(ta + he / 2, th + he / 2 * kk2[0], dth + he / 2 * kk2[1])
        kk4 = f(ta + he, th + he * kk3[0], dth + he * kk3[1])
        self.th = th + he / 6 * (kk1[0] + 2 * kk2[0] + 2 * kk3[0] + kk4[0])
        self.dth = 0.0
        self.locked = True
        self.events.append(
            {
                "t": te,
                "kind": "brake_engage",
                "joint": "theta",
                "cause": "zero_velocity",
                "angle": self.th,
                "energy_lost": 0.0,
            }
        )

    def _end_stop(self, ta, h, nth, ndth):
        """An end stop (joint readings stay in [0, pi]): a plastic impact, located in time."""
        th, dth = self.th, self.dth
        lim = 0.0 if nth < 0.0 else math.pi

        def pos(tt, ta=ta, d0=dth, d1=ndth, x0=th, x1=nth, lim=lim, h=h):
            return _hermite(ta, ta + h, x0, x1, d0, d1, tt) - lim

        te = brentq(pos, ta, ta + h, xtol=1e-13)
        inertia = self.pend.inertia
        self.events.append(
            {
                "t": te,
                "kind": "end_stop",
                "joint": "theta",
                "angle": lim,
                "energy_lost": (0.5 * inertia * dth**2 if inertia is not None else None),
            }
        )
        self.th, self.dth = lim, 0.0

    def result(self, record_every, wall):
        """The run's :class:`SimulationResult`, every ``record_every``-th tick and the last."""
        n, pend = self.n, self.pend
        keep = np.arange(0, n + 1, record_every)
        if keep[-1] != n:
            keep = np.r_[keep, n]
        r = self.rec[keep]
        return SimulationResult(
            t=r[:, 0],
            q=r[:, [1, 2]],
            dq=np.c_[np.gradient(r[:, 1], r[:, 0]) if len(r) > 1 else np.zeros(len(r)), r[:, 3]],
            tau=np.zeros((len(r), 2)),
            brake=r[:, [5]].astype(bool),
            stuck=r[:, [5]].astype(bool),
            names=self.names,
            tilt_joints=("phi",),
            passive_joints=("theta",),
            events=self.events,
            meta={
                "model": f"ModulatedPendulum(A={pend.A:.6g}, alpha={pend.alpha:.6g})",
                "effects": asdict(self.e),
                "dt": self.dt,
                "substeps": self.substeps,
                "wall_time_s": wall,
                "t_final": self.t_final,
                "integrator": "RK4, fixed step, Hermite event location",
            },
        )
