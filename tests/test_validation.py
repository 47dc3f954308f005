"""Models are validated on load, and generator specs before anything is written (issue 12):
each bad file gets one ModelError / GeometryError that names the link or joint and the value."""

from __future__ import annotations

import json
import re

import pytest

import pin_snake as ps
from pin_snake.generator import ArmSpec

from .conftest import REPO

URDF = (REPO / "urdf" / "fixed3.urdf").read_text()
SPEC = json.loads((REPO / "urdf" / "fixed3.json").read_text())


def _link2_inertia(attr: str, value: str) -> str:
    """fixed3's URDF with one inertia attribute of link2 replaced."""
    i = URDF.index('<link name="link2">')
    j = URDF.index("<inertia ", i)
    k = URDF.index("/>", j)
    tag = re.sub(rf'{attr}="[^"]*"', f'{attr}="{value}"', URDF[j:k])
    return URDF[:j] + tag + URDF[k:]


def _link2_mass(value: str) -> str:
    i = URDF.index('<link name="link2">')
    j = URDF.index("<mass value=", i)
    k = URDF.index("/>", j)
    return URDF[:j] + f'<mass value="{value}"' + URDF[k:]


def _joint(name: str, old: str, new: str) -> str:
    i = URDF.index(f'<joint name="{name}"')
    k = URDF.index("</joint>", i)
    return URDF[:i] + URDF[i:k].replace(old, new, 1) + URDF[k:]


BAD_URDFS = {
    "mass nan": (_link2_mass("nan"), "link 'link2' mass = 'nan'"),
    "mass inf": (_link2_mass("inf"), "link 'link2' mass = 'inf'"),
    "mass text": (_link2_mass("heavy"), "link 'link2' mass = 'heavy'"),
    "mass negative": (_link2_mass("-1"), "link 'link2' mass = -1.0 kg must be >= 0"),
    "inertia nan": (_link2_inertia("ixx", "nan"), "link 'link2' ixx = 'nan'"),
    "triangle": (_link2_inertia("izz", "1"), "link 'link2' inertia breaks the triangle"),
    "not psd": (_link2_inertia("ixy", "1"), "link 'link2' inertia is not positive"),
    "reversed limits": (
        _joint("joint2", 'lower="0" upper="3.14159265359"', 'lower="1" upper="0.5"'),
        "joint 'joint2' has reversed limits: lower 1.0 > upper 0.5",
    ),
    "prismatic tilt": (
        _joint("tilt", 'type="revolute"', 'type="prismatic"'),
        "joint 'tilt' is 'prismatic'",
    ),
    "vertical tilt": (
        _joint("tilt", 'xyz="-1 0 0"/>', 'xyz="0 0 1"/>'),
        "tilt joint 'tilt' turns about",
    ),
    "tilted joint2": (
        _joint("joint2", '<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/>'),
        "joint 'joint2' turns about",
    ),
    "origin nan": (
        _joint("joint2", '<origin xyz="', '<origin xyz="nan '),
        "joint 'joint2' origin xyz",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_URDFS))
def test_a_bad_urdf_is_refused_with_the_link_and_the_value(tmp_path, case):
    text, expected = BAD_URDFS[case]
    assert text != URDF, case
    path = tmp_path / f"{case.replace(' ', '_')}.urdf"
    path.write_text(text)
    with pytest.raises(ps.ModelError) as exc:
        ps.load(path)
    msg = str(exc.value)
    assert expected in msg and "\n" not in msg, msg


def test_the_embedded_models_pass():
    for name in ("fixed3", "hexapod4"):
        ps.load(name)


def _spec(**changes):
    d = json.loads(json.dumps(SPEC))
    for key, value in changes.items():
        if "." in key:
            a, b = key.split(".")
            d[a][b] = value
        else:
            d[key] = value
    return d


BAD_SPECS = {
    "path name": (_spec(name="../../evil"), "name = '../../evil' must be a plain identifier"),
    "empty name": (_spec(name=""), "must be a plain identifier"),
    "negative clearance": (_spec(clearance=-0.001), "clearance = -0.001 must be >= 0"),
    "zero mast radius": (_spec(mast_radius=0.0), "mast_radius = 0.0 must be > 0"),
    "nan arm height": (_spec(arm_height=float("nan")), "arm_height = nan must be > 0"),
    "text density": (_spec(density="dense"), "density = 'dense' must be > 0"),
    "negative base": (_spec(**{"base.mass": -4.0}), "base.mass = -4.0 kg must be > 0"),
}


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_a_bad_generator_spec_is_refused(tmp_path, case):
    d, expected = BAD_SPECS[case]
    with pytest.raises(ps.GeometryError, match=re.escape(expected)):
        ArmSpec.from_dict(d)
    assert not list(tmp_path.parent.glob("evil*"))
