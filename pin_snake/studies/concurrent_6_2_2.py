"""6.2.2 (Fig. 6-9): the concurrent plans of Fig. 4-8 and 4-9, run open loop on hexapod4.

The plans of Fig. 4-8 (in phase, 0 -> 60, 80 -> 25 deg) and Fig. 4-9 (out of phase, 0 -> 80,
0 -> 90 deg), 8 s, run open loop on the simulated hexapod4 (friction, stiction, hose, plant
error, encoders), final positions beside the thesis's experiment.  The plans are made on the
double pendulum (3.22) with the simulated plant's viscous friction of each joint (hexapod4's
defaults 0.657, 0.266 N m s; Fig. 4-9's by continuation, see plan_concurrent).  Fig. 4-8's
move has no such plan: with link 2's friction raised from 0.2 towards 0.657 N m s its path
leaves the joint range (link 2 dips below its stop at 0 deg) at 30 % of the way and no solve
converges past 40 %; it is planned with the one b_v = 0.2 N m s instead, and says so
(``plan_friction``, ``per_joint_plan_message``).
Writes fig6-9.png and prints one JSON object.

    python -m pin_snake.studies.concurrent_6_2_2 [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math

import numpy as np

import pin_snake as ps
from pin_snake.model.friction import default_viscous
from pin_snake.studies import _common

THESIS = {"fig6-9 in-phase": [56.25, 29.97], "fig6-9 out-of-phase": [77.58, 90.45]}
CASES = {"fig6-9 in-phase": ((0, 80), (60, 25)), "fig6-9 out-of-phase": ((0, 0), (80, 90))}
#: the one b_v [N m s] of a move that has no plan with the per-joint friction (6.1.1's)
FALLBACK_BV = 0.2


def main(argv: list[str] | None = None) -> dict:
    """Plan and simulate both cases of Fig. 6-9, write fig6-9.png and print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (the same run),
            ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"thesis": the thesis's final angles [deg] per case; for each case ("fig6-9 in-phase",
        "fig6-9 out-of-phase"): plan_friction ({joint: b} [N m s], or the one b_v of a move
        without a per-joint plan, with per_joint_plan_message), plan_success, plan_message,
        target_deg, final_deg (at 8 s), error_deg, thesis_final_deg, thesis_error_deg [deg]
        as (joint2, joint3) pairs, and max_tilt_deg [deg]; "png": the figure's path}.
    """
    args = _common.parse(argv, __doc__, "(same run; it is short)")
    plt = _common.figures()

    _common.out_dir(args)
    sub = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    dp = sub.double_pendulum()
    friction = default_viscous(sub)  # the simulator's Effects() viscous defaults
    out: dict = {"thesis": THESIS}
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (key, (q0, qf)) in zip(axs, CASES.items(), strict=True):
        plan = ps.plan_concurrent(dp, np.radians(q0), np.radians(qf), 8.0, friction=friction)
        row: dict = {"plan_friction": friction}
        if not plan.success:  # Fig. 4-8's: none with the per-joint friction (docstring)
            row = {"plan_friction": FALLBACK_BV, "per_joint_plan_message": plan.message}
            plan = ps.plan_concurrent(dp, np.radians(q0), np.radians(qf), 8.0, friction=FALLBACK_BV)
        res = ps.simulate(sub, plan, 8.5, theta0=np.radians(q0), target=np.radians(qf))
        k = int(np.searchsorted(res.t, 8.0 - 1e-9))
        final = [math.degrees(res.joint(j)[k]) for j in ("joint2", "joint3")]
        out[key] = row | {
            "plan_success": plan.success,
            "plan_message": plan.message,
            "target_deg": list(qf),
            "final_deg": final,
            "error_deg": [f - t for f, t in zip(final, qf, strict=True)],
            "thesis_final_deg": THESIS[key],
            "thesis_error_deg": [f - t for f, t in zip(THESIS[key], qf, strict=True)],
            "max_tilt_deg": math.degrees(res.max_tilt),
        }
        for j in ("joint2", "joint3"):
            ax.plot(res.t, np.degrees(res.joint(j)), label=j)
        ax.plot(plan.t, np.degrees(plan.theta), "k:", lw=0.8)
        ax.set_title(key)
        ax.set_xlabel("t [s]")
        ax.legend()
    axs[0].set_ylabel("joint angle [deg] (dotted: the plan)")
    png = args.out / "fig6-9.png"
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    out["png"] = str(png)
    print(json.dumps(out, indent=1, default=float))
    return out


if __name__ == "__main__":
    main()
