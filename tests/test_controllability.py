"""Controllability (3.3, Appendix B) on the exact model."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.analysis import controllability as C
from pin_snake.analysis.controllability import ControlAffine, _span_residual

from .conftest import REPO, perturbed_urdf


def test_linear_rank_drops_only_where_g_vanishes(sub_fixed3):
    th_star = C.singular_free_angles(sub_fixed3)
    # one singular angle in [0, 180] deg; it is 180 deg - alpha = 93.22 deg
    np.testing.assert_allclose(np.degrees(th_star), [93.22], atol=1e-9)
    np.testing.assert_allclose(th_star, sub_fixed3.singular_angles(), atol=1e-12)
    grid = np.linspace(0, math.pi, 181)
    lc = C.linear_controllability(sub_fixed3, grid)
    assert (lc["rank"] == 4).all()  # the grid misses theta* by 0.22 deg
    at = C.linear_controllability(sub_fixed3, th_star)
    assert at["rank"][0] < 4
    # det(Lambda) of (3.29) vanishes at theta* only, as a double root: Lambda is built of two
    # copies of one 2x2 block, so det = (N11 (N11 A23 - N12 A13) - ...)^2 up to sign
    d = np.abs(lc["det"])
    assert abs(at["det"][0]) < 1e-15 * d.max()
    assert np.argmin(d) == np.argmin(np.abs(grid - th_star[0]))
    delta = math.radians(0.5)
    d1, d2 = np.abs(
        C.linear_controllability(sub_fixed3, th_star[0] + np.array([delta, 2 * delta]))["det"]
    )
    assert d2 / d1 == pytest.approx(4.0, rel=0.05)


def test_brackets_at_the_singular_state(sub_fixed3):
    th = C.singular_free_angles(sub_fixed3)[0]
    r = C.lie_bracket_report(sub_fixed3, th)
    # analytic Jacobians agree with finite differences
    assert r.fd_check < 1e-6
    # f(x*) = 0
    assert np.linalg.norm(r.brackets["f"]) < 1e-12 * np.linalg.norm(r.brackets["g"])
    # LARC: g, [f,g], [g,[f,g]], [f,[g,[f,g]]] span R^4 (Appendix B)
    assert r.larc
    assert r.larc_singular_values.min() > 1e-3
    # Sussmann's condition fails: the bad bracket is not in span{g, [f,g]} (as in 3.3.1)
    assert not r.sussmann and r.sussmann_residual > 0.99
    # g and [f,[f,g]] are parallel at x* ...
    assert _span_residual(r.brackets["[f,[f,g]]"], [r.brackets["g"]]) < 1e-9
    # ... so (3.32) fails on the exact model, and so does the usual ad_f^k form
    assert not r.hermes and r.hermes_residual > 0.99
    assert not r.hermes_adf and r.hermes_adf_residual > 0.99


def test_brackets_with_products_of_inertia(tmp_path):
    """Asymmetric inertias do not rescue (3.32): g and [f,[f,g]] stay parallel."""
    path = perturbed_urdf(
        REPO / "pin_snake" / "models" / "data" / "fixed3.urdf", 2, tmp_path / "p.urdf"
    )
    sub = ps.load(path).subsystem(free=["joint2"], locked={"joint3": math.radians(45)})
    th = C.singular_free_angles(sub)[0]
    r = C.lie_bracket_report(sub, th)
    assert r.larc and not r.hermes
    assert _span_residual(r.brackets["[f,[f,g]]"], [r.brackets["g"]]) < 1e-9


def test_control_affine_needs_one_tilt(hexapod4):
    sub = hexapod4.subsystem(free=["joint2"])
    with pytest.raises(ps.RangeError, match="one tilt joint"):
        ControlAffine(sub, np.zeros(2 * sub.nq))


def test_concurrent_singular_set_on_hexapod4(hexapod4):
    sub = hexapod4.subsystem(free=["joint2", "joint3"])
    pts = C.concurrent_singular_set(sub, np.radians([0, 45, 90, 135]))
    assert len(pts) >= 4
    typical = abs(np.linalg.det(C.concurrent_input_matrix(sub, [0.5, 1.0])))
    dp = sub.double_pendulum()
    for p in pts:
        b = C.concurrent_input_matrix(sub, p)
        # rank of (3.40) drops to 2 on the set
        assert abs(np.linalg.det(b)) < 1e-10 * typical
        rank, _ = C.concurrent_rank(b)
        assert rank == 2
        # the double pendulum (3.22) agrees: O2C23 parallel to O3C3, B singular
        c23, c3 = dp.com_vectors(p)
        assert abs(c23[0] * c3[1] - c23[1] * c3[0]) < 1e-12
        assert abs(np.linalg.det(dp.input_matrix(p))) < 1e-10 * typical
    # away from it the rank is 4
    rng = np.random.default_rng(2)
    for _ in range(20):
        qf = rng.uniform(0, math.pi, 2)
        if abs(C.com_cross(sub, qf)) > 1e-3:
            assert C.concurrent_rank(C.concurrent_input_matrix(sub, qf))[0] == 4


def test_concurrent_exact_and_approximate_input_matrices_agree(hexapod4):
    sub = hexapod4.subsystem(free=["joint2", "joint3"], locked={"joint4": 0.5})
    dp = sub.double_pendulum()
    rng = np.random.default_rng(8)
    for _ in range(10):
        qf = rng.uniform(0, math.pi, 2)
        np.testing.assert_allclose(
            dp.input_matrix(qf), C.concurrent_input_matrix(sub, qf), rtol=1e-9, atol=1e-9
        )
