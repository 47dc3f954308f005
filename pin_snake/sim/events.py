"""Events inside a step, located on the step's cubic Hermite interpolant and applied.

The events: velocity zero crossings (stick, brake at rest), end stops and breakaways.
"""

from __future__ import annotations

import math

import numpy as np

from ..integrate import hermite, hermite_root, locate


class EventMixin:
    """Event location and application of a run (mixed into the engine's ``_Run``)."""

    def find_event(self, rhs, t0, t1, qa, va, aa, qb, vb, ab, ht1):
        """Earliest event in (t0, t1] as (time, kind, passive index, extra), or None.

        Cheap sign tests of the guards at the step's ends come first (a joint's velocity and
        slip direction, its end stops, the stuck joints' holding torques against their
        capacity), on Python floats; the Hermite interpolant of the step and brentq locate an
        event only in a step where a guard changes sign.  Candidates are taken in a fixed
        order (per moving joint: conditional brake, zero velocity, end stop; then a
        breakaway); the first of equal times wins.

        Args:
            rhs: the phase's accelerations f(q, v, stage, t).
            t0: the step's start [s].
            t1: its end [s].
            qa: moving joints' angles at t0 [rad].
            va: their velocities at t0 [rad/s].
            aa: their accelerations at t0 [rad/s^2].
            qb: angles at t1 [rad].
            vb: velocities at t1 [rad/s].
            ab: accelerations at t1 [rad/s^2].
            ht1: the passive joints' holding torques at t1 [N m] (None if nothing is stuck).

        Returns:
            The earliest event, or None.
        """
        found: list[tuple] = []
        step = (t0, t1, qa, va, aa, qb, vb)
        events = self.phase.events
        if events:
            val, vbl, qbl = va.tolist(), vb.tolist(), qb.tolist()
            direction = self.direction
            for ev in events:
                j, k, _, lo_l, hi_l = ev
                vaj, vbj, qbj = val[j], vbl[j], qbl[j]
                s = direction[k]
                # the guards of _joint_events: a velocity sign, a slip's direction, a stop
                if vaj * vbj <= 0 or (s != 0 and vbj * s < 0) or qbj < lo_l or qbj > hi_l:
                    self._joint_events(found, step, ab, *ev)
        if ht1 is not None and self._beyond_capacity(ht1):
            self._breakaway_event(found, rhs, step, ab, ht1)
        best = None
        for ev in found:
            if best is None or ev[0] < best[0]:
                best = ev
        return best

    def _beyond_capacity(self, ht) -> bool:
        """Whether a stuck joint's holding torque is beyond its capacity (or not a number).

        Args:
            ht: the passive joints' holding torques [N m].

        Returns:
            True where :meth:`_breakaway_event` has an event to look for.
        """
        ph = self.phase
        for h, lo, hi in zip(ht[ph.stuck_k].tolist(), ph.cap_lo_l, ph.cap_hi_l, strict=True):
            if h > hi or h < lo or h != h:
                return True
        return False

    def _joint_events(self, found, step, ab, j, k, name, lo_l, hi_l) -> None:
        """Append moving joint j's candidate events in the step to ``found``.

        Args:
            found: list of (time [s], kind, passive index, extra) to extend.
            step: (t0, t1, qa, va, aa, qb, vb) of the step.
            ab: the moving joints' accelerations at t1 [rad/s^2].
            j: the joint's index among the moving joints.
            k: its index among the passive joints.
            name: its name.
            lo_l: its lower end stop [rad].
            hi_l: its upper end stop [rad].
        """
        t0, t1, qa, va, aa, qb, vb = step
        s = self.direction[k]
        vaj, vbj, qbj = va[j], vb[j], qb[j]
        crosses = vaj * vbj < 0 or (s != 0 and vbj * s < 0)
        stop = qbj < lo_l or qbj > hi_l
        if not (crosses or stop or vaj * vbj == 0):
            return
        cond = [
            c
            for c in self.conditional
            if not c[1]
            and c[0].joint == name
            and t1 >= c[0].after
            and (c[0].until is None or t0 < c[0].until)
        ]
        if not (crosses or stop or cond):
            return

        def vel(tt):
            return hermite(t0, t1, va[j], vb[j], aa[j], ab[j], tt)

        def vel_root(lo, hi):  # where the joint's velocity crosses zero in [lo, hi]
            return hermite_root(t0, t1, va[j], vb[j], aa[j], ab[j], 0.0, lo, hi)

        def pos_root(stop):  # where the joint reaches the stop
            return hermite_root(t0, t1, qa[j], qb[j], va[j], vb[j], stop)

        for c in cond:
            be = c[0]
            lo_t = max(t0, be.after)
            hi_t = t1 if be.until is None else min(t1, be.until)
            if hi_t > lo_t and vel(lo_t) * vel(hi_t) < 0:
                found.append((vel_root(lo_t, hi_t), "conditional", k, c))
        if s != 0 and vb[j] * s < 0:
            if va[j] * s > 0:
                found.append((vel_root(t0, t1), "zero_velocity", k, None))
            else:  # slipping began at t0 with zero speed: the crossing comes after it
                grid = np.linspace(t0, t1, 17)[1:]
                ahead = [g for g in grid if vel(g) * s > 0]
                if ahead:
                    found.append((vel_root(ahead[0], t1), "zero_velocity", k, None))
        if qb[j] < lo_l <= qa[j]:
            found.append((pos_root(lo_l), "end_stop", k, -1.0))
        elif qb[j] > hi_l >= qa[j]:
            found.append((pos_root(hi_l), "end_stop", k, 1.0))

    def _breakaway_event(self, found, rhs, step, ab, ht1) -> None:
        """Append the first breakaway of a stuck joint in the step (if any) to ``found``.

        Args:
            found: list of (time [s], kind, passive index, extra) to extend.
            rhs: the phase's accelerations f(q, v, stage, t).
            step: (t0, t1, qa, va, aa, qb, vb) of the step.
            ab: the moving joints' accelerations at t1 [rad/s^2].
            ht1: holding torques of the passive joints at t1 [N m].
        """
        t0, t1, qa, va, aa, qb, vb = step
        ph = self.phase
        stuck_k, cap_lo, cap_hi = ph.stuck_k, ph.cap_lo, ph.cap_hi

        def worst(ht):
            hs = ht[stuck_k]
            ex = np.maximum(hs - cap_hi, cap_lo - hs)
            i = int(np.argmax(ex))
            return float(ex[i]), int(stuck_k[i])

        ex1, _ = worst(ht1)
        if ex1 <= 0:
            return

        def excess(tt):
            qm = hermite(t0, t1, qa, qb, va, vb, tt)
            vm = hermite(t0, t1, va, vb, aa, ab, tt)
            return worst(self.hold_torques(ph, qm, vm, rhs(qm, vm, 1, tt)))

        ex0, k0 = worst(self.hold_torques(ph, qa, va, aa))
        if ex0 > 0:
            found.append((t0, "breakaway", k0, None))
        else:
            tt = locate(lambda x: excess(x)[0], t0, t1)
            found.append((tt, "breakaway", excess(min(t1, tt + 1e-12))[1], None))

    def apply_event(self, ev, tau_t) -> None:
        """Apply an event :meth:`find_event` located: brake, stick, slip, stop or breakaway.

        Args:
            ev: (time [s], kind, passive index, extra) of the event.
            tau_t: the servo torque held over the step [N m], shape (n_tilt,).
        """
        t, kind, k, extra = ev
        sim = self.sim
        name = sim.passive[k]
        idx = sim.names.index(name)
        if kind == "conditional":
            extra[1] = True
            self.brake_action(name, extra[0].action, t, "zero_velocity")
            if self.stuck[k]:
                return
            # the brake is still engaging: the crossing itself makes the link stick or turn
            # back (else it would slide on against a stale friction direction)
            kind = "zero_velocity"
        if kind == "zero_velocity":
            self.v[idx] = 0.0
            self.stuck[k] = True
            self.direction[k] = 0.0
            self.phase = self.new_phase()
            ph = self.phase
            rhs = self.make_rhs(ph, tau_t)
            qm, vm = self.q[ph.idx], self.v[ph.idx]
            ht = self.hold_torques(ph, qm, vm, rhs(qm, vm, 0, t))[k]
            lo, hi = self.capacity(k)
            if lo <= ht <= hi:
                if self.brake[k]:  # a brake's stop ends here
                    self.close_stop(k, t, 0.0, locked=True)
                self.events.append(
                    {
                        "t": t,
                        "kind": "stick",
                        "joint": name,
                        "angle": float(self.q[idx]),
                        "brake": bool(self.brake[k]),
                    }
                )
                return
            self.stuck[k] = False
            self.direction[k] = -math.copysign(1.0, ht)
            self.events.append(
                {"t": t, "kind": "reverse", "joint": name, "angle": float(self.q[idx])}
            )
        elif kind == "end_stop":
            lost = self.impulsive_stop(k)
            self.at_stop[k] = extra
            self.q[idx] = sim.lower[idx] if extra < 0 else sim.upper[idx]
            self.close_stop(k, t, 0.0, locked=True)  # a brake's stop ended by the stop
            self.events.append(
                {
                    "t": t,
                    "kind": "end_stop",
                    "joint": name,
                    "angle": float(self.q[idx]),
                    "energy_lost": lost,
                }
            )
        elif kind == "breakaway":
            ph = self.phase
            rhs = self.make_rhs(ph, tau_t)
            qm, vm = self.q[ph.idx], self.v[ph.idx]
            ht = self.hold_torques(ph, qm, vm, rhs(qm, vm, 0, t))[k]
            lo, hi = self.capacity(k)
            self.stuck[k] = False
            self.at_stop[k] = 0.0
            self.direction[k] = -math.copysign(1.0, ht)
            self.events.append(
                {
                    "t": t,
                    "kind": "brake_slip" if self.brake[k] else "slip",
                    "joint": name,
                    "angle": float(self.q[idx]),
                    "holding_torque_Nm": float(ht),
                    "limit_Nm": float(hi if ht > 0 else -lo),
                }
            )
        self.phase = self.new_phase()
