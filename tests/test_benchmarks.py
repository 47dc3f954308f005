"""benchmarks/bench_issue14.py runs (--quick) and prints a well-formed table (issue 14).

Structure only: every row has our time, the peer's and a finite, positive ratio (or says why
it was skipped).  Never the speed itself: timings on a shared machine are not test material.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pytest

from .conftest import REPO

COLUMNS = ["work", "ours", "time", "peer", "time", "ratio ours/peer", "target", "met?", "note"]


@pytest.fixture(scope="module")
def quick():
    pytest.importorskip("numba")
    pytest.importorskip("mujoco")
    path = os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p)
    env = {**os.environ, "PYTHONPATH": path}  # this checkout's pin_snake
    r = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "bench_issue14.py"), "--quick", "--json", "-"],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
        cwd=REPO,
    )
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-4000:]
    return json.loads(r.stdout), r.stderr


def _cells(line: str) -> list[str]:
    assert line.startswith("|") and line.endswith("|"), line
    return [c.strip() for c in line[1:-1].split(" | ")]


def test_table_structure(quick):
    result, printed = quick
    lines = result["table"].splitlines()
    assert _cells(lines[0]) == COLUMNS
    assert set(lines[1].replace("|", "")) == {"-"}
    assert len(lines) == 2 + len(result["rows"])
    for line, row in zip(lines[2:], result["rows"], strict=True):
        assert len(_cells(line)) == len(COLUMNS)
        assert _cells(line)[0] == row["work"]
    assert result["table"] in printed  # the Markdown is what was printed
    works = " ".join(r["work"] for r in result["rows"])
    for what in ("sigmoid plan", "certificate", "optimal control", "simulation"):
        assert what in works


def test_every_ratio_finite_and_positive(quick):
    result, _ = quick
    for row in result["rows"]:
        if row["skipped"]:
            assert row["note"] and row["ratio"] is None  # says why
            continue
        for key in ("ours_s", "peer_s", "ratio"):
            assert math.isfinite(row[key]) and row[key] > 0, (key, row)
        assert math.isclose(row["ratio"], row["ours_s"] / row["peer_s"])
        if row["target_max"] is None:
            assert row["target"] == "-" and row["met"] is None
        else:
            assert row["met"] == (row["ratio"] <= row["target_max"])


def test_same_answers(quick):
    """The peers solve the same problems: the numba plan finds the planner's root with
    sensitivities that match central differences, MuJoCo M1 follows the ideal simulator, a
    crocoddyl environment that ran passed the aba check."""
    d = quick[0]["details"]
    assert d["issue14_sigmoid"]["max_param_deviation_rad"] < 1e-8
    assert d["issue14_sigmoid"]["sensitivity_vs_central_differences"] < 1e-6
    assert d["issue14_simulate"]["agreement"]["m1_vs_ideal_deg"] < 1e-6
    opt = d["issue14_optimal"]
    if "croc_env" in opt:
        assert opt["croc_env"]["check"]["ok"]
        assert all(not t["check"]["ok"] for t in opt["tried"][:-1] if t.get("check"))
