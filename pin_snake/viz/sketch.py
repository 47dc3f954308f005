"""A matplotlib sketch of the arm in the wing-box, for machines without Chromium."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..kinematics import tip_position
from ..model import Arm
from .scene import _arm_plane_z
from .wingbox import WingBox


def snapshot_matplotlib(png, arm: Arm, q=None, wingbox: WingBox | None = None) -> Path:
    """A PNG of configuration q without a browser, drawn with matplotlib.

    The links as segments between their joints and tips, the wing-box's outline (skins, the
    spars' and ribs' edges, the porthole), in 3D, to scale, seen from behind the mast and the
    outboard side like the meshcat camera.  No pyplot: the caller's backend is left alone.

    Args:
        png: path of the PNG to write; its folder is created if missing.
        arm: the loaded arm.
        q: the arm's full configuration [rad], shape (arm.model.nq,); default neutral (folded,
            untilted).
        wingbox: the wing-box to draw (default :class:`WingBox()`).

    Returns:
        The path of the PNG written.
    """
    from matplotlib.figure import Figure  # no pyplot: the caller's backend is left alone

    box = wingbox or WingBox()
    q = pin.neutral(arm.model) if q is None else np.asarray(q, float)
    d = arm.model.createData()
    pin.forwardKinematics(arm.model, d, q)
    pts = [d.oMi[arm.joint_id(j)].translation for j in arm.passive_joints]
    pts = np.array([*pts, tip_position(arm, q)])
    # the mast: the tilt pivot, the foot of the joint-2 axis (the azimuth joint), joint 2
    foot = d.oMi[int(arm.model.parents[arm.joint_id(arm.passive_joints[0])])].translation
    mast = np.array([np.zeros(3), foot, pts[0]])
    fig = Figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    z0 = _arm_plane_z(arm) - box.skin_below_arm
    z1 = z0 + box.height
    (x0, x1), (y0, y1) = box.chord, box.span
    for z in (z0, z1):
        ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], [z] * 5, color="0.6", lw=0.8)
    for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        ax.plot([x, x], [y, y], [z0, z1], color="0.6", lw=0.8)
    ym, xm = (y0 + y1) / 2, (x0 + x1) / 2
    ax.text(x0, ym, z1, "front spar", color="0.4", fontsize=7)
    ax.text(xm, y1, z1, "inboard rib", color="0.4", fontsize=7)
    t = np.linspace(0, 2 * np.pi, 60)
    ax.plot(box.porthole[0] / 2 * np.cos(t), box.porthole[1] / 2 * np.sin(t), z0, color="k")
    ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=(0.95, 0.55, 0.1), lw=4)
    ax.plot(mast[:, 0], mast[:, 1], mast[:, 2], color="0.4", lw=3)
    zlo = min(0.0, z0)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_zlim(zlo, z1)
    ax.set_box_aspect((x1 - x0, y1 - y0, z1 - zlo))
    ax.view_init(elev=30, azim=-150)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{arm.name} in the wing-box")
    out = Path(png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    return out
