"""Fig. 3-2: the modulating coefficients H12/H22, f2/H22, g2/H22 of (3.6) over theta2 on fixed3.

Checks the claim behind the figure (gravity dominant, then inertial, then centrifugal) for
link 2 with joint 3 locked at 0 deg (the "2-link version" of the prototype) and at 30 deg
(the experiment of 6.1.2), and writes fig3-2.png.

The coefficients do not share a unit (g2/H22 is in 1/m, the others are dimensionless), so
their ordering depends on the unit of length: here max|g2/H22| / max|H12/H22| is exactly
1/h, h the height of the links above the tilt pivot.  The script also compares the three
contributions to the free link's acceleration, g g2/H22 sin(phi), H12/H22 phiddot and
f2/H22 phidot^2, at the pseudo-input bounds of a sigmoid plan (1.5 deg over 1.32 s).

    python -m pin_snake.studies.fig3_2_modulating_coefficients [--quick] [--out DIR]
"""

from __future__ import annotations

import json
import math

import numpy as np

import pin_snake as ps
from pin_snake.reports import modulating_report, sigmoid_bounds
from pin_snake.studies import _common


def main(argv: list[str] | None = None) -> dict:
    """Compute the modulating coefficients of (3.6) on fixed3, write fig3-2.png, print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (37 instead of 181
            values of theta2), ``--out`` (output folder, ``out/analysis``).

    Returns:
        {"joint3_0deg", "joint3_30deg": {max_gravity_per_m [1/m], max_inertial, max_centrifugal
        (dimensionless), the two ratios, ordering_holds, g2_sign_change_deg [deg], and
        accel_gravity_max, accel_inertial_max, accel_centrifugal_max [rad/s^2]: the three
        contributions at the sigmoid's pseudo-input bounds}; "png": the figure's path}.
    """
    args = _common.parse(argv, __doc__, "coarser grid (for the tests)")
    plt = _common.figures()

    arm = ps.load("fixed3")
    n = 37 if args.quick else 181
    b = sigmoid_bounds(math.radians(1.5), 0.33 * 4.0)
    results = {}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, lock in zip(axes, (0.0, 30.0), strict=True):
        sub = arm.subsystem(free=["joint2"], locked={"joint3": math.radians(lock)})
        rep = modulating_report(sub, n=n)
        th = np.degrees(rep.theta)
        ax.plot(th, rep.gravity, label=r"$g_2/H_{22}$ [1/m]")
        ax.plot(th, rep.inertial, label=r"$H_{12}/H_{22}$")
        ax.plot(th, rep.centrifugal, label=r"$f_2/H_{22}$")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel(r"$\theta_2$ [deg]")
        ax.set_title(f"fixed3, joint3 locked at {lock:g} deg")
        ax.grid(alpha=0.3)
        results[f"joint3_{lock:g}deg"] = {
            "max_gravity_per_m": rep.max["gravity"],
            "max_inertial": rep.max["inertial"],
            "max_centrifugal": rep.max["centrifugal"],
            "ratio_gravity_to_inertial": rep.ratio_gravity_to_inertial,
            "ratio_inertial_to_centrifugal": rep.ratio_inertial_to_centrifugal,
            "ordering_holds": rep.ordering_holds,
            "g2_sign_change_deg": np.degrees(sub.singular_angles()).tolist(),
            "accel_gravity_max": rep.max["gravity_accel"] * math.sin(b.phi),
            "accel_inertial_max": rep.max["inertial"] * b.ddphi,
            "accel_centrifugal_max": rep.max["centrifugal"] * b.dphi**2,
        }
    axes[0].set_ylabel("modulating coefficient")
    axes[0].legend()
    fig.tight_layout()
    _common.out_dir(args)
    png = args.out / "fig3-2.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    results["png"] = str(png)
    print(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
