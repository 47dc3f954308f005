"""`pin-snake demo`: the main job, end to end (quick mode)."""

from __future__ import annotations

import json
from pathlib import Path

from pin_snake.cli import main


def test_demo_quick_deploys_corrects_and_folds(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--quick", "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    names = [r["phase"] for r in d["table"]]
    assert names[0] == "deploy joint2" and "concurrent joint2+joint3" in names
    assert names[-1] in ("contract joint2", "seat joint2 on its stop")
    rows = d["table"]
    for k, row in enumerate(rows):
        assert row["brake_events"] >= 1 and row["max_tilt_deg"] < 5.0
        fix = ("correct", "seat")
        later = {j for r in rows[k + 1 :] if r["phase"].startswith(fix) for j in r["links"]}
        corrected = rows[k + 1]["phase"].startswith(fix) if k + 1 < len(rows) else False
        if not (corrected and set(row["links"]) & later):  # a stage's last word on its links
            assert max(abs(e) for e in row["error_deg"]) < 0.5, row
    assert max(abs(e) for e in d["summary"]["final_fold_error_deg"]) < 0.5
    for key in ("result", "playback", "joints_png", "tilt_png"):
        assert Path(d["files"][key]).stat().st_size > 10_000
    # the concurrent phase was checked against its prediction
    assert d["summary"]["simulated_s"] > 30
