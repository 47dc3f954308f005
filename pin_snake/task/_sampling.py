"""The samplers behind :meth:`Clearance.along` and :meth:`Clearance.porthole_pass`.

Both bisect intervals on a Lipschitz bound of the distance (the guarantees are in those
methods' docstrings).
"""

from __future__ import annotations

import math

import numpy as np


def _max_rate(h, q0, q1, d0, d1) -> np.ndarray:
    """Max over [0, h] of |x'| for the cubic Hermite x of (q0, d0) -> (q1, d1), per joint."""
    a = 6 * (q0 - q1) / h + 3 * (d0 + d1)
    b = 6 * (q1 - q0) / h - 4 * d0 - 2 * d1
    out = np.maximum(np.abs(d0), np.abs(d1))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(a) > 1e-300, -b / (2 * a), -1.0)
    inside = (s > 0) & (s < 1)
    v = a * s * s + b * s + d0
    return np.where(inside, np.maximum(out, np.abs(v)), out)


GUARANTEE = (
    "motion between samples = cubic Hermite of the recorded (q, dq); every point of an arm "
    "object moves at most V = sum_i R_i max|dq_i| (lever arms R_i from the joint offsets and "
    "the objects' bounding radii); on [ta, tb] a distance is >= (d(ta) + d(tb) - V (tb - ta))/2; "
    "intervals are bisected until that bound is >= margin or within tol of the sampled minimum"
)


def _trace(cl, t, q, dq, margin, tol, stride) -> dict:
    """:meth:`Clearance.along`'s refinement (its docstring): the ``ClearanceTrace`` fields."""
    n = len(t)
    piece = _max_rate(np.diff(t)[:, None], q[:-1], q[1:], dq[:-1], dq[1:])
    cache = {}

    def at_index(i):
        if i not in cache:
            cache[i] = cl.distances(q[i])
        return cache[i]

    idx = sorted(set(range(0, n, stride)) | {n - 1})
    evals = {float(t[i]): at_index(i) for i in idx}
    stack = [(idx[k], idx[k + 1]) for k in range(len(idx) - 1)]
    lower, certified = math.inf, True
    sub = []  # intervals inside one recorded step: (ta, qa, va, da, tb, qb, vb, db)
    while stack:
        ia, ib = stack.pop()
        da, db = at_index(ia), at_index(ib)
        w = piece[ia:ib].max(axis=0)
        lb = float(np.min((da + db - cl.pair_lever @ w * (t[ib] - t[ia])) / 2))
        if lb >= margin or min(da.min(), db.min()) - lb <= tol:
            lower = min(lower, lb)
        elif ib - ia > 1:
            im = (ia + ib) // 2
            evals[float(t[im])] = at_index(im)
            stack += [(ia, im), (im, ib)]
        else:
            sub.append((t[ia], q[ia], dq[ia], da, t[ib], q[ib], dq[ib], db))
    while sub:
        ta, qa, va, da, tb, qb, vb, db = sub.pop()
        h = tb - ta
        w = _max_rate(h, qa, qb, va, vb)
        lb = float(np.min((da + db - cl.pair_lever @ w * h) / 2))
        if lb >= margin or min(da.min(), db.min()) - lb <= tol:
            lower = min(lower, lb)
            continue
        if h < 1e-9:
            lower, certified = min(lower, lb), False
            continue
        qm = 0.5 * (qa + qb) + 0.125 * h * (va - vb)
        vm = 1.5 * (qb - qa) / h - 0.25 * (va + vb)
        dm = cl.distances(qm)
        tm = ta + h / 2
        evals[float(tm)] = dm
        sub += [(ta, qa, va, da, tm, qm, vm, dm), (tm, qm, vm, dm, tb, qb, vb, db)]
    ts = np.array(sorted(evals))
    mins = np.array([evals[x].min() for x in ts])
    k = int(np.argmin(mins))
    kk = int(np.argmin(evals[float(ts[k])]))
    return dict(
        t=ts,
        min_distance_m=mins,
        worst_m=float(mins[k]),
        t_worst=float(ts[k]),
        pair=cl._bodies(kk),
        lower_bound_m=float(min(lower, mins[k])),
        certified=certified,
        in_collision=bool(mins[k] < 0),
        margin=margin,
        tol=tol,
        guarantee=GUARANTEE,
    )


def _refine_path(f, length: float, step: float, tol: float):
    """Distances along a 1-Lipschitz path s in [0, length]: (s, d per pair, lower bound)."""
    if length <= 0:
        d = f(0.0)
        return np.array([0.0]), d[None, :], float(d.min())
    m = max(1, int(math.ceil(length / step)))
    ss = list(np.linspace(0.0, length, m + 1))
    ds = {s: f(s) for s in ss}
    stack = list(zip(ss[:-1], ss[1:], strict=True))
    lower = math.inf
    while stack:
        a, b = stack.pop()
        lb = float(np.min((ds[a] + ds[b] - (b - a)) / 2))
        if lb >= 0 or min(ds[a].min(), ds[b].min()) - lb <= tol or b - a < 1e-9:
            lower = min(lower, lb)
            continue
        m = (a + b) / 2
        ds[m] = f(m)
        stack += [(a, m), (m, b)]
    keys = sorted(ds)
    return np.array(keys), np.array([ds[s] for s in keys]), lower
