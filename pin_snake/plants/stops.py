"""The end-stop model of two free links (4.2 on the exact arm).

A link held on its stop, the stop force that holds it, when the stop lets go, and the plastic
impulse of a link reaching it.

Every function takes a two-link plant with ``mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx,
ddpy) -> ((m22, m23, m33), (r2, r3))``, M ddq = r, and ``accel`` from it.  The planners'
shooting (:meth:`ExactTwoLinkPlant.shoot`) and the certifying replay
(:func:`pin_snake.planning.certify.replay_double`) share them.
"""

from __future__ import annotations

__all__ = ["PRESS_EPS", "held_dynamics", "release_pulled", "stop_impulse", "stop_push"]

#: Stop force [N m] below which a held link is let go (a stop never pulls; a zero force, as at
#: zero tilt, keeps the link resting there instead of releasing and re-catching it at once).
PRESS_EPS = 1e-9


def held_dynamics(plant, held, q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy):
    """Accelerations of two free links, those in ``held`` resting on their stops.

    With joint k held (a_k = 0) and the other, o, free: a_o = r_o / M_oo and
    lambda_k = M_ko a_o - r_k, from M ddq = r + lambda e_k (``plant.mass_bias``).

    Args:
        plant: a two-link plant.
        held: {joint index: side} (-1 the low stop, +1 the high one).
        q2: joint 2's reading [rad].
        q3: joint 3's reading [rad].
        d2: joint 2's rate [rad/s].
        d3: joint 3's rate [rad/s].
        px: the table tilt phi_x [rad].
        py: the table tilt phi_y [rad].
        dpx: phi_x' [rad/s].
        dpy: phi_y' [rad/s].
        ddpx: phi_x'' [rad/s^2].
        ddpy: phi_y'' [rad/s^2].

    Returns:
        ((a2, a3) [rad/s^2], {k: the stop force lambda_k [N m] on each held link k}).
    """
    if not held:
        return plant.accel(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy), {}
    (m22, m23, m33), (r2, r3) = plant.mass_bias(q2, q3, d2, d3, px, py, dpx, dpy, ddpx, ddpy)
    if len(held) == 2:
        return (0.0, 0.0), {0: -r2, 1: -r3}
    if 0 in held:  # joint 2 held, joint 3 free
        a3 = r3 / m33
        return (0.0, a3), {0: m23 * a3 - r2}
    a2 = r2 / m22
    return (a2, 0.0), {1: m23 * a2 - r3}


def stop_push(plant, held, k: int, y, tl) -> float:
    """The stop force on held link k [N m], signed > 0 while the stop must push it into place.

    ``y`` = (q2, q3, d2, d3), ``tl`` the tilt row (px, py, dpx, ...).
    """
    return -held[k] * held_dynamics(plant, held, *y, *tl)[1][k]


def release_pulled(plant, held, y, tl) -> dict:
    """``held`` with every link let go whose stop would have to pull.

    A link whose force is below -PRESS_EPS in the mode goes, the most pulled first, until the
    rest push.
    """
    held = dict(held)
    while held:
        force = {k: stop_push(plant, held, k, y, tl) for k in held}
        k = min(force, key=force.get)
        if force[k] >= -PRESS_EPS:
            break
        del held[k]
    return held


def stop_impulse(plant, k, q2, q3, d2, d3, tl) -> tuple[float, float]:
    """Rates (d2, d3) [rad/s] after a plastic impulse on link k stops it (the other one free).

    iota = -d_k / (M^-1)_kk, d_o += (M^-1)_ok iota.
    """
    (m22, m23, m33), _ = plant.mass_bias(q2, q3, d2, d3, *tl)
    # M^-1 = [[m33, -m23], [-m23, m22]] / det: (M^-1)_ok / (M^-1)_kk = -m23 / m_oo
    d = [d2, d3]
    m_oo = m33 if k == 0 else m22
    d[1 - k] += d[k] * m23 / m_oo
    d[k] = 0.0
    return d[0], d[1]
