"""The planners of Ch. 4 on the setups the thesis reports, our numbers beside the thesis's.

* Fig. 4-1: optimal control 20 -> 50 deg in 4 s with J0 = int phiddot^2 and J0' = int tau^2
  (fixed3, link 2, joint 3 at 30 deg): max tilt, overshoot, peak and mean torque; and the
  parameterized plan beside it (Fig. 4-4).
* Fig. 4-5: a sigmoid plan across the sign change of g2 (fixed3, joint 3 at 30 deg: g2 changes
  sign at 93.22 deg, "near 90 deg" (4.1.3); 60 -> 130 deg) keeps the tilt's sign; one that
  does not cross it (40 -> 80 deg) changes sign; the optimal control of both moves does the
  same.
* Fig. 4-3: sigmoid 0 -> 60 deg in 4 s, eta = 0.33/0.67 and 0.20/0.50, on the identified
  pendulum (A = 32.8 s^-2, alpha = 86.78 deg) and on the exact model.
* 6.1.1: sigmoid 0 -> 50 deg, eta = 0.33/0.67, b_v = 0.2 N m s, joint 3 at 0 deg, and the plan
  run open loop on the simulated prototype (friction, stiction, hose, plant error, encoders),
  the brake locking the link at rest: where it stops (the thesis's experiment: 51 deg); for
  both setups from the fold, also the optimal control.
* 6.2.1: arbitrary axis 0 -> 90 deg on hexapod4 (nominal arm).
* Fig. 4-8 / 4-9: concurrent in-phase (0 -> 60, 80 -> 25 deg) and out-of-phase (0 -> 80,
  0 -> 90 deg), 8 s, on the double pendulum and on the exact hexapod subsystem.

Thesis values are quoted for comparison only (``THESIS``); every number of ours is computed.
Writes planners-ch4.png (Fig. 4-1's comparison) and prints one JSON object.

    python -m pin_snake.studies.planners_ch4 [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math

import numpy as np

import pin_snake as ps
from pin_snake.deploy import deploy_axis
from pin_snake.planning import plan_concurrent, plan_optimal, plan_sigmoid
from pin_snake.studies import _common

#: Values printed in the thesis (degrees), for the comparison columns.
THESIS = {
    "fig4-3 eta 0.33/0.67": {"phi_a": 1.1, "phi_b": -1.51},
    "fig4-3 eta 0.20/0.50": {"phi_a": 1.51, "phi_b": -1.26},
    "6.1.1": {"phi_a": 1.10, "phi_b": -1.10},
    "6.2.1": {"reached": 87.75},
    "fig4-8": {"phi_xa": -0.05, "phi_xb": -0.20, "phi_ya": -0.35, "phi_yb": 0.44},
    "fig4-9": {"phi_xa": -0.39, "phi_xb": 0.38, "phi_ya": -0.38, "phi_yb": 0.32},
}


def _deg(d: dict, keys) -> dict:
    return {k: round(math.degrees(d[k]), 4) for k in keys}


def _tilt_row(o, tt) -> dict:
    """An optimal plan's success, min and max tilt [deg] over ``tt`` and its sign changes."""
    ph = np.array([o.phi(x)[0] for x in tt])
    nz = ph[np.abs(ph) > 1e-6]
    return {
        "success": o.success,
        "min_tilt_deg": math.degrees(ph.min()),
        "max_tilt_deg": math.degrees(ph.max()),
        "sign_changes": int(np.sum(np.diff(np.sign(nz)) != 0)),
    }


def main(argv: list[str] | None = None) -> dict:
    """Run the planners of Ch. 4 on the thesis's setups, write planners-ch4.png, print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (skip the slow
            J0' = int tau^2 solve), ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"thesis": :data:`THESIS`; "fig4-1": {cost: success, max_tilt_deg, overshoot_deg
        [deg], peak_torque_Nm, mean_abs_torque_Nm [N m], solve_ms [ms]}; "fig4-4", "fig4-5",
        "fig4-3 eta 0.33/0.67", "fig4-3 eta 0.20/0.50", "6.1.1", "fig4-3 optimal from the
        fold", "6.1.1 optimal from the fold": the plans' success, tilt parameters and max
        tilts [deg], landings and sign changes; "6.2.1", "6.2.1 actual system": the
        arbitrary-axis deployment's reached angles and errors [deg]; "fig4-8", "fig4-9": the
        concurrent plans' parameters [deg] on the double pendulum and the exact model;
        "png": the figure's path}.
    """
    args = _common.parse(argv, __doc__, "skip the slow J0' solve")
    plt = _common.figures()

    fixed3 = ps.load("fixed3")
    sub30 = fixed3.subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    sub0 = fixed3.subsystem(free=["joint2"], locked={"joint3": 0.0})
    pend = ps.ModulatedPendulum(A=32.8, alpha=math.radians(86.78))
    out: dict = {"thesis": THESIS}
    oc, sig, out["fig4-1"], out["fig4-4"] = _fig4_1(sub30, args.quick)
    out["fig4-5"] = _fig4_5(sub30)
    out.update(_from_the_fold(pend, sub30, sub0))
    hexa = ps.load("hexapod4")
    out.update(_axis_621(hexa))
    out.update(_concurrent(hexa))
    png = _plot(plt, sig, oc, _common.out_dir(args))
    out["png"] = str(png)
    print(json.dumps(out, indent=2, default=str))
    return out


