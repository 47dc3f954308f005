"""The tilt law (5.1) and its reference (5.16) in simulation and on the simulated prototype.

Simulation is 5.1.3-5.1.4, the prototype 6.1.2; our numbers beside the thesis's.

* Fig. 5-4: the modulated pendulum (A = 32.8 s^-2, alpha = 86.78 deg: the thesis's -3.22 deg
  in the frame of its figures; viscous friction),
  35 -> 50 deg, the three gain sets of 6.1.2: max tilt, settling time, overshoot.
* Fig. 5-5: sigmoid reference (tf1 = 10 s) against the fixed reference, 10 -> 70 deg: max tilt.
* 6.1.2 on fixed3 in the simulator (friction, stiction, hose, plant error, encoders): 35 -> 50
  deg with joint 3 at 30 deg for the three gain sets; and (5.16) 10 -> 70 deg, joint 3 at 0,
  k = 5, k1 = 1, k2bar = 0.2 s, tf1 = 12 s.
* Fig. 6-4: gravitational, inertial and centrifugal parts of link 2's acceleration along those
  runs, from the exact model and the simulated (true) states.
* Closed loop against open loop: the same moves and disturbances (three plant seeds), an
  open-loop sigmoid planned on the nominal model with b_v = 0.2 against feedback.

Thesis values are quoted for comparison only (``THESIS``).  Writes fig5-4.png, fig5-5.png,
fig6-3.png, fig6-4.png and prints one JSON object.

    python -m pin_snake.studies.feedback_ch5 [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np

import pin_snake as ps
from pin_snake.control import LyapunovController
from pin_snake.sim import Effects
from pin_snake.studies import _common

THESIS = {
    "fig5-4 / 6.1.2": {"max_tilt_deg (k=12, k1=1.2)": 1.3, "convergence_s": [6.5, 4.0, 2.5]},
    "fig5-5": {"max_tilt_sigmoid_ref_deg": 0.4, "max_tilt_fixed_ref_deg": 10.0},
    "6.1.2 time-varying": {"theta_at_12s_deg": 69.7, "max_tilt_deg": 1.1},
}
GAINS_612 = [(12, 1.2, 0.2), (12, 1.0, 0.4), (12, 0.8, 0.4)]
D = math.radians


def _settle(res, joint, target, tol_deg):
    return res.settle_time(joint, target, D(tol_deg))


def _summary(res, joint, target, t_ref=None):
    x = res.joint(joint)
    d = {
        "max_tilt_deg": math.degrees(res.max_tilt),
        "final_deg": math.degrees(float(x[-1])),
        "final_error_deg": math.degrees(float(x[-1]) - target),
        "overshoot_deg": max(0.0, math.degrees(float(np.max(x)) - target)),
        "settle_1deg_s": _settle(res, joint, target, 1.0),
        "settle_0.5deg_s": _settle(res, joint, target, 0.5),
    }
    if t_ref is not None:
        k = min(int(np.searchsorted(res.t, t_ref - 1e-9)), len(x) - 1)
        d["theta_at_tf1_deg"] = math.degrees(float(x[k]))
    return d


def contributions(sub: ps.Subsystem, res) -> dict:
    """Fig. 6-4: link 2's acceleration split into its gravity, inertial and centrifugal parts.

    The parts are -G2/H22 (gravity), -H21 phi''/H22 (inertial) and -F2/H22 (centrifugal and
    Coriolis), from the exact model (3.1) on the recorded states, every 10th sample; phi'' is
    the numerical derivative of the recorded tilt rate.

    Args:
        sub: the single-free-link subsystem that was simulated.
        res: its simulation result (``names``, ``t`` [s], ``q`` [rad], ``dq`` [rad/s]).

    Returns:
        {"t": times [s]; "gravity", "inertial", "centrifugal": the parts [rad/s^2], each of
        shape (m,) with m = ceil(n_samples / 10); "max_abs", "max_abs_after_0.5s", "rms",
        "rms_after_0.5s": {part: value [rad/s^2]}, over the run and after its first 0.5 s}.
    """
    names = [res.names.index(n) for n in (*sub.tilt_joints, *sub.free_joints)]
    q, dq, t = res.q[:, names], res.dq[:, names], res.t
    ddphi = np.gradient(dq[:, 0], t)
    n = sub.n_tilt
    g, inert, cent = (np.zeros(len(t)) for _ in range(3))
    for k in range(0, len(t), 10):
        h, f, gg = sub.terms(q[k], dq[k])
        g[k] = -gg[n] / h[n, n]
        inert[k] = -h[n, 0] * ddphi[k] / h[n, n]
        cent[k] = -f[n] / h[n, n]
    sel = slice(0, len(t), 10)
    return {
        "t": t[sel],
        "gravity": g[sel],
        "inertial": inert[sel],
        "centrifugal": cent[sel],
        "max_abs": {
            "gravity": float(np.max(np.abs(g[sel]))),
            "inertial": float(np.max(np.abs(inert[sel]))),
            "centrifugal": float(np.max(np.abs(cent[sel]))),
        },
        # after the first 0.5 s: the step to the initial tilt (5.14), smoothed by the command
        # filter, gives the inertial term a 50 ms peak at the start that dominates the maxima
        "max_abs_after_0.5s": {
            key: float(np.max(np.abs(arr[sel][t[sel] > 0.5])))
            for key, arr in (("gravity", g), ("inertial", inert), ("centrifugal", cent))
        },
        "rms": {
            key: float(np.sqrt(np.mean(arr[sel] ** 2)))
            for key, arr in (("gravity", g), ("inertial", inert), ("centrifugal", cent))
        },
        "rms_after_0.5s": {
            key: float(np.sqrt(np.mean(arr[sel][t[sel] > 0.5] ** 2)))
            for key, arr in (("gravity", g), ("inertial", inert), ("centrifugal", cent))
        },
    }


def main(argv: list[str] | None = None) -> dict:
    """Run the feedback studies of Ch. 5 and 6.1.2, write the four figures, print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (one plant seed,
            shorter runs), ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"thesis": :data:`THESIS`; "fig5-4", "fig5-5", "6.1.2": {run label: its summary,
        max_tilt_deg, final_deg, final_error_deg, overshoot_deg [deg], settle_1deg_s,
        settle_0.5deg_s [s], ...}; "fig6-4": {run label: the maxima and rms [rad/s^2] of
        :func:`contributions`}; "open_vs_closed": {seed: final errors and max tilts [deg] of
        the open-loop sigmoid and the feedback}; "open_loop_plans": phi_a_deg, phi_b_deg
        [deg] and success of the two open-loop plans}.
    """
    args = _common.parse(argv, __doc__, "one plant seed, shorter runs")
    args = _common.parse(argv, __doc__, "one plant seed, shorter runs")
    plt = _common.figures()

    _common.out_dir(args)
    fixed3 = ps.load("fixed3")
    sub30 = fixed3.subsystem(free=["joint2"], locked={"joint3": D(30)})
    sub0 = fixed3.subsystem(free=["joint2"], locked={"joint3": 0.0})
    p30 = sub30.pendulum()
    pend = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=p30.inertia)
    fx_pend = replace(Effects.ideal(), viscous=0.05)
    out: dict = {"thesis": THESIS}
    t_fb = 15.0 if args.quick else 20.0
    out["fig5-4"] = _fig5_4(plt, pend, fx_pend, t_fb, args.out)
    out["fig5-5"] = _fig5_5(plt, pend, fx_pend, args.out)
    real = Effects()
    out["6.1.2"] = {"effects": _effects_612(fixed3, real)}
    runs = _prototype_612(plt, out["6.1.2"], sub0, sub30, real, t_fb, args.out)
    out["fig6-4"] = _fig6_4(plt, runs, args.out)
    out["open_vs_closed"], out["open_loop_plans"] = _open_vs_closed(sub30, real, t_fb, args.quick)
    print(json.dumps(out, indent=1, default=float))
    return out


def _fig5_4(plt, pend, fx_pend, t_fb, out_dir) -> dict:
    """Fig. 5-4: the tilt law on the pendulum for the gain sets of 6.1.2; writes fig5-4.png."""
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    res = {"friction_Nms": fx_pend.viscous, "inertia": pend.inertia}
    for k, k1, k2 in GAINS_612:
        c = LyapunovController(pend, D(50), k=k, k1=k1, k2bar=k2)
        r = ps.simulate(pend, c, t_fb, theta0=D(35), effects=fx_pend, target=D(50))
        lab = f"k={k}, k1={k1}, k2={k2} s"
        res[lab] = _summary(r, "theta", D(50))
        res[lab]["initial_tilt_deg"] = math.degrees(c.initial_tilt(D(35)))
        axs[0].plot(r.t, np.degrees(r.phi[:, 0]), label=lab)
        axs[1].plot(r.t, np.degrees(r.theta[:, 0]))
    axs[0].set_ylabel("phi [deg]")
    axs[1].set_ylabel("theta2 [deg]")
    axs[1].set_xlabel("t [s]")
    axs[0].legend()
    axs[0].set_title("Fig. 5-4: the tilt law on the modulated pendulum, 35 -> 50 deg")
    fig.savefig(out_dir / "fig5-4.png", dpi=110)
    plt.close(fig)
    return res


def _fig5_5(plt, pend, fx_pend, out_dir) -> dict:
    """Fig. 5-5: sigmoid reference against the fixed one, 10 -> 70 deg; writes fig5-5.png."""
    res: dict = {}
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for k in (1, 2, 5):
        for tf1 in (None, 10.0):
            c = LyapunovController(pend, D(70), k=k, k1=1.0, k2bar=0.2, tf1=tf1)
            r = ps.simulate(pend, c, 25.0, theta0=D(10), effects=fx_pend, target=D(70))
            lab = f"k={k}, " + ("fixed reference" if tf1 is None else f"sigmoid tf1={tf1:g} s")
            res[lab] = _summary(r, "theta", D(70), tf1)
            axs[0 if tf1 else 1].plot(r.t, np.degrees(r.phi[:, 0]), label=lab)
    # the thesis does not give Fig. 5-5's friction: the sigmoid reference's tilt against it
    res["sigmoid k=5 max tilt vs b_v"] = {}
    for b_v in (0.0, 0.05, 0.2):
        c = LyapunovController(pend, D(70), k=5, k1=1.0, k2bar=0.2, tf1=10.0)
        fx = replace(Effects.ideal(), viscous=b_v)
        r = ps.simulate(pend, c, 25.0, theta0=D(10), effects=fx, target=D(70))
        res["sigmoid k=5 max tilt vs b_v"][f"{b_v:g}"] = math.degrees(r.max_tilt)
    axs[0].set_ylabel("phi [deg], sigmoid ref")
    axs[1].set_ylabel("phi [deg], fixed ref")
    axs[1].set_xlabel("t [s]")
    for a in axs:
        a.legend(fontsize=8)
    axs[0].set_title("Fig. 5-5: tilt with the sigmoid reference (5.16) and the fixed one (5.1)")
    fig.savefig(out_dir / "fig5-5.png", dpi=110)
    plt.close(fig)
    return res


def _effects_612(fixed3, real) -> dict:
    """The simulated prototype's effects of 6.1.2 (the per-joint viscous friction if default)."""
    effects = {
        k: getattr(real, k)
        for k in (
            "viscous",
            "coulomb",
            "stiction",
            "hose_stiffness",
            "mass_error",
            "com_error",
            "encoder_counts",
        )
    }
    if real.viscous is None:  # the default: per joint, each link damped as b_v = 0.2 does link 2
        from pin_snake.sim.friction import damping_matched_viscous

        effects["viscous"] = damping_matched_viscous(fixed3)
    return effects


