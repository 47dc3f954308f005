"""Controllability results of 3.3 on the exact models.

* fixed3 (link 2 free, joint 3 at 30 deg): rank and |det| of the linearised controllability
  matrix (3.29) over theta2, the singular angle theta2* where g2 = 0, and at x* the Lie
  brackets with the LARC, Sussmann and Hermes (3.32) conditions (Appendix B).
* hexapod4 (links 2 and 3 free): |det B| of (3.40) over (theta2, theta3) and the singular set
  (3.41) where O2C23 and O3C3 are parallel or antiparallel.

Writes controllability-3-3.png.

    python -m pin_snake.studies.controllability_3_3 [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math

import numpy as np

import pin_snake as ps
from pin_snake.analysis import controllability as C
from pin_snake.studies import _common


def main(argv: list[str] | None = None) -> dict:
    """Run the controllability checks of 3.3, write controllability-3-3.png, print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (coarser grids),
            ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"fixed3_theta2_star_deg": the singular angles [deg]; "fixed3_rank_on_grid": the ranks
        of (3.29) seen over theta2; "fixed3_rank_at_theta2_star"; the Lie-bracket conditions at
        x* (Appendix B) "larc", "larc_min_singular_value", "sussmann_condition",
        "sussmann_residual", "hermes_3_32", "hermes_3_32_residual", "hermes_adf",
        "hermes_adf_residual", "fd_check"; "hexapod4_singular_theta3_deg": theta3 [deg] of the
        singular set (3.41); "hexapod4_max_abs_det_on_set", "hexapod4_median_abs_det": |det B|
        of (3.40) on the set and over the grid; "png": the figure's path}.
    """
    args = _common.parse(argv, __doc__, "coarser grids (for the tests)")
    plt = _common.figures()

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    grid = np.linspace(0, math.pi, 61 if args.quick else 361)
    lc = C.linear_controllability(sub, grid)
    th_star = C.singular_free_angles(sub)
    at = C.linear_controllability(sub, th_star)
    rep = C.lie_bracket_report(sub, th_star[0])
    hexa = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    n2 = 13 if args.quick else 37
    t2 = np.linspace(0, math.pi, n2)
    pts = C.concurrent_singular_set(hexa, t2, n=91 if args.quick else 361)
    n3 = 25 if args.quick else 91
    t3 = np.linspace(0, math.pi, n3)
    det = np.array(
        [[np.linalg.det(C.concurrent_input_matrix(hexa, [a, b])) for a in t2] for b in t3]
    )
    on_set = [abs(np.linalg.det(C.concurrent_input_matrix(hexa, p))) for p in pts]

    fig = _plot(plt, grid, lc, th_star, t2, t3, det, pts)
    png = _common.out_dir(args) / "controllability-3-3.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    results = {
        "fixed3_theta2_star_deg": np.degrees(th_star).tolist(),
        "fixed3_rank_on_grid": sorted(set(lc.rank.tolist())),
        "fixed3_rank_at_theta2_star": int(at.rank[0]),
        "larc": rep.larc,
        "larc_min_singular_value": float(rep.larc_singular_values.min()),
        "sussmann_condition": rep.sussmann,
        "sussmann_residual": rep.sussmann_residual,
        "hermes_3_32": rep.hermes,
        "hermes_3_32_residual": rep.hermes_residual,
        "hermes_adf": rep.hermes_adf,
        "hermes_adf_residual": rep.hermes_adf_residual,
        "fd_check": rep.fd_check,
        "hexapod4_singular_theta3_deg": sorted({round(float(np.degrees(p[1])), 6) for p in pts}),
        "hexapod4_max_abs_det_on_set": float(max(on_set)),
        "hexapod4_median_abs_det": float(np.median(np.abs(det))),
        "png": str(png),
    }
    print(json.dumps(results, indent=2))
    return results


def _plot(plt, grid, lc, th_star, t2, t3, det, pts):
    """|det| of (3.29) over theta2 on fixed3 and log10 |det B| (3.40) on hexapod4: the figure."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].semilogy(np.degrees(grid), np.abs(lc.det) + 1e-300)
    ax[0].axvline(
        np.degrees(th_star[0]),
        color="r",
        ls="--",
        label=rf"$\theta_2^*$ = {np.degrees(th_star[0]):.2f} deg",
    )
    ax[0].set_xlabel(r"$\theta_2$ [deg]")
    ax[0].set_ylabel(r"|det $\Lambda$| (3.29)")
    ax[0].set_title("fixed3: linearised controllability")
    ax[0].legend()
    im = ax[1].pcolormesh(
        np.degrees(t2), np.degrees(t3), np.log10(np.abs(det) + 1e-12), shading="auto"
    )
    ax[1].plot(np.degrees(pts[:, 0]), np.degrees(pts[:, 1]), "r.", label="(3.41) singular set")
    ax[1].set_xlabel(r"$\theta_2$ [deg]")
    ax[1].set_ylabel(r"$\theta_3$ [deg]")
    ax[1].set_title("hexapod4: log10 |det B| (3.40)")
    ax[1].legend(loc="upper right")
    fig.colorbar(im, ax=ax[1])
    fig.tight_layout()
    return fig


if __name__ == "__main__":
    main()
