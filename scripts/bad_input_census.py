"""Bad-input census: a fresh re-run of the fuzz review's full table (reviews/fuzz.md).

Every row of the sections CLI, CLI extra, generator --spec, URDF ps.load, ps.simulate API and
API misc is run again; the five property-fuzzing summary rows are not (they are measured
elsewhere).  Each case gets its own fresh temporary folder: a working directory, a copy of
the assets (``$A`` in the table: corrupt and truncated result files, broken URDFs, spec
files, ...), and its own TMPDIR.  The assets are generated at run time from the embedded
models and from the CLI itself.

CLI rows run in-process through ``pin_snake.cli.main(argv)`` (stdout and stderr captured at
the file-descriptor level, so urdfdom's C++ messages are caught too); demo, reproduce, the
long runs and the Chromium snapshots run in a subprocess with a timeout.  The old
``python scripts/generate_models.py --spec F --out D`` rows map to
``pin-snake generate --spec F --out D``.  Paths under ``/nonexistent`` are moved into the
case's folder (the CLI now creates missing parent folders on purpose).

Verdicts:

OK         a clear error (CLI: exit 2 and an ``error:`` line; API: a PinSnakeError), a failed
           plan or fault with exit 1 and its message, or a correct result
TRACEBACK  a Python traceback on the CLI, or an API exception that is not a PinSnakeError
SILENT     exit 0 / a result where the row expects an error, or a NaN / impossible number
HANG       no answer within the case's timeout
FILES      a file written, changed or removed that the command was not asked to write
           (checked in the case's cwd, its assets folder, their parent, and its TMPDIR)
WEAK       handled, but late (after the long run), vague, or not compact
REJECTED   a valid input refused

Prints a markdown table of every row and a count by section (or writes them to ``--out``).
Writes nothing outside its temporary folders and the ``--out`` file.

    python scripts/bad_input_census.py [--quick] [--section cli,urdf] [--out census.md]
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import functools
import io
import json
import math
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

SECTIONS = (
    "CLI",
    "CLI extra",
    "generator --spec",
    "URDF ps.load",
    "ps.simulate API",
    "API misc",
)
SECTION_KEYS = {
    "cli": "CLI",
    "cli-extra": "CLI extra",
    "extra": "CLI extra",
    "generator": "generator --spec",
    "urdf": "URDF ps.load",
    "simulate": "ps.simulate API",
    "api": "API misc",
}
VERDICTS = ("OK", "ACCEPTED/NOTE", "WEAK", "TRACEBACK", "SILENT", "HANG", "FILES", "REJECTED")
TILT_LIMIT_DEG = 15.0  # the embedded and generated arms' tilt joints (+-15 deg)
GOT_CHARS = 160
IN_PROCESS_CODE = "import sys; from pin_snake.cli import main; sys.exit(main(sys.argv[1:]))"


# ======================================================================================
# rows
# ======================================================================================
@dataclass
class Case:
    section: str
    input: str
    expected: str
    run: Callable  # (Ctx) -> (verdict, got)
    slow: bool = False


@dataclass
class Row:
    case: Case
    verdict: str
    got: str
    seconds: float


# The CLI section of the table, verbatim (input, expected).
CLI_ROWS = [
    ("pin-snake ", "usage error rc!=0"),
    ("pin-snake frobnicate", "usage error"),
    ("pin-snake models --json", "valid JSON rc0"),
    ("pin-snake models extra", "usage error"),
    ("pin-snake models --bogus --json", "usage error, stdout empty"),
    ("pin-snake inspect", "usage error"),
    ("pin-snake inspect nosuch --json", "clear error, JSON empty"),
    ('pin-snake inspect ""', "clear error"),
    ("pin-snake inspect fixed3 --free joint9 --json", "JointNameError"),
    ("pin-snake inspect fixed3 --free tilt", "clear error"),
    ("pin-snake inspect hexapod4 --free joint2 joint2", "clear error"),
    ("pin-snake inspect hexapod4 --free joint2 joint3 joint4 --json", "ok or clear error"),
    ("pin-snake inspect fixed3 --lock joint3=400 --json", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint3=-10", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint3=nan --json", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint3=inf", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint3=abc", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint3", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint3=1e308", "RangeError"),
    ("pin-snake inspect fixed3 --lock joint9=30", "JointNameError"),
    ("pin-snake inspect fixed3 --free joint2 --lock joint2=30", "conflict error"),
    ("pin-snake inspect fixed3 --lock tilt=5 --json", "error (tilt not lockable) or ok"),
    ("pin-snake inspect fixed3 --lock tilt=90", "RangeError"),
    ("pin-snake inspect /nonexistent/x.urdf --json", "ModelError"),
    ("pin-snake inspect $A/dir", "ModelError"),
    ("pin-snake inspect $A/notxml.urdf --json", "ModelError"),
    ("pin-snake inspect $A/corrupt.npz", "ModelError"),
    ("pin-snake inspect hexapod4 --free joint2 joint3 --lock joint4=nan", "RangeError"),
    ("pin-snake inspect fixed3 --free", "usage error"),
    ("pin-snake simulate --json", "clear error"),
    ("pin-snake simulate fixed3", "clear error"),
    ("pin-snake simulate nosuch --tilt 1 --json", "ModelError"),
    ("pin-snake simulate fixed3 --tilt nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt inf", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1e308 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 400 --json", "RangeError (tilt range 15)"),
    ("pin-snake simulate fixed3 --tilt -400", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 20 --json", "RangeError (beyond +-15 deg hardware)"),
    ("pin-snake simulate fixed3 --tilt abc", "usage error"),
    ("pin-snake simulate fixed3 --tilt 1 --theta0 -10 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --theta0 400", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --theta0 nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --theta0 inf", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --theta0 10 20 --json", "RangeError count"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 0 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final -1", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final inf", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 1e12 --json", "RangeError or bounded"),
    ("pin-snake simulate fixed3 --tilt 1 --ramp 0 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --ramp -1", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --ramp nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --hold -1 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --hold nan", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --dt 0 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --dt -0.001", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --dt nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --dt 10 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --lam 0 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --lam -5", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --lam nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --gamma nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --gamma 45 --json", "RangeError (fixed axis 0/180)"),
    ("pin-snake simulate hexapod4 --tilt 1 --gamma nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --target 400 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --target nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --target -10", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --viscous -1 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --viscous nan --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --seed -1 --json", "RangeError or ok"),
    ("pin-snake simulate fixed3 --tilt 1 --seed abc", "usage error"),
    ("pin-snake simulate fixed3 --tilt 1 --ideal --seed 3 --json", "RangeError (documented)"),
    ("pin-snake simulate fixed3 --tilt 1 --lock-at-rest --lock-after -5 --json", "RangeError"),
    ("pin-snake simulate fixed3 --tilt 1 --lock-at-rest --lock-after nan --json", "RangeError"),
    ("pin-snake simulate --A 32.8 --tilt 1", "RangeError"),
    ("pin-snake simulate --A -5 --alpha 0 --tilt 1 --json", "RangeError"),
    ("pin-snake simulate --A 0 --alpha 0 --tilt 1 --json", "RangeError"),
    ("pin-snake simulate --A nan --alpha 0 --tilt 1 --json", "RangeError"),
    ("pin-snake simulate --A inf --alpha 0 --tilt 1 --json", "RangeError"),
    ("pin-snake simulate --A 32.8 --alpha nan --tilt 1 --json", "RangeError"),
    ("pin-snake simulate --A 32.8 --alpha 400 --tilt 1 --json", "RangeError or ok (periodic)"),
    ("pin-snake simulate --A 32.8 --alpha -3.22 --inertia -1 --tilt 1 --json", "RangeError"),
    ("pin-snake simulate --A 32.8 --alpha -3.22 --inertia 0 --tilt 1 --json", "RangeError"),
    ("pin-snake simulate fixed3 --A 32.8 --alpha -3.22 --tilt 1", "RangeError (documented)"),
    ("pin-snake simulate --A 32.8 --alpha -3.22 --tilt 1 --theta0 400 --json", "RangeError"),
    ("pin-snake simulate --A 32.8 --alpha -3.22 --tilt 1 --theta0 nan --json", "RangeError"),
    ("pin-snake simulate --A 32.8 --alpha -3.22 --tilt 400 --json", "RangeError"),
    ("pin-snake simulate fixed3 --free joint9 --tilt 1 --json", "JointNameError"),
    ("pin-snake simulate fixed3 --free tilt --tilt 1", "clear error"),
    ("pin-snake simulate fixed3 --free joint2 joint3 --tilt 1 --json", "ok or clear error"),
    ("pin-snake simulate fixed3 --tilt 1 --lock joint3=400 --json", "RangeError"),
    ("pin-snake simulate fixed3 --controller lyapunov --json", "RangeError (names gains)"),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 0 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --json",
        "RangeError k>=1",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 0.5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --json",
        "RangeError k>=1",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 -1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0 --thetaf 50 "
        "--theta0 35 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k nan --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 400 "
        "--theta0 35 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf nan "
        "--theta0 35 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf -10 "
        "--theta0 35 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --tf1 0 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --tf1 -3 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --max-tilt 0 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --max-tilt -1 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --max-tilt nan --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --filter-omega -1 --json",
        "RangeError",
    ),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--theta0 35 --filter-omega nan --json",
        "RangeError",
    ),
    ("pin-snake simulate fixed3 --controller pid", "usage error"),
    (
        "pin-snake simulate fixed3 --controller lyapunov --k 5 --k1 1 --k2 0.2 --thetaf 50 "
        "--tilt 1 --json",
        "RangeError (documented)",
    ),
    ("pin-snake simulate fixed3 --tilt 1 --k 5 --json", "RangeError"),
    (
        "pin-snake simulate fixed3 --tilt 1 --t-final 1 --out /nonexistent/d/x.npz --json",
        "clear error or creates",
    ),
    (
        "pin-snake simulate fixed3 --tilt 1 --t-final 1 --out $A/dir --json",
        "clear error, dir untouched",
    ),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 1 --out /dev/full --json", "clear error"),
    (
        "pin-snake simulate fixed3 --tilt 1 --t-final 1 --out $A/file.txt/x.npz --json",
        "clear error",
    ),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 1 --out /proc/x.npz --json", "clear error"),
    (
        "pin-snake simulate fixed3 --tilt 1 --t-final 1 --out run.txt --json",
        "writes run.txt or .npz, reports path",
    ),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 1 --csv $A/dir --json", "clear error"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 1 --csv /proc/x.csv --json", "clear error"),
    ("pin-snake simulate fixed3 --tilt 1 --t-final 1 --csv $A/file.txt/x.csv", "clear error"),
    (
        "pin-snake simulate hexapod4 --free joint2 --theta0 0 --tilt -1 --gamma 24.72 "
        "--lock-at-rest --target 60 --json",
        "valid run (doc example)",
    ),
    ("pin-snake plan", "usage error"),
    ("pin-snake plan fixed3 --theta0 20 --thetaf 50 --tf 4", "usage error"),
    ("pin-snake plan sigmoid fixed3 --tf 4", "usage error"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --json", "RangeError (needs tf)"),
    (
        "pin-snake plan sigmoid fixed3 --lock joint3=30 --theta0 20 --thetaf 50 --tf 4 --json",
        "success",
    ),
    ("pin-snake plan sigmoid nosuch --theta0 20 --thetaf 50 --tf 4 --json", "ModelError"),
    (
        "pin-snake plan sigmoid fixed3 --free joint9 --theta0 20 --thetaf 50 --tf 4 --json",
        "JointNameError",
    ),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 0 --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf -1 --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf nan --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf inf --json", "RangeError"),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 1e9 --json",
        "fail cleanly or RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 1e-6 --json",
        "fail (tilt beyond limits) not success",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 0.3 --json",
        "fail or success within tilt limit 15 deg",
    ),
    ("pin-snake plan sigmoid fixed3 --theta0 -10 --thetaf 50 --tf 4 --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 400 --thetaf 50 --tf 4 --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 400 --tf 4 --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf -10 --tf 4", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 nan --thetaf 50 --tf 4 --json", "RangeError"),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf inf --tf 4 --json", "RangeError"),
    (
        "pin-snake plan sigmoid fixed3 --theta0 50 --thetaf 50 --tf 4 --json",
        "success trivially (zero tilt) or clear",
    ),
    (
        "pin-snake plan sigmoid --A 32.8 --alpha -3.22 --theta0 0 --thetaf 60 --tf 4 --json",
        "documented failure, rc!=0, JSON valid, success false",
    ),
    (
        "pin-snake plan sigmoid --A 32.8 --alpha -3.22 --theta0 0 --thetaf 60 --tf 4 "
        "--replay --json",
        "failure, no replay",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --eta 0.7 0.3 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --eta 0 1 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --eta nan nan --json",
        "RangeError",
    ),
    ("pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --eta 0.5", "usage error"),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --friction -1 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --friction nan --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --friction 1e6 --json",
        "fail cleanly",
    ),
    (
        "pin-snake plan sigmoid --A 32.8 --alpha -3.22 --theta0 20 --thetaf 50 --tf 4 "
        "--friction 0.2 --json",
        "RangeError (needs inertia)",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --max-tilt 0.01 --json",
        "success false, status 2",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --max-tilt -1 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --max-tilt nan --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid hexapod4 --theta0 20 --thetaf 50 --tf 4 --gamma nan --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid fixed3 --theta0 20 --thetaf 50 --tf 4 --gamma 45 --json",
        "RangeError (fixed axis)",
    ),
    (
        "pin-snake plan sigmoid fixed3 --lock joint3=30 --theta0 20 --thetaf 50 --tf 4 "
        "--replay --json",
        "success with replay",
    ),
    (
        "pin-snake plan sigmoid --A -1 --alpha 0 --theta0 20 --thetaf 50 --tf 4 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid --A nan --alpha 0 --theta0 20 --thetaf 50 --tf 4 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid --A 1e300 --alpha 0 --theta0 20 --thetaf 50 --tf 4 --json",
        "success or clean failure",
    ),
    ("pin-snake plan sigmoid fixed3 --theta0 20 30 --thetaf 50 --tf 4 --json", "RangeError"),
    (
        "pin-snake plan sinusoid fixed3 --lock joint3=30 --theta0 20 --thetaf 50 --tf1 2 "
        "--tf2 4 --json",
        "success",
    ),
    (
        "pin-snake plan sinusoid fixed3 --theta0 20 --thetaf 50 --json",
        "RangeError (needs tf1/tf2)",
    ),
    (
        "pin-snake plan sinusoid fixed3 --theta0 20 --thetaf 50 --tf1 3 --tf2 2 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sinusoid fixed3 --theta0 20 --thetaf 50 --tf1 -1 --tf2 2 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sinusoid fixed3 --theta0 20 --thetaf 50 --tf1 nan --tf2 2 --json",
        "RangeError",
    ),
    (
        "pin-snake plan sinusoid fixed3 --theta0 20 --thetaf 50 --tf 4 --json",
        "ok (tf splits) or RangeError",
    ),
    (
        "pin-snake plan optimal fixed3 --lock joint3=30 --theta0 20 --thetaf 50 --tf 4 --json",
        "success",
    ),
    ("pin-snake plan optimal fixed3 --theta0 20 --thetaf 50 --tf 0 --json", "RangeError"),
    ("pin-snake plan optimal fixed3 --theta0 20 --thetaf 50 --tf nan --json", "RangeError"),
    ("pin-snake plan optimal fixed3 --theta0 20 --thetaf 400 --tf 4 --json", "RangeError"),
    ("pin-snake plan optimal fixed3 --theta0 20 --thetaf 160 --tf 0.2 --json", "fail cleanly"),
    (
        "pin-snake plan optimal --A 32.8 --alpha -3.22 --theta0 20 --thetaf 50 --tf 4 "
        "--cost torque --json",
        "RangeError or ok",
    ),
    (
        "pin-snake plan optimal fixed3 --theta0 20 --thetaf 50 --tf 4 --max-tilt 0.01 --json",
        "fail status 2",
    ),
    ("pin-snake plan optimal fixed3 --theta0 20 --thetaf 50 --json", "RangeError"),
    ("pin-snake plan axis hexapod4 --theta0 0 --thetaf 90 --json", "success"),
    ("pin-snake plan axis fixed3 --theta0 0 --thetaf 90 --json", "RangeError or ok"),
    ("pin-snake plan axis hexapod4 --theta0 0 --thetaf 90 --tilt 0 --json", "RangeError"),
    ("pin-snake plan axis hexapod4 --theta0 0 --thetaf 90 --tilt -1 --json", "RangeError or ok"),
    ("pin-snake plan axis hexapod4 --theta0 0 --thetaf 90 --tilt nan --json", "RangeError"),
    ("pin-snake plan axis hexapod4 --theta0 0 --thetaf 90 --tilt 400 --json", "RangeError"),
    ("pin-snake plan axis hexapod4 --theta0 40 --thetaf 40 --json", "ok or clear"),
    ("pin-snake plan axis hexapod4 --theta0 0 --thetaf 400 --json", "RangeError"),
    (
        "pin-snake plan axis --A 32.8 --alpha -3.22 --theta0 0 --thetaf 90 --json",
        "RangeError or ok",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 90 100 "
        "--tf 8 --json",
        "success",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 --thetaf 90 --tf 8 "
        "--json",
        "RangeError",
    ),
    (
        "pin-snake plan concurrent hexapod4 --theta0 30 60 --thetaf 90 100 --tf 8 --json",
        "RangeError",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 90 400 "
        "--tf 8 --json",
        "RangeError",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 nan --thetaf 90 100 "
        "--tf 8 --json",
        "RangeError",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 90 100 "
        "--tf 0 --json",
        "RangeError",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 90 100 "
        "--json",
        "RangeError (documented)",
    ),
    (
        "pin-snake plan concurrent fixed3 --free joint2 joint3 --theta0 30 60 --thetaf 90 100 "
        "--tf 8 --json",
        "RangeError or fail cleanly",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 90 100 "
        "--tf 8 --max-tilt 0.001 --json",
        "fail status 2",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 90 100 "
        "--tf 8 --approx --json",
        "success",
    ),
    (
        "pin-snake plan concurrent hexapod4 --free joint2 joint3 --theta0 30 60 --thetaf 150 170 "
        "--tf 0.3 --json",
        "fail cleanly",
    ),
    (
        "pin-snake plan concurrent --A 32.8 --alpha -3.22 --theta0 30 60 --thetaf 90 100 --tf 8 "
        "--json",
        "RangeError",
    ),
    (
        "pin-snake plan sigmoid hexapod4 --free joint2 joint3 --theta0 20 --thetaf 50 --tf 4 "
        "--json",
        "RangeError",
    ),
    ("pin-snake demo fixed3 --json", "RangeError (needs hexapod)"),
    ("pin-snake demo nosuch --json", "ModelError"),
    (
        "pin-snake demo --quick --fps 0 --out $A/../demo_fps0 --json",
        "RangeError (ideally before the run)",
    ),
    ("pin-snake demo --quick --fps -1 --out $A/../demo_fpsneg --json", "RangeError"),
    ("pin-snake demo --quick --fps nan --out $A/../demo_fpsnan --json", "RangeError"),
    (
        "pin-snake demo --quick --out $A/file.txt --json",
        "clear error (ideally before the run)",
    ),
    ("pin-snake demo --quick --out /proc/demo --json", "clear error"),
    (
        "pin-snake reproduce --analysis /nonexistent --out $A/../repro_x --json",
        "clear error",
    ),
    (
        "pin-snake reproduce --analysis $A/file.txt --out $A/../repro_x --json",
        "clear error",
    ),
    (
        "pin-snake reproduce --analysis $A/emptydir --out $A/../repro_x --json",
        "clear error",
    ),
    ("pin-snake reproduce --quick --out $A/file.txt --json", "clear error"),
    ("pin-snake reproduce --quick --out /proc/repro --json", "clear error"),
    ("pin-snake play", "usage error"),
    ("pin-snake play /nonexistent.npz --json", "clear error"),
    ("pin-snake play $A/dir --json", "clear error"),
    ("pin-snake play $A/corrupt.npz --json", "clear error"),
    ("pin-snake play $A/text.npz --json", "clear error"),
    ("pin-snake play $A/empty.npz --json", "clear error"),
    ("pin-snake play $A/truncated.npz --json", "clear error"),
    ("pin-snake play $A/missingkeys.npz --json", "clear error"),
    ("pin-snake play $A/badside.npz --json", "clear error"),
    ("pin-snake play $A/noside.npz --json", "clear error"),
    ("pin-snake play $A/badmodel.npz --json", "clear error"),
    ("pin-snake play $A/pickled.npz --json", "clear error (no unpickling)"),
    ("pin-snake play $A/wrongshape.npz --html w.html --json", "clear error"),
    ("pin-snake play $A/shortt.npz --html s.html --json", "clear error"),
    ("pin-snake play $A/nan.npz --html n.html --json", "clear error (NaN trajectory)"),
    ("pin-snake play $A/valid.csv --json", "clear error"),
    ("pin-snake play $A/pend.npz --json", "clear error (no arm)"),
    ("pin-snake play $A/valid.npz --html ok.html --json", "valid"),
    ("pin-snake play $A/valid.npz --html a.html --png a.png --at -1 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html a.html --png a.png --at 1e9 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html a.html --png a.png --at nan --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html f.html --fps 0 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html f.html --fps -5 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html f.html --fps nan --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html f.html --fps 1e6 --json", "RangeError or bounded"),
    ("pin-snake play $A/valid.npz --html r.html --rib-spacing 0 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html r.html --rib-spacing -1 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html r.html --rib-spacing nan --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html r.html --spar-spacing 0 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html r.html --box-height 0 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --html r.html --box-height -1 --json", "RangeError"),
    ("pin-snake play $A/valid.npz --model nosuch --json", "ModelError"),
    (
        "pin-snake play $A/valid.npz --model fixed3 --html m.html --json",
        "clear error (result is hexapod4)",
    ),
    ("pin-snake play $A/valid.npz --html $A/dir --json", "clear error"),
    (
        "pin-snake play $A/valid.npz --html /nonexistent/d/x.html --json",
        "clear error or creates",
    ),
    ("pin-snake play $A/valid.npz --html /proc/x.html --json", "clear error"),
    ("pin-snake play $A/valid.npz --html /dev/full --json", "clear error"),
    ("pin-snake play $A/valid.npz --html p.html --png /nonexistent/d/x.png --json", "clear error"),
    ("pin-snake play $A/valid.npz --html p.html --png $A/dir --json", "clear error"),
    ("pin-snake show nosuch --json", "ModelError"),
    ("pin-snake show fixed3 --lock joint3=400 --json", "RangeError"),
    ("pin-snake show fixed3 --lock joint3=nan --json", "RangeError"),
    ("pin-snake show fixed3 --lock joint9=3 --json", "JointNameError"),
    ("pin-snake show fixed3 --lock tilt=90 --json", "RangeError"),
    ("pin-snake show fixed3 --lock tilt=5 --html t.html --json", "ok"),
    ("pin-snake show fixed3 --html s.html --png s.png --at -1 --json", "RangeError or ignored"),
    ("pin-snake show fixed3 --html $A/dir --json", "clear error"),
    ("pin-snake show fixed3 --html s.html --png /nonexistent/x.png --json", "clear error"),
    ("pin-snake show fixed3 --html s.html --box-height 0 --json", "RangeError"),
    ("pin-snake show fixed3 --html s.html --box-height nan --json", "RangeError"),
    ("pin-snake show fixed3 --html s.html --rib-spacing -1 --json", "RangeError"),
    ("pin-snake show fixed3 --html s.html --fps 0 --json", "RangeError or ignored"),
    ("pin-snake show /nonexistent.urdf --json", "ModelError"),
    ("pin-snake show $A/notxml.urdf --json", "ModelError"),
    ("pin-snake show $A/corrupt.npz --json", "ModelError"),
    ("pin-snake show --json", "writes hexapod4.html in cwd (undocumented location?)"),
]


def _weak_if(text: str, note: str):
    """A check: an error whose message contains ``text`` is WEAK (vague or misleading)."""

    def check(ctx, run, obj, verdict):
        if verdict == "OK" and run.rc == 2 and text in run.stderr:
            return "WEAK", note
        return None

    return check


_RAW_CHROMIUM = _weak_if("Chromium failed", "--at not checked: Chromium's own failure")

# CLI rows that need more than the in-process default: subprocess with a timeout [s], slow
# (skipped by --quick), late (an error after this many seconds is WEAK: the check ran after
# the long computation), allowed default outputs.
CLI_OPTIONS: dict[str, dict] = {
    'pin-snake inspect ""': {"check": _weak_if("URDF .:", "the empty name is read as '.'")},
    "pin-snake simulate fixed3 --tilt 1 --t-final 1e12 --json": {"timeout": 60},
    "pin-snake demo fixed3 --json": {"timeout": 120, "late": 10},
    "pin-snake demo nosuch --json": {"timeout": 120, "late": 10},
    "pin-snake demo --quick --fps 0 --out $A/../demo_fps0 --json": {"timeout": 120, "late": 10},
    "pin-snake demo --quick --fps -1 --out $A/../demo_fpsneg --json": {"timeout": 120, "late": 10},
    "pin-snake demo --quick --fps nan --out $A/../demo_fpsnan --json": {"timeout": 120, "late": 10},
    "pin-snake demo --quick --out $A/file.txt --json": {"timeout": 120, "late": 10},
    "pin-snake demo --quick --out /proc/demo --json": {"timeout": 120, "late": 10},
    "pin-snake reproduce --analysis /nonexistent --out $A/../repro_x --json": {"timeout": 120},
    "pin-snake reproduce --analysis $A/file.txt --out $A/../repro_x --json": {"timeout": 120},
    "pin-snake reproduce --analysis $A/emptydir --out $A/../repro_x --json": {"timeout": 120},
    "pin-snake reproduce --quick --out $A/file.txt --json": {"timeout": 120, "late": 10},
    "pin-snake reproduce --quick --out /proc/repro --json": {"timeout": 120, "late": 10},
    "pin-snake play $A/valid.npz --html a.html --png a.png --at -1 --json": {
        "check": _RAW_CHROMIUM,
        "timeout": 150,
        "slow": True,
        "late": 20,
    },
    "pin-snake play $A/valid.npz --html a.html --png a.png --at 1e9 --json": {
        "check": _RAW_CHROMIUM,
        "timeout": 150,
        "slow": True,
        "late": 20,
    },
    "pin-snake play $A/valid.npz --html a.html --png a.png --at nan --json": {"timeout": 150},
    "pin-snake play $A/valid.npz --html f.html --fps 1e6 --json": {"timeout": 60},
    "pin-snake play $A/valid.npz --html p.html --png /nonexistent/d/x.png --json": {
        "timeout": 150,
        "slow": True,
    },
    "pin-snake play $A/valid.npz --html p.html --png $A/dir --json": {"timeout": 150},
    "pin-snake show fixed3 --html s.html --png s.png --at -1 --json": {
        "check": _RAW_CHROMIUM,
        "timeout": 150,
        "slow": True,
        "late": 20,
    },
    "pin-snake show fixed3 --html s.html --png /nonexistent/x.png --json": {
        "timeout": 150,
        "slow": True,
    },
    # the row's expectation is that show writes its default page into the cwd
    "pin-snake show --json": {"allow": ["hexapod4.html"]},
}


# ======================================================================================
# expectations
# ======================================================================================
_OK_WORDS = (
    "ok",
    "valid",
    "success",
    "bounded",
    "stable",
    "1-step",
    "accept",
    "documented",
    "creates",
    "ignored",
    "clipped",
    "warning",
    "periodic",
    "no-op",
    "trivially",
    "propagates",
    "writes",
    "lands",
    "keep",
    "arm",
)


def expect_code(expected: str) -> str:
    """'err' (an error is due), 'fail' (a failed plan or an error), 'ok' (a valid result),
    'either' (a clear error or a valid result)."""
    e = expected.lower()
    if e.startswith("rangeerror (documented)"):
        return "err"
    if " only if " in e:  # "success only if it lands": a failure is fine, a false success not
        return "either"
    alts = [a.strip() for a in re.split(r" or |/", e)]

    def kind(a: str) -> str:
        if a.startswith(("fail", "documented failure", "failure", "success false", "clean fail")):
            return "fail"
        if any(a.startswith(w) or f" {w}" in f" {a}" for w in _OK_WORDS) and "error" not in a:
            return "ok"
        return "err"

    kinds = {kind(a) for a in alts if a}
    if "ok" in kinds and kinds != {"ok"}:
        return "either"
    if kinds == {"ok"}:
        return "ok"
    if "fail" in kinds:
        return "fail"
    return "err"


# ======================================================================================
# case folders, capture, file watch
# ======================================================================================
class Ctx:
    """One case's folder: ``cwd/``, ``assets/`` ($A, a fresh copy), ``tmp/`` (its TMPDIR)."""

    def __init__(self, run_root: Path, assets: Path | None, index: int):
        self.run_root = run_root
        self.root = Path(tempfile.mkdtemp(prefix=f"case{index:03d}-", dir=run_root / "cases"))
        self.cwd = self.root / "cwd"
        self.cwd.mkdir()
        self.A = self.root / "assets"
        if assets is not None:
            shutil.copytree(assets, self.A, symlinks=True)
        self.tmp = self.root / "tmp"
        self.tmp.mkdir()
        self._before = self._snapshot()

    # --- paths -----------------------------------------------------------------------
    def subst(self, token: str) -> str:
        token = token.replace("$A", str(self.A))
        if token.startswith("/nonexistent"):
            token = str(self.root) + token
        return token

    def show(self, text: str) -> str:
        return (
            text.replace(str(self.A), "$A")
            .replace(str(self.cwd) + "/", "")
            .replace(str(self.cwd), ".")
            .replace(str(self.root), "$T")
            .replace(str(self.run_root), "$RUN")
        )

    # --- file watch ------------------------------------------------------------------
    def _snapshot(self) -> dict:
        snap = {}
        for dirpath, dirnames, filenames in os.walk(self.root):
            d = Path(dirpath)
            if d == self.tmp:
                dirnames[:] = []
                continue
            for n in dirnames:
                snap[d / n] = None
            for n in filenames:
                p = d / n
                try:
                    st = p.lstat()
                    snap[p] = (st.st_size, st.st_mtime_ns)
                except OSError:
                    pass
        return snap

    def watch(self) -> None:
        self._before = self._snapshot()

    def changes(self, named: list[Path]) -> list[str]:
        """Paths created, changed or removed since :meth:`watch` that no named path covers
        (a named path, anything under it, or a folder above it), and leftovers in TMPDIR."""
        after = self._snapshot()
        before = self._before
        named = [Path(os.path.abspath(p)) for p in named]

        def covered(p: Path) -> bool:
            for n in named:
                if p == n or n in p.parents or (after.get(p, 0) is None and p in n.parents):
                    return True
            return False

        out = []
        for p, sig in after.items():
            if p not in before:
                if not covered(p):
                    out.append(f"new {self.show(str(p))}")
            elif sig is not None and before[p] != sig and not covered(p):
                out.append(f"changed {self.show(str(p))}")
        for p in before:
            if p not in after and not covered(p):
                out.append(f"removed {self.show(str(p))}")
        left = sorted(self.tmp.iterdir()) if self.tmp.exists() else []
        out += [f"left in TMPDIR: {p.name}" for p in left]
        # children first hide their parents: keep the list short
        return sorted(out)[:6]


