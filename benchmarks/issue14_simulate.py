"""Row 3 of issue 14: the actual-system simulation against MuJoCo on the same arm.

The run (the speed review's): fixed3, link 2 free, joint 3 locked at 30 deg, the certified
sigmoid plan of 20 -> 50 deg in 4 s on the exact model, simulated for 10 s at a 1 kHz control
rate from rest at 20 deg.  Timed, interleaved:

* ``ps.simulate`` with ``Effects.ideal()`` and with the default ``Effects()`` (friction,
  stiction, hose, plant error, encoders, filtered velocities; brakes checked every period);
* **M1**: ``pin_snake.mjcf.simulate_mujoco``, MuJoCo (RK4, 1 ms) on ``to_mjcf(sub)`` with a
  Python computed-torque callback per step, the simulator's digital servo (3.7)/(D.1) with
  its integral of the tilt error;
* **M1 lean**: the same callback as a user would write it for this arm (scalar Python, the
  plan tabulated at the ticks first, the table's time included), a stronger peer than M1;

every MuJoCo model carries the simulator's tilt drive, the rotor's reflected inertia as the
tilt joint's armature (``to_mjcf(..., armature=)``, 0.14 kg m^2: sim/drives.py);
* **M2**: the control precomputed (M1's torques fed forward, plus MuJoCo servos on the tilt's
  angle and rate, kp = lambda^2 M11 and kv = 2 lambda M11, to hold the unstable tilt), then a
  Python loop of ``d.ctrl[:] = u[k]; mj_step`` recording qpos;
* **M3**: the same controls through ``mujoco.rollout`` (the loop in C).

The times compared are the loops' (``result.meta["wall_time_s"]``, ``MujocoRun.wall_time_s``,
the M2 loop, the rollout call), without building models; the whole calls' times are in the
JSON.  Ratios are wall times ours / MuJoCo's (the real-time factors' inverse ratio).  The issue's
target: with every effect on, at least the real-time factor of MuJoCo with a per-step Python
controller (M1 and M1 lean: ratio <= 1).  M1 runs the same
algorithm as the ideal simulator, so their theta2(t) must agree (printed).
"""

from __future__ import annotations

import math
import time

import mujoco
import mujoco.rollout
import numpy as np
from issue14_common import TF, THETA0, THETAF, Row, fig41_subsystem

import pin_snake as ps
from pin_snake.mjcf import simulate_mujoco, to_mjcf

LAM = 100.0
DT = 1e-3


def _full_m(m, d, out):
    """A call that writes MuJoCo's dense mass matrix into ``out`` (mj_fullM's signature
    changed between 3.x and 4.x)."""
    try:
        mujoco.mj_fullM(m, d, out)
        return lambda: mujoco.mj_fullM(m, d, out)
    except TypeError:
        return lambda: mujoco.mj_fullM(m, out, d.qM)


def _mass(m, d) -> np.ndarray:
    """MuJoCo's dense mass matrix at d, shape (nv, nv)."""
    out = np.zeros((m.nv, m.nv))
    _full_m(m, d, out)()
    return out


def drive_armature(sub) -> np.ndarray:
    """The tilt drive's reflected inertia the simulator's plant has [kg m^2], shape (n_tilt,)."""
    return ps.sim.Simulator(sub.arm).drive.armature


def mjcf(sub) -> str:
    """The reduced MJCF of ``sub`` at the 1 ms step, with the simulator's tilt drive."""
    return to_mjcf(sub, timestep=DT, geometry=False, armature=drive_armature(sub))


def m2_model(sub, plan, tau):
    """The reduced MJCF with servos on the tilt beside its motor, and M2's controls per step.

    The controls: M1's torque fed forward, the planned tilt and its rate as the servos'
    references, tau = tau_ff + kp (phi_r - phi) + kv (phi_r' - phi') [N m].
    """
    xml = mjcf(sub)
    probe = mujoco.MjModel.from_xml_string(xml)
    d = _start(probe, sub)
    mujoco.mj_forward(probe, d)
    m11 = _mass(probe, d)[0, 0]
    kp, kv = float(LAM**2 * m11), float(2 * LAM * m11)
    servo = (
        f'    <general name="tilt_kp" joint="tilt" gainprm="{kp!r}" biasprm="0 {-kp!r} 0" '
        'biastype="affine"/>\n'
        f'    <general name="tilt_kv" joint="tilt" gainprm="{kv!r}" biasprm="0 0 {-kv!r}" '
        'biastype="affine"/>\n  </actuator>'
    )
    m = mujoco.MjModel.from_xml_string(xml.replace("  </actuator>", servo, 1))
    n = tau.shape[0] - 1
    tk = np.minimum(np.arange(n) * DT, TF)
    ref = np.array([[float(plan.phi(t)[0]), float(plan.dphi(t)[0])] for t in tk])
    return m, np.column_stack([tau[:n, 0], ref])


