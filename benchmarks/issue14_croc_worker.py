"""crocoddyl FDDP on Fig. 4-1's move, run in crocoddyl's own environment (row 2 of issue 14).

Needs only pinocchio, crocoddyl and numpy (not pin_snake): ``bench_issue14.py`` runs it as a
subprocess with the Python of a venv that has crocoddyl and talks to it in JSON lines on its
stdin and stdout (:func:`main`), so that crocoddyl's solves interleave with pin_snake's.

The input: the arm's URDF text, the joints to lock and the full configuration they are locked
at (the reduced model is built here with ``buildReducedModel``, as pin_snake builds its
subsystem), states with pin_snake's ``pinocchio.aba`` at them (the check), and the move.

**The check comes first.**  crocoddyl's ``DifferentialActionModelFreeFwdDynamics`` must
reproduce the given accelerations: crocoddyl 3.2.1 beside pin 4.1.0 imports and runs, but
its accelerations lack gravity (off by 15.9 rad/s^2, issue 14).  A failed check is reported
and nothing is solved.

**The problem** (the speed review's "Full + penalty" setup): state (phi, theta2, phi',
theta2'), ``ActuationModelFull`` with a 1e8 weight on the free joint's torque squared (so it
stays ~0), running cost ``ResidualModelJointAcceleration`` weighted (1, 0) (that is phi''^2,
J0 of (4.1)), terminal ``ResidualModelState`` to (0, theta_f, 0, 0) with weight 1e6, RK4 over
N nodes, ``SolverFDDP`` (th_stop 1e-9) from the quasi-static guess, one thread (pin_snake is
single-threaded too; crocoddyl's default two OpenMP threads made every ``calc`` about 25x slower
on this machine's two shared cores).  Timed: the whole solve (building the problem, the guess,
``solve``) and ``solve`` alone.  Returned per solve: the times, the iterations, and on request
the nodes (phi, phi', and phi'' at both ends of every interval under its
held torque), from which the caller rebuilds the tilt and measures the landing.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def _reduced(spec):
    """The reduced model: the URDF with ``spec["lock"]`` welded at ``spec["q_ref"]``."""
    import pinocchio as pin

    full = pin.buildModelFromXML(spec["urdf"])
    ids = [full.getJointId(n) for n in spec["lock"]]
    return pin.buildReducedModel(full, ids, np.array(spec["q_ref"]))


def check(model, spec) -> dict:
    """crocoddyl's forward dynamics and this pinocchio's aba against the given accelerations."""
    import crocoddyl
    import pinocchio as pin

    state = crocoddyl.StateMultibody(model)
    act = crocoddyl.ActuationModelFull(state)
    costs = crocoddyl.CostModelSum(state, act.nu)
    dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, act, costs)
    dd = dam.createData()
    data = model.createData()
    nq = model.nq
    croc, pina = 0.0, 0.0
    for x, u, ref in zip(spec["x"], spec["u"], spec["aba"], strict=True):
        x, u, ref = np.array(x), np.array(u), np.array(ref)
        dam.calc(dd, x, u)
        croc = max(croc, float(np.max(np.abs(dd.xout - ref))))
        pina = max(pina, float(np.max(np.abs(pin.aba(model, data, x[:nq], x[nq:], u) - ref))))
    tol = spec["check_tol"]
    return {
        "crocoddyl_vs_aba": croc,
        "pinocchio_vs_aba": pina,
        "ok": bool(croc <= tol and pina <= tol),
        "tol": tol,
    }


def problem(model, spec, n):
    """The shooting problem of Fig. 4-1 on ``n`` RK4 nodes, and the quasi-static guess."""
    import crocoddyl

    tf, th0, thf = spec["tf"], spec["theta0"], spec["thetaf"]
    state = crocoddyl.StateMultibody(model)
    act = crocoddyl.ActuationModelFull(state)
    nu = act.nu
    run = crocoddyl.CostModelSum(state, nu)
    acc = crocoddyl.ResidualModelJointAcceleration(state, nu)
    run.addCost("ddphi2", crocoddyl.CostModelResidual(state, _wq(crocoddyl, [1.0, 0.0]), acc), 1.0)
    tau = crocoddyl.ResidualModelControl(state, nu)
    run.addCost("tau2", crocoddyl.CostModelResidual(state, _wq(crocoddyl, [0.0, 1.0]), tau), 1e8)
    term = crocoddyl.CostModelSum(state, nu)
    xf = np.array([0.0, thf, 0.0, 0.0])
    term.addCost(
        "land",
        crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, xf, nu)),
        spec["terminal_weight"],
    )
    dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, act, run)
    dam_t = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, act, term)
    rk4 = crocoddyl.RKType.four
    step = crocoddyl.IntegratedActionModelRK(dam, rk4, tf / n)
    last = crocoddyl.IntegratedActionModelRK(dam_t, rk4, 0.0)
    x0 = np.array([0.0, th0, 0.0, 0.0])
    prob = crocoddyl.ShootingProblem(x0, [step] * n, last)
    prob.nthreads = 1  # its OpenMP threads, on 2 shared cores, make each calc ~25x slower
    xs = [x0] * (n + 1)
    return prob, xs, prob.quasiStatic(xs[:-1])


def _wq(crocoddyl, w):
    """A weighted quadratic activation 0.5 sum w_i r_i^2."""
    return crocoddyl.ActivationModelWeightedQuad(np.array(w))


def solve(model, spec, n):
    """One FDDP solve on ``n`` nodes: (wall [s], solve() [s], solver, converged)."""
    import crocoddyl

    t0 = time.perf_counter()
    prob, xs, us = problem(model, spec, n)
    solver = crocoddyl.SolverFDDP(prob)
    solver.th_stop = 1e-9
    t1 = time.perf_counter()
    ok = solver.solve(xs, us, 200, False)
    t2 = time.perf_counter()
    return t2 - t0, t2 - t1, solver, bool(ok)


def nodes(model, solver) -> dict:
    """The solution's tilt at the nodes: phi, phi', and phi'' at each interval's two ends."""
    import pinocchio as pin

    data = model.createData()
    nq = model.nq
    xs, us = np.array(solver.xs), np.array(solver.us)

    def ddphi(x, u):
        return float(pin.aba(model, data, x[:nq], x[nq:], u)[0])

    left = [ddphi(x, u) for x, u in zip(xs[:-1], us, strict=True)]
    right = [ddphi(x, u) for x, u in zip(xs[1:], us, strict=True)]
    return {
        "phi": xs[:, 0].tolist(),
        "dphi": xs[:, nq].tolist(),
        "ddphi_left": left,
        "ddphi_right": right,
        "theta_end": float(xs[-1, 1]),
        "max_tau2": float(np.max(np.abs(us[:, 1]))),
    }


def main() -> None:
    """Serve requests, one JSON object per line both ways.

    The first line in is the spec; the first line out the versions and the check.  If the
    check passed, each further line in, ``{"n": N, "nodes": bool}``, gets one solve on N nodes
    back (times, iterations, and with ``nodes`` the solution's nodes); an empty line or end of
    input ends the worker.  The caller interleaves these solves with its own.
    """
    import crocoddyl
    import pinocchio as pin

    spec = json.loads(sys.stdin.readline())
    model = _reduced(spec)
    head = {
        "python": sys.executable,
        "pinocchio": pin.__version__,
        "crocoddyl": crocoddyl.__version__,
        "check": check(model, spec),
    }
    _send(head)
    if not head["check"]["ok"]:
        return
    for line in sys.stdin:
        if not line.strip():
            break
        req = json.loads(line)
        wall, only, solver, ok = solve(model, spec, int(req["n"]))
        out = {"n": int(req["n"]), "wall_s": wall, "solve_s": only}
        out.update(iterations=int(solver.iter), converged=ok, cost=float(solver.cost))
        if req.get("nodes"):
            out.update(nodes(model, solver))
        _send(out)


def _send(obj) -> None:
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