_libc = None


def _fflush() -> None:
    global _libc
    try:
        if _libc is None:
            _libc = ctypes.CDLL(None)
        _libc.fflush(None)
    except OSError:
        pass


@contextlib.contextmanager
def captured(scratch: Path):
    """stdout/stderr of Python and of C++ (urdfdom, pinocchio), and every warning."""
    box: dict = {}
    f_out = tempfile.TemporaryFile(dir=scratch)
    f_err = tempfile.TemporaryFile(dir=scratch)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    os.dup2(f_out.fileno(), 1)
    os.dup2(f_err.fileno(), 2)
    old = sys.stdout, sys.stderr
    py_out, py_err = io.StringIO(), io.StringIO()
    sys.stdout, sys.stderr = py_out, py_err
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            box["warnings"] = caught
            yield box
    finally:
        sys.stdout, sys.stderr = old
        _fflush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        f_out.seek(0)
        f_err.seek(0)
        c_out = f_out.read().decode(errors="replace")
        c_err = f_err.read().decode(errors="replace")
        f_out.close()
        f_err.close()
        warn_text = "".join(
            f"{w.filename}:{w.lineno}: {w.category.__name__}: {w.message}\n"
            for w in box.get("warnings", [])
        )
        box["stdout"] = py_out.getvalue() + c_out
        box["stderr"] = py_err.getvalue() + c_err + warn_text
        box["warned"] = [f"{w.category.__name__}: {w.message}" for w in box.get("warnings", [])]


