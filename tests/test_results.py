"""The result types of issue 13 (frozen dataclasses with a mapping view), the one JSON
conversion, and the CLI's run/render split."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import math

import numpy as np
import pytest

from pin_snake import reports
from pin_snake._json import dumps_line, float_default, to_plain
from pin_snake._record import OMIT_NONE, Record
from pin_snake.analysis import controllability as C
from pin_snake.analysis.lyapunov import ClosedLoop, appendix_e_level, verify_vdot

D = math.radians


@dataclasses.dataclass(frozen=True)
class _R(Record):
    a: int
    b: float | None = dataclasses.field(default=None, metadata=OMIT_NONE)


def test_record_is_a_read_only_mapping():
    r = _R(1)
    assert r["a"] == 1 and r.keys() == ["a"] and "b" not in r and r.get("b", 7) == 7
    with pytest.raises(KeyError):
        r["b"]
    assert dict(r) == {"a": 1} == r.as_dict() == {**r}
    r2 = _R(1, 2.5)
    assert r2.keys() == ["a", "b"] and dict(r2.items()) == {"a": 1, "b": 2.5}
    assert r2.values() == [1, 2.5]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r2.a = 3


def test_to_plain_and_float_default():
    x = {1: np.float64(2.5), "v": np.arange(2), "t": (np.int64(3), math.inf), "b": np.bool_(1)}
    assert to_plain(x) == {"1": 2.5, "v": [0, 1], "t": [3, None], "b": True}
    assert dumps_line({"a": [1.0]}) == '{"a": [1.0]}\n'
    y = float_default({"n": math.nan, "f": np.float32(0.5)})
    assert math.isnan(y["n"]) and y["f"] == 0.5


def test_reports_return_result_types(sub_fixed3, hexapod4):
    rep = reports.modulating_report(sub_fixed3, n=11)
    assert isinstance(rep, reports.ModulatingReport)
    assert rep.theta.shape == rep.gravity.shape == (11,)
    assert rep["max"] is rep.max and rep.ordering_holds is True
    b = reports.sigmoid_bounds(D(1.5), 1.32)
    pe = reports.pendulum_error(sub_fixed3, b, n=20)
    assert isinstance(pe, reports.PendulumError) and pe["A"] == pe.A > 0
    de = reports.double_pendulum_error(hexapod4.subsystem(free=["joint2", "joint3"]), b, n=5)
    assert isinstance(de, reports.DoublePendulumError) and de.samples == 5


def test_analysis_returns_result_types(sub_fixed3):
    lc = C.linear_controllability(sub_fixed3, np.linspace(0, math.pi, 7))
    assert isinstance(lc, C.LinearControllability) and lc.det.shape == (7,)
    assert lc["rank"] is lc.rank
    loop = ClosedLoop(5.0, 1.0, D(50))
    v = verify_vdot(loop, 31, 11)
    assert v.points == 31 * 11 and v["max_vdot"] == v.max_vdot
    e = appendix_e_level(loop)
    assert e.l > 0 and set(e.keys()) == {"l", "psi_max", "delta", "theta_max", "dtheta_max"}


def test_export_html_returns_a_result_type(tmp_path, fixed3):
    from pin_snake.viz import HtmlExport, export_html

    out = export_html(tmp_path / "s.html", fixed3)
    assert isinstance(out, HtmlExport)
    # a static scene: no animation fields, as the dict had none
    assert out.keys() == ["html", "bytes", "commands"] and out.bytes > 0


@pytest.mark.parametrize(
    "name",
    ["models", "inspect", "simulate", "plan", "demo", "reproduce", "play", "show", "generate"],
)
def test_cli_modules_have_run_and_render(name):
    mod = importlib.import_module(f"pin_snake.cli.{name}")
    assert callable(mod.add_parser) and callable(mod.run) and callable(mod.render)


def test_cli_run_is_data_and_render_is_text():
    from pin_snake.cli import models

    out = models.run(argparse.Namespace(json=False))
    json.dumps(out)  # JSON-able as is
    text = models.render(out)
    assert text.startswith("embedded models:\n") and "hexapod4" in text
