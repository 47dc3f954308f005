"""Errors of the approximate models of Ch. 3 against the exact model.

* The modulated pendulum (3.9) for link 2 of fixed3 (joint 3 at 30 deg), parameters extracted
  from the URDF, against (3.6), with the pseudo-input bounded by a sigmoid plan of 1.5 deg over
  1.32 s segments (the size of the plans of 4.1.2).
* The modulated double pendulum (3.22) for links 2 and 3 of hexapod4 against the exact
  two-free-link subsystem: its free-free terms, its gravity with the exact and with the
  small-angle tilt (4.17)-(4.18), and its accelerations.

    python -m pin_snake.studies.approximations_ch3 [--quick]
"""

from __future__ import annotations

import argparse
import json
import math

import pin_snake as ps
from pin_snake.reports import double_pendulum_error, pendulum_error, sigmoid_bounds


def main(argv: list[str] | None = None) -> dict:
    """Compare the approximate models (3.9), (3.22) with the exact model and print the JSON.

    Args:
        argv: command-line arguments (default ``sys.argv[1:]``): ``--quick`` (300 samples
            instead of 3000), ``--amplitude-deg`` (tilt bound [deg], 1.5),
            ``--segment`` (sigmoid segment [s], 1.32).

    Returns:
        {"bounds": the sampled tilt bounds phi_deg [deg], dphi_deg_s [deg/s],
        ddphi_deg_s2 [deg/s^2]; "pendulum": A [s^-2], alpha_deg [deg] and the relative errors
        of the gravity term and the acceleration (max, rms); "double_pendulum": its params
        (masses [kg], lengths [m], angles [deg], inertias [kg m^2], s) and the relative errors
        of H, C, G (exact and small-angle tilt) and the accelerations (max, rms)}.
    """
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="fewer samples (for the tests)")
    parser.add_argument("--amplitude-deg", type=float, default=1.5, help="tilt bound [deg]")
    parser.add_argument("--segment", type=float, default=0.33 * 4.0, help="sigmoid segment [s]")
    args = parser.parse_args(argv)
    bounds = sigmoid_bounds(math.radians(args.amplitude_deg), args.segment)
    n = 300 if args.quick else 3000
    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    pe = pendulum_error(sub, bounds, n=n)
    hexa = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    de = double_pendulum_error(hexa, bounds, n=n // 3)
    dp = de.double_pendulum
    results = {
        "bounds": {
            "phi_deg": math.degrees(bounds.phi),
            "dphi_deg_s": math.degrees(bounds.dphi),
            "ddphi_deg_s2": math.degrees(bounds.ddphi),
        },
        "pendulum": {
            "A": pe.A,
            "alpha_deg": math.degrees(pe.alpha),
            "gravity_term_rel_error": pe.gravity_rel,
            "accel_max_rel_error": pe.accel_rel,
            "accel_rms_rel_error": pe.accel_rms_rel,
        },
        "double_pendulum": {
            "params": {
                "m2": dp.m2,
                "m3": dp.m3,
                "r2": dp.r2,
                "r3": dp.r3,
                "l2": dp.l2,
                "alpha2_deg": math.degrees(dp.alpha2),
                "alpha3_deg": math.degrees(dp.alpha3),
                "Izz2": dp.I2,
                "Izz3": dp.I3,
                "s": dp.s,
            },
            "mass_matrix_rel_error": de.mass_matrix_rel,
            "coriolis_rel_error": de.coriolis_rel,
            "gravity_rel_error_exact_tilt": de.gravity_rel,
            "gravity_rel_error_small_angle_tilt": de.gravity_small_angle_rel,
            "accel_max_rel_error": de.accel_rel,
            "accel_rms_rel_error": de.accel_rms_rel,
        },
    }
    print(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