def _fig4_1(sub30, quick):
    """Fig. 4-1 / 4-4: optimal control and the sigmoid, 20 -> 50 deg: plans and their rows."""
    r = math.radians
    costs = ("ddphi",) if quick else ("ddphi", "torque")
    oc = {c: plan_optimal(sub30, r(20), r(50), 4.0, cost=c) for c in costs}
    sig = plan_sigmoid(sub30, r(20), r(50), 4.0)
    fig4_1 = {
        c: {
            "success": p.success,
            "max_tilt_deg": math.degrees(p.max_tilt),
            "overshoot_deg": math.degrees(p.params["theta_overshoot"]),
            "peak_torque_Nm": p.params["peak_torque_Nm"],
            "mean_abs_torque_Nm": p.params["mean_abs_torque_Nm"],
            "solve_ms": 1e3 * p.solve_time,
        }
        for c, p in oc.items()
    }
    fig4_4 = {
        "sigmoid_max_tilt_deg": math.degrees(sig.max_tilt),
        "sigmoid": _deg(sig.params, ("phi_a", "phi_b")),
        "optimal_max_tilt_deg": math.degrees(oc["ddphi"].max_tilt),
    }
    return oc, sig, fig4_1, fig4_4


def _fig4_5(sub30) -> dict:
    """Fig. 4-5: a move across the sign change of g2 and one within, sigmoid and optimal."""
    r = math.radians
    # fixed3, joint 2's singular angle at 93.22 deg with joint 3 at 30: the tilt keeps one sign
    across = plan_sigmoid(sub30, r(60), r(130), 4.0)
    within = plan_sigmoid(sub30, r(40), r(80), 4.0)
    res = {
        "singular_deg": math.degrees(sub30.singular_angles()[0]),
        "across_60_130": {"success": across.success, **_deg(across.params, ("phi_a", "phi_b"))},
        "within_40_80": {"success": within.success, **_deg(within.params, ("phi_a", "phi_b"))},
        "tilt_keeps_sign_across": bool(across.params["phi_a"] * across.params["phi_b"] > 0),
        "tilt_changes_sign_within": bool(within.params["phi_a"] * within.params["phi_b"] < 0),
    }
    # the optimal control of the same two moves (the table constrained to the axis)
    tt = np.linspace(0.0, 4.0, 401)
    for key, a, b in (("across_60_130", 60, 130), ("within_40_80", 40, 80)):
        o = plan_optimal(sub30, r(a), r(b), 4.0)
        res[f"optimal_{key}"] = {**_tilt_row(o, tt), "solve_ms": 1e3 * o.solve_time}
    return res


def _from_the_fold(pend, sub30, sub0) -> dict:
    """Fig. 4-3 and 6.1.1: sigmoid plans from the folded position, and the optimal control."""
    r = math.radians
    res = {}
    for eta in ((0.33, 0.67), (0.20, 0.50)):
        key = f"fig4-3 eta {eta[0]:.2f}/{eta[1]:.2f}"
        row = {}
        for name, model in (("pendulum", pend), ("exact", sub30)):
            p = plan_sigmoid(model, 0.0, r(60), 4.0, eta)
            row[name] = {
                "success": p.success,
                "message": p.message,
                **_deg(p.params, ("phi_a", "phi_b")),
            }
            if name == "exact" and p.success:  # it lands on the nominal arm
                land = ps.simulate(
                    sub30, p, 4.0, theta0=0.0, effects=ps.Effects.ideal(), servo="ideal"
                )
                row[name]["landing_error_deg"] = math.degrees(land.joint("joint2")[-1] - r(60))
        res[key] = row
    p = plan_sigmoid(sub0, 0.0, r(50), 4.0, (0.33, 0.67), friction=0.2)
    res["6.1.1"] = {
        "success": p.success,
        "message": p.message,
        **_deg(p.params, ("phi_a", "phi_b")),
    }
    if p.success:
        # the experiment of Fig. 6-2: the plan open loop on the simulated prototype (our
        # friction, stiction, hose, 5 % plant error, encoders), the brake locking at rest
        act = ps.simulate(sub0, p, 8.0, theta0=0.0, target=r(50), lock_at_rest=True, lock_after=3.0)
        res["6.1.1"]["actual_final_deg"] = math.degrees(act.joint("joint2")[-1])
        res["6.1.1"]["actual_max_tilt_deg"] = math.degrees(act.max_tilt)
    # from the fold, the optimal control (J0) beside the sigmoid
    tt = np.linspace(0.0, 4.0, 401)
    for key, model, thf, fr in (("fig4-3", sub30, 60, 0.0), ("6.1.1", sub0, 50, 0.2)):
        o = plan_optimal(model, 0.0, r(thf), 4.0, friction=fr)
        res[f"{key} optimal from the fold"] = _tilt_row(o, tt)
    return res