def _prototype_612(plt, res, sub0, sub30, real, t_fb, out_dir) -> dict:
    """6.1.2 on the simulated prototype into ``res``; writes fig6-3.png, returns the runs."""
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    runs = {}
    for k, k1, k2 in GAINS_612:
        c = LyapunovController(sub30, D(50), k=k, k1=k1, k2bar=k2)
        r = ps.simulate(sub30, c, t_fb, theta0=D(35), effects=real, target=D(50))
        lab = f"k={k}, k1={k1}, k2={k2} s"
        s = _summary(r, "joint2", D(50))
        s["dead_band_deg"] = math.degrees(c.dead_band(real.stiction + real.hose_stiffness * D(50)))
        s["saturated"] = r.saturated
        res[lab] = s
        runs[lab] = (sub30, r)
        axs[0].plot(r.t, np.degrees(r.phi[:, 0]), label=lab)
        axs[1].plot(r.t, np.degrees(r.joint("joint2")))
    # the thesis ran (5.16) with joint 3 at 0 (our fixed3 then has alpha = 82.96 deg); the
    # identified model (joint 3 at 30, alpha = 86.78 deg) is run beside it
    for sub, j3, style in ((sub0, 0, "k--"), (sub30, 30, "k:")):
        c = LyapunovController(sub, D(70), k=5, k1=1.0, k2bar=0.2, tf1=12.0)
        r = ps.simulate(sub, c, t_fb + 5, theta0=D(10), effects=real, target=D(70))
        lab = f"(5.16) 10 -> 70, joint3 = {j3}, k=5, k1=1, k2=0.2 s, tf1=12 s"
        res[lab] = _summary(r, "joint2", D(70), 12.0)
        res[lab]["alpha_deg"] = math.degrees(sub.pendulum().alpha)
        runs[lab] = (sub, r)
        axs[0].plot(r.t, np.degrees(r.phi[:, 0]), style, label=lab)
        axs[1].plot(r.t, np.degrees(r.joint("joint2")), style)
    axs[0].set_ylabel("phi [deg]")
    axs[1].set_ylabel("theta2 [deg]")
    axs[1].set_xlabel("t [s]")
    axs[0].legend(fontsize=7)
    axs[0].set_title("Fig. 6-3 / 6-5: feedback on the simulated fixed3")
    fig.savefig(out_dir / "fig6-3.png", dpi=110)
    plt.close(fig)
    return runs


