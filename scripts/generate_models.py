"""Generate the embedded arm models (pin_snake/models/data/fixed3.*, hexapod4.*) from their
design values.

The nominal design values below are ours: the thesis does not publish the prototypes'
dimensions.  They are chosen so that the folded arm passes the 0.46 m x 0.25 m porthole, the
deployed arm reaches a rib 0.6 m away (half of the widest 1.2 m bay, so with the azimuth it
reaches across any bay), and, for fixed3, so that link 2's modulated pendulum matches the
identified model of 6.1.2 (A = 32.8 s^-2, alpha = 86.78 deg with joint 3 at 30 deg: the
thesis's -3.22 deg in the frame of its figures, where the folded arm lies along the tilt axis);
the calibration solves the lengths of links 2 and 3 for that.

    python scripts/generate_models.py            # calibrate fixed3, write both models
    python scripts/generate_models.py --check    # exit 1 if the committed files differ
    python scripts/generate_models.py --out DIR  # write elsewhere
    python scripts/generate_models.py --spec my_arm.json --out DIR   # any arm, from
                                                  # its parameter file
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from pin_snake.calibration import calibrate_fixed3
from pin_snake.models import (
    ArmSpec,
    BaseBody,
    Channel,
    JointHardware,
    Payload,
    build_urdf,
    deployed_reach,
    porthole_margin,
    write_model,
)

REPO = Path(__file__).resolve().parents[1]


def nominal_fixed3() -> ArmSpec:
    """fixed3 (Ch. 6.1) before calibration: aluminium channels, pneumatic brakes."""
    return ArmSpec(
        name="fixed3",
        tilt="fixed",
        channels=(
            Channel(length=0.365, web=0.100, leg=0.080, wall=0.005),
            Channel(length=0.35, web=0.086, leg=0.072, wall=0.004),
            Channel(length=0.24, web=0.074, leg=0.064, wall=0.003),
        ),
        joints=(
            JointHardware(0.35, 0.08, 0.07, radius=0.025, brake_rating=20.0),
            JointHardware(0.30, 0.08, 0.06, radius=0.022, brake_rating=10.0),
        ),
        density=2700.0,
        pin_inset=0.008,
        end_margin=0.02,
        clearance=0.002,
        arm_height=0.30,
        mast_offset=0.04,
        mast_radius=0.02,
        mast_density=2700.0,
        mast_bottom=0.05,
        base=BaseBody(size=(0.20, 0.16, 0.05), center=(0.0, -0.04, 0.025), mass=4.0),
        payload=None,
        tilt_limit=math.radians(15.0),
        notes={
            "source": "pin_snake scripts/generate_models.py; thesis Ch. 6.1",
            "brakes": "pneumatic, on joints 2 and 3; ratings are ours (not published)",
            "calibrated": "channels[1].length and channels[2].length, for A = 32.8 s^-2 and "
            "alpha = 86.78 deg (the thesis's -3.22 deg in the frame of its figures) of link 2 "
            "with joint3 at 30 deg (6.1.2)",
            "frame": "folded arm along the tilt axis (+x); tilt about -x, so a positive tilt "
            "swings link 2 open from the fold",
            "pivot": "tilt pivot 0.30 m below the arm plane; lower skin 0.20 m above the pivot",
        },
    )


def nominal_hexapod4() -> ArmSpec:
    """hexapod4 (Ch. 6.2): electromagnetic brakes 50, 20, 12 N m, a 1.5 kg tool."""
    return ArmSpec(
        name="hexapod4",
        tilt="hexapod",
        channels=(
            Channel(length=0.36, web=0.115, leg=0.085, wall=0.005),
            Channel(length=0.36, web=0.101, leg=0.078, wall=0.004),
            Channel(length=0.31, web=0.089, leg=0.072, wall=0.004),
            Channel(length=0.26, web=0.077, leg=0.066, wall=0.004),
        ),
        joints=(
            JointHardware(1.20, 0.10, 0.10, radius=0.030, brake_rating=50.0),
            JointHardware(0.70, 0.10, 0.08, radius=0.026, brake_rating=20.0),
            JointHardware(0.45, 0.10, 0.06, radius=0.022, brake_rating=12.0),
        ),
        density=2700.0,
        pin_inset=0.015,
        end_margin=0.02,
        clearance=0.002,
        arm_height=0.35,
        mast_offset=0.0,
        mast_radius=0.025,
        mast_density=2700.0,
        mast_bottom=0.06,
        base=BaseBody(size=(0.50, 0.50, 0.04), center=(0.0, 0.0, -0.02), mass=18.0),
        payload=Payload(mass=1.5, size=(0.08, 0.05, 0.05), position=0.20),
        tilt_limit=math.radians(15.0),
        notes={
            "source": "pin_snake scripts/generate_models.py; thesis Ch. 6.2",
            "brakes": "electromagnetic, rated 50, 20, 12 N m on joints 2, 3, 4 (6.2)",
            "table": "hexapod top plate 0.5 x 0.5 x 0.04 m, 18 kg, tilting about its top centre",
            "frame": "folded arm along the table's X axis; tilt_x, tilt_y are the thesis's "
            "phi_X, phi_Y",
            "neck": "solid aluminium rod (the thesis's neck is a hollow tube)",
            "payload": "1.5 kg tool box in link 4 (the 18 kg goal of 2.2 is not the prototype's)",
        },
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--out", type=Path, default=REPO / "pin_snake" / "models" / "data", help="output folder"
    )
    parser.add_argument("--check", action="store_true", help="compare with the files in --out")
    parser.add_argument("--spec", type=Path, help="generate this parameter file's arm only")
    args = parser.parse_args(argv)
    if args.spec is not None:
        spec = ArmSpec.from_json(args.spec.read_text())
        print(
            f"{spec.name}: porthole fit {porthole_margin(spec):.3f} (<= 1 passes), "
            f"reach {deployed_reach(spec):.3f} m"
        )
        for path in write_model(spec, args.out):
            print(f"wrote {path}")
        return 0

    cal = calibrate_fixed3(nominal_fixed3())
    if not cal.success:
        print(f"calibration failed: {cal.message}", file=sys.stderr)
        return 1
    print(
        f"fixed3 calibrated in {cal.iterations} evaluations: A = {cal.A:.6f} s^-2, "
        f"alpha = {math.degrees(cal.alpha):.6f} deg; link2 length = "
        f"{cal.spec.channels[1].length:.6f} m, link3 length = {cal.spec.channels[2].length:.6f} m"
    )
    specs = [cal.spec, nominal_hexapod4()]
    status = 0
    for spec in specs:
        margin = porthole_margin(spec)
        reach = deployed_reach(spec)
        print(f"{spec.name}: porthole fit {margin:.3f} (<= 1 passes), reach {reach:.3f} m")
        if args.check:
            for suffix, text in ((".json", spec.to_json()), (".urdf", build_urdf(spec))):
                path = args.out / f"{spec.name}{suffix}"
                if not path.exists() or path.read_text() != text:
                    print(f"{path} differs from the generator's output", file=sys.stderr)
                    status = 1
        else:
            for path in write_model(spec, args.out):
                print(f"wrote {path}")
    return status


if __name__ == "__main__":
    sys.exit(main())
