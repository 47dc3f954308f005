"""pin_snake.sweeps: Dask against serial, the resumable parquet store, seeds, bad input."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

pytest.importorskip("dask.distributed")
pytest.importorskip("pyarrow")

from pin_snake import sweeps  # noqa: E402
from pin_snake.cli import main  # noqa: E402
from pin_snake.errors import DataError, RangeError  # noqa: E402

#: the resume test's interruption: the call number that raises (0: never), and the count
_FLAKY = {"fail_at": 0, "calls": 0}


def same(a: list[dict], b: list[dict]) -> bool:
    """Rows equal exactly, NaN equal to NaN (a plan that did not converge has no max tilt)."""

    def key(v):
        return "nan" if isinstance(v, float) and math.isnan(v) else v

    return [{k: key(v) for k, v in r.items()} for r in a] == [
        {k: key(v) for k, v in r.items()} for r in b
    ]


class _Interrupted(Exception):
    pass


def flaky_cell(task):
    """run_convergence, raising at call ``_FLAKY["fail_at"]`` (the interruption)."""
    _FLAKY["calls"] += 1
    if _FLAKY["calls"] == _FLAKY["fail_at"]:
        raise _Interrupted
    return sweeps.run_convergence(task)


@pytest.fixture(scope="module")
def client():
    """One two-process LocalCluster for the module (its startup is the slow part)."""
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_local_cluster_equals_serial_convergence():
    """A 3 x 3 convergence map (pendulum and exact sigmoid) on a fresh two-worker LocalCluster
    gives the serial rows exactly."""
    tasks = sweeps.convergence_tasks(3, planners=["pendulum", "exact"])
    assert len(tasks) == 12
    serial = sweeps.run_sweep(tasks, sweeps.run_convergence, scheduler="serial", progress=False)
    dist = sweeps.run_sweep(
        tasks, sweeps.run_convergence, scheduler="local", n_workers=2, progress=False
    )
    assert dist.n_workers == 2 and dist.ran == 12
    assert same(dist.rows, serial.rows)
    # an independent plan of one cell agrees with the row
    import pin_snake as ps

    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})
    p = ps.plan_sigmoid(sub, 0.0, math.pi, 4.0, max_tilt=math.radians(5.0))
    row = next(r for r in serial.rows if r["task_id"] == "exact/0/2")
    assert row["success"] == p.success and row["status"] == p.status


def test_robustness_on_worker_processes_equals_serial(client):
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids  # real worker processes
    tasks = sweeps.robustness_tasks(2, seed=7, strategies=["sigmoid"], levels=(0.2,))
    serial = sweeps.run_sweep(tasks, sweeps.run_robustness, scheduler="serial", progress=False)
    dist = sweeps.run_sweep(tasks, sweeps.run_robustness, scheduler=client, progress=False)
    assert same(dist.rows, serial.rows)
    a, b = serial.rows
    assert a["seed"] != b["seed"] and a["final_error_deg"] != b["final_error_deg"]


def test_interrupted_sweep_resumes_only_the_rest(tmp_path):
    tasks = sweeps.convergence_tasks(4, planners=["pendulum"])  # 12 fast cells
    whole = sweeps.run_sweep(tasks, flaky_cell, scheduler="serial", progress=False)
    store = tmp_path / "store"
    _FLAKY.update(fail_at=8, calls=0)
    with pytest.raises(_Interrupted):
        sweeps.run_sweep(
            tasks, flaky_cell, scheduler="serial", store=store, chunk=3, progress=False
        )
    saved = sweeps.read_store(store)
    assert [r["task_id"] for r in saved] == [t.task_id for t in tasks[:7]]  # 2 chunks + rest
    (store / ".part-junk.tmp").write_bytes(b"half a file")  # a write cut off: ignored
    _FLAKY.update(fail_at=0, calls=0)
    res = sweeps.run_sweep(
        tasks, flaky_cell, scheduler="serial", store=store, chunk=3, progress=False
    )
    assert (res.ran, res.skipped, _FLAKY["calls"]) == (5, 7, 5)
    assert same(res.rows, whole.rows)
    again = sweeps.run_sweep(tasks, flaky_cell, scheduler="serial", store=store, progress=False)
    assert (again.ran, again.skipped) == (0, 12) and same(again.rows, whole.rows)
    # another sweep's task list is refused, not mixed in
    with pytest.raises(DataError, match="another sweep"):
        sweeps.run_sweep(tasks[:5], flaky_cell, scheduler="serial", store=store, progress=False)


def test_resume_on_the_cluster(client, tmp_path):
    tasks = sweeps.convergence_tasks(3, planners=["pendulum"])
    store = tmp_path / "s"
    first = sweeps.run_sweep(
        tasks, sweeps.run_convergence, scheduler=client, store=store, chunk=2, progress=False
    )
    again = sweeps.run_sweep(
        tasks, sweeps.run_convergence, scheduler=client, store=store, progress=False
    )
    assert (again.ran, again.skipped) == (0, 6) and same(again.rows, first.rows)


def test_seeds_are_spawned_and_shared_across_cells():
    s = sweeps.task_seeds(3, 4)
    ref = [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(3).spawn(4)]
    assert s == ref and len(set(s)) == 4 and s != sweeps.task_seeds(4, 4)
    tasks = sweeps.robustness_tasks(4, seed=3)
    assert len(tasks) == 4 * len(sweeps.STRATEGIES) * 3
    by_cell = {}
    for t in tasks:
        by_cell.setdefault((t.strategy, t.error), []).append(t.seed)
    assert all(v == s for v in by_cell.values())  # common random numbers
    t = tasks[0]
    assert sweeps.run_robustness(t) == sweeps.run_robustness(t)


def test_intermittent_task_plans_with_the_plants_friction():
    """The robustness study's intermittent run at 0 % plant error (hexapod4, (90, 60) -> (10,
    120) deg, one check at 4.77 s) under plain Effects(), planned with the plant's per-joint
    viscous friction (0.657, 0.266 N m s).  It lands 3.60 deg off (joint 2 short): Coulomb
    friction, stiction and the hose, which no plan models (with only the per-joint viscous
    friction it lands within 0.5 deg).  Planned with one b_v = 0.2 at both links it missed
    by 20.6 deg.  The run is deterministic; 0.05 deg is under one encoder count (0.09 deg),
    so a different reading at the check, or another planning friction, fails it."""
    from pin_snake.sweeps.tasks import RobustnessTask, _hexapod

    _, _, pp = _hexapod()
    assert pp.params["friction"] == pytest.approx({"joint2": 0.65688, "joint3": 0.26647}, abs=1e-5)
    row = sweeps.run_robustness(RobustnessTask("i0", "intermittent", 0.0, 0))
    assert row["final_error_deg"] == pytest.approx(3.6042, abs=0.05)
    assert row["settled"] and not row["fault"] and row["max_tilt_deg"] < 2.5


def test_table_and_binomial_interval():
    lo, hi = sweeps.binomial_interval(0, 20)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** (1 / 20), rel=1e-9)
    lo, hi = sweeps.binomial_interval(20, 20)
    assert hi == 1.0 and lo == pytest.approx(0.025 ** (1 / 20), rel=1e-9)
    rows = [
        {"strategy": "s", "error": 0.1, "final_error_deg": e, "settled": st, "fault": f}
        for e, st, f in [
            (0.05, True, False),
            (0.05, False, False),
            (0.05, True, True),
            (0.3, True, False),
        ]
    ]
    (cell,) = sweeps.robustness_table(rows)
    assert cell["runs"] == 4 and cell["faults"] == 1 and cell["settled"] == 3
    assert cell["success_0.1deg"]["k"] == 1 and cell["success_0.5deg"]["k"] == 2
    assert "| s | 10 % | 4 | 25 % [" in sweeps.robustness_markdown([cell])


def test_bad_input(tmp_path):
    tasks = sweeps.convergence_tasks(2, planners=["pendulum"])
    for bad in ("foo", "http://x:1", "tcp://", 3):
        with pytest.raises(RangeError, match="scheduler"):
            sweeps.run_sweep(tasks, sweeps.run_convergence, scheduler=bad)
    with pytest.raises(RangeError, match="chunk 0"):
        sweeps.run_sweep(tasks, sweeps.run_convergence, scheduler="serial", chunk=0)
    with pytest.raises(RangeError, match="more than once"):
        sweeps.run_sweep(tasks + tasks[:1], sweeps.run_convergence, scheduler="serial")
    with pytest.raises(RangeError, match="runs 0"):
        sweeps.robustness_tasks(0)
    with pytest.raises(RangeError, match="seed -1"):
        sweeps.task_seeds(-1, 3)
    afile = tmp_path / "f"
    afile.write_text("")
    with pytest.raises(DataError, match="not a folder"):
        sweeps.run_sweep(tasks, sweeps.run_convergence, scheduler="serial", store=afile)
    assert sweeps.check_scheduler("tcp://10.0.0.2:8786") == "tcp://10.0.0.2:8786"
    assert sweeps.check_scheduler("node7:8786") == "node7:8786"


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--runs", "0"], "--runs 0 must be >= 1"),
        (["--scheduler", "ftp://x"], "scheduler 'ftp://x'"),
        (["--workers", "0"], "--workers 0"),
        (["--store", "FILE"], "is not a folder"),
    ],
)
def test_cli_bad_input_is_one_line(argv, needle, tmp_path, capsys):
    argv = [str(tmp_path / "f") if a == "FILE" else a for a in argv]
    (tmp_path / "f").write_text("")
    assert main(["sweep", "roa", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err


def test_cli_convergence_serial_writes_json_and_md(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        [
            "sweep",
            "convergence",
            "--runs",
            "2",
            "--scheduler",
            "serial",
            "--no-progress",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert code == 0
    got = json.loads(capsys.readouterr().out)
    assert got["tasks"] == 2 * len(sweeps.CONVERGENCE_PLANNERS) and got["ran"] == got["tasks"]
    direct = sweeps.convergence(2, scheduler="serial", progress=False)[1]
    assert got["summary"]["solved_fraction"] == direct
    assert json.loads((out / "convergence.json").read_text())["summary"] == got["summary"]
    assert "| pendulum |" in (out / "convergence.md").read_text()
