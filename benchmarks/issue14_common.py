"""Shared pieces of the issue-14 benchmarks: the moves, the timers and the table's rows.

Every row of ``bench_issue14.py`` compares one of pin_snake's timings with a peer's, both
measured in the same run: the ratio is ours / peer (a time ratio; below 1 means pin_snake is
faster), and the target is a bound on that ratio (issue 14).
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import asdict, dataclass, field

import pin_snake as ps

#: the move of bench_planning and Fig. 4-1: fixed3, link 2, joint 3 at 30 deg, 20 -> 50 deg in
#: 4 s (the sigmoid with eta = 0.33/0.67)
THETA0, THETAF, TF = math.radians(20.0), math.radians(50.0), 4.0
JOINT3 = math.radians(30.0)


def fig41_subsystem():
    """fixed3 with link 2 free and joint 3 locked at 30 deg (azimuth locked at 0)."""
    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": JOINT3})


@dataclass
class Timing:
    """Wall times of repeated calls [s]: the minimum and the median."""

    best: float
    median: float
    samples: list = field(default_factory=list)


def timed(fn, repeat: int, inner: int = 1) -> tuple[Timing, object]:
    """Time ``fn`` ``repeat`` times (each the mean of ``inner`` calls); (Timing, last result)."""
    out = None
    samples = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        for _ in range(inner):
            out = fn()
        samples.append((time.perf_counter() - t0) / inner)
    return Timing(min(samples), statistics.median(samples), samples), out


@dataclass
class Row:
    """One row of the table: our time against a peer's, the ratio ours / peer, the target.

    Attributes:
        work: what is timed (the issue's row and the case).
        ours: what of pin_snake is timed; ours_s: its time [s] (the median of the repeats).
        peer: the peer; peer_s: its time [s] (median).
        target_max: the issue's bound on the ratio (None: it sets none).
        note: minima, accuracies, versions; or why the row was skipped.
        skipped: the peer could not be measured here (no ratio).
        ratio: ours_s / peer_s (None when skipped), set from the times.
        target: the bound as text, e.g. "<= 5" ("-" when there is none).
        met: whether the ratio meets the target (None: no target, or skipped).
    """

    work: str
    ours: str
    ours_s: float | None
    peer: str
    peer_s: float | None
    target_max: float | None = None
    note: str = ""
    skipped: bool = False
    ratio: float | None = None
    target: str = "-"
    met: bool | None = None

    def __post_init__(self):
        if not self.skipped and self.ours_s and self.peer_s:
            self.ratio = self.ours_s / self.peer_s
        if self.target_max is not None:
            self.target = f"<= {self.target_max:g}"
            if self.ratio is not None:
                self.met = bool(self.ratio <= self.target_max)

    def as_dict(self) -> dict:
        """The row as a JSON-ready dict."""
        return asdict(self)


def skipped(work: str, ours: str, peer: str, why: str, ours_s: float | None = None) -> Row:
    """A row whose peer could not be measured here, with the reason (and our time, if any)."""
    return Row(work, ours, ours_s, peer, None, note=why, skipped=True)


def fmt_time(s: float | None) -> str:
    """A time [s] in a unit that suits it (us, ms or s)."""
    if s is None:
        return "-"
    if s < 1e-3:
        return f"{1e6 * s:.3g} us"
    if s < 1.0:
        return f"{1e3 * s:.3g} ms"
    return f"{s:.3g} s"


def markdown(rows: list[Row]) -> str:
    """The rows as a Markdown table (ratio = ours / peer, both from this run)."""
    lines = [
        "| work | ours | time | peer | time | ratio ours/peer | target | met? | note |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = "skipped" if r.skipped else f"{r.ratio:.3g}"
        met = "-" if r.met is None else ("yes" if r.met else "**no**")
        lines.append(
            f"| {r.work} | {r.ours} | {fmt_time(r.ours_s)} | {r.peer} | {fmt_time(r.peer_s)} "
            f"| {ratio} | {r.target} | {met} | {r.note.replace('|', '/')} |"
        )
    return "\n".join(lines)