def _fig6_4(plt, runs, out_dir) -> dict:
    """Fig. 6-4: contributions to link 2's acceleration along the runs; writes fig6-4.png."""
    fig, axs = plt.subplots(len(runs), 1, figsize=(7, 2.2 * len(runs)), sharex=True)
    res = {}
    for ax, (lab, (sub, r)) in zip(axs, runs.items(), strict=True):
        cb = contributions(sub, r)
        res[lab] = {k: cb[k] for k in ("max_abs", "max_abs_after_0.5s", "rms", "rms_after_0.5s")}
        for key in ("gravity", "inertial", "centrifugal"):
            ax.plot(cb["t"], cb[key], label=key)
        ax.set_ylabel("rad/s^2")
        ax.set_title(lab, fontsize=8)
    axs[0].legend(fontsize=7)
    axs[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out_dir / "fig6-4.png", dpi=110)
    plt.close(fig)
    return res


def _open_loop(sub, plan, t_end, theta0, target, fx, lock_after):
    """Run an open-loop plan on the simulated prototype, the brake locking the link at rest."""
    return ps.simulate(
        sub,
        plan,
        t_end,
        theta0=theta0,
        effects=fx,
        target=target,
        lock_at_rest=True,
        lock_after=lock_after,
    )


def _plan_params(plan) -> dict:
    """An open-loop sigmoid plan's phi_a_deg, phi_b_deg [deg] and success."""
    return {
        "phi_a_deg": math.degrees(plan.params["phi_a"]),
        "phi_b_deg": math.degrees(plan.params["phi_b"]),
        "success": plan.success,
    }