@contextlib.contextmanager
def in_case(ctx: Ctx):
    """cwd and TMPDIR of the case (for in-process runs)."""
    here = os.getcwd()
    old_tmp, old_env = tempfile.tempdir, os.environ.get("TMPDIR")
    os.chdir(ctx.cwd)
    tempfile.tempdir = os.environ["TMPDIR"] = str(ctx.tmp)
    try:
        yield
    finally:
        os.chdir(here)
        tempfile.tempdir = old_tmp
        if old_env is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = old_env


# ======================================================================================
# running the CLI
# ======================================================================================
@dataclass
class CliRun:
    argv: list
    rc: int | None = None
    stdout: str = ""
    stderr: str = ""
    exc: str | None = None
    seconds: float = 0.0
    timed_out: bool = False
    max_rss_mb: float | None = None
    warned: list = field(default_factory=list)


def run_cli(ctx: Ctx, argv: list[str], timeout: float | None = None) -> CliRun:
    """``pin_snake.cli.main(argv)`` in-process, or in a subprocess when ``timeout`` is set."""
    if timeout is not None:
        return _run_cli_subprocess(ctx, argv, timeout)
    from pin_snake.cli import main

    run = CliRun(argv=argv)
    t0 = time.perf_counter()
    with in_case(ctx), captured(ctx.run_root) as box:
        try:
            run.rc = int(main(list(argv)) or 0)
        except SystemExit as exc:
            code = exc.code
            run.rc = code if isinstance(code, int) else (0 if code is None else 1)
        except KeyboardInterrupt:
            raise
        except BaseException:  # noqa: BLE001 - anything else is a traceback
            run.exc = traceback.format_exc()
            run.rc = 1
    run.seconds = time.perf_counter() - t0
    run.stdout, run.stderr, run.warned = box["stdout"], box["stderr"], box["warned"]
    return run


def _run_python(ctx: Ctx, cmd: list[str], timeout: float, max_stdout: int = 2_000_000):
    """Run ``cmd`` in the case's cwd and TMPDIR; returns (rc, stdout, stderr, seconds,
    timed_out, max RSS [MB])."""
    env = dict(
        os.environ,
        TMPDIR=str(ctx.tmp),
        PYTHONDONTWRITEBYTECODE="1",
        MPLBACKEND="Agg",
    )
    f_out = tempfile.TemporaryFile(dir=ctx.run_root)
    f_err = tempfile.TemporaryFile(dir=ctx.run_root)
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd, cwd=ctx.cwd, env=env, stdout=f_out, stderr=f_err, start_new_session=True
    )
    rc, rss, timed_out = None, None, False
    deadline = t0 + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            rc = os.waitstatus_to_exitcode(status)
            rss = usage.ru_maxrss / 1024.0
            proc.returncode = rc
            break
        if time.perf_counter() > deadline:
            timed_out = True
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = -9
            rss = usage.ru_maxrss / 1024.0
            break
        time.sleep(0.05)
    seconds = time.perf_counter() - t0
    f_out.seek(0)
    f_err.seek(0)
    out = f_out.read(max_stdout + 1)
    size = f_out.seek(0, 2)
    err = f_err.read().decode(errors="replace")
    f_out.close()
    f_err.close()
    text = out[:max_stdout].decode(errors="replace")
    if size > max_stdout:
        text += f"\n[... {size} bytes of stdout in all]"
    return rc, text, err, seconds, timed_out, rss, size


def _run_cli_subprocess(ctx: Ctx, argv: list[str], timeout: float) -> CliRun:
    run = CliRun(argv=argv)
    rc, out, err, sec, to, rss, size = _run_python(
        ctx, [sys.executable, "-c", IN_PROCESS_CODE, *argv], timeout
    )
    run.rc, run.stdout, run.stderr, run.seconds, run.timed_out = rc, out, err, sec, to
    run.max_rss_mb = rss
    run.stdout_bytes = size
    if "Traceback (most recent call last)" in err:
        run.exc = err[err.index("Traceback (most recent call last)") :]
    return run


def _named_paths(ctx: Ctx, argv: list[str]) -> list[Path]:
    out = []
    for tok in argv:
        if tok.startswith("-") or not tok:
            continue
        p = Path(tok)
        out.append(p if p.is_absolute() else ctx.cwd / p)
    return out


def _last_exception_line(tb: str) -> str:
    lines = [ln for ln in tb.strip().splitlines() if ln.strip()]
    where = ""
    for ln in reversed(lines):
        if ln.strip().startswith("File "):
            m = re.search(r'File "([^"]+)", line (\d+)', ln)
            if m:
                where = f" @ {Path(m.group(1)).name}:{m.group(2)}"
            break
    last = lines[-1] if lines else "?"
    return last + where


def _where(tb: str) -> str:
    """' @ file:line' of the innermost frame of a traceback."""
    found = re.findall(r'File "([^"]+)", line (\d+)', tb)
    return f" @ {Path(found[-1][0]).name}:{found[-1][1]}" if found else ""


def _json_or_none(text: str):
    try:
        return json.loads(text)
    except (ValueError, TypeError):
        return None


def _error_line(stderr: str) -> str | None:
    for ln in stderr.splitlines():
        if "error:" in ln and (ln.startswith("pin-snake") or ln.startswith("usage")):
            return ln.strip()
    for ln in stderr.splitlines():
        if "error:" in ln:
            return ln.strip()
    return None


def _summarize_json(obj) -> str:
    if not isinstance(obj, dict):
        return json.dumps(obj)[:120]
    keys = (
        "success",
        "status",
        "message",
        "max_tilt_deg",
        "replay_final_deg",
        "replay_error_deg",
        "final_theta_deg",
        "final_error_deg",
        "A",
        "alpha_deg",
        "frames",
        "html",
        "png",
        "png_renderer",
        "out",
        "csv",
        "written",
        "fault",
    )
    parts = []
    for k in keys:
        if k in obj:
            v = obj[k]
            if isinstance(v, float):
                v = f"{v:.4g}"
            elif isinstance(v, dict):
                v = (
                    "{"
                    + ", ".join(
                        f"{a}: {b:.4g}" if isinstance(b, float) else f"{a}: {b}"
                        for a, b in list(v.items())[:3]
                    )
                    + "}"
                )
            elif isinstance(v, str) and len(v) > 70:
                v = v[:70] + "..."
            parts.append(f"{k}={v}")
    if "events" in obj and isinstance(obj["events"], list):
        parts.append(f"events={len(obj['events'])}")
    return ", ".join(parts) if parts else json.dumps(obj)[:120]


def _nulls(obj) -> list[str]:
    """Fields that should be numbers but came out null (NaN/inf) in the JSON."""
    bad = []
    if not isinstance(obj, dict):
        return bad
    for k in ("max_tilt_deg", "A", "alpha_deg", "H22", "replay_final_deg", "replay_error_deg"):
        if k in obj and obj[k] is None:
            bad.append(k)
    ft = obj.get("final_theta_deg")
    if isinstance(ft, dict) and any(v is None for v in ft.values()):
        bad.append("final_theta_deg")
    return bad


