"""The arm models: the URDF generator of nested C-channel arms, and the embedded models it wrote.

The generator follows Ch. 2.3, Fig. 1-2 and 2-4.

The lowest layer of pin_snake: pure geometry and mass properties, no Pinocchio.  The folder
``data/`` holds the embedded models, ``fixed3`` and ``hexapod4``: each parameter file
(``.json``, an :class:`ArmSpec`) beside the URDF generated from it.  They are package data,
found through :mod:`importlib.resources` from a wheel and from a checkout alike.  Regenerate
them with ``python scripts/generate_models.py``; never edit the ``.urdf`` files by hand.

Geometry (all at the folded configuration, in the frame of the tilting body, z up). It is the
frame of the thesis's figures (DESIGN.md section 2): the folded arm lies along the tilt axis,
so a tilt gives the largest gravity torque at the fold and joint 2's singular angle is near
90 deg.

* The tilt pivot is the origin.  ``tilt`` (fixed axis) turns about -x, so that a positive tilt
  swings link 2 open from the fold (the sign of Fig. 4-3's phi_a); the hexapod table turns
  about +x (``tilt_x``) and then about its own +y (``tilt_y``), the thesis's phi_X and phi_Y.
* The azimuth axis, the mast (``neck``) and the joint-2 pin are one vertical line at
  ``(0, -mast_offset, .)``; ``mast_offset`` is the Denavit-Hartenberg ``a1`` of Appendix A,
  the links open towards the tilt axis.
* Every channel's mid-plane is at height ``arm_height``.  Its web is on the -y side, its open
  side (the leg tips) faces +y, and every pin is at ``y = 0``, ``pin_inset`` inside the leg
  tips, so each link swings out through the open side of the one it is nested in.
* Link 1 extends along +x from the joint-2 pin.  Link 2 is nested in it, pinned at the same
  end and extending along +x; link 3 is pinned at the far end of link 2 and folds back (-x),
  link 4 at the far end of link 3 extends along +x again: a zigzag.  Consecutive passive
  joints turn in opposite senses (axes +z, -z, +z, ...), the convention of (3.20), where the
  absolute angle of link 3 is theta2 - theta3.  theta_i = 0 is folded, theta_i = pi extended.
* Each passive joint carries its brake, encoder and bearing as one coaxial cylinder on the
  parent link spanning the parent's flanges (the pin unit).  An optional payload box sits in
  the open channel of the last link.

The thesis's printed (3.10)/(A.7) use a frame a quarter turn away from its figures: their
theta_2 is ours plus 90 deg (:mod:`pin_snake.appendix_a`).

Every primitive (box or cylinder) is both a visual and a collision shape, and each link's
inertial element is the exact composite of its primitives (parallel-axis theorem), so no
meshes are needed.
"""

from .fit import deployed_reach, folded_footprint, porthole_margin
from .geometry import MassProperties, Primitive, combine, link_mass_properties, link_primitives
from .spec import PORTHOLE_AXES, ArmSpec, BaseBody, Channel, JointHardware, Payload
from .urdf import build_urdf, tool_placement, write_model

__all__ = [
    "Channel",
    "JointHardware",
    "BaseBody",
    "Payload",
    "ArmSpec",
    "Primitive",
    "MassProperties",
    "link_primitives",
    "link_mass_properties",
    "build_urdf",
    "write_model",
    "tool_placement",
    "folded_footprint",
    "porthole_margin",
    "deployed_reach",
    "PORTHOLE_AXES",
    "combine",
]
