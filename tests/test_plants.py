"""One set of checks that every plant passes (as crocoddyl runs one abstract test class against
every action model): :class:`PlantChecks`, with a subclass per plant.

Each subclass gives the plant and an independent reference for its acceleration (the
approximate model's own numpy form, or Pinocchio's (3.6) through ``Subsystem``), and, for the
frictionless plant under a held tilt, its energy.  The shared checks: the kernel matches the
reference and makes the equations of motion hold, a link at rest at zero tilt stays put, the
planners' RK4 shooting agrees with scipy's solve_ivp of the plant's own acceleration, energy
is conserved under a constant tilt, the plant describes itself, and bad input raises
RangeError.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

import pin_snake as ps
from pin_snake.model.friction import default_viscous
from pin_snake.plants import (
    DoublePendulumPlant,
    ExactPlant,
    ExactTwoLinkPlant,
    PendulumPlant,
    Plant,
    plant_of,
)

D = math.radians


@functools.cache
def _arm(name: str):
    return ps.load(name)


def _tilt(n_input: int, t: float):
    """A smooth tilt (phi, phi', phi'') [rad, rad/s, rad/s^2], shape (n_input,) each:
    phi_k = a_k sin^2(pi t / T) + c_k t, T = 1 s."""
    amp = np.array([D(1.5), D(-1.0)])[:n_input]
    drift = np.array([D(0.2), D(0.3)])[:n_input]
    w = math.pi
    s, c = math.sin(w * t), math.cos(w * t)
    return amp * s * s + drift * t, amp * 2 * w * s * c + drift, amp * 2 * w * w * (c * c - s * s)


def _rows(n_input: int, grid):
    """The shooting's tilt rows at the grid points and step midpoints."""
    times = np.empty(2 * len(grid) - 1)
    times[0::2] = grid
    times[1::2] = 0.5 * (grid[:-1] + grid[1:])
    rows = []
    for t in times:
        p, dp, ddp = _tilt(n_input, t)
        rows.append(tuple(float(v) for v in np.r_[p, dp, ddp]))
    return rows


class PlantChecks:
    """The checks every plant passes.  A subclass defines :meth:`make` (the plant, with
    ``friction`` [N m s]), :meth:`reference` (its acceleration, computed independently),
    :meth:`energy` (under a held tilt, without friction), ``q0`` (a start away from the end
    stops) and ``FRICTION``."""

    FRICTION = 0.0
    q0: tuple = ()

    def make(self, friction: float) -> Plant:
        raise NotImplementedError

    def reference(self, plant, q, dq, phi, dphi, ddphi) -> np.ndarray:
        raise NotImplementedError

    def energy(self, plant, q, dq, phi) -> float:
        raise NotImplementedError

    @pytest.fixture
    def plant(self):
        return self.make(self.FRICTION)

    def _states(self, plant, n=12, seed=0):
        rng = np.random.default_rng(seed)
        for _ in range(n):
            q = rng.uniform(0.3, 2.8, plant.n_free)
            dq = rng.uniform(-1.0, 1.0, plant.n_free)
            phi = rng.uniform(-D(3.0), D(3.0), plant.n_input)
            dphi = rng.uniform(-0.2, 0.2, plant.n_input)
            ddphi = rng.uniform(-1.0, 1.0, plant.n_input)
            yield q, dq, phi, dphi, ddphi

    # --- the checks ---------------------------------------------------------------------
    def test_is_a_plant_that_describes_itself(self, plant):
        assert isinstance(plant, Plant)
        assert isinstance(plant.description, str) and plant.description.strip()
        assert plant.describe == plant.description
        assert plant.n_free in (1, 2) and plant.n_tilt in (1, 2)
        assert plant.n_input == (1 if plant.n_free == 1 else 2)
        assert len(plant.joints) == plant.n_free
        assert plant.default_steps >= 8
        assert plant.friction == self.FRICTION
        assert plant.stops is None or len(plant.stops) == plant.n_free
        assert (plant.subsystem is not None) == plant.exact
        assert plant_of(plant) is plant  # a plant is its own plant

    def test_acceleration_matches_an_independent_computation(self, plant):
        for q, dq, phi, dphi, ddphi in self._states(plant):
            got = plant.acceleration(q, dq, phi, dphi, ddphi)
            assert got.shape == (plant.n_free,)
            want = self.reference(plant, q, dq, phi, dphi, ddphi)
            assert_allclose(got, want, rtol=1e-10, atol=1e-10)
            # the float kernel and the array form are the same computation
            kernel = np.atleast_1d(plant.accel(*q, *dq, *phi, *dphi, *ddphi))
            assert_allclose(kernel, got, rtol=0, atol=0)

    def test_at_zero_tilt_a_resting_link_stays_put(self, plant):
        zero = np.zeros(plant.n_input)
        for q, *_ in self._states(plant, n=5, seed=1):
            a = plant.acceleration(q, np.zeros(plant.n_free), zero, zero, zero)
            assert_allclose(a, 0.0, atol=1e-12)
        grid = np.linspace(0.0, 2.0, 41)
        rows = [tuple([0.0] * (3 * plant.n_input))] * (2 * grid.size - 1)
        qs, dqs = plant.shoot(rows, grid, np.array(self.q0))
        assert qs.shape == dqs.shape == (grid.size, plant.n_free)
        assert_allclose(qs, np.broadcast_to(self.q0, qs.shape), atol=1e-12)
        assert_allclose(dqs, 0.0, atol=1e-12)

    def test_shooting_agrees_with_solve_ivp_of_its_own_acceleration(self, plant):
        nf, ni = plant.n_free, plant.n_input
        grid = np.linspace(0.0, 1.0, 401)
        q0, dq0 = np.array(self.q0), np.full(nf, 0.1)
        qs, dqs = plant.shoot(_rows(ni, grid), grid, q0, dq0)

        def rhs(t, y):
            p, dp, ddp = _tilt(ni, t)
            return np.r_[y[nf:], plant.acceleration(y[:nf], y[nf:], p, dp, ddp)]

        ref = solve_ivp(rhs, (0.0, 1.0), np.r_[q0, dq0], method="DOP853", rtol=1e-11, atol=1e-12)
        assert ref.success
        assert_allclose(qs[-1], ref.y[:nf, -1], rtol=0, atol=1e-9)
        assert_allclose(dqs[-1], ref.y[nf:, -1], rtol=0, atol=1e-8)
        assert np.ptp(qs[:, 0]) > D(0.5)  # the links did move

    def test_energy_is_conserved_under_a_held_tilt(self):
        plant = self.make(0.0)
        nf, ni = plant.n_free, plant.n_input
        phi = np.array([D(1.0), D(-0.5)])[:ni]
        grid = np.linspace(0.0, 0.6, 601)
        rows = [tuple(np.r_[phi, np.zeros(2 * ni)])] * (2 * grid.size - 1)
        qs, dqs = plant.shoot(rows, grid, np.array(self.q0), np.full(nf, 0.3))
        assert 0.0 < qs.min() and qs.max() < math.pi  # clear of the end stops
        e = np.array([self.energy(plant, q, dq, phi) for q, dq in zip(qs, dqs, strict=True)])
        swing = np.ptp([self.energy(plant, q, 0 * dq, phi) for q, dq in zip(qs, dqs, strict=True)])
        assert swing > 1e-4 * abs(e[0]) + 1e-12  # potential and kinetic energy exchange
        assert np.ptp(e) < 1e-9 * max(abs(e[0]), swing)

    def test_friction_takes_energy_out(self):
        plant = self.make(0.2)
        nf, ni = plant.n_free, plant.n_input
        phi = np.array([D(2.0), D(-1.0)])[:ni]
        grid = np.linspace(0.0, 1.0, 501)
        rows = [tuple(np.r_[phi, np.zeros(2 * ni)])] * (2 * grid.size - 1)
        qs, dqs = plant.shoot(rows, grid, np.array(self.q0), np.full(nf, 0.3))
        e = np.array([self.energy(plant, q, dq, phi) for q, dq in zip(qs, dqs, strict=True)])
        assert np.all(np.diff(e) < 1e-12) and e[-1] < e[0]

    def test_bad_input_raises_range_error(self, plant):
        nf, ni = plant.n_free, plant.n_input
        ok = [np.full(nf, 1.0), np.zeros(nf), np.zeros(ni), np.zeros(ni), np.zeros(ni)]
        for k in range(5):
            wrong = list(ok)
            wrong[k] = np.zeros(len(ok[k]) + 1)
            with pytest.raises(ps.RangeError, match="shape"):
                plant.acceleration(*wrong)
            wrong[k] = np.full(len(ok[k]), math.nan)
            with pytest.raises(ps.RangeError, match="non-finite"):
                plant.acceleration(*wrong)
        with pytest.raises(ps.RangeError, match="must be numbers"):
            plant.acceleration("a", *ok[1:])
        with pytest.raises(ps.RangeError, match="friction = -0.1 N m s must be >= 0"):
            self.make(-0.1)
        with pytest.raises(ps.RangeError, match="friction"):
            plant_of(plant, friction=0.7)


class TestPendulumPlant(PlantChecks):
    FRICTION = 0.2
    q0 = (1.0,)
    PEND = ps.ModulatedPendulum(A=32.8, alpha=D(86.78), inertia=0.1297, gamma=0.1)

    def make(self, friction):
        return plant_of(self.PEND, friction)

    def reference(self, plant, q, dq, phi, dphi, ddphi):
        return self.PEND.acceleration(q, dq, phi, friction=plant.friction)

    def energy(self, plant, q, dq, phi):
        """Per unit inertia [s^-2]: theta'^2 / 2 + A cos(theta + alpha - gamma) sin(phi)."""
        return 0.5 * dq[0] ** 2 + plant.A * math.cos(q[0] + plant.offset) * math.sin(phi[0])

    def test_plant_of_gives_a_pendulum_plant(self):
        p = plant_of(self.PEND, gamma=0.4)
        assert type(p) is PendulumPlant and p.gamma == 0.4 and not p.exact
        with pytest.raises(ps.RangeError, match="inertia"):
            plant_of(ps.ModulatedPendulum(A=30.0), friction=0.2)
        with pytest.raises(ps.RangeError, match="gamma"):
            plant_of(self.PEND, gamma=math.nan)


class _ExactOneLink(PlantChecks):
    """The exact one-link plants: the reference is (3.6) from ``Subsystem.free_acceleration``,
    and the equations of motion (3.1) must hold at the acceleration (RNEA)."""

    def reference(self, plant, q, dq, phi, dphi, ddphi):
        sub, u = plant.subsystem, plant.tilt_vector
        tau = [-plant.friction * dq[0]]
        return sub.free_acceleration(
            np.r_[phi[0] * u, q], np.r_[dphi[0] * u, dq], ddphi[0] * u, tau_free=tau
        )

    def test_the_equations_of_motion_hold(self, plant):
        sub, u, nt = plant.subsystem, plant.tilt_vector, plant.n_tilt
        data = sub.model.createData()
        for q, dq, phi, dphi, ddphi in self._states(plant, n=5, seed=2):
            a = plant.acceleration(q, dq, phi, dphi, ddphi)
            qq, vv = np.r_[phi[0] * u, q], np.r_[dphi[0] * u, dq]
            tau = pin.rnea(sub.model, data, qq, vv, np.r_[ddphi[0] * u, a])
            assert tau[nt] == pytest.approx(-plant.friction * dq[0], abs=1e-10)

    def energy(self, plant, q, dq, phi):
        sub, u = plant.subsystem, plant.tilt_vector
        data = sub.model.createData()
        qq, vv = np.r_[phi[0] * u, q], np.r_[np.zeros(plant.n_tilt), dq]
        return pin.computeKineticEnergy(sub.model, data, qq, vv) + pin.computePotentialEnergy(
            sub.model, data, qq
        )


class TestExactPlantFixedAxis(_ExactOneLink):
    FRICTION = 0.2
    q0 = (1.0,)

    def make(self, friction):
        sub = _arm("fixed3").subsystem(free=["joint2"], locked={"joint3": D(30)})
        return plant_of(sub, friction)

    def test_plant_of_gives_an_exact_plant(self, plant):
        assert type(plant) is ExactPlant and plant.direction is None
        assert plant.stops == (_arm("fixed3").limits("joint2"),)


class TestExactPlantHexapod(_ExactOneLink):
    """Link 3 of the hexapod, the table tilted along the axis at gamma = 0.4 rad."""

    q0 = (1.2,)

    def make(self, friction):
        sub = _arm("hexapod4").subsystem(free=["joint3"], locked={"joint2": D(70)})
        return plant_of(sub, friction, gamma=0.4)

    def test_the_tilt_moves_the_table_along_its_direction(self, plant):
        assert plant.n_tilt == 2 and plant.gamma == 0.4
        assert_allclose(plant.direction, plant.subsystem.tilt_direction(0.4), rtol=0, atol=0)


class TestDoublePendulumPlant(PlantChecks):
    FRICTION = 0.2
    q0 = (0.6, 1.2)

    @staticmethod
    def dp():
        return _arm("hexapod4").subsystem(free=["joint2", "joint3"]).double_pendulum()

    def make(self, friction):
        return plant_of(self.dp(), friction)

    def reference(self, plant, q, dq, phi, dphi, ddphi):
        dp = plant.approximation
        tilt, gamma = math.hypot(*phi), math.atan2(phi[1], phi[0])  # (4.17)-(4.18)
        rhs = -(dp.coriolis(q, dq) + dp.gravity(q, tilt, gamma)) - plant.friction * dq
        return np.linalg.solve(dp.mass_matrix(q), rhs)

    def energy(self, plant, q, dq, phi):
        dp = plant.approximation
        tilt, gamma = math.hypot(*phi), math.atan2(phi[1], phi[0])
        return dp.kinetic_energy(q, dq) + dp.potential(q, tilt, gamma)

    def test_plant_of_gives_a_double_pendulum_plant(self, plant):
        assert type(plant) is DoublePendulumPlant and plant.stops is None
        if plant.friction == 0.0:
            assert_allclose(
                plant.acceleration([0.6, 1.2], [0.1, 0.2], [0.01, 0.02], [0, 0], [0, 0]),
                plant.approximation.acceleration_xy([0.6, 1.2], [0.1, 0.2], 0.01, 0.02),
                rtol=1e-12,
            )
        with pytest.raises(ps.RangeError, match="gamma"):
            plant_of(self.dp(), gamma=0.3)


class TestExactTwoLinkPlant(PlantChecks):
    FRICTION = 0.2
    q0 = (0.6, 1.2)

    @staticmethod
    def sub():
        return _arm("hexapod4").subsystem(free=["joint2", "joint3"])

    def make(self, friction):
        return plant_of(self.sub(), friction)

    def reference(self, plant, q, dq, phi, dphi, ddphi):
        return plant.subsystem.free_acceleration(
            np.r_[phi, q], np.r_[dphi, dq], ddphi, tau_free=-plant.friction * dq
        )

    def energy(self, plant, q, dq, phi):
        sub = plant.subsystem
        data = sub.model.createData()
        qq, vv = np.r_[phi, q], np.r_[0.0, 0.0, dq]
        return pin.computeKineticEnergy(sub.model, data, qq, vv) + pin.computePotentialEnergy(
            sub.model, data, qq
        )

    def test_the_equations_of_motion_hold(self, plant):
        sub = plant.subsystem
        data = sub.model.createData()
        for q, dq, phi, dphi, ddphi in self._states(plant, n=5, seed=2):
            a = plant.acceleration(q, dq, phi, dphi, ddphi)
            tau = pin.rnea(sub.model, data, np.r_[phi, q], np.r_[dphi, dq], np.r_[ddphi, a])
            assert_allclose(tau[2:], -np.asarray(plant.friction) * dq, atol=1e-10)

    def test_plant_of_gives_an_exact_two_link_plant(self, plant):
        assert type(plant) is ExactTwoLinkPlant and plant.n_tilt == 2
        assert plant.approximation == self.sub().double_pendulum()
        with pytest.raises(ps.RangeError, match="two tilt joints"):
            plant_of(_arm("fixed3").subsystem(free=["joint2", "joint3"]))


def test_plant_of_rejects_what_is_not_a_model():
    with pytest.raises(ps.RangeError, match="got str"):
        plant_of("fixed3")
    with pytest.raises(ps.RangeError, match="friction"):
        plant_of(TestPendulumPlant.PEND, friction=math.inf)


#: per-joint viscous friction (b2, b3) [N m s]: hexapod4's damping-matched defaults, rounded
PER_JOINT = (0.657, 0.266)


class TestDoublePendulumPlantPerJoint(TestDoublePendulumPlant):
    """Every check again with friction per joint, given as {joint: b}: the reference is
    H^-1 (-(C + G) - diag(b2, b3) dq) with the numbers of :data:`PER_JOINT`."""

    FRICTION = PER_JOINT

    def make(self, friction):
        if isinstance(friction, tuple):
            friction = dict(zip(("joint2", "joint3"), friction, strict=True))
        return plant_of(self.dp(), friction)

    def reference(self, plant, q, dq, phi, dphi, ddphi):
        dp = plant.approximation
        tilt, gamma = math.hypot(*phi), math.atan2(phi[1], phi[0])
        rhs = -(dp.coriolis(q, dq) + dp.gravity(q, tilt, gamma)) - np.diag(PER_JOINT) @ dq
        return np.linalg.solve(dp.mass_matrix(q), rhs)


class TestExactTwoLinkPlantPerJoint(TestExactTwoLinkPlant):
    """Every check again with friction per joint, given as a pair (b2, b3)."""

    FRICTION = PER_JOINT

    def reference(self, plant, q, dq, phi, dphi, ddphi):
        return plant.subsystem.free_acceleration(
            np.r_[phi, q], np.r_[dphi, dq], ddphi, tau_free=-np.diag(PER_JOINT) @ dq
        )

    def test_pinocchio_aba_with_the_damping_added_by_hand_agrees(self, plant):
        """Forward dynamics of the whole subsystem (ABA) under the tilt torque that the
        plant's accelerations need and the joints' damping torques -b_k dq_k: it gives back
        the imposed tilt acceleration and the plant's free accelerations."""
        sub = plant.subsystem
        data = sub.model.createData()
        for q, dq, phi, dphi, ddphi in self._states(plant, n=6, seed=3):
            a = plant.acceleration(q, dq, phi, dphi, ddphi)
            qq, vv = np.r_[phi, q], np.r_[dphi, dq]
            tau_tilt = pin.rnea(sub.model, data, qq, vv, np.r_[ddphi, a])[:2]
            damping = np.array([-PER_JOINT[0] * dq[0], -PER_JOINT[1] * dq[1]])
            acc = pin.aba(sub.model, data, qq, vv, np.r_[tau_tilt, damping])
            assert_allclose(acc, np.r_[ddphi, a], rtol=1e-9, atol=1e-9)
            # and friction per joint is not both joints' mean: it changes the accelerations
            mean = plant_of(sub, float(np.mean(PER_JOINT))).acceleration(q, dq, phi, dphi, ddphi)
            assert np.max(np.abs(mean - a)) > 1e-3 * np.max(np.abs(dq))


def test_scalar_friction_keeps_the_arithmetic_of_one_b_v():
    """A number b (or the pair (b, b)) gives bit for bit what (3.22)'s one b_v gave before
    the friction went per joint: r = -(C + G) - b dq, Cramer's rule on the 2x2 M."""
    dp = TestDoublePendulumPlant.dp()
    plants = [
        plant_of(dp, 0.2),
        plant_of(dp, (0.2, 0.2)),
        plant_of(dp, {"joint2": 0.2, "joint3": 0.2}),
    ]
    assert all(p.friction == 0.2 and isinstance(p.friction, float) for p in plants)
    rng = np.random.default_rng(5)
    for _ in range(20):
        q2, q3, d2, d3 = rng.uniform(0.2, 2.9), rng.uniform(0.2, 2.9), *rng.uniform(-1, 1, 2)
        px, py = rng.uniform(-0.05, 0.05, 2)
        phi, gamma = math.hypot(px, py), math.atan2(py, px)
        h = dp.mass_matrix((q2, q3))
        c = dp.coriolis((q2, q3), (d2, d3))
        g = dp.gravity((q2, q3), phi, gamma)
        r0, r1 = -(c[0] + g[0]) - 0.2 * d2, -(c[1] + g[1]) - 0.2 * d3
        a, b, d = h[0, 0], h[0, 1], h[1, 1]
        det = a * d - b * b
        want = ((d * r0 - b * r1) / det, (a * r1 - b * r0) / det)
        for p in plants:
            assert p.accel(q2, q3, d2, d3, px, py, 0.0, 0.0, 0.0, 0.0) == want


def test_friction_per_joint_is_refused_when_it_does_not_fit_the_joints():
    dp, sub = TestDoublePendulumPlant.dp(), TestExactTwoLinkPlant.sub()
    with pytest.raises(ps.JointNameError, match=r"names \['joint4'\].*joint2, joint3$"):
        plant_of(dp, {"joint2": 0.6, "joint4": 0.3})
    with pytest.raises(ps.JointNameError, match=r"leaves out \['joint3'\]"):
        plant_of(sub, {"joint2": 0.6})
    with pytest.raises(ps.RangeError, match="3 values for the 2 free joints"):
        plant_of(sub, (0.6, 0.3, 0.1))
    with pytest.raises(ps.RangeError, match="friction = -0.3 N m s must be >= 0"):
        plant_of(dp, (0.6, -0.3))
    with pytest.raises(ps.RangeError, match="'actual' needs the arm"):
        plant_of(dp, "actual")
    with pytest.raises(ps.RangeError, match="but the plant has its own"):
        plant_of(plant_of(sub, PER_JOINT), (0.266, 0.657))
    for bad in ({"joint2": 0.6, "joint4": 0.3}, (0.6,), "actual"):  # one line each
        with pytest.raises(ps.PinSnakeError) as err:
            plant_of(dp, bad)
        assert "\n" not in str(err.value)


def test_actual_friction_is_the_simulators_default_of_each_free_joint():
    """friction="actual" on a subsystem is what the simulator's Effects() gives its joints
    (Simulator.viscous, read independently from the simulator) - per joint, in order."""
    from pin_snake.sim import Simulator

    sub = TestExactTwoLinkPlant.sub()
    sim = Simulator(_arm("hexapod4"))
    want = {j: float(b) for j, b in zip(sim.passive, sim.viscous, strict=True)}
    plant = plant_of(sub, "actual")
    assert plant.friction == (want["joint2"], want["joint3"])
    assert_allclose(plant.friction, (0.657, 0.266), atol=5e-4)
    assert plant_of(sub.double_pendulum(), default_viscous(sub)).friction == (plant.friction)
    one = _arm("hexapod4").subsystem(free=["joint3"], locked={"joint4": D(30)})
    assert plant_of(one, "actual").friction == want["joint3"]
