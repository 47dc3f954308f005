"""The compiled one-link kernels (issue 14): sensitivities, agreement with the Python shoots and
with Pinocchio, and the batch against one move at a time."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pin_snake as ps
from pin_snake import _kernels
from pin_snake.planning import plan_sigmoid, plan_sigmoid_batch, plan_sinusoid
from pin_snake.planning.sigmoid import _grid, _tabulate, shoot
from pin_snake.plants import plant_of
from pin_snake.plants.tabulated import MAX_ERROR, interpolation_error, kernel_of
from pin_snake.trajectory import SigmoidTilt

D = math.radians
NONE = np.empty(0)


@pytest.fixture(scope="module")
def sub():
    return ps.load("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})


def _plants(sub):
    return [
        plant_of(sub.pendulum(), 0.0, None, n_free=1, user="test"),
        plant_of(sub, 0.05, None, n_free=1, user="test"),
    ]


def _problem(plant, n=60, tf=4.0):
    grid = _grid([0.0, 0.33 * tf, 0.67 * tf, tf], n)
    table = np.array(_tabulate(lambda x: SigmoidTilt(x[0], x[1], tf, 0.33, 0.67), grid))
    return grid, table


def test_sensitivities_match_central_differences(sub):
    for plant in _plants(sub):
        kind, coef, b, lo, hi = kernel_of(plant)
        grid, table = _problem(plant)
        x, th0 = np.array([0.03, -0.02]), D(40)
        out = _kernels.shoot(kind, coef, b, th0, 0.0, *x, grid, table, lo, hi, NONE, NONE)
        assert out[8] == _kernels.OK
        jac = np.array([[out[2], out[3]], [out[4], out[5]]])
        h = 1e-6
        fd = np.empty((2, 2))
        for j in range(2):
            e = h * np.eye(2)[j]
            up = _kernels.shoot(kind, coef, b, th0, 0.0, *(x + e), grid, table, lo, hi, NONE, NONE)
            dn = _kernels.shoot(kind, coef, b, th0, 0.0, *(x - e), grid, table, lo, hi, NONE, NONE)
            fd[:, j] = (np.array(up[:2]) - np.array(dn[:2])) / (2 * h)
        assert np.max(np.abs(jac - fd)) < 1e-7 * np.max(np.abs(jac))


def test_compiled_shoot_matches_the_python_shoot(sub):
    for plant in _plants(sub):
        kind, coef, b, lo, hi = kernel_of(plant)
        grid, table = _problem(plant)
        x, th0 = (0.02, -0.03), D(70)
        ths, dths = np.empty(grid.size), np.empty(grid.size)
        out = _kernels.shoot(kind, coef, b, th0, 0.0, *x, grid, table, lo, hi, ths, dths)
        (th, dth), pths, pdths = shoot(plant, x, grid, table.tolist(), th0, keep=True)
        assert out[8] == _kernels.OK
        assert abs(th - D(70)) > D(1)  # the link moved
        assert np.max(np.abs(ths - pths)) < 1e-12 and np.max(np.abs(dths - pdths)) < 1e-12


def test_tabulated_exact_model_matches_pinocchio(sub):
    plant = _plants(sub)[1]
    kind, coef, b, _, _ = kernel_of(plant)
    assert kind == 1 and plant.kernel_error < MAX_ERROR
    rng = np.random.default_rng(3)
    th = rng.uniform(-0.5, math.pi + 0.5, 200)
    assert interpolation_error(plant.model, plant.model.createData(), coef, th) < MAX_ERROR
    # the whole right-hand side of (3.6) at random states, against the plant's RNEA/CRBA
    worst = 0.0
    for t, dt, p, dp, ddp in rng.uniform(-1, 1, (100, 5)) * [3, 2, 0.2, 0.5, 1]:
        ref = plant.accel(t, dt, p, dp, ddp)
        got = _kernels._acc(kind, coef, b, t, dt, p, dp, ddp)[0]
        worst = max(worst, abs(got - ref) / (abs(ref) + plant.A))
    assert worst < MAX_ERROR


def test_stop_flags_a_shoot_into_the_end_stop(sub):
    plant = _plants(sub)[1]
    kind, coef, b, lo, hi = kernel_of(plant)
    grid, table = _problem(plant)
    out = _kernels.shoot(kind, coef, b, D(5), 0.0, -0.1, -0.1, grid, table, lo, hi, NONE, NONE)
    (th, _), ths, _ = shoot(plant, (-0.1, -0.1), grid, table.tolist(), D(5), keep=True)
    assert np.any(ths <= lo) or np.any(ths >= hi)  # the Python shoot stopped the link
    assert out[8] == _kernels.STOP


def test_planners_take_the_compiled_path(sub):
    for model in (sub.pendulum(), sub):
        p = plan_sigmoid(model, D(20), D(50), 4.0)
        q = plan_sinusoid(model, D(20), D(50), 2.0, 4.0)
        for plan in (p, q):
            assert plan.success and plan.iterations <= 8  # finite differences took more
            assert abs(plan.residual[0]) < 1e-9


def test_batch_is_one_move_at_a_time(sub):
    g = np.radians([10.0, 40.0, 75.0, 120.0, 165.0])
    a, b = (x.ravel() for x in np.meshgrid(g, g, indexing="ij"))
    for model in (sub.pendulum(), sub):
        out = plan_sigmoid_batch(model, a, b, 4.0, max_tilt=D(5))
        assert out.converged.sum() >= 10
        for i in range(a.size):
            p = plan_sigmoid(model, a[i], b[i], 4.0, max_tilt=D(5))
            if out.converged[i]:  # the same guess and iterations: the same numbers
                assert (p.params["phi_a"], p.params["phi_b"]) == tuple(out.params[i])
            assert out.success[i] <= p.success  # certified only if the one-move plan is
        full = plan_sigmoid_batch(model, a, b, 4.0, max_tilt=D(5), fallback=True)
        ok = [
            plan_sigmoid(model, x, y, 4.0, max_tilt=D(5)).success for x, y in zip(a, b, strict=True)
        ]
        assert np.array_equal(full.success, ok)


def test_batch_certifies_only_what_it_replays(sub):
    g = np.radians([20.0, 50.0, 80.0])
    out = plan_sigmoid_batch(sub.pendulum(), g, g[::-1], 4.0, certify=1)
    assert out.replayed.sum() == 1 and out.success.sum() <= 1
    assert not np.any(out.success & ~out.replayed)
    none = plan_sigmoid_batch(sub.pendulum(), g, g[::-1], 4.0, certify="none")
    assert not none.success.any() and none.converged.sum() >= 2


def test_batch_rejects_bad_moves(sub):
    with pytest.raises(ps.RangeError, match="theta0"):
        plan_sigmoid_batch(sub.pendulum(), [0.1, 4.0], [0.2, 0.3], 4.0)
    with pytest.raises(ps.RangeError, match="shapes"):
        plan_sigmoid_batch(sub.pendulum(), [0.1], [0.2, 0.3], 4.0)
