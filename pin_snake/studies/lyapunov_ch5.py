"""The tilt law's convergence proof, checked numerically, and its domain of attraction.

The proof is 5.1.2 with Appendices C and E; the estimates of its domain of attraction are
Fig. 5-1, 5-2, 5-3.

* (5.5) by quadrature against (5.7) (both branches); (5.8) against grad V . f.
* Appendix C: the largest V-dot on a grid covering Omega for k1 below, at and above 2.
* The proof's equilibria: Hessian at (theta_f, 0), third derivative at (0, 0).
* Fig. 5-1: the direct estimate for several gains; Fig. 5-2: Lyapunov against Hamiltonian;
  Fig. 5-3: V(theta, 0) (k1 = 1.2, k2 = 0.2, theta_f = 50 deg), with Appendix E's estimate and
  the true basin found by simulating (5.3) from every grid point.
* 6.1.2's claim that its three gain sets start inside the estimated domain (35 -> 50 deg).

Every number is computed.  Writes fig5-1.png, fig5-2.png, fig5-3.png and prints one JSON
object.

    python -m pin_snake.studies.lyapunov_ch5 [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math

import numpy as np

from pin_snake.analysis import (
    ClosedLoop,
    region_of_attraction,
    simulate_closed_loop,
    verify_vdot,
)
from pin_snake.studies import _common

A, ALPHA = 32.8, math.radians(86.78)  # the identified fixed3 pendulum (6.1.2), our frame
GAINS_612 = [(12, 1.2, 0.2), (12, 1.0, 0.4), (12, 0.8, 0.4)]  # k, k1, k2bar [s]


def main(argv: list[str] | None = None) -> dict:
    """Check the proof of 5.1.2 on (5.3), write fig5-1.png to fig5-3.png, print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (grids of 81
            instead of 241 points a side, the basin simulated to tau = 100 instead of 200),
            ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"V_closed_form_vs_quadrature_max": largest |(5.7) - (5.5)|; "appendix_c": the largest
        V-dot over the gain sets, (5.8) against grad V . f, min S and the sign claims;
        "equilibria": the Hessian at (theta_f, 0) printed and numeric, its eigenvalues, and
        the third derivative at the origin; "fig5-1": {gains: level and area of the direct and
        Appendix E estimates}; "fig5-2": levels, areas, the simulated basin's area and
        coverage; "fig5-3": V near the origin; "6.1.2_start_inside": {gains: V at the start,
        the levels, whether the start is inside and whether it converges}}.  Angles of the
        non-dimensional closed loop (5.3) are in rad, its rates non-dimensional.
    """
    args = _common.parse(argv, __doc__, "coarser grids")
    plt = _common.figures()

    _common.out_dir(args)
    n = 81 if args.quick else 241
    tau = 100.0 if args.quick else 200.0
    thf = math.radians(50)
    out: dict = {}
    out.update(_proof(thf, args.quick))
    loop = ClosedLoop(1.2, 0.2, thf)
    out["equilibria"] = {
        "hessian_printed": loop.hessian_at_target().tolist(),
        "hessian_numeric": loop.hessian_numeric(thf, 0.0).tolist(),
        "hessian_eigenvalues": np.linalg.eigvalsh(loop.hessian_at_target()).tolist(),
        "d3V_origin_printed": loop.d3V_at_origin(),
        "d3V_origin_numeric": loop.d3V_numeric(),
    }
    out["fig5-1"] = _fig5_1(plt, thf, n, args.out)
    out["fig5-2"] = _fig5_2(plt, loop, n, tau, args.out)
    out["fig5-3"] = _fig5_3(plt, loop, args.out)
    out["6.1.2_start_inside"] = _start_inside(n, tau, args.quick)
    print(json.dumps(out, indent=1, default=float))
    return out


def _proof(thf, quick) -> dict:
    """(5.5) = (5.7), (5.8) = grad V . f, and Appendix C on Omega, over the gain sets."""
    rng = np.random.default_rng(0)
    agree, vdot = [], []
    for k1 in (0.5, 0.8, 1.0, 1.2, 2.0, 3.0, 5.0):
        for k2 in (0.2, 1.0, 3.0):
            loop = ClosedLoop(k1, k2, thf)
            th = rng.uniform(-3, 3, 8)
            psi = rng.uniform(-math.pi / 2, math.pi / 2, 8)
            dth = (k1 * (thf - th) - psi) / k2
            q = np.array([loop.V_quad(a, b) for a, b in zip(th, dth, strict=True)])
            agree.append(float(np.max(np.abs(q - loop.V(th, dth)))))
            r = verify_vdot(loop, 121 if quick else 361, 61 if quick else 181)
            vdot.append(r)
    return {
        "V_closed_form_vs_quadrature_max": max(agree),
        "appendix_c": {
            "gain_sets": len(vdot),
            "points_each": vdot[0].points,
            "largest_vdot": max(r.max_vdot for r in vdot),
            "largest_vdot_5_8_vs_grad": max(r.closed_form_vs_numeric for r in vdot),
            "min_S": min(r.min_S for r in vdot),
            "sign_claims_hold": all(r.sign_P_R_ok for r in vdot),
            "C7_vs_C6_over_sin2psi": max(r.S_identity for r in vdot),
        },
    }


def _fig5_1(plt, thf, n, out_dir) -> dict:
    """Fig. 5-1: direct estimates for several gains; writes fig5-1.png."""
    fig, ax = plt.subplots(figsize=(7, 5))
    res = {}
    for (k1, k2), col in zip(
        [(1.2, 0.2), (1.0, 0.4), (0.8, 0.4), (1.2, 1.0)], ["C0", "C1", "C2", "C3"], strict=True
    ):
        reg = region_of_attraction(ClosedLoop(k1, k2, thf), n=n, basin=False)
        m = reg.masks["numerical"]
        ax.contour(np.degrees(reg.theta), reg.dtheta, m.T.astype(float), [0.5], colors=col)
        ax.plot([], [], col, label=f"k1 = {k1}, k2 = {k2}")
        res[f"k1={k1},k2={k2}"] = {
            "level": reg.levels["numerical"],
            "area": reg.report["area"]["numerical"],
            "appendix_e_level": reg.levels.get("appendix_e"),
            "appendix_e_area": reg.report["area"].get("appendix_e"),
        }
    ax.plot(50, 0, "k*")
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("theta' (non-dimensional)")
    ax.set_title("Fig. 5-1: largest level set of V inside Omega (theta_f = 50 deg)")
    ax.legend()
    fig.savefig(out_dir / "fig5-1.png", dpi=110)
    plt.close(fig)
    return res


def _fig5_2(plt, loop, n, tau, out_dir) -> dict:
    """Fig. 5-2: Lyapunov against Hamiltonian, Appendix E and the true basin; fig5-2.png."""
    reg = region_of_attraction(loop, n=n, tau_final=tau)
    rep = reg.report
    res = {
        "levels": rep["levels"],
        "areas": rep["area"],
        "basin_area_in_window": rep["basin_area"],
        "coverage_of_basin": rep["coverage"],
        "estimate_points_that_converge": rep["estimate_converges"],
        "max_vdot_in_direct_estimate": rep["max_vdot_in_numerical"],
        "appendix_e": rep["appendix_e"],
        "window": {"theta_deg": [-180, 180], "dtheta": [-2, 2], "grid": n},
    }
    fig, ax = plt.subplots(figsize=(7, 5))
    T = np.degrees(reg.theta)
    ax.contourf(T, reg.dtheta, reg.basin.T.astype(float), [0.5, 1.5], colors=["0.85"])
    for key, col in (("numerical", "C0"), ("hamiltonian", "C1"), ("appendix_e", "C2")):
        ax.contour(T, reg.dtheta, reg.masks[key].T.astype(float), [0.5], colors=col)
        ax.plot([], [], col, label=key)
    ax.plot([], [], color="0.85", lw=6, label="true basin (simulated)")
    ax.plot(50, 0, "k*")
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("theta' (non-dimensional)")
    ax.set_title("Fig. 5-2: estimates of the domain of attraction (k1 = 1.2, k2 = 0.2)")
    ax.legend(loc="lower left")
    fig.savefig(out_dir / "fig5-2.png", dpi=110)
    plt.close(fig)
    return res


def _fig5_3(plt, loop, out_dir) -> dict:
    """Fig. 5-3: V on theta' = 0; writes fig5-3.png."""
    th = np.linspace(-math.pi * 0.6, math.pi * 0.9, 721)
    v = loop.V(th, 0.0)
    inside = loop.in_omega(th, 0.0)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(np.degrees(th[inside]), v[inside])
    ax.plot([0, 50], [loop.V(0.0, 0.0), 0.0], "ko")
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel("V(theta, 0)")
    ax.set_title("Fig. 5-3: (0, 0) is not a minimum of V, (theta_f, 0) is")
    fig.savefig(out_dir / "fig5-3.png", dpi=110)
    plt.close(fig)
    return {
        "V_origin": float(loop.V(0.0, 0.0)),
        "V_left_of_origin": float(loop.V(-0.05, 0.0)),
        "V_right_of_origin": float(loop.V(0.05, 0.0)),
    }


