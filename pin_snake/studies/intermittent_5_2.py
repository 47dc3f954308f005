"""Intermittent feedback for concurrent deployment (5.2): Fig. 5-8 and 5-9, model and hexapod4.

Fig. 5-8 and 5-9 on the model and on the simulated hexapod4, and (beyond the thesis, 7.2)
several updates down to a shrinking receding horizon.

* On the model (3.22), as the thesis: plan (theta2, theta3) 0 -> 100, 0 -> 120 deg (Fig. 5-8)
  and 90 -> 10, 60 -> 120 deg (Fig. 5-9) in 8 s; at tc = 4.77 s put the state off by
  (10, -30) deg, replan over Delta tf = 6 s from it, patched onto the running tilt; replay the
  patched tilt with solve_ivp (independent of the planner's RK4) and report the landing.
* On the simulated hexapod4 whose masses and centres of mass are off by up to 20 % (seeded),
  plus friction, hose and encoders: open loop, one update at 4.77 s (Delta tf = 6 s), and
  updates every 1 s that keep the end time (no replan with less than 3 s left).  The single
  update is made with the thesis's Delta tf = 6 s and with Delta tf chosen by the tilt
  acceleration bound (the default: three times the precomputed plan's peak).  The plans are
  made on (3.22) with the simulated plant's viscous friction of each joint (hexapod4's
  defaults 0.657, 0.266 N m s).  Errors are read when the last plan ends.

Writes fig5-8.png, fig5-9.png and prints one JSON object.

    python -m pin_snake.studies.intermittent_5_2 [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.control import IntermittentController
from pin_snake.model.friction import default_viscous
from pin_snake.plants import DoublePendulumPlant
from pin_snake.sim import Effects
from pin_snake.studies import _common

CASES = {"fig5-8": ((0.0, 0.0), (100.0, 120.0)), "fig5-9": ((90.0, 60.0), (10.0, 120.0))}
TC, DTF, TF = 4.77, 6.0, 8.0
KEYS = ("phi_xa", "phi_xb", "phi_ya", "phi_yb")


def _replay(dp, traj, t0, t1, y0):
    """solve_ivp of (3.22) under a tilt trajectory (independent of the planner's RK4)."""
    plant = DoublePendulumPlant(dp)

    def f(t, y):
        (px, py), (dpx, dpy), (ddpx, ddpy) = traj.evaluate(t)
        a = plant.accel(y[0], y[1], y[2], y[3], px, py, dpx, dpy, ddpx, ddpy)
        return [y[2], y[3], a[0], a[1]]

    return solve_ivp(f, (t0, t1), y0, rtol=1e-10, atol=1e-12, max_step=0.01, dense_output=True)


def _at(res, t, qf):
    k = min(int(np.searchsorted(res.t, t - 1e-9)), len(res.t) - 1)
    e = [math.degrees(res.joint(j)[k] - q) for j, q in zip(("joint2", "joint3"), qf, strict=True)]
    v = [math.degrees(res.dq[k, res.names.index(j)]) for j in ("joint2", "joint3")]
    return e, v


def main(argv: list[str] | None = None) -> dict:
    """Run Fig. 5-8 and 5-9 on the model and on the simulated hexapod4, print the JSON.

    Writes fig5-8.png and fig5-9.png.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (the model part
            and the single updates only), ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"fig5-8", "fig5-9": {"model": the precomputed and updated tilt parameters [deg], the
        update's success and solve time [ms], landing_error_deg [deg], landing_rate_deg_s
        [deg/s], the max tilts [deg] and the join mismatch of the patched tilt;
        "simulated_hexapod4": {"open_loop", "single_update_6s", "single_update_bound", and
        without --quick "updates_every_1s", "receding_every_0.5s": error_deg [deg],
        rate_deg_s [deg/s], max_tilt_deg [deg] and for the updates end_time_s [s], replans,
        the first update's reason, delta_tf [s], discrepancies and parameters, mean_solve_ms
        [ms]}}}.
    """
    args = _common.parse(argv, __doc__, "model part and one update only")
    plt = _common.figures()

    _common.out_dir(args)
    hexa = ps.load("hexapod4")
    sub = hexa.subsystem(free=["joint2", "joint3"])
    dp = sub.double_pendulum()
    out: dict = {}
    for fig_name, (q0d, qfd) in CASES.items():
        q0, qf = np.radians(q0d), np.radians(qfd)
        res: dict = {}
        res["model"] = _on_model(plt, dp, fig_name, q0, qf, qfd, args.out)
        res["simulated_hexapod4"] = _on_hexapod4(sub, dp, q0, qf, args.quick)
        out[fig_name] = res
    print(json.dumps(out, indent=1, default=float))
    return out


def _on_model(plt, dp, fig_name, q0, qf, qfd, out_dir) -> dict:
    """On the model (3.22), as the thesis: the update at TC, replayed; writes the figure."""
    p0 = ps.plan_concurrent(dp, q0, qf, TF)
    sol = _replay(dp, p0.trajectory, 0.0, TC, [*q0, 0.0, 0.0])
    y = sol.y[:, -1].copy()
    y[:2] += np.radians([10.0, -30.0])
    st = p0.trajectory.evaluate(TC)
    start = tuple((st[0][i], st[1][i], st[2][i]) for i in range(2))
    p1 = ps.plan_concurrent(dp, y[:2], qf, DTF, dq0=y[2:], start=start)
    sol1 = _replay(dp, p1.trajectory, 0.0, DTF, y)
    yf = sol1.y[:, -1]
    res = {
        "precomputed_deg": {k: math.degrees(p0.params[k]) for k in KEYS},
        "updated_deg": {k: math.degrees(p1.params[k]) for k in KEYS},
        "discrepancy_at_tc_deg": [10.0, -30.0],
        "update_success": p1.success,
        "update_solve_ms": 1e3 * p1.solve_time,
        "landing_error_deg": (np.degrees(yf[:2]) - qfd).tolist(),
        "landing_rate_deg_s": np.degrees(yf[2:]).tolist(),
        "max_tilt_precomputed_deg": math.degrees(p0.trajectory.max_abs()),
        "max_tilt_updated_deg": math.degrees(p1.trajectory.max_abs()),
        "join_mismatch": float(
            max(np.max(np.abs(a - b)) for a, b in zip(p1.trajectory.evaluate(0.0), st, strict=True))
        ),
    }
    _plot_update(plt, fig_name, p0, p1, sol, sol1, qfd, out_dir)
    return res


def _plot_update(plt, fig_name, p0, p1, sol, sol1, qfd, out_dir) -> None:
    """The precomputed and updated tilts and the replayed free joints; writes the figure."""
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    t_a = np.linspace(0, TF, 400)
    t_b = np.linspace(0, DTF, 300)
    pa = np.array([p0.trajectory.phi(t) for t in t_a])
    pb = np.array([p1.trajectory.phi(t) for t in t_b])
    for i, lab in enumerate(("phi_x", "phi_y")):
        axs[0].plot(t_a, np.degrees(pa[:, i]), f"C{i}--", label=f"{lab} precomputed")
        axs[0].plot(TC + t_b, np.degrees(pb[:, i]), f"C{i}-", label=f"{lab} updated")
    tt = np.linspace(0, TC, 200)
    for i, lab in enumerate(("theta2", "theta3")):
        axs[1].plot(tt, np.degrees(sol.sol(tt)[i]), f"C{i}-", label=lab)
        axs[1].plot(TC + t_b, np.degrees(sol1.sol(t_b)[i]), f"C{i}-")
        axs[1].axhline(qfd[i], color=f"C{i}", lw=0.5)
    axs[0].axvline(TC, color="k", lw=0.5)
    axs[1].axvline(TC, color="k", lw=0.5)
    axs[0].set_ylabel("tilt [deg]")
    axs[1].set_ylabel("free joints [deg]")
    axs[1].set_xlabel("t [s]")
    axs[0].legend(fontsize=7)
    axs[1].legend(fontsize=7)
    axs[0].set_title(f"{fig_name}: update at tc = {TC} s after a (10, -30) deg discrepancy")
    fig.savefig(out_dir / f"{fig_name}.png", dpi=110)
    plt.close(fig)


def _variants(quick) -> dict:
    """The intermittent controllers' settings: the single updates, and without quick more."""
    variants = {
        "single_update_6s": {"check_times": [TC], "delta_tf": DTF},
        "single_update_bound": {"check_times": [TC]},
    }
    if not quick:
        variants["updates_every_1s"] = {
            "check_times": np.arange(TC, TC + DTF, 1.0),
            "delta_tf": DTF,
            "horizon": "receding",
            "min_horizon": 3.0,
        }
        variants["receding_every_0.5s"] = {
            "check_times": np.arange(TC, TC + DTF, 0.5),
            "delta_tf": DTF,
            "horizon": "receding",
            "min_horizon": 3.0,
            "threshold": 0.0,
            "rate_threshold": 0.0,
        }
    return variants


def _on_hexapod4(sub, dp, q0, qf, quick) -> dict:
    """On the simulated hexapod4 with disturbances: open loop and the intermittent updates."""
    fx = replace(Effects(), mass_error=0.2, com_error=0.2, seed=2)
    pp = ps.plan_concurrent(dp, q0, qf, TF, friction=default_viscous(sub))
    sim: dict = {"planning_model": pp.model, "effects": "Effects(), masses/coms +-20 %, seed 2"}
    r = ps.simulate(sub, pp, TF + 0.5, theta0=q0, effects=fx)
    e, v = _at(r, TF, qf)
    sim["open_loop"] = {
        "error_deg": e,
        "rate_deg_s": v,
        "max_tilt_deg": math.degrees(r.max_tilt),
    }
    for name, kw in _variants(quick).items():
        c = IntermittentController(dp, pp, **kw)
        r = ps.simulate(sub, c, TC + DTF + 0.5, theta0=q0, effects=fx)
        sim[name] = _update_row(c, r, qf)
    return sim


def _update_row(c, r, qf) -> dict:
    """One intermittent run's landing, its first update and its mean solve time."""
    e, v = _at(r, c.end_time, qf)
    rep = c.report()
    first = rep["events"][0]
    return {
        "error_deg": e,
        "rate_deg_s": v,
        "max_tilt_deg": math.degrees(r.max_tilt),
        "end_time_s": c.end_time,
        "replans": rep["replans"],
        "first_reason": first.get("reason"),
        "first_delta_tf_s": first.get("delta_tf"),
        "discrepancy_at_tc_deg": np.degrees(first["discrepancy"]).tolist(),
        "rate_discrepancy_at_tc_deg_s": np.degrees(first["rate_discrepancy"]).tolist(),
        "updated_deg": (
            {k: math.degrees(x) for k, x in first["params"].items()}
            if first.get("replanned")
            else None
        ),
        "mean_solve_ms": 1e3
        * float(np.mean([ev["solve_s"] for ev in rep["events"] if "solve_s" in ev] or [0])),
    }


if __name__ == "__main__":
    main()
