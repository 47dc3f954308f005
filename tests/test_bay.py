"""The wing-box bay as data (issue 15): spec files, parts, fasteners of the three joint types."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pin_snake.errors import DataError, RangeError
from pin_snake.task import JOINT_TYPES, BaySpec, default_bay, fasteners, load_fasteners
from pin_snake.viz import WingBox

from .conftest import REPO


def test_default_bay_is_the_spec_defaults_and_the_viewers_wingbox():
    assert default_bay() == BaySpec()
    assert WingBox.from_spec(default_bay()) == WingBox()


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_spec_round_trip(tmp_path, suffix):
    spec = BaySpec(rib_spacing=0.95, spar_spacing=2.4, height=0.3, skin_below_arm=0.1)
    path = tmp_path / f"bay{suffix}"
    if suffix == ".json":
        spec.write(path)
    else:
        lines = [
            f"{k} = {json.dumps(v)}" for k, v in spec.to_dict().items()
        ]  # TOML accepts these JSON literals
        path.write_text("\n".join(lines) + "\n")
    assert BaySpec.from_file(path) == spec


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [
        ("rib_spacing", 1.3, "[0.9, 1.2] m (2.1)"),
        ("spar_spacing", 0.5, "[0.9, 3.0] m (2.1)"),
        ("height", 1.0, "[0.2, 0.9] m (2.1)"),
        ("skin_thickness", 0.0, "(0, 0.1)"),
        ("skin_below_arm", 0.6, "height"),
        ("front_spar_x", -0.2, "between the spar caps"),
    ],
)
def test_spec_refusals_name_the_value_and_range(field, value, words):
    with pytest.raises(RangeError) as e:
        BaySpec(**{field: value})
    msg = str(e.value)
    assert field in msg and repr(value) in msg and words in msg and "\n" not in msg


def test_file_refusals(tmp_path):
    bad = tmp_path / "bay.json"
    bad.write_text('{"rib_spacing": 1.0, "ribs": 2}')
    with pytest.raises(DataError, match="unknown bay spec keys"):
        BaySpec.from_file(bad)
    bad.write_text("{not json")
    with pytest.raises(DataError, match="malformed"):
        BaySpec.from_file(bad)
    yaml = tmp_path / "bay.yaml"
    yaml.write_text("rib_spacing: 1.0\n")
    with pytest.raises(DataError, match="suffix"):
        BaySpec.from_file(yaml)


def test_parts_lie_outside_the_interior_or_against_its_walls():
    spec = BaySpec()
    parts = spec.parts()
    assert len({p.name for p in parts}) == len(parts)
    bodies = {p.body for p in parts}
    assert bodies == {
        "lower_skin", "upper_skin", "front_spar", "rear_spar", "rib_inboard", "rib_outboard"
    }  # fmt: skip
    wedges = [p for p in parts if p.body == "lower_skin"]
    assert len(wedges) == spec.porthole_segments
    # the wedges cover the skin minus the hole: area of the rectangle minus the inscribed
    # polygon (shoelace on each wedge's (x, y) hull)
    from scipy.spatial import ConvexHull

    area = sum(ConvexHull(np.array(w.vertices)[:, :2]).volume for w in wedges)
    X = spec.spar_spacing + 2 * spec.spar_web_thickness
    Y = spec.rib_spacing + 2 * spec.rib_web_thickness
    n, a, b = spec.porthole_segments, spec.porthole[0] / 2, spec.porthole[1] / 2
    polygon = 0.5 * n * a * b * np.sin(2 * np.pi / n)
    np.testing.assert_allclose(area, X * Y - polygon, rtol=1e-9)
    # no wedge vertex strictly inside the ellipse: the modelled hole is inside the real one
    v = np.concatenate([np.array(w.vertices) for w in wedges])
    assert np.all((v[:, 0] / a) ** 2 + (v[:, 1] / b) ** 2 >= 1 - 1e-9)
    assert 0 < spec.porthole_sagitta() < 3e-4


def _row_counts(spec, pitch):
    """Fasteners per joint type, from the layout (independent of fasteners())."""
    (x0, x1), (y0, y1), (z0, z1) = spec.chord, spec.span, spec.skins_z
    e = spec.edge_distance

    def n(length):
        return int(np.floor((length - 2 * e) / pitch + 1e-9)) + 1

    return {
        # 2 ribs x 2 spar webs, along z between the caps
        "rib_flange_to_spar_web": 4 * n(z1 - z0 - 2 * spec.spar_cap_thickness),
        # 2 ribs x 2 skins, along x between the caps
        "rib_flange_to_skin": 4 * n(x1 - x0 - 2 * spec.spar_cap_width),
        # 2 spars x 2 skins, along y between the rib flanges
        "spar_cap_to_skin": 4 * n(y1 - y0 - 2 * spec.rib_flange_width),
    }


@pytest.mark.parametrize("pitch", [0.025, 0.04])
def test_fastener_counts_by_type(pitch):
    spec = BaySpec()
    fs = fasteners(spec, pitch)
    got = {t: sum(f.type == t for f in fs) for t in JOINT_TYPES}
    assert got == _row_counts(spec, pitch)
    if pitch == 0.025:  # the default bay: 19, 56 and 45 per row
        assert got == {
            "rib_flange_to_spar_web": 76, "rib_flange_to_skin": 224, "spar_cap_to_skin": 180
        }  # fmt: skip
    assert len({f.id for f in fs}) == len(fs)


def test_fasteners_lie_on_their_parts_with_unit_inward_normals():
    spec = BaySpec(rib_spacing=1.0, spar_spacing=2.0, height=0.4)
    (x0, x1), (y0, y1), (z0, z1) = spec.chord, spec.span, spec.skins_z
    for f in fasteners(spec):
        part = spec.part(f.part)
        p, n = np.array(f.position), np.array(f.approach)
        np.testing.assert_allclose(np.linalg.norm(n), 1.0, atol=1e-12)
        lo, hi = np.array(part.lo), np.array(part.hi)
        assert np.all(p >= lo - 1e-12) and np.all(p <= hi + 1e-12)  # on or in the box ...
        k = int(np.argmax(np.abs(n)))  # ... on the face whose outward normal is n
        assert p[k] == pytest.approx(hi[k] if n[k] > 0 else lo[k], abs=1e-12)
        # the face looks into the bay's interior: a step along n stays inside it
        s = p + 0.01 * n
        assert x0 < s[0] < x1 and y0 < s[1] < y1 and z0 < s[2] < z1
        assert f.type in JOINT_TYPES and f.part.split("/")[1].startswith(("flange", "cap"))


def test_fastener_pitch_refused():
    with pytest.raises(RangeError, match="pitch"):
        fasteners(BaySpec(), pitch=0.0)


def test_default_files_match_their_regeneration():
    out = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "write_default_fasteners.py"), "--check"],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"},
    )
    assert out.returncode == 0, out.stderr
    assert load_fasteners() == fasteners(default_bay())
