"""Where the sigmoid planner (4.1.2) converges over (theta0, thetaf) in [0, 180] deg^2 (7.2).

fixed3, link 2, joint 3 at 30 deg, tf = 4 s, eta = 0.33/0.67, on the modulated pendulum and on
the exact subsystem; a cell counts as solved if the plan converged, stays in the joint range and
keeps max |phi| under the bound (default 5 deg).  Writes convergence-map.png and prints the
solved fractions.

    python analysis/convergence_map.py [--quick] [--out DIR] [--max-tilt DEG]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import pin_snake as ps
from pin_snake.planning import plan_sigmoid


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="coarse grid (for the tests)")
    parser.add_argument("--out", type=Path, default=Path("out/analysis"), help="output folder")
    parser.add_argument("--max-tilt", type=float, default=5.0, help="tilt bound [deg]")
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    models = {"pendulum": sub.pendulum(), "exact": sub}
    n = 7 if args.quick else 19
    grid = np.linspace(0.0, 180.0, n)
    bound = math.radians(args.max_tilt)
    maps, tilts = {}, {}
    for name, model in models.items():
        ok = np.zeros((n, n), bool)
        tilt = np.full((n, n), np.nan)
        for i, th0 in enumerate(grid):
            for j, thf in enumerate(grid):
                if i == j:
                    continue
                p = plan_sigmoid(model, math.radians(th0), math.radians(thf), 4.0, max_tilt=bound)
                ok[i, j] = p.success
                if p.status in (0, 2):
                    tilt[i, j] = math.degrees(p.max_tilt)
        off = ~np.eye(n, dtype=bool)
        maps[name] = ok
        tilts[name] = tilt
        print(f"{name}: solved {ok[off].mean():.1%} of {off.sum()} moves")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, (name, ok) in zip(axes, maps.items(), strict=True):
        img = np.where(ok, tilts[name], np.nan)
        im = ax.pcolormesh(
            grid, grid, img.T, shading="nearest", cmap="viridis", vmin=0, vmax=args.max_tilt
        )
        ax.set_xlabel(r"$\theta_{20}$ [deg]")
        ax.set_title(
            f"{name}: max |phi| of converged plans [deg]\n(blank: no plan within "
            f"{args.max_tilt:g} deg)"
        )
        ax.axvline(np.degrees(sub.singular_angles()[0]), color="r", lw=0.8)
        ax.axhline(np.degrees(sub.singular_angles()[0]), color="r", lw=0.8)
    axes[0].set_ylabel(r"$\theta_{2f}$ [deg]")
    fig.colorbar(im, ax=axes)
    args.out.mkdir(parents=True, exist_ok=True)
    png = args.out / "convergence-map.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    off = ~np.eye(n, dtype=bool)
    result = {f"{k}_solved_fraction": float(v[off].mean()) for k, v in maps.items()}
    result["grid_deg"] = grid.tolist()
    result["png"] = str(png)
    print(json.dumps({k: v for k, v in result.items() if k != "grid_deg"}, indent=2))
    return result


if __name__ == "__main__":
    main()
