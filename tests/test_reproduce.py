"""`pin-snake reproduce --quick`: every figure of issue 7's list is in the report, finite,
with its PNG; the comparison table is written."""

from __future__ import annotations

import json
import re
from pathlib import Path

from pin_snake.cli import main
from pin_snake.reproduce import FIGURES

LISTED = [
    "fig3-2",
    "fig4-1",
    "fig4-3",
    "fig4-4",
    "fig4-5",
    "fig4-8",
    "fig4-9",
    "fig5-1",
    "fig5-2",
    "fig5-3",
    "fig5-4",
    "fig5-5",
    "fig5-8",
    "fig5-9",
    "fig6-2",
    "fig6-3",
    "fig6-4",
    "fig6-5",
    "fig6-8",
    "fig6-9",
    "ctrl3-3",
]


def test_reproduce_quick_writes_every_figure(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--quick", "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["finite"] and set(LISTED) <= set(d["figures"]) == set(FIGURES)
    rep = json.loads((out / "report.json").read_text())
    for fig in LISTED:
        e = rep["figures"][fig]
        assert e["numbers"], fig
        assert Path(e["png"]).stat().st_size > 5_000, fig
    comps = rep["comparisons"]
    assert len(comps) >= 20 and all(c["why"] for c in comps)
    md = (out / "report.md").read_text()
    rows = re.findall(r"^\| (?:fig\d-\d|4\.1) ", md, re.M)
    assert len(rows) == len(comps)
    # the frame of the figures (issue 11): no row blames the quarter turn, and the moves from
    # the fold (Fig. 4-3, 6.1.1) have numbers of ours beside the thesis's
    assert not [c for c in comps if "quarter" in c["why"]]
    for c in comps:
        if c["figure"] in ("fig4-3", "fig6-2", "fig4-8", "fig4-9", "fig5-4", "fig5-5"):
            assert c["ours"] is not None and c["difference"] is not None, c
    fig43 = [c for c in comps if c["figure"] == "fig4-3" and c["quantity"].endswith("pendulum")]
    assert [round(x, 2) for x in fig43[0]["ours"]] == [1.10, -1.56]