def _start(m, sub):
    """Fresh MjData at rest: the tilt at 0, the free link at 20 deg."""
    d = mujoco.MjData(m)
    d.qpos[len(sub.tilt_joints) :] = THETA0
    return d


def m2_loop(m, d, u) -> tuple[float, np.ndarray]:
    """M2: a Python mj_step loop over precomputed controls; (wall [s], qpos per tick)."""
    q = np.empty((u.shape[0] + 1, m.nq))
    t0 = time.perf_counter()
    q[0] = d.qpos
    for k in range(u.shape[0]):
        d.ctrl[:] = u[k]
        mujoco.mj_step(m, d)
        q[k + 1] = d.qpos
    return time.perf_counter() - t0, q


def m1_lean(m, d, plan, n) -> tuple[float, np.ndarray]:
    """M1 as a lean user's callback (one tilt, one free link): (wall [s], qpos per tick).

    The same servo as ``simulate_mujoco`` (the computed torque (3.7) with (D.1) from MuJoCo's M
    and bias after ``mj_forward``, the period's mean tilt acceleration fed forward, plus the
    servo's integral torque: -k_i dt m_eff e per tick with k_i = lam^3 / 10, while the torque
    is within the motor's range and |e| < 1e-3 rad, sim/servo.py), in scalar Python, with the
    plan tabulated at the ticks first (``basis_array``; that is timed too).
    """
    t0 = time.perf_counter()
    tk = np.minimum(np.arange(n + 1) * DT, TF)
    basis = plan.trajectory.basis_array(tk)
    pa, pb = plan.params["phi_a"], plan.params["phi_b"]
    phi, dphi = pa * basis[0] + pb * basis[3], pa * basis[1] + pb * basis[4]
    ref = np.column_stack([phi[:-1], dphi[:-1], np.diff(dphi) / DT]).tolist()
    q = np.empty((n + 1, m.nq))
    mm = np.zeros((2, 2))
    qpos, qvel, bias, ctrl = d.qpos, d.qvel, d.qfrc_bias, d.ctrl
    lam2, lam_sq, ki_dt = 2.0 * LAM, LAM * LAM, 0.1 * LAM**3 * DT
    lo, hi = (float(x) for x in m.actuator_ctrlrange[0])
    if not m.actuator_ctrllimited[0]:
        lo, hi = -math.inf, math.inf
    tau_i = 0.0  # the servo's integral torque [N m]
    full_m = _full_m(m, d, mm)
    for k in range(n):
        q[k] = qpos
        p, dp, ddp = ref[k]
        e = float(qpos[0]) - p
        a = ddp - lam2 * (float(qvel[0]) - dp) - lam_sq * e
        mujoco.mj_forward(m, d)
        full_m()
        m00, m01, m11 = float(mm[0, 0]), float(mm[0, 1]), float(mm[1, 1])
        aff = -(m01 * a + float(bias[1])) / m11  # the free link's acceleration
        tau = m00 * a + m01 * aff + float(bias[0]) + tau_i
        ctrl[0] = tau
        if lo <= tau <= hi and abs(e) < 1e-3:
            tau_i -= ki_dt * (m00 - m01 * m01 / m11) * e
        mujoco.mj_step(m, d)
    q[n] = qpos
    return time.perf_counter() - t0, q


