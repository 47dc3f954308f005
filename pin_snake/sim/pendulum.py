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
        if kind == "trajectory" and fault is None:
            tl = min(tt, getattr(driver, "duration", math.inf))
            return float(np.atleast_1d(driver.phi(tl))[0])
        return held

    def acc(x, v, phi):
        if locked:
            return 0.0
        return float(pend.acceleration(x, v, phi, friction=e.viscous))

    next_phi = 0.0  # a trajectory's tilt at the next tick (checked one tick ahead)

    def go_safe(t, reason):
        """The safe state: brake the link, level the tilt from where it is (recorded)."""
        nonlocal fault, locked, dth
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

    t0 = time.perf_counter()
    for k in range(n + 1):
        t = k * dt
        if kind == "trajectory" and fault is None:
            # a non-finite tilt (now or at the end of this period) never reaches the link:
            # the safe state from the last finite tilt, as for a failing controller
            ends = (t, t + dt) if k == 0 else (t + dt,)  # t itself was checked a tick ago
            vals = [(x, phi_of(x, 0.0)) for x in ends]
            now = vals[0][1] if k == 0 else next_phi
            bad = [(x, p) for x, p in vals if not math.isfinite(p)]
            if math.isfinite(now):
                phi_hold = now  # the safe state levels from the tilt at this tick
            if bad:
                reason = f"the trajectory gave phi = {bad[0][1]!r} at t = {bad[0][0]:.6g} s"
                go_safe(t, reason)
            else:
                next_phi = vals[-1][1]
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
                go_safe(t, reason)
        if fault is not None:
            s_ = min(max((t - fault[0]) / SAFE_RAMP, 0.0), 1.0)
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
            if not (math.isfinite(nth) and math.isfinite(ndth)) and fault is None:
                # a non-finite tilt between the ticks (the RK4 stages): the step is dropped
                go_safe(
                    ta, f"the trajectory gave a non-finite tilt within [{ta:.6g}, {ta + h:.6g}] s"
                )
                break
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