def classify_cli(
    ctx: Ctx,
    run: CliRun,
    expected: str,
    *,
    named: list[Path] | None = None,
    allow: list[str] | None = None,
    late: float | None = None,
    check: Callable | None = None,
) -> tuple[str, str]:
    """The verdict and the 'got' text of one CLI run."""
    expect = expect_code(expected)
    argv = run.argv
    run.stdout, run.stderr = ctx.show(run.stdout), ctx.show(run.stderr)
    if run.exc:
        run.exc = ctx.show(run.exc)
    named = list(named if named is not None else _named_paths(ctx, argv))
    named += [ctx.cwd / a for a in (allow or [])]
    files = ctx.changes(named)
    as_json = "--json" in argv
    obj = _json_or_none(run.stdout) if as_json else None
    notes = []
    if run.warned:
        notes.append(f"[{len(run.warned)} warning(s): {run.warned[0][:60]}]")

    if run.timed_out:
        verdict, got = "HANG", f"no answer after {run.seconds:.0f} s (killed)"
    elif run.exc is not None or (run.rc == 1 and "Traceback" in run.stderr):
        verdict = "TRACEBACK"
        got = f"rc {run.rc}; " + _last_exception_line(run.exc or run.stderr)
    elif run.rc == 2:
        line = _error_line(run.stderr)
        if line is None:
            verdict, got = "WEAK", "rc 2 without an error: line; stderr: " + run.stderr[:100]
        else:
            got = f"rc 2; {line}"
            verdict = {"err": "OK", "fail": "OK", "either": "OK", "ok": "REJECTED"}[expect]
            if as_json and run.stdout.strip():
                notes.append("[stdout not empty]")
                if verdict == "OK":
                    verdict = "WEAK"
            if late is not None and run.seconds > late and verdict == "OK":
                verdict = "WEAK"
                notes.append(f"[error only after {run.seconds:.0f} s]")
    elif run.rc == 1:
        # a failed plan or a fault: exit 1 with its message
        if as_json and obj is None:
            verdict, got = "SILENT", "rc 1; stdout is not one JSON object: " + run.stdout[:80]
        else:
            msg = _summarize_json(obj) if obj is not None else (run.stdout.strip() or run.stderr)
            msg = msg.strip().splitlines()[0] if msg.strip() else ""
            got = f"rc 1; {msg}"
            if not msg:
                verdict = "WEAK"
            else:
                verdict = {"err": "OK", "fail": "OK", "either": "OK", "ok": "REJECTED"}[expect]
    elif run.rc == 0:
        if as_json and obj is None:
            verdict = "SILENT"
            got = "rc 0; stdout is not one JSON object: " + run.stdout[:80]
        else:
            text = _summarize_json(obj) if obj is not None else run.stdout.strip()
            got = "rc 0; " + (text.splitlines()[0] if text else "(no output)")
            if expect in ("err", "fail"):
                verdict = "SILENT"
            else:
                verdict = "OK"
                bad = _nulls(obj)
                if bad:
                    verdict = "SILENT"
                    notes.append(f"[NaN in {', '.join(bad)}]")
                cmd = argv[0] if argv else ""
                if (
                    obj is not None
                    and cmd in ("simulate", "plan")
                    and "--A" not in argv
                    and isinstance(obj.get("max_tilt_deg"), (int, float))
                    and obj["max_tilt_deg"] > TILT_LIMIT_DEG + 0.5
                ):
                    verdict = "SILENT"
                    notes.append(f"[max tilt {obj['max_tilt_deg']:.4g} deg > +-15 deg joint]")
                if (
                    obj is not None
                    and isinstance(obj.get("replay_error_deg"), (int, float))
                    and abs(obj["replay_error_deg"]) > 0.1
                ):
                    verdict = "SILENT"
                    notes.append(f"[replay misses by {obj['replay_error_deg']:+.3g} deg]")
    else:
        verdict, got = "TRACEBACK", f"rc {run.rc}; " + (run.stderr.strip()[-120:] or "no output")

    if check is not None and verdict not in ("HANG", "TRACEBACK"):
        res = check(ctx, run, obj, verdict)
        if res is not None:
            verdict, note = res
            if note:
                notes.append(f"[{note}]")
    if files:
        notes.append("[" + "; ".join(files) + "]")
        if verdict in ("OK", "WEAK", "REJECTED", "ACCEPTED/NOTE"):
            verdict = "FILES"
    got = _trunc(ctx.show(got)) + (" " + " ".join(notes) if notes else "")
    return verdict, got


def cli_case(section: str, display: str, expected: str, argv_text: str | None = None, **opt):
    """A case that runs one command line (``argv_text`` defaults to ``display``)."""
    text = argv_text if argv_text is not None else display
    timeout = opt.pop("timeout", None)
    slow = opt.pop("slow", False)

    def run(ctx: Ctx):
        toks = shlex.split(text)
        if toks and toks[0] == "pin-snake":
            toks = toks[1:]
        argv = [ctx.subst(t) for t in toks]
        ctx.watch()
        r = run_cli(ctx, argv, timeout=timeout)
        return classify_cli(ctx, r, expected, **opt)

    return Case(section, f"`{display.strip() or 'pin-snake'}`", expected, run, slow=slow)


# ======================================================================================
# assets
# ======================================================================================
def _in_element(text: str, tag: str, name: str, fn) -> str:
    pat = re.compile(rf'<{tag} name="{re.escape(name)}"[^>]*?(/>|>.*?</{tag}>)', re.S)
    m = pat.search(text)
    if not m:
        raise RuntimeError(f"census set-up: no <{tag} name={name!r}> in the URDF")
    new = fn(m.group(0))
    if new == m.group(0):
        raise RuntimeError(f"census set-up: mutation of <{tag} {name}> changed nothing")
    return text[: m.start()] + new + text[m.end() :]


def _attr(elem: str, tag: str, attr: str, value: str) -> str:
    pat = re.compile(rf'(<{tag}\b[^>]*?\b{attr}=")[^"]*(")')
    if not pat.search(elem):
        raise RuntimeError(f"census set-up: no {tag}@{attr}")
    return pat.sub(lambda m: m.group(1) + value + m.group(2), elem, count=1)


def _drop(elem: str, pattern: str) -> str:
    new = re.sub(pattern, "", elem, flags=re.S)
    if new == elem:
        raise RuntimeError(f"census set-up: nothing matched {pattern!r}")
    return new


def _before_end(text: str, xml: str) -> str:
    return text.replace("</robot>", xml + "\n</robot>")


