"""Run a list of independent tasks serially or on Dask, with a resumable parquet store.

A sweep is a list of picklable task specs (frozen dataclasses with a unique ``task_id``) and
a pure function ``fn(spec) -> row``, a dict of floats, ints, bools and strings.  Every random
draw of a task comes from its spec (its ``seed`` field, made by :func:`task_seeds` from one
sweep seed), so a task gives the same row wherever and in whatever order it runs, and the
serial and the distributed sweep are equal exactly.

The store (``store=PATH``) is a folder of parquet files, one per ``chunk`` of finished rows,
each written to a scratch name and renamed, so an interrupted sweep leaves only whole chunks;
run again, it reads the done task ids and runs only the others.  ``sweep.json`` beside the
chunks names the sweep (a digest of its task list and function): a store made by another sweep
is refused, not mixed in.

The progress bar is our own (:class:`_Bar`, on stderr): dask.distributed's ``progress``
blocks until every future is done, but the loop here must write each chunk as it completes,
and tqdm would be one more dependency for a line of text.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DataError, RangeError

__all__ = ["SweepResult", "run_sweep", "task_seeds", "check_scheduler", "read_store"]

#: a scheduler address: a protocol URL (tcp://host:port, tls://, ucx://, ws://, wss://,
#: inproc://) or host:port
_ADDRESS = re.compile(
    r"^((tcp|tls|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?|inproc://\S+|[\w.\-]+:\d{1,5})$"
)
_META = "sweep.json"


@dataclass
class SweepResult:
    """A finished sweep.

    Attributes:
        rows: one row per task, in the order of the tasks (each with its ``task_id``).
        ran: tasks run by this call; skipped: tasks read back from the store.
        wall_s: wall time of this call [s]; scheduler: ``"serial"``, ``"local"`` or the
            address; n_workers: the Dask workers (1 serially).
    """

    rows: list[dict]
    ran: int
    skipped: int
    wall_s: float
    scheduler: str
    n_workers: int = 1
    store: str | None = None
    meta: dict = field(default_factory=dict)


def task_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent 32-bit seeds from one sweep seed (``SeedSequence(seed).spawn(n)``).

    Task ``i`` gets the same seed for a given ``(seed, n)``, wherever it runs.
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise RangeError(f"seed {seed!r} must be an integer >= 0")
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(int(seed)).spawn(n)]


def check_scheduler(scheduler) -> str:
    """``"serial"``, ``"local"`` (also for None) or a scheduler address, else a RangeError."""
    if scheduler is None or scheduler == "local":
        return "local"
    if scheduler == "serial":
        return "serial"
    if hasattr(scheduler, "submit") and hasattr(scheduler, "scheduler_info"):
        return "client"
    if isinstance(scheduler, str) and _ADDRESS.match(scheduler):
        return scheduler
    raise RangeError(
        f"scheduler {scheduler!r}: give 'serial', 'local' or an address such as "
        "tcp://127.0.0.1:8786 or 127.0.0.1:8786"
    )


def _digest(tasks: Sequence, fn: Callable) -> str:
    h = hashlib.sha256(f"{fn.__module__}.{fn.__qualname__}".encode())
    for t in tasks:
        h.update(repr(t).encode())
    return h.hexdigest()[:16]


def _task_ids(tasks: Sequence) -> list[str]:
    ids = []
    for t in tasks:
        if not dataclasses.is_dataclass(t) or not hasattr(t, "task_id"):
            raise RangeError(f"task {t!r} is not a dataclass with a task_id field")
        ids.append(str(t.task_id))
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise RangeError(f"task_id {dup!r} appears more than once; each task needs its own")
    return ids


def _open_store(store: Path, digest: str, n: int) -> None:
    """Make the store folder (or check that it is this sweep's), or a one-line DataError."""
    if store.exists() and not store.is_dir():
        raise DataError(f"store {store} exists and is not a folder")
    meta = store / _META
    if meta.exists():
        try:
            old = json.loads(meta.read_text())
        except (OSError, ValueError) as exc:
            raise DataError(f"store {store}: cannot read {_META} ({exc})") from exc
        if old.get("digest") != digest:
            raise DataError(
                f"store {store} holds another sweep (digest {old.get('digest')}, this one "
                f"{digest}); give a new folder"
            )
        return
    if store.exists() and any(store.glob("*.parquet")):
        raise DataError(f"store {store} holds parquet files but no {_META}; give a new folder")
    try:
        store.mkdir(parents=True, exist_ok=True)
        tmp = store / f".{_META}.{os.getpid()}"
        tmp.write_text(json.dumps({"digest": digest, "tasks": n}))
        tmp.replace(meta)
    except OSError as exc:
        raise DataError(f"store {store}: cannot write there ({exc.strerror or exc})") from exc


def read_store(store) -> list[dict]:
    """Every row saved in the store folder (chunk order; empty if there is none)."""
    import pyarrow.parquet as pq

    rows: list[dict] = []
    for part in sorted(Path(store).glob("part-*.parquet")):
        rows.extend(pq.read_table(part).to_pylist())
    return rows


def _write_chunk(store: Path, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    name = f"part-{time.time_ns():020d}-{os.getpid()}"
    tmp = store / f".{name}.tmp"
    pq.write_table(pa.Table.from_pylist(rows), tmp)
    tmp.replace(store / f"{name}.parquet")


class _Bar:
    """A one-line text progress bar on stderr (nothing if ``enabled`` is false)."""

    def __init__(self, total: int, done: int, enabled: bool, label: str):
        self.total, self.done, self.enabled, self.label = total, done, enabled, label
        self.t0 = time.perf_counter()
        self.show()

    def step(self, k: int = 1) -> None:
        self.done += k
        self.show()

    def show(self) -> None:
        if not self.enabled or self.total == 0:
            return
        frac = self.done / self.total
        bar = "#" * int(30 * frac)
        dt = time.perf_counter() - self.t0
        sys.stderr.write(
            f"\r{self.label} [{bar:<30}] {self.done}/{self.total} {frac:4.0%} {dt:6.0f} s"
        )
        if self.done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


class _Flusher:
    """Collects finished rows and writes them to the store every ``chunk`` rows."""

    def __init__(self, store: Path | None, chunk: int):
        self.store, self.chunk, self.buffer, self.rows = store, chunk, [], []

    def add(self, row: dict) -> None:
        self.rows.append(row)
        self.buffer.append(row)
        if len(self.buffer) >= self.chunk:
            self.flush()

    def flush(self) -> None:
        if self.store is not None and self.buffer:
            _write_chunk(self.store, self.buffer)
        self.buffer = []


def _call(fn: Callable, spec) -> dict:
    """``fn(spec)`` with the task's id added (runs on the worker)."""
    row = {k: v.item() if isinstance(v, np.generic) else v for k, v in fn(spec).items()}
    row["task_id"] = str(spec.task_id)
    return row


def _run_dask(client, fn, todo, out: _Flusher, bar: _Bar) -> None:
    from dask.distributed import as_completed

    futures = [client.submit(_call, fn, spec, pure=False) for spec in todo]
    try:
        for fut in as_completed(futures):
            out.add(fut.result())
            bar.step()
    finally:
        out.flush()
        for f in futures:
            f.cancel()


def _client(kind: str, scheduler, n_workers: int, processes: bool):
    """The Dask client for ``kind`` and whatever must be closed after (cluster, client)."""
    from dask.distributed import Client, LocalCluster

    if kind == "client":
        return scheduler, ()
    if kind == "local":
        cluster = LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=processes,
            dashboard_address=":0",
        )
        client = Client(cluster)
        return client, (client, cluster)
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise DataError(f"scheduler {scheduler}: cannot connect ({exc})") from exc
    return client, (client,)


def run_sweep(
    tasks: Sequence,
    fn: Callable[[object], dict],
    *,
    scheduler=None,
    n_workers: int = 2,
    store=None,
    progress: bool = True,
    chunk: int = 50,
    processes: bool = True,
    label: str = "sweep",
) -> SweepResult:
    """Run ``fn`` on every task, serially or on Dask, saving finished rows to ``store``.

    Args:
        tasks: frozen dataclasses, each with a unique ``task_id``; picklable.
        fn: a pure, picklable (module-level) function ``spec -> dict`` of scalars.
        scheduler: ``"serial"`` (this process), ``None`` or ``"local"`` (a
            ``dask.distributed.LocalCluster`` of ``n_workers`` one-thread workers), a scheduler
            address (``tcp://host:port``) of an existing cluster, or a ``dask.distributed.Client``.
        n_workers: workers of the local cluster (>= 1).
        store: a folder for the parquet chunks (None: nothing saved).  A store from an
            interrupted run of the same sweep is resumed: its tasks are not run again.
        progress: show a progress bar on stderr.
        chunk: rows per parquet file (>= 1).
        processes: the local cluster's workers are processes (False: threads, for tests).
        label: the progress bar's label.

    Returns:
        A :class:`SweepResult`; its ``rows`` are in the order of ``tasks``.
    """
    kind = check_scheduler(scheduler)
    for name, v in (("n_workers", n_workers), ("chunk", chunk)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
            raise RangeError(f"{name} {v!r} must be an integer >= 1")
    ids = _task_ids(tasks)
    t0 = time.perf_counter()
    path = None if store is None else Path(store)
    done: dict[str, dict] = {}
    if path is not None:
        _open_store(path, _digest(tasks, fn), len(tasks))
        wanted = set(ids)
        done = {r["task_id"]: r for r in read_store(path) if r["task_id"] in wanted}
    todo = [t for t, i in zip(tasks, ids, strict=True) if i not in done]
    out = _Flusher(path, int(chunk))
    bar = _Bar(len(tasks), len(done), progress, label)
    workers = 1
    if todo and kind == "serial":
        try:
            for spec in todo:
                out.add(_call(fn, spec))
                bar.step()
        finally:
            out.flush()
    elif todo:
        client, closers = _client(kind, scheduler, int(n_workers), processes)
        try:
            workers = len(client.scheduler_info().get("workers", {})) or int(n_workers)
            _run_dask(client, fn, todo, out, bar)
        finally:
            for c in closers:
                c.close()
    by_id = {**done, **{r["task_id"]: r for r in out.rows}}
    return SweepResult(
        rows=[by_id[i] for i in ids],
        ran=len(out.rows),
        skipped=len(done),
        wall_s=time.perf_counter() - t0,
        scheduler=kind if kind != "client" else "client",
        n_workers=workers,
        store=None if path is None else str(path),
    )
