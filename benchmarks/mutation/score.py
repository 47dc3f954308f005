"""Score of a mutmut 3 run of the physics kernels, per area and per function.

Run from the folder that holds ``mutants/`` (the clone mutmut ran in):

    python benchmarks/mutation/score.py            # the table
    python benchmarks/mutation/score.py --survivors  # plus the surviving mutants' names

``--merge OTHER_MUTANTS_DIR`` takes a mutant's verdict from OTHER where this run has none or
"no tests"/"survived" there but OTHER killed it (used to combine a run over the survivors of
an earlier run with that run: a mutant killed by fewer tests stays killed with more).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
from collections import Counter, defaultdict

KERNELS = {
    "costate": [
        "pin_snake.planning.optimal.xǁ_OCPǁ_derivatives",
        "pin_snake.planning.optimal.xǁ_OCPǁrhs",
        "pin_snake.planning.optimal.xǁ_OCPǁcontrol",
        "pin_snake.planning.optimal.xǁ_PendulumOCPǁrhs",
    ],
    "pendulum (3.6)": [
        "pin_snake.approximate.xǁModulatedPendulumǁacceleration",
        "pin_snake.approximate.xǁModulatedPendulumǁg",
        "pin_snake.approximate.xǁModulatedPendulumǁsingular_theta",
    ],
    "lyapunov (5.1)/(5.16)": [
        "pin_snake.control.lyapunov.xǁLyapunovControllerǁtilt",
        "pin_snake.control.lyapunov.x_sigmoid_reference",
        "pin_snake.control.lyapunov.xǁLyapunovControllerǁdead_band",
        "pin_snake.control.lyapunov.xǁLyapunovControllerǁinitial_tilt",
    ],
    "servo": [
        "pin_snake.sim.servo.xǁServoMixinǁservo",
    ],
    "brake/stiction": [
        "pin_snake.sim.contacts.xǁContactMixinǁhold_torques",
        "pin_snake.sim.contacts.xǁContactMixinǁcapacity",
        "pin_snake.sim.contacts.xǁContactMixinǁimpulsive_stop",
        "pin_snake.sim.contacts.xǁContactMixinǁbrake_action",
        "pin_snake.sim.engine.xǁ_Phaseǁset_friction",
        "pin_snake.sim.events.xǁEventMixinǁfind_event",
        "pin_snake.sim.events.xǁEventMixinǁapply_event",
    ],
}
# the same kernels before the simulator became the package pin_snake.sim (commit 03c0c81)
OLD = {
    "pin_snake.sim.servo.xǁServoMixinǁ": "pin_snake.simulate.xǁ_Runǁ",
    "pin_snake.sim.contacts.xǁContactMixinǁ": "pin_snake.simulate.xǁ_Runǁ",
    "pin_snake.sim.events.xǁEventMixinǁ": "pin_snake.simulate.xǁ_Runǁ",
    "pin_snake.sim.engine.xǁ_Phaseǁ": "pin_snake.simulate.xǁ_Phaseǁ",
}
for _funcs in KERNELS.values():
    for _f in list(_funcs):
        for _new, _old in OLD.items():
            if _f.startswith(_new):
                _funcs.append(_old + _f[len(_new) :])
STATUS = {
    1: "killed",
    3: "killed",
    0: "survived",
    5: "no tests",
    33: "no tests",
    36: "timeout",
    24: "timeout",
    -24: "timeout",
    152: "timeout",
    255: "timeout",
}


def verdicts(folder: str) -> dict[str, str]:
    out = {}
    for f in glob.glob(os.path.join(folder, "**", "*.meta"), recursive=True):
        with open(f) as fh:
            for k, code in json.load(fh)["exit_code_by_key"].items():
                out[k] = "not checked" if code is None else STATUS.get(code, f"other({code})")
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mutants", default="mutants")
    ap.add_argument("--merge", action="append", default=[])
    ap.add_argument("--survivors", action="store_true")
    a = ap.parse_args()
    v = verdicts(a.mutants)
    for other in a.merge:
        for k, s in verdicts(other).items():
            if v.get(k) in (None, "not checked") or (s == "killed" and v[k] != "killed"):
                v[k] = s
    rows, total, surv = [], Counter(), defaultdict(list)
    for area, funcs in KERNELS.items():
        c = Counter()
        for k, s in v.items():
            if k.rsplit("__mutmut_", 1)[0] in funcs:
                c[s] += 1
                if s != "killed":
                    surv[area].append((k, s))
        total.update(c)
        rows.append((area, c))
    rows.append(("total", total))
    print(
        f"{'area':24s} {'killed':>7s} {'total':>6s} {'share':>6s} {'surv':>5s} {'t/o':>4s}"
        f" {'no tests':>8s} {'unchecked':>9s}"
    )
    for area, c in rows:
        n = sum(c.values())
        share = f"{100 * c['killed'] / n:5.1f}%" if n else "  -  "
        print(
            f"{area:24s} {c['killed']:7d} {n:6d} {share:>6s} {c['survived']:5d} "
            f"{c['timeout']:4d} {c['no tests']:8d} {c['not checked']:9d}"
        )
    if a.survivors:
        for area, items in surv.items():
            print(f"\n[{area}]")
            for k, s in sorted(
                items, key=lambda x: (x[0].rsplit("__mutmut_", 1)[0], int(x[0].rsplit("_", 1)[1]))
            ):
                print(f"  {s:10s} {k}")


if __name__ == "__main__":
    main()