def urdf_variants(f3: str, hx: str) -> dict[str, str]:
    """The broken URDFs of the review's URDF section, made from the embedded fixed3 (and
    hexapod4 for hex_no_tilt_y)."""
    L2 = lambda fn: _in_element(f3, "link", "link2", fn)  # noqa: E731
    J = lambda name, fn: _in_element(f3, "joint", name, fn)  # noqa: E731

    def mass(v):
        return L2(lambda e: _attr(e, "mass", "value", v))

    def inertia(**kw):
        def fn(e):
            for k, v in kw.items():
                e = _attr(e, "inertia", k, v)
            return e

        return L2(fn)

    def jtype(name, t):
        return J(name, lambda e: e.replace('type="revolute"', f'type="{t}"', 1))

    def rename_joint(old, new):
        return J(old, lambda e: e.replace(f'name="{old}"', f'name="{new}"', 1))

    def joint2(fn):
        return J("joint2", fn)

    limit = '<limit lower="-0.26" upper="0.26" effort="64" velocity="3"/>'
    v = {
        "not_xml": "this is not xml <<< at all\n",
        "empty_file": "",
        "xml_not_urdf": '<?xml version="1.0"?>\n<html><body>hello</body></html>\n',
        "robot_no_links": '<?xml version="1.0"?>\n<robot name="empty">\n</robot>\n',
        "truncated_half": f3[: len(f3) // 2],
        "link2_no_inertial": L2(lambda e: _drop(e, r"\s*<inertial>.*?</inertial>")),
        "all_no_inertial": re.sub(r"\s*<inertial>.*?</inertial>", "", f3, flags=re.S),
        "link2_mass0": mass("0"),
        "link2_mass_neg": mass("-1"),
        "link2_mass_nan": mass("nan"),
        "link2_mass_inf": mass("inf"),
        "link2_mass_abc": mass("abc"),
        "link2_mass_huge": mass("1e30"),
        "link2_mass_tiny": mass("1e-30"),
        "link3_mass0_nogeom": _in_element(
            f3,
            "link",
            "link3",
            lambda e: _drop(
                _attr(e, "mass", "value", "0"), r"\s*<(visual|collision)\b.*?</(visual|collision)>"
            ),
        ),
        "link2_inertia_negdiag": inertia(ixx="-0.01"),
        "link2_inertia_indefinite_offdiag": inertia(ixy="1"),
        "link2_inertia_triangle_violation": inertia(ixx="1e-06", iyy="1e-06", izz="1", ixy="0"),
        "link2_inertia_nan": inertia(izz="nan"),
        "link2_inertia_zero": inertia(ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0"),
        "link2_com_nan": L2(
            lambda e: re.sub(
                r'(<inertial>\s*<origin xyz=")[^"]*(")', r"\g<1>nan 0 0\g<2>", e, count=1
            )
        ),
        "joint2_continuous": jtype("joint2", "continuous"),
        "joint2_prismatic": jtype("joint2", "prismatic"),
        "joint3_prismatic": jtype("joint3", "prismatic"),
        "tilt_prismatic": jtype("tilt", "prismatic"),
        "azimuth_prismatic": jtype("azimuth", "prismatic"),
        "joint2_floating": jtype("joint2", "floating"),
        "joint2_planar": jtype("joint2", "planar"),
        "joint2_fixed": jtype("joint2", "fixed"),
        "no_tilt_joint": rename_joint("tilt", "roll"),
        "tilt_x_only": rename_joint("tilt", "tilt_x"),
        "no_azimuth": rename_joint("azimuth", "yaw"),
        "no_joint2": rename_joint("joint2", "jointX"),
        "gap_joint3_as_joint4": rename_joint("joint3", "joint4"),
        "duplicate_joint_names": rename_joint("joint3", "joint2"),
        "duplicate_link_names": _before_end(f3, '  <link name="link2"/>'),
        "two_parents": _before_end(
            f3,
            '  <joint name="extra" type="fixed"><parent link="base"/><child link="link2"/></joint>',
        ),
        "cycle": J("tilt", lambda e: e.replace('<parent link="base"/>', '<parent link="link3"/>')),
        "child_missing_link": J(
            "joint3", lambda e: e.replace('<child link="link3"/>', '<child link="nolink"/>')
        ),
        "joint2_axis_zero": joint2(lambda e: _attr(e, "axis", "xyz", "0 0 0")),
        "joint2_axis_nan": joint2(lambda e: _attr(e, "axis", "xyz", "0 0 nan")),
        "joint2_axis_x": joint2(lambda e: _attr(e, "axis", "xyz", "1 0 0")),
        "joint2_origin_nan": joint2(lambda e: _attr(e, "origin", "xyz", "nan 0 0")),
        "joint2_origin_inf": joint2(lambda e: _attr(e, "origin", "xyz", "inf 0 0")),
        "joint2_limit_reversed": joint2(
            lambda e: _attr(_attr(e, "limit", "lower", "3"), "limit", "upper", "0")
        ),
        "joint2_limit_equal": joint2(
            lambda e: _attr(_attr(e, "limit", "lower", "1"), "limit", "upper", "1")
        ),
        "joint2_limit_missing": joint2(lambda e: _drop(e, r"\s*<limit\b[^>]*/>")),
        "joint2_limit_nan": joint2(lambda e: _attr(e, "limit", "lower", "nan")),
        "joint2_limit_wide": joint2(
            lambda e: _attr(_attr(e, "limit", "lower", "-10"), "limit", "upper", "10")
        ),
        "tilt_limit_huge": J(
            "tilt", lambda e: _attr(_attr(e, "limit", "lower", "-3"), "limit", "upper", "3")
        ),
        "mesh_missing_file": L2(
            lambda e: e.replace(
                "</link>",
                '  <visual name="extra_mesh"><geometry><mesh filename="package://nope/x.stl"/>'
                "</geometry></visual>\n  </link>",
            )
        ),
        "tilt_and_tiltxy": _before_end(
            J("tilt", lambda e: e.replace('<parent link="base"/>', '<parent link="gimbal"/>')),
            '  <link name="gimbal"/>\n  <joint name="tilt_y" type="revolute"><parent link="base"/>'
            f'<child link="gimbal"/><axis xyz="0 1 0"/>{limit}</joint>',
        ),
        "hex_no_tilt_y": _in_element(
            hx, "joint", "tilt_y", lambda e: e.replace('name="tilt_y"', 'name="pitch"', 1)
        ),
        "extra_revolute_role": _before_end(
            f3,
            '  <joint name="spin" type="revolute"><parent link="link3"/><child link="spinner"/>'
            f'<axis xyz="0 0 1"/>{limit}</joint>\n  <link name="spinner"><inertial>'
            '<origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" '
            'iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>',
        ),
    }
    return v


def spec_variants(base: dict) -> dict[str, object]:
    """The generator specs of the review's generator section (from hexapod4.json)."""
    import copy

    def mod(fn):
        d = copy.deepcopy(base)
        fn(d)
        return d

    def setk(k, v):
        return mod(lambda d: d.__setitem__(k, v))

    return {
        "spec_bad_tilt": setk("tilt", "gimbal"),
        "spec_extra_key": setk("extra_key", 1),
        "spec_inf_length": mod(lambda d: d["channels"][0].__setitem__("length", math.inf)),
        "spec_list": [1, 2, 3],
        "spec_missing_channels": mod(lambda d: d.pop("channels")),
        "spec_name_traversal": setk("name", "../../evil"),
        "spec_name_xml": setk("name", 'a"b<c'),
        "spec_nan_payload": mod(lambda d: d["payload"].__setitem__("mass", math.nan)),
        "spec_neg_base_mass": mod(lambda d: d["base"].__setitem__("mass", -1.0)),
        "spec_neg_clearance": setk("clearance", -0.01),
        "spec_neg_density": setk("density", -2700.0),
        "spec_neg_mast_radius": setk("mast_radius", -0.025),
        "spec_neg_payload_size": mod(
            lambda d: d["payload"].__setitem__("size", [-0.08, 0.05, 0.05])
        ),
        "spec_neg_pin_inset": setk("pin_inset", -0.05),
        "spec_notjson": None,  # written as "{"
        "spec_one_link": mod(
            lambda d: (d.__setitem__("channels", d["channels"][:1]), d.__setitem__("joints", []))
        ),
        "spec_str_web": mod(lambda d: d["channels"][0].__setitem__("web", "0.115")),
        "spec_zero_density": setk("density", 0.0),
    }


def arm20_spec(base: dict) -> dict:
    """A 20-link nested-channel arm that passes the generator's checks."""
    import copy

    d = copy.deepcopy(base)
    n = 20
    d["name"] = "arm20"
    d["clearance"] = 0.001
    d["end_margin"] = 0.004
    wall = 0.002
    chans, length = [], 0.42
    for i in range(n):
        if i >= 2:
            length -= 2 * d["end_margin"] + 0.001
        chans.append(
            {
                "web": round(0.2 - i * (2 * wall + 2 * d["clearance"]), 6),
                "leg": round(0.12 - i * (wall + d["clearance"]), 6),
                "wall": wall,
                "length": round(length, 6),
            }
        )
    d["channels"] = chans
    d["joints"] = [
        {
            "bearing_mass": 0.02,
            "brake_mass": 0.1,
            "brake_rating": 5.0,
            "encoder_mass": 0.02,
            "radius": 0.01,
        }
        for _ in range(n - 1)
    ]
    d["payload"] = None
    return d


def build_assets(folder: Path, scratch: Ctx) -> None:
    """Every ``$A`` file of the table (made once, copied into each case)."""
    import importlib.resources as ir

    import numpy as np

    from pin_snake.models import ArmSpec, build_urdf

    folder.mkdir(parents=True)
    (folder / "dir").mkdir()
    (folder / "dir" / "keep.txt").write_text("a file inside the folder\n")
    (folder / "emptydir").mkdir()
    (folder / "file.txt").write_text("a plain text file\n")
    (folder / "notxml.urdf").write_text("this is not xml <<< at all\n")
    rng = np.random.default_rng(12)
    (folder / "corrupt.npz").write_bytes(b"\xaa" + rng.bytes(4095))
    (folder / "text.npz").write_text("this is a text file, not an archive\n")
    (folder / "empty.npz").write_bytes(b"")
    # a valid hexapod4 result and a pendulum result, written by the CLI itself
    for argv in (
        [
            "simulate",
            "hexapod4",
            "--tilt",
            "1",
            "--out",
            str(folder / "valid.npz"),
            "--csv",
            str(folder / "valid.csv"),
            "--json",
        ],
        [
            "simulate",
            "--A",
            "32.8",
            "--alpha",
            "-3.22",
            "--tilt",
            "1",
            "--out",
            str(folder / "pend.npz"),
            "--json",
        ],
    ):
        r = run_cli(scratch, argv)
        if r.rc != 0:
            raise RuntimeError(f"census set-up: {argv} failed: {r.stderr[-300:]} {r.exc}")
    raw = (folder / "valid.npz").read_bytes()
    (folder / "truncated.npz").write_bytes(raw[: len(raw) // 2])
    with np.load(folder / "valid.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    side = json.loads(str(arrays["side"]))
    np.savez(folder / "missingkeys.npz", t=arrays["t"], q=arrays["q"])
    np.savez(folder / "badside.npz", **{**arrays, "side": np.array("{not: json")})
    np.savez(folder / "noside.npz", **{k: a for k, a in arrays.items() if k != "side"})
    bad = json.loads(json.dumps(side))
    bad["meta"].pop("model", None)  # a result that does not say which arm it was made on
    np.savez(folder / "badmodel.npz", **{**arrays, "side": np.array(json.dumps(bad))})
    np.savez(
        folder / "pickled.npz",
        **{**arrays, "side": np.array([side], dtype=object)},
        allow_pickle=True,
    )
    np.savez(folder / "wrongshape.npz", **{**arrays, "q": arrays["q"][:, :3]})
    np.savez(folder / "shortt.npz", **{**arrays, "t": arrays["t"][:5]})
    np.savez(folder / "nan.npz", **{**arrays, "q": np.full_like(arrays["q"], np.nan)})
    # URDFs
    f3 = (ir.files("pin_snake.models") / "data" / "fixed3.urdf").read_text()
    hx = (ir.files("pin_snake.models") / "data" / "hexapod4.urdf").read_text()
    ud = folder / "urdf"
    ud.mkdir()
    for name, text in urdf_variants(f3, hx).items():
        (ud / f"{name}.urdf").write_text(text)
    base = json.loads((ir.files("pin_snake.models") / "data" / "hexapod4.json").read_text())
    spec20 = ArmSpec.from_dict(arm20_spec(base))
    (ud / "arm20.urdf").write_text(build_urdf(spec20))
    # generator specs
    for name, d in spec_variants(base).items():
        p = folder / f"{name}.json"
        p.write_text("{" if d is None else json.dumps(d, indent=1))


# ======================================================================================
# CLI extra, generator
# ======================================================================================
def _vague_unless(word: str):
    def check(ctx, run, obj, verdict):
        if verdict == "OK" and run.rc == 2 and word.lower() not in run.stderr.lower():
            return "WEAK", f"message does not mention {word!r}"
        return None

    return check


def _compact(ctx, run, obj, verdict):
    size = getattr(run, "stdout_bytes", len(run.stdout))
    n = len(obj.get("events", [])) if isinstance(obj, dict) else None
    note = (
        f"{size / 1e6:.2f} MB of JSON, {n} events, {run.seconds:.1f} s, RSS {run.max_rss_mb:.0f} MB"
    )
    if verdict == "OK" and (size > 1_000_000 or (n or 0) > 2000):
        return "WEAK", note
    return verdict, note


def _replay_pendulum(ctx, run, obj, verdict):
    """An independent replay (solve_ivp, DOP853, rtol 1e-11) of a pendulum plan that claims
    success."""
    if run.rc != 0 or not isinstance(obj, dict) or not obj.get("success"):
        return None
    import numpy as np
    from scipy.integrate import solve_ivp

    import pin_snake as ps

    a = {
        run.argv[i]: run.argv[i + 1 : i + 3]
        for i in range(len(run.argv))
        if run.argv[i][:2] == "--"
    }
    pend = ps.ModulatedPendulum(A=float(a["--A"][0]), alpha=math.radians(float(a["--alpha"][0])))
    th0, thf = math.radians(float(a["--theta0"][0])), math.radians(float(a["--thetaf"][0]))
    tf = float(a["--tf"][0])
    plan = ps.plan_sigmoid(pend, th0, thf, tf, (float(a["--eta"][0]), float(a["--eta"][1])))

    def rhs(t, x):
        return [x[1], float(pend.acceleration(x[0], x[1], float(np.ravel(plan.phi(t))[0])))]

    sol = solve_ivp(rhs, (0, tf), [th0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12)
    miss = math.degrees(sol.y[0, -1] - thf)
    note = f"independent replay lands {math.degrees(sol.y[0, -1]):.3f} deg ({miss:+.3g})"
    if "--replay" in run.argv and "replay_final_deg" not in obj:
        note += "; --replay printed nothing on the pendulum"
    if abs(miss) > 0.1:
        return "SILENT", note
    return verdict, note


def _executable_plan(ctx, run, obj, verdict):
    if run.rc != 0 or not isinstance(obj, dict) or not obj.get("success"):
        return None
    if "replay_error_deg" not in obj:
        return "SILENT", "success but no replay reported"
    return None  # tilt and replay error are checked by classify_cli


def _demo_existing(ctx: Ctx):
    ex = ctx.cwd / "existing"
    (ex / "sub").mkdir(parents=True)
    (ex / "precious.txt").write_text("precious\n")
    (ex / "sub" / "keep.md").write_text("keep me\n")
    (ex / "demo.npz").write_bytes(b"old demo")
    ctx.watch()
    r = run_cli(ctx, ["demo", "--quick", "--out", "existing/"], timeout=240)
    v, got = classify_cli(ctx, r, "keep other files", named=[ex])
    lost = [
        str(p.relative_to(ctx.cwd))
        for p, want in (
            (ex / "precious.txt", "precious\n"),
            (ex / "sub" / "keep.md", "keep me\n"),
        )
        if not p.exists() or p.read_text() != want
    ]
    replaced = (ex / "demo.npz").exists() and (ex / "demo.npz").read_bytes() != b"old demo"
    if lost:
        v, got = "FILES", got + f" [lost or changed: {', '.join(lost)}]"
    elif v == "OK":
        state = "replaced" if replaced else "NOT replaced"
        got += f" [other files kept; demo.npz {state}; {r.seconds:.0f} s]"
    return v, got


def _play_beside(ctx: Ctx, quick: bool):
    shutil.copy(ctx.A / "valid.npz", ctx.cwd / "run.npz")
    (ctx.cwd / "run.html").write_text("mine")
    ctx.watch()
    r = run_cli(ctx, ["play", "run.npz"])
    v, got = classify_cli(ctx, r, "ok or clear error", named=[ctx.cwd / "run.npz"])
    parts = [f"(a) `play run.npz`: {v}: {got}"]
    worst = v
    if (ctx.cwd / "run.html").read_text() != "mine":
        worst = "FILES"
        parts.append("run.html OVERWRITTEN")
    if not quick:
        ctx.watch()
        r = run_cli(ctx, ["play", "run.npz", "--png", "snap.png", "--json"], timeout=150)
        v2, got2 = classify_cli(ctx, r, "ok", named=[ctx.cwd / "snap.png", ctx.cwd / "run.npz"])
        parts.append(f"(b) `--png snap.png`: {v2}: {got2[:60]}")
        if (ctx.cwd / "run.html").read_text() != "mine":
            v2 = "FILES"
            parts.append("run.html OVERWRITTEN by --png")
        if v2 != "OK":
            worst = v2 if worst == "OK" else worst
    return worst, " ".join(parts)


def _show_beside(ctx: Ctx):
    (ctx.cwd / "hexapod4.html").write_text("mine")
    ctx.watch()
    r = run_cli(ctx, ["show", "--png", "shot.png", "--json"], timeout=150)
    v, got = classify_cli(ctx, r, "ok", named=[ctx.cwd / "shot.png"])
    if (ctx.cwd / "hexapod4.html").read_text() != "mine":
        v, got = "FILES", got + " [hexapod4.html OVERWRITTEN]"
    return v, got


def _reproduce_readme(ctx: Ctx):
    ex = ctx.cwd / "existing2"
    ex.mkdir()
    (ex / "precious.txt").write_text("precious\n")
    readme = ctx.cwd / "nomarkers.md"
    readme.write_text("# a README without the reproduce-table markers\n")
    ctx.watch()
    r = run_cli(
        ctx,
        ["reproduce", "--quick", "--out", "existing2/", "--readme", "nomarkers.md", "--json"],
        timeout=420,
    )
    v, got = classify_cli(
        ctx, r, "validate --readme first; keep files", named=[ex, readme], late=20
    )
    if v == "REJECTED":  # an error is what the row wants; only its timing matters
        v = "WEAK" if r.seconds > 20 else "OK"
        got += f" [after {r.seconds:.0f} s]"
    if readme.read_text() != "# a README without the reproduce-table markers\n":
        v, got = "FILES", got + " [README changed]"
    if (ex / "precious.txt").read_text() != "precious\n":
        v, got = "FILES", got + " [precious.txt changed]"
    return v, got


def extra_cases(quick: bool) -> list[Case]:
    S = "CLI extra"
    out = []
    for name, note, exp in (
        ("link2_mass_nan", ' (mass="nan")', "ModelError"),
        ("link2_inertia_nan", ' (izz="nan")', "ModelError"),
        ("joint2_axis_x", " (joint2 axis along x)", "ModelError"),
        ("tilt_prismatic", "", "ModelError"),
        ("joint2_prismatic", "", "ModelError naming prismatic"),
        ("joint2_axis_zero", "", "ModelError"),
        ("azimuth_prismatic", "", "ModelError"),
        ("joint2_limit_reversed", " (lower 3 > upper 0)", "ModelError"),
    ):
        c = cli_case(
            S,
            f"pin-snake inspect {name}.urdf --json",
            exp,
            f"pin-snake inspect $A/urdf/{name}.urdf --json",
            check=_vague_unless("prismatic" if "naming prismatic" in exp else "URDF"),
        )
        c.input += note
        out.append(c)
    c = cli_case(
        S,
        "pin-snake inspect arm20.urdf --free joint19 joint20 --json",
        "valid",
        "pin-snake inspect $A/urdf/arm20.urdf --free joint19 joint20 --json",
    )
    c.input += " (20 links)"
    out.append(c)
    out.append(
        cli_case(
            S,
            "pin-snake show arm20.urdf --html arm20.html --json",
            "valid",
            "pin-snake show $A/urdf/arm20.urdf --html arm20.html --json",
        )
    )
    c = cli_case(
        S,
        "pin-snake simulate --A 32.8 --alpha -3.22 --tilt 1 --hold 298 --t-final 300 --json",
        "valid, compact",
        timeout=120,
        slow=True,
        check=_compact,
    )
    c.input += " (link at its end stop)"
    out.append(c)
    out.append(
        cli_case(
            S,
            "pin-snake play valid.npz --html fps5k.html --fps 5000 --json",
            "RangeError or bounded",
            "pin-snake play $A/valid.npz --html fps5k.html --fps 5000 --json",
            timeout=120,
        )
    )
    out.append(
        cli_case(
            S,
            "pin-snake simulate fixed3 --tilt 1 --t-final 100000 --json",
            "RangeError or warning",
            timeout=60,
        )
    )
    out.append(
        cli_case(
            S,
            "pin-snake simulate fixed3 --tilt 1 --dt 1e-8 --json",
            "RangeError or warning",
            timeout=60,
        )
    )
    out.append(
        cli_case(
            S,
            "pin-snake plan sigmoid --A 32.8 --alpha -3.22 --theta0 11.0541 --thetaf 178.9264 "
            "--tf 3.1229 --eta 0.19293 0.38586 --replay --json",
            "success only if it lands",
            check=_replay_pendulum,
        )
    )
    for txt in (
        "pin-snake plan sigmoid fixed3 --lock joint3=30 --theta0 136.36 --thetaf 31.9257 "
        "--tf 2.3799 --eta 0.5572 0.6072 --replay --json",
        "pin-snake plan sigmoid fixed3 --lock joint3=30 --theta0 10.9601 --thetaf 114.3296 "
        "--tf 1.9954 --eta 0.52773 0.71902 --replay --json",
    ):
        out.append(cli_case(S, txt, "success only if executable", check=_executable_plan))
    out.append(
        Case(
            S,
            "`pin-snake demo --quick --out existing/` (folder with precious.txt, sub/keep.md, "
            "old demo.npz)",
            "keep other files",
            _demo_existing,
            slow=True,
        )
    )
    out.append(
        Case(
            S,
            "`pin-snake play run.npz` with a user's run.html beside it"
            + ("" if quick else " (and `play run.npz --png snap.png`)"),
            "no silent overwrite of unnamed files",
            lambda ctx: _play_beside(ctx, quick),
        )
    )
    out.append(
        Case(
            S,
            "`pin-snake show --png shot.png` in a folder holding hexapod4.html",
            "no silent overwrite",
            _show_beside,
            slow=True,
        )
    )
    out.append(
        Case(
            S,
            "`pin-snake reproduce --quick --out existing2/ --readme nomarkers.md`",
            "validate --readme first; keep files",
            _reproduce_readme,
            slow=True,
        )
    )
    return out


GENERATOR_ROWS = [
    ("dir.json", "$A/dir"),
    ("nonexistent.json", "/nonexistent.json"),
    ("spec_bad_tilt.json", None),
    ("spec_extra_key.json", None),
    ("spec_inf_length.json", None),
    ("spec_list.json", None),
    ("spec_missing_channels.json", None),
    ("spec_name_traversal.json", None),
    ("spec_name_xml.json", None),
    ("spec_nan_payload.json", None),
    ("spec_neg_base_mass.json", None),
    ("spec_neg_clearance.json", None),
    ("spec_neg_density.json", None),
    ("spec_neg_mast_radius.json", None),
    ("spec_neg_payload_size.json", None),
    ("spec_neg_pin_inset.json", None),
    ("spec_notjson.json", None),
    ("spec_one_link.json", None),
    ("spec_str_web.json", None),
    ("spec_zero_density.json", None),
]


def generator_cases() -> list[Case]:
    out = []
    for spec, path in GENERATOR_ROWS:
        d = "out_" + spec.removesuffix(".json")
        path = path or f"$A/{spec}"
        old = f"python scripts/generate_models.py --spec {spec} --out {d}"
        new = f"pin-snake generate --spec {path} --out {d}"
        c = cli_case("generator --spec", old, "GeometryError, one line", new)
        c.input = f"`{old}` (now `{new}`)"
        out.append(c)
    return out


# ======================================================================================
# API rows
# ======================================================================================
class Fix:
    """Objects shared by the API rows (built on first use)."""

    _cache: dict = {}

    @classmethod
    def get(cls, key):
        if key not in cls._cache:
            cls._cache[key] = getattr(cls, "_" + key)()
        return cls._cache[key]

    @staticmethod
    def _arm():
        import pin_snake as ps

        return ps.load("fixed3")

    @staticmethod
    def _sub():
        return Fix.get("arm").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})

    @staticmethod
    def _pend():
        import pin_snake as ps

        return ps.ModulatedPendulum(A=32.8, alpha=math.radians(-3.22))

    @staticmethod
    def _hexa():
        import pin_snake as ps

        return ps.load("hexapod4")

    @staticmethod
    def _drv():
        from pin_snake.trajectory import RampHoldTilt

        return RampHoldTilt(math.radians(1.0), 0.25, 0.5)  # 1 deg, 1 s in all


class _Returned:
    """A returned value: ``text`` for the table, ``problem`` (it is wrong: SILENT), or
    ``failed`` (a documented failure carried in the result: a fault event, a failed plan)."""

    def __init__(self, value, text: str, problem: str | None = None, failed: str | None = None):
        self.value, self.text, self.problem, self.failed = value, text, problem, failed


def _sim_text(res, t_final=None, dt: float = 1e-3) -> _Returned:
    import numpy as np

    finite = bool(np.isfinite(res.q).all())
    tilt = math.degrees(res.max_tilt)
    kinds = sorted({e["kind"] for e in res.events})
    text = (
        f"returned: len(t)={len(res.t)} t_end={res.t[-1]:.4g} finite_q={finite} "
        f"max_tilt_deg={tilt:.4g} events={len(res.events)} {kinds[:6]}"
    )
    faults = [e for e in res.events if e["kind"] == "fault"]
    if faults:
        f = faults[0]
        return _Returned(
            res, f"fault at t={f['t']:.3g} s: {f.get('reason')} (safe state)", failed="fault"
        )
    problem = None
    if not finite:
        problem = "NaN state"
    elif res.tilt_joints and tilt > TILT_LIMIT_DEG + 0.5:
        problem = f"tilt {tilt:.4g} deg beyond the +-15 deg joint"
    elif t_final is not None and res.t[-1] > t_final + dt + 1e-9:
        problem = f"simulated to {res.t[-1]:g} s for t_final {t_final:g} s"
    return _Returned(res, text, problem)


def api_case(section, label, expected, fn, *, accept=(), accept_if=None, weak_if=None, slow=False):
    """A case that calls ``fn()``: it raises (a PinSnakeError is OK), or returns a value or a
    :class:`_Returned` (its ``problem`` makes a result SILENT)."""

    def run(ctx: Ctx):
        from pin_snake.errors import PinSnakeError

        expect = expect_code(expected)
        ctx.watch()
        with in_case(ctx), captured(ctx.run_root) as box:
            try:
                value = fn(ctx)
                err = None
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001
                value, err = None, exc
                tb = traceback.format_exc()
        warned = box["warned"]
        files = ctx.changes([])
        if err is not None:
            name = type(err).__name__
            msg = " ".join(str(err).split())
            if isinstance(err, PinSnakeError):
                verdict = "REJECTED" if expect == "ok" else "OK"
                got = f"{name}: {msg}"
                if verdict == "OK" and weak_if is not None and weak_if(msg):
                    verdict, got = "WEAK", got + " [misleading]"
            elif isinstance(err, accept) and (accept_if is None or accept_if(err)):
                verdict, got = "OK", f"{name}: {msg} (accepted for this row)"
            else:
                verdict = "TRACEBACK"
                got = f"NON-PinSnake {name}: {msg}{_where(tb)}"
        else:
            r = (
                value
                if isinstance(value, _Returned)
                else _Returned(value, f"returned {value!r}"[:120])
            )
            got = r.text
            if r.failed is not None:
                verdict = "REJECTED" if expect == "ok" else "OK"
            elif expect in ("err", "fail"):
                verdict = "SILENT"
                if warned:
                    got += f" [warning: {warned[0][:70]}]"
                    if "warning" in expected.lower():
                        verdict = "OK"
            elif r.problem:
                if warned and "warning" in expected.lower():
                    verdict = "OK"
                    got += f" [warning: {warned[0][:70]}]"
                else:
                    verdict = "SILENT"
                    got += f" [{r.problem}]"
            else:
                verdict = "OK"
        if files:
            got += " [" + "; ".join(files) + "]"
            if verdict == "OK":
                verdict = "FILES"
        return verdict, ctx.show(got)

    return Case(section, f"`{label}`", expected, run, slow=slow)


def group_case(section, label, expected, variants, *, want="error"):
    """Several variants of one input: each must raise a PinSnakeError (``want='error'``)."""

    def run(ctx: Ctx):
        from pin_snake.errors import PinSnakeError

        ctx.watch()
        outcomes = []
        worst = "OK"
        with in_case(ctx), captured(ctx.run_root):
            for vname, fn in variants:
                try:
                    v = fn(ctx)
                    outcomes.append(f"{vname}: returned {str(v)[:40]}")
                    worst = "SILENT" if worst != "TRACEBACK" else worst
                except PinSnakeError as exc:
                    outcomes.append(
                        f"{vname}: {type(exc).__name__}: {' '.join(str(exc).split())[:60]}"
                    )
                except Exception as exc:  # noqa: BLE001
                    outcomes.append(f"{vname}: NON-PinSnake {type(exc).__name__}: {str(exc)[:50]}")
                    worst = "TRACEBACK"
        n_err = sum(": returned" not in o and "NON-PinSnake" not in o for o in outcomes)
        got = f"{n_err}/{len(variants)} raise a PinSnakeError; " + "; ".join(
            o for o in outcomes if worst == "OK" or ": returned" in o or "NON-" in o
        )
        files = ctx.changes([])
        if files:
            got += " [" + "; ".join(files) + "]"
            worst = "FILES" if worst == "OK" else worst
        return worst, ctx.show(got)

    return Case(section, f"`{label}`", expected, run)


def simulate_cases() -> list[Case]:
    import numpy as np

    import pin_snake as ps
    from pin_snake.trajectory import RampHoldTilt, TiltTrajectory

    S = "ps.simulate API"
    nan, inf = math.nan, math.inf

    def sim(model=None, driver=None, t_final=1.0, **kw):
        model = Fix.get("sub") if model is None else model
        driver = Fix.get("drv") if driver is None else driver
        res = ps.simulate(model, driver, t_final, **kw)
        return _sim_text(
            res, t_final if isinstance(t_final, (int, float)) else None, kw.get("dt", 1e-3)
        )

    class NanTraj(TiltTrajectory):
        duration = 1.0

        def evaluate(self, t):
            return np.array([nan]), np.array([0.0]), np.array([0.0])

    def boom(t, m):
        raise ZeroDivisionError("controller bug")

    def failed_plan_run(ctx):
        sub = Fix.get("sub")
        plan = ps.plan_sigmoid(sub, math.radians(20), math.radians(50), 0.3)  # fails
        if plan.success:
            raise RuntimeError("census: the 20 -> 50 deg plan in 0.3 s did not fail")
        r = sim(driver=plan, t_final=4.0, theta0=math.radians(20))
        r.text = f"(plan: {plan.message[:40]}) " + r.text
        r.problem = r.problem or "a failed plan simulated without a word"
        return r

    P = lambda: Fix.get("pend")  # noqa: E731
    A = lambda: Fix.get("arm")  # noqa: E731
    rows = [
        ("t_final=-1", "RangeError", lambda c: sim(t_final=-1)),
        ("t_final=0", "RangeError", lambda c: sim(t_final=0)),
        ("t_final=nan", "RangeError", lambda c: sim(t_final=nan)),
        ("t_final=inf", "RangeError", lambda c: sim(t_final=inf)),
        ("t_final=1e-9 (< dt)", "RangeError or 1-step result", lambda c: sim(t_final=1e-9)),
        ("t_final='3'", "RangeError/TypeError clear", lambda c: sim(t_final="3")),
        ("t_final=1e13", "RangeError (too long)", lambda c: sim(t_final=1e13)),
        ("theta0=-0.1", "RangeError", lambda c: sim(theta0=-0.1)),
        ("theta0=4.0", "RangeError", lambda c: sim(theta0=4.0)),
        ("theta0=nan", "RangeError", lambda c: sim(theta0=nan)),
        ("theta0=[0.1,0.2] (2 for 1)", "RangeError", lambda c: sim(theta0=[0.1, 0.2])),
        ("theta0={'joint9':0.1}", "JointNameError", lambda c: sim(theta0={"joint9": 0.1})),
        ("theta0='abc'", "RangeError", lambda c: sim(theta0="abc")),
        ("pend theta0=-0.1", "RangeError", lambda c: sim(model=P(), theta0=-0.1)),
        ("pend theta0=nan", "RangeError", lambda c: sim(model=P(), theta0=nan)),
        ("pend t_final=-1", "RangeError", lambda c: sim(model=P(), t_final=-1)),
        ("pend t_final=nan", "RangeError", lambda c: sim(model=P(), t_final=nan)),
        ("driver NaN traj", "RangeError", lambda c: sim(driver=NanTraj())),
        ("pend driver NaN traj", "RangeError", lambda c: sim(model=P(), driver=NanTraj())),
        ("driver = 'abc'", "RangeError", lambda c: sim(driver="abc")),
        ("driver = 3.0", "RangeError", lambda c: sim(driver=3.0)),
        (
            "controller returns NaN",
            "RangeError",
            lambda c: sim(driver=lambda t, m: np.array([nan])),
        ),
        (
            "controller raises ZeroDivisionError",
            "propagates (caller bug) is fine",
            lambda c: sim(driver=boom),
        ),
        (
            "controller returns 1e6 rad",
            "RangeError or clipped to tilt limit",
            lambda c: sim(driver=lambda t, m: np.array([1e6])),
        ),
        ("dt=nan", "RangeError", lambda c: sim(dt=nan)),
        ("dt=2 (> t_final)", "RangeError", lambda c: sim(dt=2.0)),
        ("dt=0.5", "RangeError or warning (unstable servo)", lambda c: sim(dt=0.5, t_final=3.0)),
        ("substeps=0", "RangeError", lambda c: sim(substeps=0)),
        ("substeps=-1", "RangeError", lambda c: sim(substeps=-1)),
        ("substeps=1.5", "RangeError", lambda c: sim(substeps=1.5)),
        ("record_every=0", "RangeError", lambda c: sim(record_every=0)),
        ("record_every=-3", "RangeError", lambda c: sim(record_every=-3)),
        ("lam=inf", "RangeError", lambda c: sim(lam=inf)),
        ("lam=1e9", "RangeError or stable", lambda c: sim(lam=1e9)),
        ("servo='bogus'", "RangeError", lambda c: sim(servo="bogus")),
        (
            "lock_after=nan",
            "RangeError",
            lambda c: sim(lock_at_rest=True, lock_after=nan, t_final=3.0),
        ),
        ("target=4.0", "RangeError", lambda c: sim(target=4.0)),
        ("target=[0.1,0.2] (2 for 1)", "RangeError", lambda c: sim(target=[0.1, 0.2])),
        ("Effects(viscous=-1)", "RangeError", lambda c: sim(effects=ps.Effects(viscous=-1))),
        ("Effects(seed=-1)", "RangeError", lambda c: sim(effects=ps.Effects(seed=-1))),
        ("effects='ideal'", "RangeError", lambda c: sim(effects="ideal")),
        ("model=None", "RangeError", lambda c: ps.simulate(None, Fix.get("drv"), 1.0)),
        (
            "free=['joint3'] with Subsystem joint2",
            "RangeError",
            lambda c: sim(free=["joint3"]),
        ),
        ("Arm with free=['joint9']", "JointNameError", lambda c: sim(model=A(), free=["joint9"])),
        (
            "Arm free=[] (nothing free)",
            "RangeError or valid no-op",
            lambda c: sim(model=A(), free=[]),
        ),
        (
            "RampHoldTilt(400 deg) on fixed3 (tilt limit 15 deg)",
            "RangeError (beyond tilt joint range)",
            lambda c: sim(driver=RampHoldTilt(math.radians(400), 0.5, 0.5), t_final=2.0),
        ),
        (
            "RampHoldTilt(20 deg) on fixed3 (tilt limit 15 deg)",
            "RangeError (beyond tilt joint range)",
            lambda c: sim(driver=RampHoldTilt(math.radians(20), 0.5, 0.5), t_final=2.0),
        ),
        (
            "simulate(failed plan success=False)",
            "RangeError/warning (plan did not converge)",
            failed_plan_run,
        ),
    ]
    out = []
    for label, exp, fn in rows:
        kw = {}
        if "ZeroDivisionError" in label:
            kw["accept"] = (ZeroDivisionError,)
        if label == "t_final='3'":
            kw["accept"] = (TypeError,)
            kw["accept_if"] = lambda e: "t_final" in str(e)
        out.append(api_case(S, f"ps.simulate(..., {label})", exp, fn, **kw))
    return out


def _terms_variants():
    import numpy as np

    def v(which, k, x):
        def fn(ctx):
            sub = Fix.get("sub")
            q, dq = np.zeros(sub.nq), np.zeros(sub.nq)
            q[1] = 0.5
            (q if which == "q" else dq)[k] = x
            return sub.terms(q, dq)[0]

        return (f"{which}[{k}]={x}", fn)

    return [v(w, k, x) for w in ("q", "dq") for k in (0, 1) for x in (math.nan, math.inf)]


def _arm20_valid(ctx: Ctx):
    import numpy as np

    import pin_snake as ps

    t0 = time.perf_counter()
    arm = ps.load(ctx.A / "urdf" / "arm20.urdf")
    load_s = time.perf_counter() - t0
    allfree = arm.subsystem(free=list(arm.passive_joints))
    q = np.zeros(allfree.nq)
    q[allfree.n_tilt :] = 0.3
    H, F, G = allfree.terms(q, np.zeros(allfree.nq))
    ev = np.linalg.eigvalsh((H + H.T) / 2)
    sub = arm.subsystem(free=["joint2"])
    pend = sub.pendulum()
    plan = ps.plan_sigmoid(sub, math.radians(20), math.radians(50), 4.0)
    text = (
        f"loads in {load_s:.2f} s, {len(arm.passive_joints)} passive; H min eig {ev[0]:.3g}, "
        f"cond {ev[-1] / ev[0]:.3g}; pendulum A={pend.A:.4g}; plan 20->50: success "
        f"{plan.success} ({plan.message[:60]})"
    )
    problem = None if ev[0] > 0 and math.isfinite(pend.A) else "H not PD / NaN pendulum"
    return _Returned(plan, text, problem)


def _arm20_sim(ctx: Ctx):
    import pin_snake as ps

    arm = ps.load(ctx.A / "urdf" / "arm20.urdf")
    sub = arm.subsystem(free=["joint2"])
    plan = ps.plan_sigmoid(sub, math.radians(20), math.radians(50), 4.0)
    if not plan.success:
        return _Returned(plan, f"plan refused: {plan.message[:110]}")
    res = ps.simulate(sub, plan, plan.duration, theta0=math.radians(20), effects=ps.Effects.ideal())
    end = math.degrees(float(res.joint("joint2")[-1]))
    text = f"plan success; simulated lands {end:.2f} deg for 50; saturated={res.saturated}"
    problem = None
    if abs(end - 50) > 0.5:
        problem = "misses" + ("" if res.saturated else " without saying why")
    return _Returned(res, text, problem)


LONG_RUN_CODE = r"""
import json, math, sys, time
import pin_snake as ps
from pin_snake.trajectory import RampHoldTilt
which = sys.argv[1]
t0 = time.perf_counter()
if which == "pendulum":
    m = ps.ModulatedPendulum(A=32.8, alpha=math.radians(-3.22))
    r = ps.simulate(m, RampHoldTilt(math.radians(1), 0.5, 298.0), 300.0)
elif which == "fixed3":
    m = ps.load("fixed3").subsystem(free=["joint2"])
    r = ps.simulate(m, RampHoldTilt(math.radians(1), 0.5, 298.0), 300.0)
elif which == "lyapunov":
    m = ps.load("fixed3").subsystem(free=["joint2"])
    c = ps.LyapunovController(m, math.radians(50), k=5, k1=1, k2bar=0.2)
    r = ps.simulate(m, c, 300.0, theta0=math.radians(35))
else:
    m = ps.load("hexapod4").subsystem(free=["joint2", "joint3"])
    r = ps.simulate(m, RampHoldTilt(math.radians(1), 0.5, 298.0, n_tilt=2), 300.0)
print(json.dumps({"samples": len(r.t), "events": len(r.events),
                  "wall": time.perf_counter() - t0}))
"""


def _long_runs(ctx: Ctx):
    ctx.watch()
    parts, worst = [], "OK"
    for which in ("pendulum", "fixed3", "lyapunov", "hexapod4"):
        rc, out, err, sec, to, rss, _ = _run_python(
            ctx, [sys.executable, "-c", LONG_RUN_CODE, which], timeout=240
        )
        if to:
            parts.append(f"{which}: killed after {sec:.0f} s")
            worst = "HANG"
            continue
        if rc != 0:
            parts.append(f"{which}: rc {rc} {_last_exception_line(err)[:60]}")
            worst = "TRACEBACK" if "Traceback" in err else worst
            continue
        d = json.loads(out.strip().splitlines()[-1])
        parts.append(f"{which}: RSS {rss:.0f} MB, {sec:.0f} s, {d['events']} events")
        if rss > 1500:
            worst = "HANG" if worst == "OK" else worst
    files = ctx.changes([])
    if files:
        parts.append("[" + "; ".join(files) + "]")
        worst = "FILES" if worst == "OK" else worst
    return worst, "; ".join(parts)


def _plan_tol(plan, tol, ctx):
    return plan(tol=tol).text


def misc_cases() -> list[Case]:
    import numpy as np

    import pin_snake as ps

    S = "API misc"
    nan = math.nan
    P = lambda: Fix.get("pend")  # noqa: E731
    deg = math.radians

    def plan(*a, model=None, **kw):
        m = P() if model is None else model
        args = a if a else (deg(20), deg(50), 4.0)
        p = ps.plan_sigmoid(m, *args, **kw)
        return _Returned(
            p,
            f"Plan success={p.success} status={p.status}: {p.message[:90]}",
            failed=None if p.success else "failed plan",
        )

    def plan_eta(ctx):
        r = plan(eta=(0.3,))
        r.text += (
            f"; params { ({k: round(v, 3) for k, v in r.value.params.items() if 'eta' in k}) }"
        )
        return r

    def subsystem_str(ctx):
        sub = Fix.get("arm").subsystem(free="joint2")
        return _Returned(sub, f"Subsystem free={sub.free_joints}")

    def terms_outside(ctx):
        sub = Fix.get("sub")
        H, F, G = sub.terms(np.array([1.0, 5.0]), np.zeros(2))
        return _Returned(H, f"returned H diag {np.diag(H).round(4).tolist()}")

    def fd_nan(ctx):
        sub = Fix.get("sub")
        return sub.forward_dynamics(np.array([nan, 0.5]), np.zeros(2), np.zeros(2))

    def strict_fail(ctx):
        try:
            p = ps.plan_sigmoid(P(), 0.0, deg(60), 4.0, strict=True)
        except ps.PlanningError as exc:
            raise exc
        except ps.PinSnakeError as exc:
            raise RuntimeError(f"{type(exc).__name__} instead of PlanningError: {exc}") from exc
        return _Returned(p, f"Plan success={p.success}", "no PlanningError")

    def load_path(ctx):
        import importlib.resources as ir

        arm = ps.load(Path(str(ir.files("pin_snake.models") / "data" / "fixed3.urdf")))
        return _Returned(arm, f"{type(arm).__name__} {arm.name}")

    rows = [
        api_case(S, "ps.load(Path(fixed3.urdf))", "Arm", load_path),
        api_case(
            S, "ps.load(binary corrupt.npz)", "ModelError", lambda c: ps.load(c.A / "corrupt.npz")
        ),
        group_case(
            S,
            "ps.load(None) / ps.load(3) / ps.load('FIXED3')",
            "ModelError",
            [
                ("None", lambda c: ps.load(None)),
                ("3", lambda c: ps.load(3)),
                ("'FIXED3'", lambda c: ps.load("FIXED3")),
            ],
        ),
        api_case(
            S, "ps.load('')", "ModelError", lambda c: ps.load(""), weak_if=lambda m: "'.'" in m
        ),
        api_case(
            S,
            "arm.subsystem(free='joint2') (str)",
            "clear error or accept",
            subsystem_str,
            weak_if=lambda m: "'j'" in m,
        ),
        api_case(
            S,
            "arm.subsystem(locked={'joint3': None})",
            "RangeError",
            lambda c: Fix.get("arm").subsystem(free=["joint2"], locked={"joint3": None}),
        ),
        group_case(
            S,
            "sub.terms(q with NaN/inf) x4, (dq with NaN/inf) x4",
            "RangeError",
            _terms_variants(),
        ),
        api_case(
            S,
            "sub.terms(q outside joint range: theta2=5 rad, phi=1 rad)",
            "RangeError or documented",
            terms_outside,
        ),
        api_case(S, "sub.forward_dynamics(q with NaN)", "RangeError", fd_nan),
        api_case(
            S,
            "sub.terms(shape (1,))",
            "RangeError",
            lambda c: Fix.get("sub").terms(np.zeros(1), np.zeros(1)),
        ),
        api_case(
            S,
            "sub.terms('ab', ...)",
            "RangeError/TypeError",
            lambda c: Fix.get("sub").terms("ab", np.zeros(2)),
            accept=(TypeError,),
        ),
        api_case(
            S,
            "ps.plan_sigmoid(pend, 'a', ...)",
            "RangeError",
            lambda c: plan("a", deg(50), 4.0),
        ),
        api_case(S, "ps.plan_sigmoid(pend, ..., eta=(0.3,))", "RangeError", plan_eta),
        api_case(
            S, "ps.plan_sigmoid(pend, ..., n_steps=4)", "RangeError", lambda c: plan(n_steps=4)
        ),
        group_case(
            S,
            "ps.plan_sigmoid(pend, ..., tol=0 / -1 / nan)",
            "RangeError",
            [(f"tol={t}", functools.partial(_plan_tol, plan, t)) for t in (0.0, -1.0, nan)],
        ),
        api_case(
            S,
            "ps.plan_sigmoid(pend, ..., x0=(nan, nan))",
            "RangeError",
            lambda c: plan(x0=(nan, nan)),
        ),
        api_case(
            S,
            "ps.plan_sigmoid(pend(inertia=0.1), ..., friction=-1)",
            "RangeError",
            lambda c: plan(
                model=ps.ModulatedPendulum(A=32.8, alpha=deg(-3.22), inertia=0.1), friction=-1.0
            ),
        ),
        api_case(
            S, "ps.plan_sigmoid(pend, ..., gamma=nan)", "RangeError", lambda c: plan(gamma=nan)
        ),
        api_case(S, "ps.plan_sigmoid('x', ...)", "RangeError", lambda c: plan(model="x")),
        api_case(
            S,
            "ps.plan_sigmoid(..., strict=True) on the failing 0 -> 60 deg move",
            "PlanningError",
            strict_fail,
        ),
        api_case(
            S,
            "hexa.subsystem(free=[joint2, joint3]).pendulum()",
            "RangeError",
            lambda c: Fix.get("hexa").subsystem(free=["joint2", "joint3"]).pendulum(),
        ),
        api_case(
            S,
            "20-link generated arm: load, terms (19 free), pendulum, plan 20->50 deg",
            "valid",
            _arm20_valid,
        ),
        Case(
            S,
            "`20-link arm: ps.simulate(plan) with Effects.ideal()`",
            "lands or reports why",
            _arm20_sim_case,
        ),
        Case(
            S,
            "`300 s runs: pendulum at end stop / fixed3 open loop / fixed3 Lyapunov / hexapod4 "
            "two free`",
            "bounded memory",
            _long_runs,
            slow=True,
        ),
    ]
    return rows


def _arm20_sim_case(ctx: Ctx):
    c = api_case("API misc", "", "lands or reports why", _arm20_sim)
    v, got = c.run(ctx)
    if v == "SILENT" and "saturated=True" in got:
        v = "WEAK"  # it misses, but the result says the drive saturated
    return v, got


# ======================================================================================
# URDF rows
# ======================================================================================
URDF_ROWS = [
    ("not_xml", "ModelError"),
    ("empty_file", "ModelError"),
    ("xml_not_urdf", "ModelError"),
    ("robot_no_links", "ModelError"),
    ("truncated_half", "ModelError"),
    ("link2_no_inertial", "ModelError"),
    ("all_no_inertial", "ModelError"),
    ("link2_mass0", "ModelError"),
    ("link2_mass_neg", "ModelError"),
    ("link2_mass_nan", "ModelError"),
    ("link2_mass_inf", "ModelError"),
    ("link2_mass_abc", "ModelError"),
    ("link2_mass_huge", "ModelError or valid"),
    ("link2_mass_tiny", "ModelError or valid"),
    ("link3_mass0_nogeom", "ModelError"),
    ("link2_inertia_negdiag", "ModelError"),
    ("link2_inertia_indefinite_offdiag", "ModelError"),
    ("link2_inertia_triangle_violation", "ModelError (non-physical)"),
    ("link2_inertia_nan", "ModelError"),
    ("link2_inertia_zero", "valid (point mass) or ModelError"),
    ("link2_com_nan", "ModelError"),
    ("joint2_continuous", "ModelError"),
    ("joint2_prismatic", "ModelError"),
    ("joint3_prismatic", "ModelError"),
    ("tilt_prismatic", "ModelError"),
    ("azimuth_prismatic", "ModelError"),
    ("joint2_floating", "ModelError"),
    ("joint2_planar", "ModelError"),
    ("joint2_fixed", "ModelError"),
    ("no_tilt_joint", "ModelError"),
    ("tilt_x_only", "ModelError"),
    ("no_azimuth", "ModelError"),
    ("no_joint2", "ModelError"),
    ("gap_joint3_as_joint4", "ModelError"),
    ("duplicate_joint_names", "ModelError"),
    ("duplicate_link_names", "ModelError"),
    ("two_parents", "ModelError"),
    ("cycle", "ModelError"),
    ("child_missing_link", "ModelError"),
    ("joint2_axis_zero", "ModelError"),
    ("joint2_axis_nan", "ModelError"),
    ("joint2_axis_x", "ModelError or valid-but-flagged"),
    ("joint2_origin_nan", "ModelError"),
    ("joint2_origin_inf", "ModelError"),
    ("joint2_limit_reversed", "ModelError"),
    ("joint2_limit_equal", "ModelError"),
    ("joint2_limit_missing", "ModelError"),
    ("joint2_limit_nan", "ModelError"),
    ("joint2_limit_wide", "ModelError or valid"),
    ("tilt_limit_huge", "ModelError or valid"),
    ("mesh_missing_file", "ModelError"),
    ("tilt_and_tiltxy", "ModelError"),
    ("hex_no_tilt_y", "ModelError"),
    ("extra_revolute_role", "ModelError"),
]


def urdf_case(name: str, expected: str) -> Case:
    def run(ctx: Ctx):
        import pin_snake as ps
        from pin_snake.errors import PinSnakeError

        expect = expect_code(expected)
        path = ctx.A / "urdf" / f"{name}.urdf"
        ctx.watch()
        with in_case(ctx), captured(ctx.run_root) as box:
            stage, err, tb, text = "load", None, "", ""
            try:
                arm = ps.load(path)
                stage = "use"
                masses = {
                    arm.model.names[j]: round(arm.model.inertias[j].mass, 6)
                    for j in range(1, arm.model.njoints)
                }
                pend = arm.subsystem(free=[arm.passive_joints[0]]).pendulum()
                text = (
                    f"loaded; masses {masses}; pendulum A={pend.A:.4g} "
                    f"alpha={math.degrees(pend.alpha):.4g}deg"
                )
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # noqa: BLE001
                err, tb = exc, traceback.format_exc()
        noise = "(urdfdom printed to stderr)" if box["stderr"].strip() else ""
        warned = box["warned"]
        if err is None:
            got = text
            if expect in ("err", "fail"):
                verdict = "OK" if ("flagged" in expected and warned) else "SILENT"
            else:
                verdict = "OK"
            if warned:
                got += f" [warning: {warned[0][:60]}]"
        else:
            msg = f"{type(err).__name__}: {' '.join(str(err).split())}"
            if not isinstance(err, PinSnakeError):
                verdict = "TRACEBACK"
                got = f"{'load' if stage == 'load' else 'loaded; use'} raised NON-PinSnake {msg}"
                got += _where(tb)
            elif stage == "load":
                verdict, got = "OK", msg + (" " + noise if noise else "")
                if re.search(r"(are|:)\s*$", msg):
                    verdict, got = "WEAK", got + " [the message lists nothing]"
            else:
                verdict = "WEAK" if expect in ("err", "fail") else "OK"
                got = f"loaded; use raised {msg}"
        files = ctx.changes([])
        if files:
            got += " [" + "; ".join(files) + "]"
            verdict = "FILES" if verdict == "OK" else verdict
        return verdict, ctx.show(got)

    return Case("URDF ps.load", f"`ps.load('{name}.urdf')`", expected, run)


# ======================================================================================
# the run
# ======================================================================================
def all_cases(quick: bool) -> list[Case]:
    cases = []
    for text, exp in CLI_ROWS:
        opt = dict(CLI_OPTIONS.get(text, {}))
        cases.append(cli_case("CLI", text, exp, **opt))
    cases += extra_cases(quick)
    cases += generator_cases()
    cases += [urdf_case(n, e) for n, e in URDF_ROWS]
    cases += simulate_cases()
    cases += misc_cases()
    return cases


def _cell(s: str) -> str:
    s = " ".join(str(s).split())
    return s.replace("|", "\\|")


def _trunc(s: str, n: int = GOT_CHARS) -> str:
    s = " ".join(s.split())
    return s if len(s) <= n else s[: n - 3] + "..."


def report(rows: list[Row], skipped: list[Case], sections: list[str], seconds: float) -> str:
    lines = [
        "# Bad-input census: the fuzz review's table, re-run",
        "",
        f"{len(rows)} rows run, {len(skipped)} skipped (--quick), in {seconds:.0f} s. "
        "The 5 property-fuzzing summary rows are not re-run.",
        "",
        "## Counts",
        "",
        "| section | rows | " + " | ".join(VERDICTS) + " | skipped |",
        "|---|---|" + "---|" * len(VERDICTS) + "---|",
    ]
    tot = {v: 0 for v in VERDICTS}
    tot_n = tot_s = 0
    for s in sections:
        rs = [r for r in rows if r.case.section == s]
        sk = sum(c.section == s for c in skipped)
        counts = {v: sum(r.verdict == v for r in rs) for v in VERDICTS}
        for v in VERDICTS:
            tot[v] += counts[v]
        tot_n += len(rs)
        tot_s += sk
        lines.append(
            f"| {s} | {len(rs)} | " + " | ".join(str(counts[v]) for v in VERDICTS) + f" | {sk} |"
        )
    lines.append(
        f"| **total** | **{tot_n}** | "
        + " | ".join(f"**{tot[v]}**" for v in VERDICTS)
        + f" | **{tot_s}** |"
    )
    for s in sections:
        lines += ["", f"## {s}", "", "| input | expected | got | verdict |", "|---|---|---|---|"]
        for r in rows:
            if r.case.section == s:
                v = r.verdict if r.verdict == "OK" else f"**{r.verdict}**"
                lines.append(
                    f"| {_cell(r.case.input)} | {_cell(r.case.expected)} | "
                    f"{_cell(_trunc(r.got, 2 * GOT_CHARS))} | {v} |"
                )
        for c in skipped:
            if c.section == s:
                lines.append(f"| {_cell(c.input)} | {_cell(c.expected)} | (skipped: --quick) | - |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--out", type=Path, help="write the markdown report here")
    parser.add_argument(
        "--section",
        help="comma-separated sections: " + ", ".join(SECTION_KEYS) + " (or the table's names)",
    )
    parser.add_argument(
        "--quick", action="store_true", help="skip the rows that take more than a few seconds"
    )
    parser.add_argument("--match", help="only rows whose input contains this text")
    parser.add_argument("--keep", action="store_true", help="keep the temporary folders")
    args = parser.parse_args(argv)

    sections = list(SECTIONS)
    if args.section:
        wanted = []
        for key in args.section.split(","):
            k = key.strip()
            name = SECTION_KEYS.get(k.lower()) or next(
                (s for s in SECTIONS if s.lower() == k.lower()), None
            )
            if name is None:
                parser.error(f"--section {k!r}: one of {', '.join(SECTION_KEYS)}")
            wanted.append(name)
        sections = [s for s in SECTIONS if s in wanted]

    sys.dont_write_bytecode = True
    os.environ.setdefault("MPLBACKEND", "Agg")
    t_start = time.perf_counter()
    run_root = Path(tempfile.mkdtemp(prefix="pin-snake-census-"))
    (run_root / "cases").mkdir()
    rows: list[Row] = []
    skipped: list[Case] = []
    try:
        scratch = Ctx(run_root, None, 999)
        assets = run_root / "assets"
        build_assets(assets, scratch)
        cases = [c for c in all_cases(args.quick) if c.section in sections]
        if args.match:
            cases = [c for c in cases if args.match in c.input]
        for i, case in enumerate(cases):
            if args.quick and case.slow:
                skipped.append(case)
                continue
            ctx = Ctx(run_root, assets, i)
            t0 = time.perf_counter()
            try:
                verdict, got = case.run(ctx)
            except KeyboardInterrupt:
                raise
            except Exception:  # noqa: BLE001 - a bug of the census, not of pin_snake
                verdict, got = "CENSUS-ERROR", _last_exception_line(traceback.format_exc())
            sec = time.perf_counter() - t0
            rows.append(Row(case, verdict, got, sec))
            print(
                f"[{i + 1:3d}/{len(cases)}] {sec:6.1f} s {verdict:<9} {case.input[:90]}",
                file=sys.stderr,
                flush=True,
            )
            if not args.keep:
                shutil.rmtree(ctx.root, ignore_errors=True)
    finally:
        if not args.keep:
            shutil.rmtree(run_root, ignore_errors=True)
        else:
            print(f"kept {run_root}", file=sys.stderr)
    text = report(rows, skipped, sections, time.perf_counter() - t_start)
    if args.out:
        args.out.write_text(text)
        print(f"wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    counts = {v: sum(r.verdict == v for r in rows) for v in (*VERDICTS, "CENSUS-ERROR")}
    return {"rows": len(rows), "skipped": len(skipped), "counts": counts}


if __name__ == "__main__":
    main()
