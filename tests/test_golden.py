"""Golden outputs (issue 13, Part 1): a set of plans and simulations pinned to every digit in
tests/golden/fast.json, so a restructuring that changes any number fails here.  After a change
that is meant to move the numbers, re-pin with ``python scripts/golden.py --write`` and say why
in the commit.  The slow set (demo, reproduce --quick) is ``scripts/golden.py --slow --check``."""

from __future__ import annotations

import importlib.util
import json

from .conftest import REPO


def test_golden_outputs_are_unchanged_to_the_digit():
    spec = importlib.util.spec_from_file_location("golden", REPO / "scripts" / "golden.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    pinned = json.loads((REPO / "tests" / "golden" / "fast.json").read_text())
    diffs = mod._diff(pinned, json.loads(json.dumps(mod.fast())))
    assert not diffs, "\n".join(diffs)