def _axis_621(hexa) -> dict:
    """6.2.1: the arbitrary axis on the nominal hexapod4 and on the actual system."""
    r = math.radians
    dep = deploy_axis(hexa, "joint2", r(90), effects=ps.Effects.ideal(), max_moves=1)
    res = {
        "6.2.1": {
            "reached_deg": math.degrees(dep.reached[-1]),
            "error_deg": math.degrees(dep.final_error),
            "gamma_deg": math.degrees(dep.plans[0].gamma),
        }
    }
    # and on the actual system (friction, hose, plant error, encoders), with the corrections
    act = deploy_axis(hexa, "joint2", r(90), effects=ps.Effects(), max_moves=3)
    res["6.2.1 actual system"] = {
        "stages": act.stages,
        "reached_deg": [math.degrees(x) for x in act.reached],
        "error_deg": math.degrees(act.final_error),
        "success": act.success,
        "fine_stage_max_tilt_deg": math.degrees(act.results[-1].max_tilt),
    }
    return res


def _concurrent(hexa) -> dict:
    """Fig. 4-8 / 4-9: the concurrent plans on the double pendulum and the exact model."""
    h23 = hexa.subsystem(free=["joint2", "joint3"])
    keys = ("phi_xa", "phi_xb", "phi_ya", "phi_yb")
    res = {}
    for fig, q0, qf in (("fig4-8", (0, 80), (60, 25)), ("fig4-9", (0, 0), (80, 90))):
        row = {}
        for name, model in (("double_pendulum", h23.double_pendulum()), ("exact", h23)):
            p = plan_concurrent(model, np.radians(q0), np.radians(qf), 8.0)
            row[name] = {
                "success": p.success,
                "status": p.status,
                "message": p.message,
                **_deg(p.params, keys),
                "max_tilt_deg": math.degrees(p.max_tilt),
            }
        # started from the thesis's own parameters (our tilt_x, tilt_y are its phi_X, phi_Y),
        # the solve on (3.22) lands on the same root as ours, or on another
        th = np.radians([THESIS[fig][k] for k in keys])
        p = plan_concurrent(h23.double_pendulum(), np.radians(q0), np.radians(qf), 8.0, x0=th)
        row["double_pendulum_from_thesis_start"] = {
            "success": p.success,
            **_deg(p.params, keys),
            "same_root": bool(
                p.success
                and max(abs(p.params[k] - math.radians(row["double_pendulum"][k])) for k in keys)
                < math.radians(1e-3)
            ),
        }
        res[fig] = row
    return res


def _plot(plt, sig, oc, out_dir):
    """Fig. 4-1's comparison (the sigmoid and the optimal controls); writes planners-ch4.png."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    t = np.linspace(0, 4.0, 401)
    for name, p in [("sigmoid", sig)] + [(f"optimal {c}", q) for c, q in oc.items()]:
        ax[0].plot(t, [math.degrees(p.phi(x)[0]) for x in t], label=name)
        ax[1].plot(p.t, np.degrees(p.theta), label=name)
    ax[0].set_ylabel(r"$\phi$ [deg]")
    ax[1].set_ylabel(r"$\theta_2$ [deg]")
    for a in ax:
        a.set_xlabel("t [s]")
        a.grid(alpha=0.3)
        a.legend()
    fig.suptitle("fixed3, 20 -> 50 deg in 4 s (Fig. 4-1, 4-4)")
    fig.tight_layout()
    png = out_dir / "planners-ch4.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


if __name__ == "__main__":
    main()
