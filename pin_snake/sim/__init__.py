"""The "actual system" of Fig. 5-6, on which every plan and controller is judged.

The exact arm plus brakes, friction, cables, sensors and actuator limits.

What it simulates
-----------------
* The full arm of a loaded model.  Only the joints that currently move are integrated: the
  tilt joint(s) and every passive joint whose brake is released and which is not stuck.
  Everything else is locked at its current angle (a reduced Pinocchio model per phase).
* The tilt is servoed by the computed-torque law (3.7) with the error feedback of (D.1),
  ``phi_ddot = phi_ddot_d - 2 lam (phi_dot - phi_dot_d) - lam^2 (phi - phi_d)``, computed by a
  digital servo on the *nominal* model from the *measured* state, held constant over each
  control period (zero-order hold) and saturated at the drive's torque and speed (0.64 N m
  motor through a 100:1 harmonic drive: 64 N m; 3000 rpm / 100 = 3.14 rad/s).  For a
  trajectory the feedforward is the period's mean acceleration (dphi_d(t + dt) - dphi_d(t)) / dt,
  which removes the lag a held phiddot_d(t) would cause.
* Passive joints feel viscous friction, Coulomb friction with stiction, and a cable/hose torque
  (a spring and damper about a rest angle).  A brake is the same friction law with the brake's
  rating as its static and kinetic level, acting ``Effects.brake_engage_time`` (20 ms) after
  its command: a brake engaged on a moving joint decelerates it at the rated torque over a
  finite travel and locks it where its velocity reaches zero (the ``brake_engage`` event
  records the travel, the stop's duration and the brake's friction work), and a holding
  torque above the rating makes it slip until it sticks again.  A lock at a located zero of
  the velocity without delay holds at once.  The joint limits [0, pi] are end stops (plastic,
  momentum-consistent impacts; the energy lost is recorded).  ``SimulationResult.energy``
  balances the run: E(end) - E(0) = tilt work + hose spring work - dissipated.
* The plant may differ from the model the controller uses (masses and centres of mass off by
  a given fraction, seeded).  The controller sees only quantized encoder angles (1000 pulses x 4
  per revolution on the passive joints, 2500 x 4 x 100 on the tilt motors), a noisy tilt sensor,
  and velocities estimated by a low-pass filtered difference of those.

With ``servo="ideal"`` the tilt instead follows the error dynamics of (D.1) exactly and
continuously (the cascade of Appendix D with a perfect inner loop: the tilt is the
pseudo-input of (3.6)); the free links follow (3.14) and the tilt torque (3.7) is recorded
(a torque beyond the drive's rating is reported, not enforced).

Integration
-----------
Fixed-step classical Runge-Kutta (RK4) with one or more steps per control period.  The
dynamics between events are smooth (the servo torque is constant over a period, the Coulomb
direction is fixed while a joint slips), and the links' time scales (1/sqrt(A sin phi) of
seconds, the servo's 1/lam of tens of ms) are far above a 1 ms step, so RK4's global error is
about 1e-10 rad; an adaptive integrator would only add restarts at every control tick.
Events are not stepped over: velocity zero crossings (stick, brake-at-rest), end stops and
breakaways are found inside the step on the cubic Hermite interpolant of the step (brentq,
1e-12 s), the step is redone up to the event, the event is applied, and integration goes on
from there with the same held torque.  Scheduled brake events split the step at their time.
"""

from .api import simulate
from .config import DT_RANGE, MAX_TICKS, BrakeEvent, Effects, Measurement, Move
from .engine import Simulator
from .result import SimulationResult
from .sequence import contraction, simulate_sequence

__all__ = [
    "Effects",
    "BrakeEvent",
    "Measurement",
    "Move",
    "SimulationResult",
    "Simulator",
    "simulate",
    "simulate_sequence",
    "contraction",
    "DT_RANGE",
    "MAX_TICKS",
]
