"""pin_snake._checks: one argument check with one message shape, and the renamed keywords
(docs/conventions.md) that still work under their old names with a DeprecationWarning."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import pin_snake as ps
from pin_snake._checks import MISSING, angle, choice, number, renamed
from pin_snake.errors import GeometryError, RangeError

D = math.radians


@pytest.mark.parametrize(
    "value,kw,message",
    [
        (0.0, dict(lo=0.0, lo_open=True), "tf = 0.0 s must be > 0"),
        (-1, dict(lo=0.0), "tf = -1 s must be >= 0"),
        (5.0, dict(hi=4.0), "tf = 5.0 s must be <= 4"),
        (4.0, dict(hi=4.0, hi_open=True), "tf = 4.0 s must be < 4"),
        (7.0, dict(lo=0.0, hi=2.0), "tf = 7.0 s must be in [0, 2]"),
        (0.0, dict(lo=0.0, hi=240.0, lo_open=True), "tf = 0.0 s must be in (0, 240]"),
        (240.0, dict(lo=0.0, hi=240.0, hi_open=True), "tf = 240.0 s must be in [0, 240)"),
        (4.0, dict(lo=0.0, hi=math.pi), "tf = 4.0 s must be in [0, pi]"),
        (2.0, dict(lo=0.0, hi=math.pi / 2, lo_open=True), "tf = 2.0 s must be in (0, pi/2]"),
    ],
)
def test_each_bound_is_named_with_the_value(value, kw, message):
    with pytest.raises(RangeError) as e:
        number("tf", value, "s", **kw)
    assert str(e.value) == message


@pytest.mark.parametrize("value", [0.0, 1e-300, 2.0])
def test_values_on_the_closed_side_pass_and_come_back_as_floats(value):
    out = number("x", np.float64(value), lo=0.0, hi=2.0)
    assert out == value and type(out) is float
    assert number("x", np.array(value)) == value  # a 0-d array is a number
    assert number("x", np.int64(3), lo=3, integer=True) == 3


def test_nan_is_refused_even_without_bounds():
    with pytest.raises(RangeError, match=r"^x = nan must be finite$"):
        number("x", math.nan)
    with pytest.raises(RangeError, match=r"^x = nan rad/s must be > 0$"):
        number("x", math.nan, "rad/s", lo=0.0, lo_open=True, finite=False)


@pytest.mark.parametrize("value", [math.inf, -math.inf])
def test_inf_is_refused_unless_asked_for(value):
    with pytest.raises(RangeError, match=r"must be > 0 and finite$"):
        number("x", value, lo=0.0, lo_open=True)
    with pytest.raises(RangeError, match=r"must be finite$"):
        number("x", value)
    if value > 0:  # finite=False lets +inf through a lower bound
        assert number("x", value, lo=0.0, lo_open=True, finite=False) == math.inf
    else:
        with pytest.raises(RangeError, match=r"x = -inf must be > 0"):
            number("x", value, lo=0.0, lo_open=True, finite=False)


@pytest.mark.parametrize("value", [True, False, np.bool_(True), "1.0", None, [1.0], np.ones(2)])
def test_a_bool_a_string_or_an_array_is_not_a_number(value):
    with pytest.raises(RangeError, match=r"^k1 = .* must be a number > 0 \[s\]$"):
        number("k1", value, "s", lo=0.0, lo_open=True)


def test_integer_and_error_class():
    with pytest.raises(RangeError, match=r"^n = 1\.5 must be an integer >= 0$"):
        number("n", 1.5, lo=0, integer=True)
    with pytest.raises(RangeError, match=r"^n = inf must be an integer$"):
        number("n", math.inf, integer=True, finite=False)
    with pytest.raises(GeometryError, match=r"^mast_radius = 0\.0 must be > 0$"):
        number("mast_radius", 0.0, lo=0.0, lo_open=True, error=GeometryError)


def test_angle_gives_the_degrees_and_the_range():
    assert angle("thetaf", 1.0) == 1.0
    assert angle("thetaf", math.pi) == math.pi
    with pytest.raises(RangeError) as e:
        angle("thetaf", 4.0)
    assert str(e.value) == f"thetaf = 4.0 rad ({math.degrees(4.0):.4g} deg) must be in [0, pi]"
    with pytest.raises(RangeError, match=r"^thetaf = nan rad must be in \[0, pi\]$"):
        angle("thetaf", math.nan)
    with pytest.raises(RangeError, match=r"must be a number in \[0, pi\] \[rad\]"):
        angle("thetaf", True)


def test_choice_names_the_value_and_the_options():
    assert choice("fine", "none", ("feedback", "none")) == "none"
    with pytest.raises(RangeError, match=r"^fine = 'x' must be one of 'feedback', 'none'$"):
        choice("fine", "x", ("feedback", "none"))
    with pytest.raises(RangeError, match=r"fine = \[1\] must be one of"):
        choice("fine", [1], {"a", "b"})  # unhashable against a set


def test_renamed_keyword():
    assert renamed("f", "new", 1.0, "old", MISSING) == 1.0
    with pytest.warns(DeprecationWarning, match="f: old= is deprecated, use new="):
        assert renamed("f", "new", MISSING, "old", 2.0) == 2.0
    with pytest.raises(TypeError, match="'new' and its old name 'old'"):
        renamed("f", "new", 1.0, "old", 2.0)
    with pytest.raises(TypeError, match="missing required argument: 'new'"):
        renamed("f", "new", MISSING, "old", MISSING)


# --- the renamed public keywords -------------------------------------------------------
PEND = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.13)


def _law(**kw):
    return ps.LyapunovController(PEND, **kw, k=5, k1=1.0, tf1=4.0, theta0=D(20))


def test_lyapunov_controller_old_names_warn_and_give_the_same_law():
    new = _law(thetaf=D(70), k2bar=0.2)
    with pytest.warns(DeprecationWarning, match="theta_f= is deprecated, use thetaf="):
        old_t = _law(theta_f=D(70), k2bar=0.2)
    with pytest.warns(DeprecationWarning, match="k2= is deprecated, use k2bar="):
        old_k = _law(thetaf=D(70), k2=0.2)
    for c in (old_t, old_k):
        assert (c.thetaf, c.k2bar) == (new.thetaf, new.k2bar)
        for t, th, dth in ((0.0, D(20), 0.0), (2.0, D(41), 0.3), (9.0, D(69), -0.05)):
            assert c.tilt(t, th, dth) == new.tilt(t, th, dth)
    # the attributes read under the old names too
    assert new.theta_f == new.thetaf == D(70) and new.k2 == new.k2bar == 0.2
    # and the (5.1) damping is not the (5.3) one: k2 = sqrt(A / k) k2bar
    assert new.closed_loop().k2 == pytest.approx(math.sqrt(32.8 / 5) * 0.2, rel=1e-15)


def test_lyapunov_controller_renamed_keywords_refuse_both_or_neither():
    with pytest.raises(TypeError, match="'thetaf' and its old name 'theta_f'"):
        _law(thetaf=1.0, theta_f=1.0, k2bar=0.2)
    with pytest.raises(TypeError, match="missing required argument: 'k2bar'"):
        _law(thetaf=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new names warn of nothing
        _law(thetaf=1.0, k2bar=0.2)


def test_effects_velocity_cutoff_hz_is_velocity_bandwidth_rad_s():
    e = ps.Effects()
    assert e.velocity_bandwidth == 2.0 * math.pi * 20.0  # the old default, 20 Hz
    assert e.velocity_cutoff == 20.0
    with pytest.warns(DeprecationWarning, match="velocity_cutoff= is deprecated"):
        old = ps.Effects(velocity_cutoff=20.0)
    assert old == e  # the identical filter, to the bit
    with pytest.warns(DeprecationWarning):
        ten = ps.Effects(velocity_cutoff=10.0)
    assert ten.velocity_bandwidth == 2.0 * math.pi * 10.0
    with pytest.warns(DeprecationWarning):
        off = dataclasses.replace(e, velocity_cutoff=None)
    assert off.velocity_bandwidth is None and off.velocity_cutoff is None
    with pytest.warns(DeprecationWarning), pytest.raises(RangeError, match="velocity_cutoff = 0"):
        ps.Effects(velocity_cutoff=0)
    with pytest.raises(RangeError, match=r"velocity_bandwidth = -1.0 rad/s must be > 0"):
        ps.Effects(velocity_bandwidth=-1.0)


def test_effects_velocity_cutoff_gives_the_identical_run():
    """The velocity estimator's filter under the old name in Hz and the new one in rad/s: the
    same run, to the bit, under feedback that uses the measured velocity (and another
    bandwidth gives another run, so the filter is in the loop)."""
    sub = ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})

    def run(fx):
        law = ps.LyapunovController(
            sub, D(50), k=12, k1=1.2, k2bar=0.2, observer_omega=None, filter_omega=None
        )
        return ps.simulate(sub, law, 0.4, theta0=D(35), effects=fx)

    with pytest.warns(DeprecationWarning):
        fx_old = ps.Effects(velocity_cutoff=7.0, seed=1)
    a = run(fx_old)
    b = run(ps.Effects(velocity_bandwidth=2.0 * math.pi * 7.0, seed=1))
    c = run(ps.Effects(velocity_bandwidth=2.0 * math.pi * 3.0, seed=1))
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.dq, b.dq)
    assert np.max(np.abs(a.q - c.q)) > 0