def m3_rollout(m, d, u) -> tuple[float, np.ndarray]:
    """M3: ``mujoco.rollout`` of the same controls; (wall [s], full states per step)."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    t0 = time.perf_counter()
    state, _ = mujoco.rollout.rollout(m, d, x0[None], u[None])
    return time.perf_counter() - t0, state[0]


def _ours(sub, plan, t_final, effects, calls):
    """ps.simulate: (its loop's wall time [s], theta2 per tick); the call's time into calls."""
    t0 = time.perf_counter()
    res = ps.simulate(sub, plan, t_final, theta0=THETA0, effects=effects)
    calls.append(time.perf_counter() - t0)
    return res.meta["wall_time_s"], res.q[:, res.names.index("joint2")]


def _m1(sub, plan, t_final, calls):
    """M1: (its loop's wall time [s], the MujocoRun); the call's time into calls."""
    t0 = time.perf_counter()
    run = simulate_mujoco(
        sub, plan, t_final, theta0=THETA0, dt=DT, lam=LAM, armature=drive_armature(sub)
    )
    calls.append(time.perf_counter() - t0)
    return run.wall_time_s, run


def measure(quick: bool) -> tuple[list[Row], dict]:
    """Row 3's measurements: (rows, details for the JSON)."""
    sub = fig41_subsystem()
    plan = ps.plan_sigmoid(sub, THETA0, THETAF, TF)
    t_final = 1.0 if quick else 10.0
    rep = 1 if quick else 5
    w = {k: [] for k in ("ideal", "default", "m1", "m1_lean", "m2", "m3")}
    calls = {k: [] for k in ("ideal", "default", "m1")}
    _ours(sub, plan, 0.05, ps.Effects.ideal(), [])  # warm-up (imports, caches)
    for _ in range(rep):  # interleaved: a load spike hits every engine
        t, th_ideal = _ours(sub, plan, t_final, ps.Effects.ideal(), calls["ideal"])
        w["ideal"].append(t)
        t, th_default = _ours(sub, plan, t_final, ps.Effects(), calls["default"])
        w["default"].append(t)
        t, run = _m1(sub, plan, t_final, calls["m1"])
        w["m1"].append(t)
        m0 = mujoco.MjModel.from_xml_string(mjcf(sub))
        t, q1 = m1_lean(m0, _start(m0, sub), plan, round(t_final / DT))
        w["m1_lean"].append(t)
        m, u = m2_model(sub, plan, run.tau)
        t, q2 = m2_loop(m, _start(m, sub), u)
        w["m2"].append(t)
        t, st = m3_rollout(m, _start(m, sub), u)
        w["m3"].append(t)
    j2 = run.names.index("joint2")
    agree = {
        "m1_vs_ideal_deg": math.degrees(float(np.max(np.abs(run.q[:, j2] - th_ideal)))),
        "m1_lean_vs_ideal_deg": math.degrees(float(np.max(np.abs(q1[:, j2] - th_ideal)))),
        "m2_vs_ideal_deg": math.degrees(float(np.max(np.abs(q2[:, j2] - th_ideal)))),
        "m3_vs_m2_deg": math.degrees(float(np.max(np.abs(st[:, 1 + j2] - q2[1:, j2])))),
        "default_vs_ideal_end_deg": math.degrees(float(th_default[-1] - th_ideal[-1])),
    }
    med = {k: float(np.median(v)) for k, v in w.items()}

    def rtf(k):
        return t_final / med[k]

    work = f"simulation, {t_final:g} s at 1 kHz, fixed3 link 2"
    rows = []
    for ours, key, peer, target in (
        ("simulate, Effects()", "default", "m1", 1.0),
        ("simulate, Effects()", "default", "m1_lean", 1.0),
        ("simulate, Effects.ideal()", "ideal", "m1_lean", None),
        ("simulate, Effects()", "default", "m2", None),
        ("simulate, Effects()", "default", "m3", None),
    ):
        note = f"real-time factors {rtf(key):.3g}x / {rtf(peer):.3g}x"
        if key == "ideal":
            note += (
                f"; theta2(t) agrees to {agree['m1_lean_vs_ideal_deg']:.0e} deg (M1 "
                f"{agree['m1_vs_ideal_deg']:.0e} deg)"
            )
        rows.append(Row(work, ours, med[key], PEERS[peer], med[peer], target, note))
    details = {"t_final_s": t_final, "loop_s": w, "call_s": calls, "agreement": agree}
    details["plan_ok"] = plan.success
    details["rtf"] = {k: rtf(k) for k in med}
    return rows, details


PEERS = {
    "m1": "MuJoCo M1: simulate_mujoco (Python computed torque per step)",
    "m1_lean": "MuJoCo M1 lean: the same callback in scalar Python",
    "m2": "MuJoCo M2: precomputed ctrl, Python mj_step loop",
    "m3": "MuJoCo M3: mujoco.rollout",
}