def _open_vs_closed(sub30, real, t_fb, quick) -> tuple[dict, dict]:
    """Closed loop against open loop, same disturbances: per seed, and the two plans."""
    seeds = [0] if quick else [0, 1, 2]
    res = {}
    plan = ps.plan_sigmoid(sub30, D(35), D(50), 4.0, eta=(0.33, 0.67), friction=0.2)
    plan_tv = ps.plan_sigmoid(sub30, D(10), D(70), 12.0, eta=(0.33, 0.67), friction=0.2)
    for seed in seeds:
        fx = replace(real, seed=seed)
        o = _open_loop(sub30, plan, 8.0, D(35), D(50), fx, 3.5)
        c = LyapunovController(sub30, D(50), k=12, k1=1.2, k2bar=0.2)
        f = ps.simulate(sub30, c, t_fb, theta0=D(35), effects=fx, target=D(50))
        o2 = _open_loop(sub30, plan_tv, 16.0, D(10), D(70), fx, 11.5)
        c2 = LyapunovController(sub30, D(70), k=5, k1=1.0, k2bar=0.2, tf1=12.0)
        f2 = ps.simulate(sub30, c2, t_fb + 5, theta0=D(10), effects=fx, target=D(70))
        res[f"seed {seed}"] = {
            "35->50 open-loop sigmoid error_deg": math.degrees(o.phases[0]["error"][0]),
            "35->50 feedback (5.1) error_deg": math.degrees(f.phases[0]["error"][0]),
            "10->70 (joint3 = 30) open-loop sigmoid error_deg": math.degrees(
                o2.phases[0]["error"][0]
            ),
            "10->70 (joint3 = 30) feedback (5.16) error_deg": math.degrees(
                f2.phases[0]["error"][0]
            ),
            "open-loop max tilt_deg": [math.degrees(o.max_tilt), math.degrees(o2.max_tilt)],
            "feedback max tilt_deg": [math.degrees(f.max_tilt), math.degrees(f2.max_tilt)],
        }
    return res, {"35->50": _plan_params(plan), "10->70": _plan_params(plan_tv)}


if __name__ == "__main__":
    main()
