"""Throughput of the actual-system simulator against a plain solve_ivp + pinocchio.aba loop.

Two runs of 10 s at a 1 kHz control rate, measured in the same process:

* one free link (fixed3, link 2, joint 3 locked at 30 deg) in closed loop: the tilt law (5.1)
  (k = 12, k1 = 1.2, k2bar = 0.2 s, 35 -> 50 deg), with the default unmodelled effects
  (friction, stiction, hose, plant error, quantized encoders, filtered velocities), brakes
  checked for slip every period;
* two free links on hexapod4 (links 2 and 3) under a ramp-hold tilt, default effects.

The baseline is what a user would write with scipy alone: solve_ivp (RK45, rtol 1e-8) on
pinocchio.aba of the reduced model, with the same tilt law and computed torque evaluated inside
the right-hand side (continuous control: no sampling, no sensors, no friction, no events), so
it does less work than the simulator.  Prints simulated seconds per wall-clock second.

    python benchmarks/bench_simulate.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.sim import simulate
from pin_snake.trajectory import RampHoldTilt


def lyapunov_law(pend, thetaf, k=12.0, k1=1.2, k2bar=0.2):
    """sin(phi) = sin(k1 (theta_f - theta) - k2bar theta_dot) sin(theta) / k, (5.1)."""

    def law(theta_i, dtheta):
        th = theta_i + pend.alpha
        s = math.sin(k1 * (thetaf + pend.alpha - th) - k2bar * dtheta) * math.sin(th) / k
        return math.asin(max(-1.0, min(1.0, s)))

    return law


def baseline(sub, law, t_final, theta0, lam=100.0):
    m, d = sub.model, sub.model.createData()

    def f(_t, y):
        q, v = y[:2], y[2:]
        phi_d = law(q[1], v[1])
        a = -2 * lam * v[0] - lam**2 * (q[0] - phi_d)
        h = pin.crba(m, d, q)
        nle = pin.nonLinearEffects(m, d, q, v)
        aff = -(h[0, 1] * a + nle[1]) / h[1, 1]
        tau = np.array([h[0, 0] * a + h[0, 1] * aff + nle[0], 0.0])
        return np.r_[v, pin.aba(m, d, q, v, tau)]

    sol = solve_ivp(f, (0, t_final), [0.0, theta0, 0.0, 0.0], rtol=1e-8, atol=1e-10)
    return sol


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="1 s instead of 10 s")
    args = parser.parse_args(argv)
    t_final = 1.0 if args.quick else 10.0
    arm = ps.load("fixed3")
    sub = arm.subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    pend = sub.pendulum()
    law = lyapunov_law(pend, math.radians(50))

    def controller(_t, meas):
        return law(meas.angle("joint2"), meas.velocity("joint2"))

    th0 = math.radians(35)
    simulate(sub, controller, 0.05, theta0=th0)  # warm-up
    t0 = time.perf_counter()
    res = simulate(sub, controller, t_final, theta0=th0)
    w_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    sol = baseline(sub, law, t_final, th0)
    w_base = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate(sub, controller, t_final, theta0=th0, effects=ps.Effects.ideal())
    w_ideal = time.perf_counter() - t0
    hexa = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    traj = RampHoldTilt(math.radians(1.0), 0.5, t_final, gamma=0.5, n_tilt=2)
    t0 = time.perf_counter()
    res2 = simulate(hexa, traj, t_final, theta0=[0.6, 0.9])
    w_hex = time.perf_counter() - t0
    rows = [
        ("fixed3, 1 free link, closed loop (5.1)", t_final / w_sim),
        ("same, Effects.ideal() (no friction/sensors)", t_final / w_ideal),
        ("baseline solve_ivp + aba, same loop", t_final / w_base),
        ("hexapod4, 2 free links, ramp-hold tilt", t_final / w_hex),
    ]
    print(f"{'run':<44}{'sim s / wall s':>16}")
    for name, x in rows:
        print(f"{name:<44}{x:>16.1f}")
    print(f"ratio simulator / baseline (1 free link): {rows[0][1] / rows[2][1]:.2f}")
    print(f"target >= 50x real time for one free link: {'met' if rows[0][1] >= 50 else 'NOT met'}")
    print(
        f"final joint2: simulator {math.degrees(res.final_theta()['joint2']):.3f} deg, "
        f"baseline {math.degrees(sol.y[1, -1]):.3f} deg (target 50; effects differ)"
    )
    print(f"hexapod4 events: {len(res2.events)}; baseline RHS calls: {sol.nfev}")
    return {
        "sim_rt": rows[0][1],
        "ideal_rt": rows[1][1],
        "baseline_rt": rows[2][1],
        "hexapod_rt": rows[3][1],
    }


if __name__ == "__main__":
    main()
