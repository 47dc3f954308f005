"""pin_snake.task.design: holding torques against a closed form, the worst case against a fine
grid, the 18 kg proposal re-checked on its generated URDF, the CLI's keys and bad input."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from pin_snake.cli import main
from pin_snake.errors import ModelError, RangeError
from pin_snake.kinematics import tip_in_link
from pin_snake.model import load
from pin_snake.model.arm import model_path
from pin_snake.models import ArmSpec, link_mass_properties
from pin_snake.task.design import (
    Workspace,
    check_design,
    holding_torques,
    payload_model,
    propose_design,
)

G = 9.81


@pytest.fixture(scope="module")
def fixed3():
    return load("fixed3")


@pytest.mark.parametrize("phi_deg", [1.0, 15.0])
def test_holding_torque_is_m_g_r_sin_phi(fixed3, phi_deg):
    """The last joint, folded (link 3 along the tilt axis): tau = (m3 c3x + m_p x_tip) g sin phi,
    from the spec's own mass properties (no Pinocchio) and the tip point."""
    spec = ArmSpec.from_json(model_path("fixed3").with_suffix(".json").read_text())
    mp = link_mass_properties(spec)["link3"]
    _, tip = tip_in_link(fixed3)
    m_p, phi = 18.0, math.radians(phi_deg)
    closed = (mp.mass * mp.com[0] + m_p * tip[0]) * G * math.sin(phi)
    tau = holding_torques(payload_model(fixed3, m_p), {"tilt": phi})["joint3"]
    assert abs(tau) == pytest.approx(abs(closed), rel=1e-3)
    assert abs(tau) > 0.5  # the payload's moment is there (0.8 N m at 1 deg)


def test_worst_brake_torque_matches_a_fine_grid(fixed3):
    """check_design's worst holding torque (13-step grid, refined) against a brute-force
    1-degree grid over both passive angles and both tilt signs."""
    rep = check_design("fixed3", 18.0, workspace=Workspace(passive_steps=13))
    model = payload_model(fixed3, 18.0)
    fine = np.radians(np.arange(0.0, 181.0, 1.0))
    worst = {"joint2": 0.0, "joint3": 0.0}
    bound = math.radians(15.0)
    for t2, t3, s in itertools.product(fine, fine, (1.0, -1.0)):
        h = holding_torques(model, {"joint2": t2, "joint3": t3, "tilt": s * bound})
        for j in worst:
            worst[j] = max(worst[j], abs(h[j]))
    for b in rep.brakes:
        assert b.holding == pytest.approx(worst[b.joint], rel=2e-3)
        assert b.holding >= worst[b.joint] * (1 - 2e-4)  # the refinement finds the grid's max


def test_issue_numbers_on_hexapod4():
    """18 kg at the tip of hexapod4: at +-15 deg the brakes slip (51.5, 30.5, 14.0 N m against
    50, 20, 12), and the tilt_y drive needs about 200 N m level (more than 64 N m)."""
    rep = check_design("hexapod4", 18.0)
    held = [b.holding for b in rep.brakes]
    assert held == pytest.approx([51.5, 30.5, 14.0], abs=0.15)
    assert all(b.margin < 1 for b in rep.brakes)
    assert rep.coverage is None and not rep.passes
    small = check_design("hexapod4", 18.0, tilt_bound=math.radians(2.0))
    margins = [b.rating / b.holding for b in small.brakes]
    assert margins == pytest.approx([7.2, 4.9, 6.4], abs=0.1)


def test_18kg_proposal_passes_its_recheck(tmp_path):
    prop = propose_design("fixed3", 18.0, 1.5)
    assert prop.recheck.passes and prop.recheck.margin == 1.5
    assert all(b.margin >= 1.5 for b in prop.recheck.brakes)
    assert all(d.margin >= 1.5 for d in prop.recheck.drives)
    # the brakes grew: stronger than the prototype's, and heavier
    for a, b in zip(prop.original.joints, prop.spec.joints, strict=True):
        assert b.brake_rating > a.brake_rating and b.brake_mass > a.brake_mass
    assert ArmSpec.from_json(prop.spec.to_json()) == prop.spec
    # the original, with its 18 kg as a box at the tip, fails the same check
    assert not check_design(prop.original, 18.0, margin=1.5).passes


def test_cli_json_keys(capsys):
    assert main(["design", "fixed3", "--payload", "18", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("brakes", "drives", "legs", "porthole_fit", "reach_m", "coverage", "passes"):
        assert key in out
    assert out["coverage"] is None and out["coverage_computed"] is False
    assert {b["joint"] for b in out["brakes"]} == {"joint2", "joint3"}


def test_cli_propose_writes_a_loadable_spec(tmp_path, capsys):
    args = ["design", "fixed3", "--payload", "18", "--propose", "--out", str(tmp_path), "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passes"] and len(out["written"]) == 2
    arm = load(tmp_path / "fixed3.urdf")
    assert check_design(arm, 0.0, margin=1.5).passes


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--payload", "-1"], "--payload = -1"),
        (["--payload", "18", "--margin", "0.9"], "--margin = 0.9"),
        (["nomodel", "--payload", "18"], "unknown model 'nomodel'"),
        (["--payload", "18", "--out", "x"], "--propose"),
    ],
)
def test_cli_bad_input(argv, text, capsys):
    assert main(["design", *argv]) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1


def test_api_bad_input():
    with pytest.raises(RangeError, match="payload_kg"):
        check_design("fixed3", -1.0)
    with pytest.raises(RangeError, match="margin"):
        check_design("fixed3", 1.0, margin=0.5)
    with pytest.raises(ModelError):
        check_design("nomodel", 1.0)
