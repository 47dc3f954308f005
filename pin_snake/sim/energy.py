"""Energy bookkeeping of a run.

The work of the tilt drive and of the passive torques, and the energy dissipated by friction,
brakes and plastic stops.

With E = T + V (kinetic and gravitational potential energy of the plant, the perturbed
masses of ``Effects.mass_error``, with the tilt rotor's 1/2 J_r dphi^2 in T: Pinocchio's
``computeKineticEnergy`` leaves the armature out) the run keeps

    E(t_final) - E(0) = tilt_work + hose_spring_work - dissipated

where ``tilt_work`` is the integral of tau_tilt . dphi (with the digital servo tau_tilt is held
over each period, so each period gives tau . (phi_end - phi_start), exactly; with the ideal
servo tau_tilt(t) is Pinocchio's RNEA on the step's cubic Hermite interpolant, integrated by
Simpson's rule, plus the work of the drive's impulse when a plastic stop jolts a tilt whose
motion the ideal servo holds), ``hose_spring_work`` the work of the cable/hose spring
(conservative: minus the change of its potential 1/2 k (theta - rest)^2), and ``dissipated``
the work against viscous and Coulomb friction, the brakes' friction and the plastic stops'
loss (friction by Simpson's rule on the same interpolant; a stop's loss exactly).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..integrate import hermite_midpoint, hermite_midpoint_derivative, simpson

if TYPE_CHECKING:
    from .engine import _Phase


class EnergyMixin:
    """Work and dissipation of a run (mixed into the engine's ``_Run``)."""

    def init_energy(self) -> None:
        """Zero the accumulators (called once by the run)."""
        self.w_tilt = 0.0  # the tilt drive's work, impulses included [J]
        self.w_tilt_impulse = 0.0  # of which its impulses (ideal servo at plastic stops) [J]
        self.w_passive = 0.0  # work of the passive joints' friction and hose torques [J]
        self.w_hose = 0.0  # of which the hose spring's [J]
        self.w_impulsive = 0.0  # energy dissipated by plastic stops [J]
        self.last_power = None  # (phase, t, accelerations, tilt power) at the last stretch's end

    def add_impulse(self, lost: float, tilt_work: float) -> None:
        """Record a plastic stop: ``lost`` [J] dissipated, ``tilt_work`` [J] done by the drive."""
        self.w_impulsive += lost
        self.w_tilt += tilt_work
        self.w_tilt_impulse += tilt_work

    def account(self, ph: _Phase, t0: float, t1: float, a: tuple, b: tuple, tau_t) -> None:
        """Add the work done over a smooth stretch [t0, t1] of phase ``ph``.

        Args:
            ph: the phase the stretch belongs to.
            t0: start of the stretch [s].
            t1: its end [s] (nothing is added if t1 <= t0).
            a: (q [rad], v [rad/s], accelerations [rad/s^2]) of the phase's moving joints at
                t0, each shape (n_moving,).
            b: the same at t1.
            tau_t: the servo torque held over the stretch [N m], shape (n_tilt,) (digital
                servo; the ideal servo's is computed here).
        """
        h = t1 - t0
        if h <= 0.0:
            return
        nt = ph.nt
        (qa, va, aa), (qb, vb, ab) = a, b
        if self.sim.servo_mode != "digital":
            self.w_tilt += self._ideal_tilt_work(ph, t0, h, a, b)
        else:
            self.w_tilt += float(np.dot(tau_t, qb[:nt] - qa[:nt]))
        if len(ph.moving) > nt:
            self._passive_work(
                ph, h, qa.tolist(), va.tolist(), aa.tolist(), qb.tolist(), vb.tolist(), ab.tolist()
            )

    def _ideal_tilt_work(self, ph: _Phase, t0: float, h: float, a: tuple, b: tuple) -> float:
        """Simpson's rule on tau_tilt . dphi/dt over [t0, t0 + h] [J].

        tau_tilt is the plant's RNEA on the step's Hermite interpolant.  At mid-step the
        accelerations are the interpolant's derivative: the servo law's lam^2 would turn the
        interpolant's O(h^4) angle error into a torque error 10^4 times larger (3e-8 J against
        2e-10 J over a 0.3 s ramp at 1 ms).
        """
        nt = ph.nt
        (qa, va, aa), (qb, vb, ab) = a, b
        qm = hermite_midpoint(h, qa, qb, va, vb)  # the Hermite interpolant at mid-step
        vm = hermite_midpoint(h, va, vb, aa, ab)
        rnea, m, d = pin.rnea, ph.plant, ph.pdata
        last = self.last_power
        if last is not None and last[0] is ph and last[1] == t0 and np.array_equal(last[2], aa):
            pa = last[3]  # the previous stretch ended in this state
        else:
            pa = float(rnea(m, d, qa, va, aa)[:nt] @ va[:nt])
        am = hermite_midpoint_derivative(h, va, vb, aa, ab)  # the derivative of the interpolant
        pm = float(rnea(m, d, qm, vm, am)[:nt] @ vm[:nt])
        pb = float(rnea(m, d, qb, vb, ab)[:nt] @ vb[:nt])
        self.last_power = (ph, t0 + h, ab, pb)
        return simpson(h, pa, pm, pb)

    def _passive_work(self, ph: _Phase, h: float, qa, va, aa, qb, vb, ab) -> None:
        """Add the passive torques' work over a stretch of length h [s] (Simpson's rule).

        Also the hose spring's work and the applied brakes' friction work (lists over the
        moving joints: angles [rad], velocities [rad/s], accelerations [rad/s^2]).
        """
        coef = getattr(ph, "energy_coef", None)
        if coef is None:  # constant over a phase: brakes and slip directions change phases
            n = len(ph.pas)
            coef = ph.energy_coef = (
                np.broadcast_to(ph.bias, (n,)).tolist(),
                np.broadcast_to(ph.cv, (n,)).tolist(),
                np.broadcast_to(ph.kh, (n,)).tolist(),
                [
                    (int(k), float(self.sim.rating[k] * self.direction[k]))
                    if self.brake[k]
                    else None
                    for k in ph.pas
                ],
            )
        bias, cv, kh, braking = coef
        rest = self.sim.effects.hose_rest
        nt = ph.nt
        work = hose = 0.0
        for j in range(len(bias)):
            i = nt + j
            q0, q1, v0, v1 = qa[i], qb[i], va[i], vb[i]
            qm = hermite_midpoint(h, q0, q1, v0, v1)
            vm = hermite_midpoint(h, v0, v1, aa[i], ab[i])
            work += (
                bias[j] * (v0 + 4.0 * vm + v1)
                - cv[j] * (v0 * v0 + 4.0 * vm * vm + v1 * v1)
                - kh[j] * (q0 * v0 + 4.0 * qm * vm + q1 * v1)
            )
            hose -= 0.5 * kh[j] * ((q1 - rest) ** 2 - (q0 - rest) ** 2)
            if braking[j] is not None:  # an applied brake slides: its own friction work
                k, r_dir = braking[j]
                self.brake_work[k] += r_dir * (q1 - q0)
        self.w_passive += h / 6.0 * work  # Simpson's rule, its weights 1, 4, 1 applied above
        self.w_hose += hose

    def energy_report(self) -> dict:
        """The run's energy flows [J] (see the module docstring).

        Returns:
            ``tilt_work_J``, ``tilt_impulse_work_J``, ``hose_spring_work_J``,
            ``dissipated_J`` = ``friction_J`` + ``impulsive_J``.
        """
        friction = self.w_hose - self.w_passive
        return {
            "tilt_work_J": self.w_tilt,
            "tilt_impulse_work_J": self.w_tilt_impulse,
            "hose_spring_work_J": self.w_hose,
            "dissipated_J": friction + self.w_impulsive,
            "friction_J": friction,
            "impulsive_J": self.w_impulsive,
        }
