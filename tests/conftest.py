"""Shared fixtures: the embedded models, loaded once per session (models are immutable)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import pin_snake as ps
from pin_snake.trajectory import TiltTrajectory

REPO = Path(__file__).resolve().parents[1]


class Hold(TiltTrajectory):
    """A constant tilt ``phi`` [rad] (a scalar, or one value per tilt joint), for ever."""

    duration = math.inf

    def __init__(self, phi):
        self.value = np.atleast_1d(np.asarray(phi, float))

    def evaluate(self, t):
        z = np.zeros_like(self.value)
        return self.value, z, z


@pytest.fixture(scope="session")
def fixed3():
    return ps.load("fixed3")


@pytest.fixture(scope="session")
def hexapod4():
    return ps.load("hexapod4")


@pytest.fixture(scope="session")
def sub_fixed3(fixed3):
    """The 2-DOF system of 6.1.2: link 2 free, joint 3 locked at 30 deg."""
    return fixed3.subsystem(free=["joint2"], locked={"joint3": math.radians(30)})


def perturbed_urdf(path: Path, seed: int, out: Path) -> Path:
    """A copy of a URDF whose inertials get seeded offsets (also along z) and products of
    inertia, so that every term of the closed forms is exercised. Tensors stay positive."""
    rng = np.random.default_rng(seed)
    tree = ET.parse(path)
    for inertial in tree.getroot().iter("inertial"):
        origin = inertial.find("origin")
        xyz = np.array([float(v) for v in origin.get("xyz").split()])
        xyz += rng.uniform(-0.02, 0.02, 3)
        origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
        el = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        vals = {k: float(el.get(k)) for k in keys}
        m = np.array(
            [
                [vals["ixx"], vals["ixy"], vals["ixz"]],
                [vals["ixy"], vals["iyy"], vals["iyz"]],
                [vals["ixz"], vals["iyz"], vals["izz"]],
            ]
        )
        # rotate the principal axes by a random small rotation: stays positive definite
        a = rng.normal(size=3) * 0.3
        k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        th = np.linalg.norm(a)
        r = np.eye(3) + math.sin(th) / th * k + (1 - math.cos(th)) / th**2 * k @ k
        m = r @ m @ r.T
        for k_, (i, j) in zip(keys, [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)], strict=True):
            el.set(k_, repr(float(m[i, j])))
    tree.write(out)
    return out
