"""The tilt drives of the actual system.

Their reflected inertia (Pinocchio ``armature`` on the simulator's models) and, for the
hexapod, the tilt torque and speed its legs can give.

* Fixed axis (fixed3): the thesis's AC servo (0.64 N m, 3000 rpm) through a 100:1 harmonic
  drive (6.1).  Its rotor's inertia is not given; we take a catalogue value for a 200 W servo
  of that rating, 0.14e-4 kg m^2 (Panasonic MINAS A6 MSMF022, low inertia, without brake;
  Yaskawa's SGM7J-02 lists 0.263e-4 at medium inertia), reflected as N^2 J = 0.14 kg m^2 at
  the tilt.  The harmonic drive's wave generator (of the order of 0.1e-4 kg m^2 more at the
  motor) is not included.  Torque and speed limits stay the URDF's (0.64 N m x 100, 3000 rpm
  / 100: the thesis's figures).
* Hexapod (hexapod4): six ball-screw legs (6.2: "AC servomotors coupled to linear ball screw
  mechanisms"; the thesis gives no ratings).  Ours (:class:`LegDrive`): the same 200 W servo
  class on a 5 mm lead screw, efficiency 0.9, direct drive: a leg pushes F = 2 pi eta T / l =
  724 N at rated torque, moves at n l = 0.25 m/s, and its rotor is a reflected mass
  J (2 pi / l)^2 = 22.1 kg along the leg.  Through the legs' Jacobian of
  :class:`~pin_snake.kinematics.Hexapod` (its geometry is ours too) that gives each tilt axis
  an armature of 2.23 kg m^2, a torque limit of 419 N m (tilt_x) and 367 N m (tilt_y), each
  with the other axis' torque zero and the legs also carrying the table and arm, and a speed
  limit of 1.45 and 1.38 rad/s.  These replace the 64 N m and 3.14 rad/s of the fixed3
  drive that the hexapod's URDF carries (no basis for a hexapod, audit-ch3-sim 3).
  The servo clips each axis' torque on its own: a combination of both axes near both limits
  can ask a leg for more than 724 N; this is not checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import Hexapod
from ..model import Arm

#: rotor inertia of the 200 W, 0.64 N m, 3000 rpm AC servo [kg m^2] (MINAS A6 MSMF022)
ROTOR_INERTIA = 0.14e-4
#: the harmonic drive's ratio (6.1)
GEAR_RATIO = 100.0
#: gravity [m/s^2]
G = 9.81


@dataclass(frozen=True)
class LegDrive:
    """A hexapod leg: an AC servo driving a ball screw (values ours, see the module docstring).

    Attributes:
        rotor_inertia: the motor's rotor inertia [kg m^2].
        rated_torque: the motor's rated torque [N m].
        rated_speed: the motor's rated speed [rpm].
        lead: the screw's lead [m per revolution].
        efficiency: the screw's efficiency (0-1).
    """

    rotor_inertia: float = ROTOR_INERTIA
    rated_torque: float = 0.64
    rated_speed: float = 3000.0
    lead: float = 0.005
    efficiency: float = 0.9

    @property
    def force_limit(self) -> float:
        """Axial force at rated torque [N]: 2 pi eta T / lead."""
        return 2.0 * math.pi * self.efficiency * self.rated_torque / self.lead

    @property
    def speed_limit(self) -> float:
        """Leg speed at rated speed [m/s]."""
        return self.rated_speed / 60.0 * self.lead

    @property
    def reflected_mass(self) -> float:
        """The rotor's inertia seen along the leg [kg]: J (2 pi / lead)^2."""
        return self.rotor_inertia * (2.0 * math.pi / self.lead) ** 2


def _leg_wrench_matrix(hexapod: Hexapod) -> tuple[np.ndarray, np.ndarray]:
    """The legs' wrench matrix and tilt Jacobian on a level table.

    A (6 x 6): the wrench at the tilt pivot [force; moment] of unit leg forces; and the legs'
    Jacobian dL/d(phi_x, phi_y) [m/rad] (6 x 2).
    """
    b, p = hexapod.anchors()
    d = p - b
    u = d / np.linalg.norm(d, axis=1)[:, None]
    arm = np.cross(p, u)
    return np.vstack([u.T, arm.T]), arm[:, :2]


@dataclass(frozen=True)
class TiltDrive:
    """The tilt drive a simulation uses.

    Attributes:
        armature: reflected drive inertia of each tilt joint [kg m^2].
        effort: torque limit of each tilt joint [N m].
        velocity: speed limit of each tilt joint [rad/s].
        source: what the numbers come from.
    """

    armature: np.ndarray
    effort: np.ndarray
    velocity: np.ndarray
    source: str


def hexapod_drive(hexapod: Hexapod, leg: LegDrive, supported_mass: float) -> TiltDrive:
    """The tilt drive of a Stewart platform's legs about the table's x and y axes.

    Args:
        hexapod: the platform's geometry.
        leg: the leg drive.
        supported_mass: mass the legs carry (table and arm) [kg], its weight taken at the
            pivot (the arm's moment is part of the tilt torque).

    Returns:
        The :class:`TiltDrive` about (phi_x, phi_y), arrays of shape (2,): the armature
        m_r sum_i (dL_i/dphi)^2 [kg m^2], and each axis' torque limit [N m]: the largest |tau|
        about it for which every leg's force, with the weight's share, stays within the leg's
        limit; the speed limit [rad/s] at which the fastest leg reaches its own.
    """
    a, jac = _leg_wrench_matrix(hexapod)
    f_weight = np.linalg.solve(a, [0.0, 0.0, supported_mass * G, 0.0, 0.0, 0.0])
    effort = []
    for k in (3, 4):  # moments about x and y
        f_unit = np.linalg.solve(a, np.eye(6)[k])
        effort.append(float(np.min((leg.force_limit - np.abs(f_weight)) / np.abs(f_unit))))
    armature = leg.reflected_mass * np.einsum("ij,ij->j", jac, jac)
    velocity = leg.speed_limit / np.abs(jac).max(axis=0)
    return TiltDrive(armature, np.array(effort), velocity, "hexapod ball-screw legs (ours)")


def tilt_drive(arm: Arm, effort: np.ndarray, velocity: np.ndarray) -> TiltDrive:
    """The tilt drive of ``arm``: the harmonic drive on a fixed axis, the legs on a table.

    Args:
        arm: the loaded arm.
        effort: the URDF's tilt torque limits [N m], shape (n_tilt,) (kept on a fixed axis).
        velocity: the URDF's tilt speed limits [rad/s], shape (n_tilt,) (kept on a fixed
            axis).

    Returns:
        The :class:`TiltDrive`: on a fixed axis the armature N^2 J_r = 0.14 kg m^2 and the
        URDF's limits; on a table :func:`hexapod_drive` of the default :class:`LegDrive`,
        the legs carrying the mass of every body of the arm's model.
    """
    if len(arm.tilt_joints) == 1:  # a fixed axis (fixed3, or the pendulum's)
        n2j = np.array([GEAR_RATIO**2 * ROTOR_INERTIA])
        return TiltDrive(n2j, effort, velocity, "AC servo, harmonic drive 100:1 (6.1)")
    mass = sum(arm.model.inertias[j].mass for j in range(1, arm.model.njoints))
    return hexapod_drive(Hexapod(), LegDrive(), mass)
