"""The modulated pendulum (3.9)/(3.18) as an arm (issue 13).

One rigid body whose exact dynamics are the pendulum's, so the simulator runs it like any arm.

A body on a revolute joint ``theta`` (axis the link plane's normal), carried by a tilt joint
``phi`` (an in-plane axis through the joint's origin), whose inertia about the joint's origin
is isotropic in the link plane: principal moments about its centre of mass I_a (along the
centre of mass' direction), I_b (in-plane, normal to it) and I_n (the normal), with
I_a = I_b + m r^2.  Its inertia about the origin is then K in every in-plane direction
(K = I_b + m r^2) and I_z = I_n + m r^2 about the normal, with no products, and its kinetic
energy is 1/2 K phi'^2 + 1/2 I_z theta'^2 whatever theta: the mass matrix is constant and
diagonal, so the passive joint's equation has no tilt-rate or tilt-acceleration terms.  With
the tilt axis at the angle s gamma in the link plane (s = ``axis_sign``) and the centre of
mass at theta + alpha + pi/2 from it, the potential is m g r sin(phi) sin(theta + alpha +
pi/2 - s gamma), and the passive equation is (3.9) exactly,
theta'' = A sin(theta + alpha - s gamma) sin(phi) - (b / I_z) theta', with A = m g r / I_z.

The body: m r^2 = I_z / 4, I_b = I_z / 2 (so I_a = 3 I_z / 4, I_n = 3 I_z / 4, a rigid body:
the triangle inequality holds), r = g / (4 A), m = 4 A^2 I_z / g^2.  I_z is the pendulum's
``inertia``, or 1 kg m^2 if it has none: torques and energies are then per unit inertia
[N m / (kg m^2), J / (kg m^2)].  The pendulum's ``mass`` and ``radius`` (informative) are not
used: only A, alpha, the inertia and the tilt axis enter (3.9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..approximate import G0, ModulatedPendulum
from ..errors import RangeError
from .arm import Arm, _arm_from_urdf

#: the tilt joint's and the passive joint's names (those of the pendulum's results)
TILT, PASSIVE = "phi", "theta"

#: the tilt's range [rad]: sin(phi) modulates gravity up to a quarter turn
TILT_RANGE = math.pi / 2

#: the passive joint's brake rating per unit inertia [N m / (kg m^2)]: the pendulum's lock
#: holds whatever gravity does (A <= 1e4 s^-2 in practice), and stops a moving link at once
BRAKE_RATING = 1e6


@dataclass(frozen=True)
class PendulumArm(Arm):
    """An :class:`Arm` built from a :class:`~pin_snake.approximate.ModulatedPendulum`.

    Attributes:
        pendulum: the pendulum it realises.
        unit_inertia: the pendulum had no inertia and the body has I_z = 1 kg m^2 (torques
            and energies per unit inertia).
    """

    pendulum: ModulatedPendulum | None = field(default=None, repr=False)
    unit_inertia: bool = False


def _urdf(pend: ModulatedPendulum, gamma: float, inertia: float, name: str) -> str:
    """The URDF text of the body of the module docstring."""
    r = G0 / (4.0 * pend.A)
    m = inertia / (4.0 * r * r)
    i_a, i_b, i_n = 0.75 * inertia, 0.5 * inertia, 0.75 * inertia
    beta = pend.alpha + math.pi / 2
    ax = pend.axis_sign * gamma
    big = BRAKE_RATING * inertia
    return f"""<?xml version="1.0"?>
<robot name="{name}">
  <link name="base"/>
  <link name="link1"/>
  <link name="body">
    <inertial>
      <origin xyz="{r * math.cos(beta)!r} {r * math.sin(beta)!r} 0" rpy="0 0 {beta!r}"/>
      <mass value="{m!r}"/>
      <inertia ixx="{i_a!r}" ixy="0" ixz="0" iyy="{i_b!r}" iyz="0" izz="{i_n!r}"/>
    </inertial>
  </link>
{_joint(TILT, "base", "link1", (math.cos(ax), math.sin(ax)), -TILT_RANGE, TILT_RANGE, 1e12)}
{_joint(PASSIVE, "link1", "body", (0.0, 0.0), 0.0, math.pi, big)}
</robot>
"""


def _joint(name: str, parent: str, child: str, axis_xy, lower: float, upper: float, effort):
    """A revolute joint's URDF element, its axis (x, y, 0) or, for (0, 0), the normal z."""
    ax = f"{axis_xy[0]!r} {axis_xy[1]!r} 0" if any(axis_xy) else "0 0 1"
    return f"""  <joint name="{name}" type="revolute">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <axis xyz="{ax}"/>
    <limit lower="{lower!r}" upper="{upper!r}" effort="{effort!r}" velocity="1e12"/>
  </joint>"""


def pendulum_arm(pend: ModulatedPendulum, gamma: float | None = None) -> PendulumArm:
    """The arm whose exact dynamics are the modulated pendulum (see the module docstring).

    Args:
        pend: the pendulum.
        gamma: the tilt axis [rad] (default the pendulum's own).

    Returns:
        The :class:`PendulumArm`: tilt joint ``phi`` (range +-90 deg), passive joint
        ``theta`` (end stops at 0 and pi, a brake that holds at once), named
        ``ModulatedPendulum(A=..., alpha=...)``.

    Raises:
        RangeError: ``pend`` is not a ModulatedPendulum, or ``gamma`` is not finite.
    """
    if not isinstance(pend, ModulatedPendulum):
        raise RangeError(
            "simulate() takes a Subsystem, an Arm or a ModulatedPendulum, got "
            f"{type(pend).__name__}"
        )
    gamma = pend.resolve_gamma(gamma)
    inertia = 1.0 if pend.inertia is None else float(pend.inertia)
    name = f"ModulatedPendulum(A={pend.A:.6g}, alpha={pend.alpha:.6g})"
    return _arm_from_urdf(
        _urdf(pend, gamma, inertia, name),
        f"<{name}>",
        roles=((TILT,), (PASSIVE,)),
        cls=PendulumArm,
        pendulum=pend,
        unit_inertia=pend.inertia is None,
    )
