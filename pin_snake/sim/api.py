"""``simulate``: one run on an arm, a subsystem or the pendulum."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import RangeError
from ..model import Arm, PendulumArm, Subsystem, pendulum_arm
from .config import BrakeEvent, Effects, _angles
from .engine import Simulator
from .result import SimulationResult, _add_phase


def simulate(
    model,
    driver,
    t_final: float,
    theta0=None,
    *,
    free: Sequence[str] | None = None,
    locked: dict[str, float] | None = None,
    effects: Effects | None = None,
    dt: float = 1e-3,
    lam: float = 100.0,
    substeps: int = 1,
    servo: str | None = None,
    lock_at_rest: bool = False,
    lock_after: float = 0.0,
    brake_events: Sequence[BrakeEvent] = (),
    record_every: int = 1,
    target=None,
) -> SimulationResult:
    """Simulate one move on the actual system (DESIGN.md section 5).

    Args:
        model: a :class:`~pin_snake.model.Subsystem` (its free joints are released, its locked
            joints start at their lock angles), an :class:`~pin_snake.model.Arm` (release
            ``free``, lock the rest at ``locked``), or a
            :class:`~pin_snake.approximate.ModulatedPendulum` (the approximate model, run as
            the arm :func:`~pin_snake.model.pendulum_arm` whose exact dynamics it is: joints
            ``phi`` and ``theta``, the tilt a pseudo-input, effects ideal by default).
        driver: a tilt trajectory (``phi``, ``dphi``, ``ddphi``, ``duration``) or a controller
            ``f(t, Measurement) -> phi_d`` (or ``(phi_d, dphi_d, ddphi_d)``).
        t_final: simulated time [s] (> 0, at most ``MAX_TICKS`` control periods).
        theta0: initial angle(s) of the free joint(s) [rad] (a number, a sequence in the order
            of the free joints, or a dict); joints not given start at 0 (folded).
        free: the passive joints an :class:`~pin_snake.model.Arm` releases (default none);
            on a Subsystem or the pendulum it may only repeat their own free joints.
        locked: lock angles {joint: angle [rad]} of the braked joints of an Arm (joints not
            named: 0, folded); on a Subsystem they add to or replace its lock angles; the
            pendulum has none.
        effects: unmodelled effects; default ``Effects()`` for arms, ideal for the pendulum.
        dt: control period [s] (in ``DT_RANGE``): servo, controller and sensors run at 1/dt.
        lam: servo gain lambda of (D.1) [1/s] (error dynamics (D.2)); the digital servo needs
            lam * dt <= 0.5.
        substeps: RK4 steps per control period (a positive integer).
        servo: ``"digital"`` (the default on arms), ``"ideal"`` or ``"pseudo"`` (see
            :class:`Simulator`).  On the pendulum the tilt is a pseudo-input (``"pseudo"``:
            it follows a trajectory exactly, a controller's command is held over each
            period): another ``servo`` or a ``lam`` is refused, and so are a plant error
            (``mass_error``, ``com_error``: its plant is (3.9)) and ``Effects.viscous=None``.
            Friction, the hose, brake events and a brake's engagement time work on its joint
            ``theta`` when the pendulum has an ``inertia``; without one the body has
            I_z = 1 kg m^2, friction is refused, and torques and energies are per unit
            inertia.  A driver with a ``reset()`` method (a controller) is reset first, so
            a controller reused for another run starts fresh.
        lock_at_rest: engage each free joint's brake when its velocity crosses zero after
            ``lock_after`` seconds (the lock of 4.1.4).
        lock_after: the time from which ``lock_at_rest`` watches for the zero velocity [s]
            (>= 0).
        brake_events: further scheduled or conditional brake events.
        record_every: record one control period in this many (a positive integer; the last
            one is always recorded).
        target: target angle(s) of the free joint(s) [rad] (as ``theta0``); ``result.phases``
            then holds the move with its final error.

    Returns:
        The :class:`SimulationResult`: its ``phases`` hold one phase ``"move"`` over
        [0, t_final], its ``meta["free"]`` the free joints.

    Raises:
        RangeError: ``t_final``, ``dt`` or ``lock_after`` not a finite number in its range
            (``dt`` in ``DT_RANGE``, too many ticks), ``effects`` not an :class:`Effects`, a
            plan that did not succeed, ``free`` or ``locked`` conflicting with the model, a
            ``servo``, ``lam`` or effect the pendulum refuses, a trajectory that tilts beyond
            the tilt joints' range, or an angle outside its joint's limits.
        JointNameError: a joint name that is not one of the arm's (passive) joints.
    """
    t_final, dt, lock_after = _checked(driver, t_final, dt, lock_after, effects)
    arm, free, lock = _arm_free_locked(model, free, locked)
    servo, effects = _servo_effects(arm, servo, lam, effects)
    angles = {**lock, **_angles(free, theta0, "theta0")}
    q0 = arm.configuration(angles)
    _check_tilt_range(arm, driver, t_final)
    events = list(brake_events)
    if lock_at_rest:
        events += [BrakeEvent(j, "engage", when="zero_velocity", after=lock_after) for j in free]
    sim = Simulator(arm, effects, dt=dt, lam=lam, substeps=substeps, servo=servo)
    res = sim.run(
        q0,
        [(0.0, float(t_final), driver)],
        t_final,
        released=free,
        brake_events=events,
        record_every=record_every,
    )
    res.meta["free"] = list(free)
    _add_phase(res, "move", free, 0.0, float(t_final), target)
    return res


def _checked(driver, t_final, dt, lock_after, effects) -> tuple[float, float, float]:
    """``simulate``'s checks of its arguments, and the reset of a reused controller.

    Returns:
        (t_final [s], dt [s], lock_after [s]) as floats.
    """
    t_final = _number("t_final", t_final, "s", positive=True)
    dt = _number("dt", dt, "s", positive=True)
    lock_after = _number("lock_after", lock_after, "s")
    if lock_after < 0:
        raise RangeError(f"lock_after = {lock_after!r} s must be >= 0 (the brake arms then)")
    if effects is not None and not isinstance(effects, Effects):
        raise RangeError(f"effects = {effects!r} must be an Effects (or None for the default)")
    if not bool(getattr(driver, "success", True)):  # a Plan that failed: never run silently
        raise RangeError(
            f"the plan did not succeed (status {getattr(driver, 'status', '?')}: "
            f"{getattr(driver, 'message', '')}); simulate plan.trajectory to run it anyway"
        )
    if callable(getattr(driver, "reset", None)):
        driver.reset()  # a controller reused for another run starts fresh
    return t_final, dt, lock_after


def _servo_effects(arm: Arm, servo, lam, effects) -> tuple[str, Effects | None]:
    """The servo and effects of a run.

    An arm's are as given (servo default ``"digital"``); on the modulated pendulum the tilt is
    a pseudo-input (``servo="pseudo"``), its effects default ideal and are checked
    (:func:`_check_pendulum_effects`).
    """
    if not isinstance(arm, PendulumArm):
        return ("digital" if servo is None else servo), effects
    unused = [
        n for n, given in (("servo", servo not in (None, "pseudo")), ("lam", lam != 100.0)) if given
    ]
    if unused:
        raise RangeError(
            f"simulate() on the modulated pendulum has no tilt servo: {', '.join(unused)} would "
            "be ignored (the tilt is a pseudo-input)"
        )
    effects = Effects.ideal() if effects is None else effects
    _check_pendulum_effects(arm, effects)
    return "pseudo", effects


def _check_pendulum_effects(arm: PendulumArm, e: Effects) -> None:
    """Check the effects the modulated pendulum takes.

    No plant error (its plant is (3.9) itself), the viscous friction as a number or a mapping,
    and friction only with its inertia.
    """
    if e.mass_error or e.com_error:
        raise RangeError(
            f"Effects.mass_error = {e.mass_error!r}, com_error = {e.com_error!r}: the modulated "
            "pendulum's plant is (3.9) itself (limit 0); give it another A or alpha instead"
        )
    if e.viscous is None:
        raise RangeError(
            "Effects.viscous = None (the arms' damping-matched default): give the modulated "
            "pendulum's viscous friction as a number [N m s]"
        )
    fric = {"viscous": e.viscous, "coulomb": e.coulomb, "stiction": e.stiction}
    fric.update(hose_stiffness=e.hose_stiffness, hose_damping=e.hose_damping)
    given = {
        k: v for k, v in fric.items() if (v if not isinstance(v, Mapping) else any(v.values()))
    }
    if given and arm.unit_inertia:
        k, v = next(iter(given.items()))
        unit = "N m s" if k in ("viscous", "hose_damping") else "N m"
        raise RangeError(
            f"{k} friction {v} {unit} needs the pendulum's inertia [kg m^2]: "
            "ModulatedPendulum(A, alpha, inertia=...)"
        )


def _arm_free_locked(model, free, locked) -> tuple[Arm, tuple[str, ...], dict[str, float]]:
    """The arm, its free joints and its locked angles [rad] from a Subsystem or an Arm.

    Returns:
        (arm, free joint names, {locked joint: angle [rad]}).
    """
    if isinstance(model, Subsystem):
        if free is not None and tuple(free) != model.free_joints:
            raise RangeError(
                f"free={list(free)} conflicts with the subsystem's {list(model.free_joints)}"
            )
        return model.arm, model.free_joints, {**model.locked, **(locked or {})}
    if isinstance(model, Arm):
        return model, tuple(free or ()), dict(locked or {})
    arm = pendulum_arm(model)  # the modulated pendulum as an arm (or a RangeError)
    if free is not None and tuple(free) != arm.passive_joints:
        raise RangeError(f"free={list(free)}: the modulated pendulum's free joint is 'theta'")
    if locked:
        raise RangeError(f"locked={locked}: the modulated pendulum has no joint to lock")
    return arm, arm.passive_joints, {}


def _number(name: str, value, unit: str, positive: bool = False) -> float:
    """``value`` as a finite float (> 0 with ``positive``), or a RangeError naming it."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise RangeError(f"{name} = {value!r} must be a number [{unit}]")
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0):
        raise RangeError(f"{name} = {v!r} {unit} must be {'> 0 and ' if positive else ''}finite")
    return v


def _check_tilt_range(arm: Arm, driver, t_final: float) -> None:
    """Refuse, before the run, a tilt trajectory that asks for more than the tilt joints' range.

    A controller's commands are clipped at run time instead, and the clipping is an event.
    """
    traj = getattr(driver, "trajectory", driver)
    if not all(hasattr(traj, k) for k in ("phi", "dphi", "ddphi")):
        return
    limit = min(min(abs(x) for x in arm.limits(j)) for j in arm.tilt_joints)
    quick = getattr(traj, "max_abs", None)
    if callable(quick) and quick() < limit - 1e-6:  # a fine sample of |phi|, well inside
        return
    span = min(float(getattr(traj, "duration", t_final)), t_final)
    ts = np.linspace(0.0, span, 2001)
    mags = [float(np.linalg.norm(np.atleast_1d(traj.phi(t)))) for t in ts]
    k = int(np.argmax(mags))
    if mags[k] > limit + 1e-9:
        raise RangeError(
            f"the trajectory tilts {math.degrees(mags[k]):.4g} deg at t = {ts[k]:.3g} s, beyond "
            f"the tilt joints' range +-{math.degrees(limit):.4g} deg"
        )
