"""Models are validated on load, and generator specs before anything is written (issue 12):
each bad file gets one ModelError / GeometryError that names the link or joint and the value."""

from __future__ import annotations

import json
import re

import pytest

import pin_snake as ps
from pin_snake.models import ArmSpec

from .conftest import REPO

URDF = (REPO / "pin_snake" / "models" / "data" / "fixed3.urdf").read_text()
SPEC = json.loads((REPO / "pin_snake" / "models" / "data" / "fixed3.json").read_text())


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
    "equal limits": (
        _joint("joint2", 'lower="0" upper="3.14159265359"', 'lower="1" upper="1"'),
        "joint 'joint2' has an empty range: lower = upper = 1.0 rad",
    ),
    "zero axis": (
        _joint("joint2", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>'),
        "joint 'joint2' has a zero axis",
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
    "text density": (_spec(density="dense"), "density = 'dense' must be a number > 0"),
    "negative base": (_spec(**{"base.mass": -4.0}), "base.mass = -4.0 kg must be > 0"),
}


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_a_bad_generator_spec_is_refused(tmp_path, case):
    d, expected = BAD_SPECS[case]
    with pytest.raises(ps.GeometryError, match=re.escape(expected)):
        ArmSpec.from_dict(d)
    assert not list(tmp_path.parent.glob("evil*"))


# --- the API's bad input (the fresh census of ../shared/reviews/fuzz.md) ---------------------
@pytest.fixture(scope="module")
def sub30():
    import math

    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": math.radians(30)})


def _ramp(deg, n_tilt=1):
    import math

    from pin_snake.trajectory import RampHoldTilt

    return RampHoldTilt(math.radians(deg), ramp=0.2, hold=0.2, n_tilt=n_tilt)


@pytest.mark.parametrize(
    "kwargs,expected",
    [
        ({"t_final": "3"}, "t_final = '3' must be a number [s]"),
        ({"t_final": float("nan")}, "t_final = nan s must be > 0 and finite"),
        ({"theta0": "abc"}, "theta0 = 'abc' must be angles [rad]"),
        ({"lock_after": float("nan")}, "lock_after = nan s must be finite"),
        ({"effects": "ideal"}, "effects = 'ideal' must be an Effects"),
        ({"effects": ps.Effects(seed=3)}, None),  # a valid call runs
    ],
)
def test_simulate_refuses_bad_arguments_by_name(sub30, kwargs, expected):
    args = {"t_final": 0.5, "theta0": 0.5, **kwargs}
    if expected is None:
        assert ps.simulate(sub30, _ramp(1.0), **args).t[-1] == pytest.approx(0.5)
        return
    with pytest.raises(ps.RangeError, match=re.escape(expected)):
        ps.simulate(sub30, _ramp(1.0), **args)


def test_effects_seed_and_types_are_checked():
    with pytest.raises(ps.RangeError, match="Effects.seed = -1 must be an integer >= 0"):
        ps.Effects(seed=-1)
    with pytest.raises(ps.RangeError, match="Effects.seed = 1.5 must be an integer"):
        ps.Effects(seed=1.5)
    with pytest.raises(ps.RangeError, match="Effects.viscous = 'a' must be a number"):
        ps.Effects(viscous="a")


def test_a_trajectory_beyond_the_tilt_range_and_a_failed_plan_are_refused(sub30):
    """The API as the CLI: 20 deg on a +-15 deg tilt joint fails before the run (it was clipped
    silently), and a plan that did not succeed is not run (plan.trajectory runs it)."""
    import math

    with pytest.raises(ps.RangeError, match=r"tilts 20 deg at t = .* beyond the tilt joints' "):
        ps.simulate(sub30, _ramp(20.0), 1.0, theta0=0.5)
    bad = ps.plan_sigmoid(sub30, math.radians(20), math.radians(50), 0.3)
    assert not bad.success
    with pytest.raises(ps.RangeError, match="the plan did not succeed"):
        ps.simulate(sub30, bad, 0.3, theta0=math.radians(20))
    res = ps.simulate(sub30, bad.trajectory, 0.3, theta0=math.radians(20))
    assert res.t[-1] == pytest.approx(0.3)


def test_a_non_finite_trajectory_on_the_pendulum_is_a_fault():
    """On the pendulum as on the arm: the link is braked, the tilt levelled, a fault recorded;
    no NaN reaches the state."""
    import math

    import numpy as np

    class Bad:
        duration = 2.0

        def phi(self, t):
            return np.array([math.nan if t > 1.0 else 0.01])

        def dphi(self, t):
            return np.zeros(1)

        def ddphi(self, t):
            return np.zeros(1)

    pend = ps.ModulatedPendulum(A=32.8, alpha=math.radians(86.78), inertia=0.13)
    res = ps.simulate(pend, Bad(), 2.0, theta0=0.5)
    kinds = [e["kind"] for e in res.events]
    # the engine's order: the fault, then the brake it engages, which stops the link
    assert kinds == ["fault", "brake_engage", "stick"] and "phi = nan" in res.events[0]["reason"]
    assert 1.0 <= res.events[0]["t"] < 1.001  # within the step that met the NaN, not later
    assert np.all(np.isfinite(res.q)) and np.all(res.brake[res.t > 1.0])
    assert abs(res.phi[-1, 0]) < 1e-12  # levelled


def test_subsystem_and_terms_check_their_arguments(sub30):
    import numpy as np

    arm = ps.load("fixed3")
    assert arm.subsystem(free="joint2").free_joints == ("joint2",)  # one name, not letters
    with pytest.raises(ps.RangeError, match="lock angle of 'joint3' = None must be a number"):
        arm.subsystem(free=["joint2"], locked={"joint3": None})
    with pytest.raises(ps.RangeError, match="q = .* has non-finite values"):
        sub30.terms(np.array([0.0, np.nan]), np.zeros(2))
    with pytest.raises(ps.RangeError, match="dq = .* has non-finite values"):
        sub30.forward_dynamics(np.zeros(2), np.array([np.inf, 0.0]), np.zeros(2))
    with pytest.raises(ps.RangeError, match="must be numbers"):
        sub30.terms("ab", np.zeros(2))


def test_planner_angles_and_eta_are_checked():
    import math

    pend = ps.ModulatedPendulum(A=32.8, alpha=math.radians(86.78))
    with pytest.raises(ps.RangeError, match=r"eta = \(0.3,\) must be two numbers"):
        ps.plan_sigmoid(pend, 0.3, 0.9, 4.0, eta=(0.3,))
    with pytest.raises(ps.RangeError, match="must satisfy 0 < eta1 < eta2 < 1"):
        ps.plan_sigmoid(pend, 0.3, 0.9, 4.0, eta=(0.7, 0.3))
    with pytest.raises(ps.RangeError, match=r"theta0 = 'a' must be a number in \[0, pi\] \[rad\]"):
        ps.plan_sigmoid(pend, "a", 0.9, 4.0)


def test_an_empty_model_name_or_a_urdf_without_joints(tmp_path):
    with pytest.raises(ps.ModelError, match="the model name is empty"):
        ps.load("")
    path = tmp_path / "bare.urdf"
    path.write_text('<robot name="bare"><link name="base"/></robot>')
    with pytest.raises(ps.ModelError, match="has no joints"):
        ps.load(path)


def test_a_non_finite_tilt_between_ticks_is_a_fault_too():
    """A NaN on (0.5002, 0.5008) s falls between the 1 ms ticks, inside the RK4 substeps: the
    step is dropped and the arm goes safe (it returned theta = NaN with no fault)."""
    import math

    import numpy as np

    class Gap:
        duration = 1.0

        def phi(self, t):
            return np.array([math.nan if 0.5002 < t < 0.5008 else 0.01])

        def dphi(self, t):
            return np.zeros(1)

        def ddphi(self, t):
            return np.zeros(1)

    pend = ps.ModulatedPendulum(A=32.8, alpha=math.radians(86.78), inertia=0.13)
    res = ps.simulate(pend, Gap(), 1.0, theta0=0.5, substeps=4)
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.dq))
    faults = [e for e in res.events if e["kind"] == "fault"]
    assert len(faults) == 1 and 0.5 <= faults[0]["t"] < 0.5008
    assert ps.simulate(pend, Gap(), np.array(0.3), theta0=0.5).t[-1] == pytest.approx(0.3)
