"""Configuration of a simulation.

The unmodelled effects, brake events, moves, the measurement a controller sees, and the
bounds on a run's size.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._checks import MISSING, number, renamed
from ..errors import RangeError

TWO_PI = 2.0 * math.pi
#: the safe state levels the tilt over this time [s] (a quintic from the tilt at the fault)
SAFE_RAMP = 0.5

#: a spring-applied electromagnetic brake's engagement time [s]: INTORQ BFK458 brakes of 4 to
#: 32 N m (operating instructions BA 14.0217, Tab. 9, DC-side switching) take t11 = 15-28 ms
#: from the command to the first torque and t1 = 28-53 ms to full torque; 20 ms of dead time then
#: the full rating stands for t11 plus part of the rise t12.  (fixed3's brakes are pneumatic;
#: the thesis gives no timing for them, and we use the same value.)
BRAKE_ENGAGE_TIME = 0.02
#: the longest engagement time accepted [s]
MAX_ENGAGE_TIME = 1.0


def _check_engage_time(v) -> None:
    number("Effects.brake_engage_time", v, "s", lo=0.0, hi=MAX_ENGAGE_TIME)


@dataclass(frozen=True)
class Effects:
    """Unmodelled effects of the actual system.

    ``Effects()`` has plausible values; ``Effects.ideal()`` switches every one off (the
    nominal model, exact sensors).  Every field is checked on construction: a value out of
    its range raises :class:`~pin_snake.errors.RangeError`.

    Attributes:
        viscous: viscous friction b_v of the passive joints [N m s]: a number (every joint),
            a mapping {joint name: b_v} (joints it does not name take the default), or None,
            the default: each joint gets the damping ratio that the thesis's b_v = 0.2 N m s
            (6.1.1) gives fixed3's link 2, zeta = 1.02 at a 1 deg tilt
            (:func:`~pin_snake.sim.friction.damping_matched_viscous`: fixed3 0.200 and 0.0203;
            hexapod4 0.657, 0.266, 0.147 N m s).  One 0.2 at every joint made fixed3's link 3
            overdamped ten times over (zeta = 10 at 1 deg) and hexapod4's link 2 underdamped
            (0.31).
        coulomb: kinetic Coulomb friction of the passive joints [N m]: a number or a mapping
            as ``viscous`` (joints not named: 0.001).  The default is the same at every
            joint: it and the stiction model the joint unit's seals and brake drag, the same
            hardware at every joint, sized against link 2 (below).
        stiction: breakaway torque of the passive joints [N m] (>= coulomb at each joint): a
            number or a mapping (joints not named: 0.002).
        hose_stiffness: cable/hose spring about ``hose_rest`` [N m/rad].

            The defaults of these three are sized against the thesis's experiments: a 1 deg
            tilt gives link 2 of fixed3 (joint 3 at 30 deg) a gravity torque of about
            M g r sin(theta) sin(1 deg) = 0.04 N m at 35 deg, and the thesis's 1.1 deg plans land
            within 1 deg (6.1.1) while its feedback converges in 2.5-6.5 s (6.1.2), so the
            unmodelled torques must be a small fraction of that: here stiction plus hose at
            35 deg is 0.003 N m (8 %).  (Earlier values ten times larger, 78 %, let no
            1 deg plan move the link as far as the thesis's did.)
        hose_damping: cable/hose damping [N m s/rad].
        hose_rest: rest angle of the hose spring [rad].
        mass_error: the plant's masses differ from the nominal model's by up to this fraction
            (seeded, uniform in +-mass_error per body).
        com_error: the plant's centres of mass are scaled by up to 1 +- com_error (seeded).
        encoder_counts: counts per revolution of the passive joints' encoders (None: exact):
            the thesis's 1000 pulses/rev read in quadrature (x4), as the tilt encoders are.
            Read x1 (1000), one count is 0.36 deg, and no correction of 4.1.4 or feedback can
            confirm the 0.1 deg the issues ask for.
        tilt_encoder_counts: counts per revolution of the tilt joints: the 23-bit absolute
            encoder (2^23 = 8 388 608 counts/rev) of a 200 W AC servo of the thesis's rating
            (0.64 N m, 3000 rpm; e.g. Panasonic MINAS A6 MSMF022), through the 100:1
            harmonic drive (the thesis gives 1000 pulses/rev only for the joints).  A 2500-line
            encoder read x4 (1e6 counts/rev at the tilt) made the servo hunt by a count at
            lam^2 x count = 0.06 rad/s^2, which put 0.03 N m peak to peak on a stuck link
            of fixed3 (H12 = 0.13 kg m^2) and shook it out of a 0.05 N m stiction at 0.99x
            its breakaway tilt; at 2^23 x 100 the ripple is 3e-5 N m.
        tilt_noise: standard deviation of the tilt sensor's noise [rad].
        velocity_bandwidth: bandwidth of the velocity estimator's first-order low-pass
            filter [rad/s] (None: the controller is given the exact velocities); the default
            is 2 pi x 20 Hz.  ``velocity_cutoff=`` [Hz] is its deprecated name: it is
            converted as 2 pi f, and the attribute ``velocity_cutoff`` reads it back in Hz.
        seed: seed of every random draw (plant perturbation, noise).
        brake_engage_time: delay between a brake's engage command and its torque [s]: the
            link moves on freely for this long, then the brake applies its rated torque until
            the link stops (``BRAKE_ENGAGE_TIME``; 0 in ``ideal()``).  A release acts at once.
    """

    viscous: float | Mapping[str, float] | None = None
    coulomb: float | Mapping[str, float] = 0.001
    stiction: float | Mapping[str, float] = 0.002
    hose_stiffness: float = 0.002
    hose_damping: float = 0.0
    hose_rest: float = 0.0
    mass_error: float = 0.05
    com_error: float = 0.05
    encoder_counts: int | None = 4000
    tilt_encoder_counts: int | None = 100 * 2**23
    tilt_noise: float = math.radians(0.01)
    velocity_bandwidth: float | None = TWO_PI * 20.0
    seed: int = 0
    brake_engage_time: float = BRAKE_ENGAGE_TIME

    def __post_init__(self) -> None:
        for name in ("viscous", "coulomb", "stiction"):
            _check_friction(name, getattr(self, name), none_ok=name == "viscous")
        for name in (
            "hose_stiffness",
            "hose_damping",
            "mass_error",
            "com_error",
            "tilt_noise",
        ):
            number(f"Effects.{name}", getattr(self, name), lo=0.0)
        if _is_number(self.stiction) and _is_number(self.coulomb) and self.stiction < self.coulomb:
            raise RangeError(
                f"Effects.stiction = {self.stiction} N m must be >= coulomb = {self.coulomb} N m"
            )
        if self.mass_error >= 1:
            raise RangeError(f"Effects.mass_error = {self.mass_error} must be < 1")
        for name in ("encoder_counts", "tilt_encoder_counts"):
            v = getattr(self, name)
            if v is not None and not (int(v) == v and v > 0):
                raise RangeError(f"Effects.{name} = {v!r} must be a positive integer or None")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise RangeError(f"Effects.seed = {self.seed!r} must be an integer >= 0")
        if self.seed < 0:
            raise RangeError(f"Effects.seed = {self.seed!r} must be an integer >= 0")
        if self.velocity_bandwidth is not None:
            number("Effects.velocity_bandwidth", self.velocity_bandwidth, "rad/s", lo=0.0,
                   lo_open=True, finite=False)  # fmt: skip
        _check_engage_time(self.brake_engage_time)

    @property
    def velocity_cutoff(self) -> float | None:
        """The deprecated name of ``velocity_bandwidth``, in Hz (bandwidth / 2 pi)."""
        w = self.velocity_bandwidth
        return None if w is None else w / TWO_PI

    @classmethod
    def ideal(cls) -> Effects:
        """The nominal model with exact sensors and no friction."""
        return cls(
            viscous=0.0,
            coulomb=0.0,
            stiction=0.0,
            hose_stiffness=0.0,
            hose_damping=0.0,
            mass_error=0.0,
            com_error=0.0,
            encoder_counts=None,
            tilt_encoder_counts=None,
            tilt_noise=0.0,
            velocity_bandwidth=None,
            brake_engage_time=0.0,
        )


_effects_init = Effects.__init__


@functools.wraps(_effects_init)
def _init_effects(self, *args, velocity_cutoff=MISSING, **kwargs):
    """Effects(...), with ``velocity_cutoff=`` [Hz] taken as velocity_bandwidth = 2 pi f."""
    if velocity_cutoff is not MISSING:
        # dataclasses.replace passes the current bandwidth along: the old name wins then
        kwargs.pop("velocity_bandwidth", None)
        f = renamed("Effects", "velocity_bandwidth", MISSING, "velocity_cutoff", velocity_cutoff)
        if f is not None:
            number("Effects.velocity_cutoff", f, "Hz", lo=0.0, lo_open=True, finite=False)
        kwargs["velocity_bandwidth"] = None if f is None else TWO_PI * f
    _effects_init(self, *args, **kwargs)


Effects.__init__ = _init_effects


def _is_number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float, np.number))


def _check_friction(name: str, value, none_ok: bool) -> None:
    """Check a friction field: a number >= 0, a mapping {joint name: number >= 0} or None.

    None only if ``none_ok``; anything else is a RangeError naming the field and the value.
    """
    if value is None and none_ok:
        return
    items = value.items() if isinstance(value, Mapping) else [(None, value)]
    for joint, v in items:
        where = f"Effects.{name}" + (f"[{joint!r}]" if joint is not None else "")
        if joint is not None and not isinstance(joint, str):
            raise RangeError(f"Effects.{name} has the key {joint!r}: keys are joint names")
        if not _is_number(v):
            kinds = "a number, a mapping {joint: number}" + (" or None" if none_ok else "")
            raise RangeError(f"{where} = {v!r} must be {kinds}")
        if not (v >= 0 and math.isfinite(v)):
            raise RangeError(f"{where} = {v!r} must be >= 0 and finite")


#: the control period's range [s]
DT_RANGE = (1e-5, 0.05)
#: the most control periods one run may take (about 2.8 h at 1 kHz; the record holds them all)
MAX_TICKS = 10_000_000


def _check_ticks(t_final: float, dt: float) -> None:
    n = t_final / dt
    if n > MAX_TICKS:
        raise RangeError(
            f"t_final = {t_final:g} s at dt = {dt:g} s is {n:.3g} control periods; one run takes "
            f"at most {MAX_TICKS:.0e} (split the run, or raise dt)"
        )


@dataclass(frozen=True)
class BrakeEvent:
    """Engage or release a passive joint's brake at a time or on a condition.

    The fields are checked on construction (:class:`~pin_snake.errors.RangeError`): an
    unknown ``action`` or ``when``, not exactly one of ``at`` and ``when``, or ``at < 0``.

    Attributes:
        joint: passive joint name.
        action: ``"engage"`` or ``"release"``.
        at: time [s] (for a scheduled event).
        when: ``"zero_velocity"``: when the joint's velocity crosses zero, once armed.
        after: the condition is armed from this time on [s].
        until: and disarmed from this time on [s] (None: never).
    """

    joint: str
    action: str
    at: float | None = None
    when: str | None = None
    after: float = 0.0
    until: float | None = None

    def __post_init__(self) -> None:
        if self.action not in ("engage", "release"):
            raise RangeError(f"BrakeEvent.action = {self.action!r}: 'engage' or 'release'")
        if (self.at is None) == (self.when is None):
            raise RangeError(
                "a BrakeEvent needs exactly one of at= (a time) or when= (a condition)"
            )
        if self.when is not None and self.when != "zero_velocity":
            raise RangeError(f"BrakeEvent.when = {self.when!r}: only 'zero_velocity' is known")
        if self.at is not None and not (self.at >= 0 and math.isfinite(self.at)):
            raise RangeError(f"BrakeEvent.at = {self.at!r} s must be >= 0")


@dataclass
class Measurement:
    """What a controller sees at time ``t``.

    The tilt servo closes its loop on the motor encoders, not on the MEMS sensor.

    Attributes:
        t: time [s].
        q: the encoder angles (quantized) [rad], shape (n_joints,), model order ``names``.
        dq: the estimated velocities [rad/s], shape (n_joints,) (exact with
            ``Effects.velocity_bandwidth=None``).
        names: the arm's joint names, tilt joints first.
        tilt_joints: the tilt joints' names.
        released: the passive joints whose brakes are off (one commanded to engage counts as
            off until it applies).
        tilt_sensor: the tilt joints' angles read by the (noisy) MEMS tilt sensor [rad],
            shape (n_tilt,).
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    names: tuple[str, ...]
    tilt_joints: tuple[str, ...]
    released: tuple[str, ...]
    tilt_sensor: np.ndarray | None = None

    def angle(self, name: str) -> float:
        """The encoder angle of joint ``name`` [rad] (ValueError if it is not in ``names``)."""
        return float(self.q[self.names.index(name)])

    def velocity(self, name: str) -> float:
        """The estimated velocity of joint ``name`` [rad/s] (ValueError if not in ``names``)."""
        return float(self.dq[self.names.index(name)])

    @property
    def phi(self) -> np.ndarray:
        """The tilt joints' encoder angles [rad], shape (n_tilt,)."""
        return self.q[: len(self.tilt_joints)]

    @property
    def dphi(self) -> np.ndarray:
        """The tilt joints' estimated velocities [rad/s], shape (n_tilt,)."""
        return self.dq[: len(self.tilt_joints)]


@dataclass(frozen=True)
class Move:
    """One move of a deployment sequence (2.4, 2.5).

    Release the brake of ``joint``, drive the tilt with ``driver`` for ``duration`` seconds,
    engage the brake.  ``duration``, ``lock`` and ``target`` are checked on construction
    (:class:`~pin_snake.errors.RangeError`).

    Attributes:
        joint: the passive joint to move (or a tuple of joints for a concurrent move).
        driver: a tilt trajectory (``phi``, ``dphi``, ``ddphi``) or a controller
            ``f(t, Measurement) -> phi_d`` (or ``(phi_d, dphi_d, ddphi_d)``); time is measured
            from the start of the move.
        duration: how long the move lasts [s].
        target: the target angle(s) [rad], for the result's final error.
        lock: ``"end"`` engages the brake at the end of the move; ``"zero_velocity"`` engages it
            when the joint's velocity crosses zero after ``lock_after`` seconds (4.1.4), or at
            the end at the latest.
        lock_after: see ``lock`` [s].
        settle: time after the move with every brake engaged and the tilt held [s].
    """

    joint: str | tuple[str, ...]
    driver: object
    duration: float
    target: float | tuple[float, ...] | None = None
    lock: str = "end"
    lock_after: float = 0.0
    settle: float = 0.0

    @property
    def joints(self) -> tuple[str, ...]:
        """The joint(s) of the move as a tuple."""
        return (self.joint,) if isinstance(self.joint, str) else tuple(self.joint)

    def __post_init__(self) -> None:
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise RangeError(f"Move.duration = {self.duration!r} s must be > 0")
        if self.lock not in ("end", "zero_velocity"):
            raise RangeError(f"Move.lock = {self.lock!r}: 'end' or 'zero_velocity'")
        if self.target is not None:
            for x in np.atleast_1d(self.target):
                if not 0.0 <= float(x) <= math.pi:
                    raise RangeError(
                        f"Move.target = {float(x)!r} rad ({math.degrees(float(x)):.4g} deg) is "
                        "outside [0, pi]"
                    )


def _angles(joints, values, what) -> dict[str, float]:
    if values is None:
        return {}
    try:
        if isinstance(values, dict):
            return {k: float(v) for k, v in values.items()}
        vals = np.atleast_1d(np.asarray(values, float))
    except (TypeError, ValueError):
        raise RangeError(f"{what} = {values!r} must be angles [rad]") from None
    if vals.size != len(joints):
        raise RangeError(
            f"{what} has {vals.size} value(s) for {len(joints)} joint(s) {list(joints)}"
        )
    return dict(zip(joints, vals.tolist(), strict=True))
