"""Where the single-link planners converge over (theta0, thetaf) in [0, 180] deg^2 (7.2).

fixed3, link 2, joint 3 at 30 deg, tf = 4 s: the sigmoid (4.1.2, eta = 0.33/0.67) and the
sinusoid (Remark 4.1.1, tf1 = 2 s) on the modulated pendulum and on the exact subsystem, and the
optimal control (4.1.1, J0) on the exact subsystem (a coarser grid: each solve takes 0.1-1 s).
A cell counts as solved if the plan succeeded, i.e. is certified: converged, stays in the joint
range, keeps max |phi| under the bound (default 5 deg) and the tilt joint's limit, and lands
within 0.01 deg in an independent DOP853 replay (``pin_snake.planning.certify``).  The
arbitrary-axis plan (4.1.4) has a closed form and the concurrent plan a four-dimensional
domain; they are not mapped here.  Writes
convergence-map.png and prints the solved fractions.

    python -m pin_snake.studies.convergence_map [--quick] [--out DIR] [--max-tilt DEG]
"""

from __future__ import annotations

import json
import math

import numpy as np

import pin_snake as ps
from pin_snake.planning import plan_sigmoid_batch
from pin_snake.studies import _common
from pin_snake.sweeps import CONVERGENCE_PLANNERS, convergence_plan


def main(argv: list[str] | None = None) -> dict:
    """Map where each planner solves over (theta0, thetaf), write convergence-map.png.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (7 x 7 grid, 4 x 4
            for the optimal control, instead of 19 x 19 and 10 x 10), ``--out`` (output folder,
            ``out/analysis``), ``--max-tilt`` (tilt bound [deg], 5).

    Returns:
        {"<planner>_solved_fraction": fraction of the off-diagonal moves whose plan is
        certified, for planner in pendulum, exact, sinusoid_pendulum, sinusoid_exact,
        optimal_exact; "grid_deg": {planner: the grid of theta0 = thetaf values [deg]};
        "png": the figure's path}.
    """
    parser = _common.parser(__doc__, "coarse grid (for the tests)")
    parser.add_argument("--max-tilt", type=float, default=5.0, help="tilt bound [deg]")
    args = parser.parse_args(argv)
    plt = _common.figures()

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    pend = sub.pendulum()
    bound = math.radians(args.max_tilt)
    r = math.radians
    n = 7 if args.quick else 19
    n_oc = 4 if args.quick else 10
    models = {"pendulum": pend, "exact": sub}

    def batch(m, a, b):
        return plan_sigmoid_batch(
            m, np.radians(a), np.radians(b), 4.0, max_tilt=bound, fallback=True
        )

    planners = {  # the sigmoid maps in one compiled call; the other cells as the sweep's
        name: (
            models[kind],
            batch
            if name in ("pendulum", "exact")
            else (lambda m, a, b, name=name: convergence_plan(name, m, r(a), r(b), bound)),
            n_oc if name == "optimal_exact" else n,
        )
        for name, (kind, _) in CONVERGENCE_PLANNERS.items()
    }
    maps, tilts, grids = _map(planners)
    fig = _plot(plt, maps, tilts, grids, sub, args.max_tilt)
    _common.out_dir(args)
    png = args.out / "convergence-map.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    result = {}
    for k, v in maps.items():
        off = ~np.eye(v.shape[0], dtype=bool)
        result[f"{k}_solved_fraction"] = float(v[off].mean())
    result["grid_deg"] = {k: g.tolist() for k, g in grids.items()}
    result["png"] = str(png)
    print(json.dumps({k: v for k, v in result.items() if k != "grid_deg"}, indent=2))
    return result


def _map(planners):
    """Plan every off-diagonal move of each planner's grid: solved, max tilt [deg], grid.

    The sigmoid maps plan all their moves in one compiled call (:func:`plan_sigmoid_batch`,
    every move it does not certify planned again one at a time: the same cells as a loop of
    :func:`plan_sigmoid`); the others one move at a time.
    """
    maps, tilts, grids = {}, {}, {}
    for name, (model, plan, k) in planners.items():
        grid = np.linspace(0.0, 180.0, k)
        ok = np.zeros((k, k), bool)
        tilt = np.full((k, k), np.nan)
        off = ~np.eye(k, dtype=bool)
        if plan.__name__ == "batch":
            th0, thf = (x[off] for x in np.meshgrid(grid, grid, indexing="ij"))
            out = plan(model, th0, thf)
            ok[off] = out.success
            shown = out.converged & (out.status % 10 != 3)  # planned plans (status 0 or 2)
            tilt[off] = np.where(shown, np.degrees(np.max(np.abs(out.params), axis=1)), np.nan)
        else:
            for i, th0 in enumerate(grid):
                for j, thf in enumerate(grid):
                    if i == j:
                        continue
                    p = plan(model, th0, thf)
                    ok[i, j] = p.success
                    if p.status in (0, 2):
                        tilt[i, j] = math.degrees(p.max_tilt)
        maps[name], tilts[name], grids[name] = ok, tilt, grid
        print(f"{name}: solved {ok[off].mean():.1%} of {off.sum()} moves")
    return maps, tilts, grids


def _plot(plt, maps, tilts, grids, sub, max_tilt):
    """The max tilt [deg] of the solved plans over (theta0, thetaf), one panel per planner."""
    fig, axes = plt.subplots(1, len(maps), figsize=(4.2 * len(maps), 4.2), sharey=True)
    for ax, (name, ok) in zip(axes, maps.items(), strict=True):
        grid = grids[name]
        img = np.where(ok, tilts[name], np.nan)
        im = ax.pcolormesh(
            grid, grid, img.T, shading="nearest", cmap="viridis", vmin=0, vmax=max_tilt
        )
        ax.set_xlabel(r"$\theta_{20}$ [deg]")
        ax.set_title(f"{name}\nmax |phi| of solved plans [deg]", fontsize=9)
        ax.axvline(np.degrees(sub.singular_angles()[0]), color="r", lw=0.8)
        ax.axhline(np.degrees(sub.singular_angles()[0]), color="r", lw=0.8)
    axes[0].set_ylabel(r"$\theta_{2f}$ [deg]")
    fig.colorbar(im, ax=axes)
    return fig


if __name__ == "__main__":
    main()
