"""The simulator's hot paths (pin_snake/sim/hotpath.py): the reduced models cached per phase."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

import pin_snake as ps
from pin_snake.sim import Simulator
from pin_snake.sim.hotpath import reduced_models


def _aba(models, q, v, tau):
    plant, pdata = models[0], models[1]
    return pin.aba(plant, pdata, q, v, tau).copy()


def test_cached_models_are_the_rebuilt_ones_and_the_key_holds_the_locked_angles():
    sim = Simulator(ps.load("fixed3"))
    moving = (*sim.tilt, "joint2")
    q = np.zeros(len(sim.names))
    q[sim.names.index("joint3")] = math.radians(30)
    first = reduced_models(sim, q, moving)
    q_again = q.copy()
    q_again[sim.names.index("joint2")] = 0.7  # a moving joint's angle is not baked in
    assert reduced_models(sim, q_again, moving) is first
    assert first[0].nq == 2  # the tilt and joint2; azimuth and joint3 locked
    qm, vm, tau = np.array([0.1, 0.4]), np.array([0.2, -0.3]), np.array([1.0, 0.05])
    # an independent build of the same reduced model gives the same numbers, bit for bit
    lock = [sim.arm.model.getJointId(n) for n in sim.names if n not in moving]
    fresh = pin.buildReducedModel(sim.plant_model, lock, q)
    ref = pin.aba(fresh, fresh.createData(), qm, vm, tau)
    assert np.array_equal(_aba(first, qm, vm, tau), ref)
    # another lock angle of joint3 is another model (its placement differs)
    q_other = q.copy()
    q_other[sim.names.index("joint3")] = math.radians(60)
    other = reduced_models(sim, q_other, moving)
    assert other is not first
    assert not np.allclose(_aba(other, qm, vm, tau), ref)
