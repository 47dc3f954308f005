"""Kinematics of the arm and its base: the end-effector, a result's configurations, Stewart legs.

The hexapod's Stewart legs come with their inverse kinematics.

* :class:`Hexapod`: a Stewart platform under hexapod4's table (six legs, base and table anchor
  circles) with its inverse kinematics: leg lengths from the table's tilt, and the frames where
  a leg leaves its stroke.  The geometry is ours (the thesis gives none): base circle radius
  0.30 m at 0.45 m below the tilt pivot, table anchors on a 0.20 m circle at the pivot, anchor
  pairs 20 deg apart, stroke +-50 mm about the level-table length (a 15 deg tilt of the
  table needs 46.1 mm about x, 47.1 mm about y, at most 48.3 mm about any axis).  Its anchors
  are fixed in the table's frame, whose tilt axes (``tilt_x`` about x, ``tilt_y`` about y) do
  not depend on where the arm points, so it is drawn the same whatever the arm's layout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import Arm


@dataclass(frozen=True)
class Hexapod:
    """A Stewart platform under hexapod4's table (geometry ours, see the module docstring).

    Attributes:
        base_radius: radius of the base anchor circle [m].
        table_radius: radius of the table anchor circle [m], at the tilt pivot's height.
        base_z: height of the base anchors relative to the tilt pivot [m].
        pair_angle_deg: angle between the two anchors of a pair [deg].
        stroke: leg stroke either side of the level-table length [m].
    """

    base_radius: float = 0.30
    table_radius: float = 0.20
    base_z: float = -0.45
    pair_angle_deg: float = 20.0
    stroke: float = 0.05

    def anchors(self) -> tuple[np.ndarray, np.ndarray]:
        """Anchor points of the six legs, leg i joining base anchor i to table anchor i.

        Returns:
            (base anchors in the world [m], table anchors in the table frame [m]), each of
            shape (6, 3).
        """
        half = math.radians(self.pair_angle_deg) / 2
        b, p = [], []
        for k in range(3):
            c = math.radians(120 * k)
            for s in (-1, 1):
                a = c + s * half
                b.append(
                    [self.base_radius * math.cos(a), self.base_radius * math.sin(a), self.base_z]
                )
                a2 = c + math.radians(60) + s * half
                p.append([self.table_radius * math.cos(a2), self.table_radius * math.sin(a2), 0.0])
        b, p = np.array(b), np.array(p)
        # leg i joins base anchor i to the nearest table anchor (the usual zigzag)
        order = [5, 0, 1, 2, 3, 4]
        return b, p[order]

    def leg_lengths(self, rotation: np.ndarray, translation=None) -> np.ndarray:
        """Leg lengths for a table pose (inverse kinematics).

        Args:
            rotation: the table's orientation in the world, shape (3, 3), about the tilt
                pivot.
            translation: the pivot's displacement from its level-table position [m], shape
                (3,) (Fig. 2-8(b)'s translations of the table); None is none.

        Returns:
            Leg lengths [m], shape (6,).
        """
        b, p = self.anchors()
        t = np.zeros(3) if translation is None else np.asarray(translation, float)
        return np.linalg.norm((rotation @ p.T).T + t - b, axis=1)

    def nominal(self) -> np.ndarray:
        """Leg lengths of the level table, the middle of each leg's stroke.

        Returns:
            Leg lengths [m], shape (6,).
        """
        return self.leg_lengths(np.eye(3))


def tip_in_link(arm: Arm) -> tuple[int, np.ndarray]:
    """The end-effector: the far end of the last link's longest visual box.

    Args:
        arm: the loaded arm.

    Returns:
        (Pinocchio id of the last passive joint, the point [m] in that joint's frame, shape
        (3,)); the point is the origin if the last link has no box.
    """
    j = arm.joint_id(arm.passive_joints[-1])
    best, far = -1.0, np.zeros(3)
    for go in arm.visual_model.geometryObjects:
        if go.parentJoint != j:
            continue
        half = getattr(go.geometry, "halfSide", None)
        if half is None:
            continue
        k = int(np.argmax(half))
        if half[k] > best:
            best = float(half[k])
            axis = go.placement.rotation[:, k]
            c = go.placement.translation
            ends = [c + axis * half[k], c - axis * half[k]]
            far = max(ends, key=lambda e: float(np.linalg.norm(e)))
    return j, far


def tip_position(arm: Arm, q) -> np.ndarray:
    """The end-effector's position in the world (:func:`tip_in_link`).

    Args:
        arm: the loaded arm.
        q: the arm's full configuration [rad], shape (arm.model.nq,).

    Returns:
        Position [m] in the world, shape (3,).
    """
    j, local = tip_in_link(arm)
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, np.asarray(q, float))
    return d.oMi[j].act(local)


def configuration_at(arm: Arm, result, i: int) -> np.ndarray:
    """The arm's full configuration at sample i of a simulation result.

    Args:
        arm: the loaded arm.
        result: anything with ``names`` (joint names, naming all of the arm's joints) and ``q``
            (joint angles [rad], shape (n_samples, len(names))), as
            :class:`~pin_snake.sim.SimulationResult`.
        i: sample index.

    Returns:
        q [rad], shape (arm.model.nq,).

    Raises:
        RangeError: an angle outside its joint's limits.
    """
    names = list(result.names)
    return arm.configuration({n: float(result.q[i, names.index(n)]) for n in arm.joint_names})