def _start_inside(n, tau, quick) -> dict:
    """6.1.2: do the three gain sets start inside the estimated domain (35 -> 50 deg)?"""
    # The move 35 -> 50 deg in joint readings is 121.78 -> 136.78 deg in pendulum angles
    # (alpha = 86.78 deg); V-dot <= 0 is checked on Omega at that target too, and the start
    # is simulated on (5.3)
    th0, th1 = math.radians(35) + ALPHA, math.radians(50) + ALPHA
    res = {}
    for k, k1, k2bar in GAINS_612:
        lp = ClosedLoop.from_gains(A, k, k1, k2bar, th1)
        r = region_of_attraction(lp, n=n, basin=False)
        v0 = float(lp.V(th0, 0.0))
        xf, vf = simulate_closed_loop(lp, [th0], [0.0], tau)
        res[f"k={k},k1={k1},k2bar={k2bar}"] = {
            "k2_nondim": lp.k2,
            "theta_f_pendulum_deg": math.degrees(th1),
            "V_start": v0,
            "level_direct": r.levels["numerical"],
            "level_appendix_e": r.levels.get("appendix_e"),
            "inside_direct": v0 < r.levels["numerical"],
            "inside_appendix_e": v0 < (r.levels.get("appendix_e") or 0.0),
            "largest_vdot_on_omega": verify_vdot(lp, 121 if quick else 361, 61).max_vdot,
            "start_converges": bool(abs(xf[0] - th1) < 1e-2 and abs(vf[0]) < 1e-2),
        }
    return res


if __name__ == "__main__":
    main()
