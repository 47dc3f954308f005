"""The clearance on the playback, and the bay's fasteners (issue 15).

* :class:`ClearanceColours`: every arm body's smallest signed distance (to the bay and, with
  self-collision, to the arm's other bodies: :class:`pin_snake.task.Clearance`) at each
  animation frame, and the colour tracks that draw a body red in the frames where it is in
  collision (distance < 0) and amber where it is nearer than the margin.
* :func:`overlay_html`: the minimum clearance over time in the page: a readout that follows
  the animation's clock (meshcat's ``viewer.animator.time``, the simulated time) and an inline
  SVG plot of the run's :class:`~pin_snake.task.ClearanceTrace` with the collisions in red and
  a cursor at the current time.
* :func:`draw_fasteners`: the fasteners as small octahedra with a tick along their approach,
  coloured by joint type, or reached (green) / not reached (red) given a coverage mapping.
"""

from __future__ import annotations

import html as _html
import json
from dataclasses import dataclass

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from ..errors import RangeError
from ..kinematics import configuration_at
from ..model import Arm
from ..task import JOINT_TYPES, BaySpec, Clearance, ClearanceTrace, bay_for
from .scene import frame_samples
from .wingbox import GREEN, RED

#: a body in collision, and one nearer than the margin
COLLISION, NEAR = RED, 0xFFC400
#: the fasteners' colours by joint type; reached, not reached, not in the coverage mapping
FASTENER_COLOURS = dict(zip(JOINT_TYPES, (0x1F77B4, 0x17BECF, 0xE377C2), strict=True))
REACHED, UNREACHED, UNCHECKED = GREEN, RED, 0x7F7F7F
LEG_COLOUR = 0x555555  # as the scene draws the hexapod's legs


def _rgb(colour: int) -> list[float]:
    return [((colour >> s) & 0xFF) / 255 for s in (16, 8, 0)]


def _mesh_rgb(rgba) -> list[float]:
    """A visual's colour as pinocchio's meshcat viewer draws it (8 bits per channel)."""
    return [int(float(c) * 255) / 255 for c in rgba[:3]]


def body_paths(arm: Arm, legs: bool) -> dict[str, list[tuple[str, list[float]]]]:
    """{arm body: [(its meshcat path, its drawn colour)]}: the arm's visuals, the legs."""
    out: dict[str, list] = {}
    for go in arm.visual_model.geometryObjects:
        body = arm.model.frames[go.parentFrame].name
        out.setdefault(body, []).append((f"arm/visuals/{go.name}", _mesh_rgb(go.meshColor)))
    for k in range(6 if legs else 0):
        out[f"leg{k}"] = [(f"markers/legs/{k}", _rgb(LEG_COLOUR))]
    return out


class ClearanceColours:
    """Each arm body's clearance at each animation frame of a run, and its colour tracks.

    Args:
        arm: the arm.
        result: the run (a :class:`~pin_snake.sim.SimulationResult`), or None for the single
            configuration ``q``.
        fps: the animation's frames per second (the frames of
            :func:`~pin_snake.viz.scene.frame_samples`).
        bay: the bay (default :func:`pin_snake.task.default_bay`), placed at the arm's plane
            (:func:`pin_snake.task.bay_for`) as the scene draws it.
        margin: a body nearer than this [m] (and not in collision) is drawn amber; 0: never.
        q: the configuration of a static scene [rad].

    Attributes:
        distance: {body: its smallest distance [m] at each frame, shape (n_frames,)}.
        pairs: the closest pair of bodies at each frame.
        in_collision: {body: the frames at which it is in collision} (bodies that never are
            left out).
    """

    def __init__(self, arm: Arm, result=None, fps: float = 25.0, *, bay=None, margin=0.0, q=None):
        self.clearance = Clearance(arm, bay_for(arm, bay))
        self.margin = max(0.0, float(margin))
        if result is not None:
            self.times, samples = frame_samples(result, fps)
            qs = [configuration_at(arm, result, i) for i in samples]
        else:
            self.times, qs = np.zeros(1), [q]
        cl = self.clearance
        arm_bodies = sorted({cl.body[i] for i in range(cl.n_arm)})
        index = {b: k for k, b in enumerate(arm_bodies)}
        a, b = cl.pairs[:, 0], cl.pairs[:, 1]
        ia = np.array([index[cl.body[i]] for i in a], dtype=int)
        ib = np.array([index[cl.body[i]] if i < cl.n_arm else -1 for i in b], dtype=int)
        dist = np.full((len(qs), len(arm_bodies)), np.inf)
        self.pairs = []
        for k, qk in enumerate(qs):
            d = cl.distances(qk)
            np.minimum.at(dist[k], ia, d)
            np.minimum.at(dist[k], ib[ib >= 0], d[ib >= 0])
            j = int(np.argmin(d))
            self.pairs.append((cl.body[a[j]], cl.body[b[j]]))
        self.distance = {body: dist[:, index[body]] for body in arm_bodies}
        self.in_collision = {
            body: [int(k) for k in np.flatnonzero(d < 0)]
            for body, d in self.distance.items()
            if np.any(d < 0)
        }
        self.paths = body_paths(arm, legs=cl.hexapod is not None)

    def _colour(self, body: str, k: int, base: list[float]) -> list[float]:
        d = self.distance[body][k]
        if d < 0:
            return _rgb(COLLISION)
        return _rgb(NEAR) if d < self.margin else base

    def marked(self) -> list[str]:
        """The drawn bodies that are red or amber in some frame (they get colour tracks)."""
        return [b for b, d in self.distance.items() if b in self.paths and d.min() < self.margin]

    def on_frame(self, frame, k: int) -> None:
        """Write frame ``k``'s colour of every :meth:`marked` body's visuals."""
        for body in self.marked():
            for path, base in self.paths[body]:
                frame[path]["<object>"].set_property(
                    "material.color", "color", self._colour(body, k, base)
                )

    def draw_static(self, vis) -> None:
        """Colour the bodies of the single configuration (a static scene)."""
        for body in self.distance:
            for path, base in self.paths.get(body, []):
                rgb = self._colour(body, 0, base)
                if rgb != base:
                    vis[path].set_property("color", [*rgb, 1.0])

    def collision_times(self) -> list[float]:
        """The frame times [s] at which some body is in collision."""
        frames = sorted({k for ks in self.in_collision.values() for k in ks})
        return [float(self.times[k]) for k in frames]


def resolve_trace(clearance, colours: ClearanceColours, result, margin: float, tol: float):
    """The run's :class:`ClearanceTrace`: ``clearance`` itself, or computed (``True``)."""
    if isinstance(clearance, ClearanceTrace):
        return clearance
    if result is None:
        return None
    return colours.clearance.along(result, margin=margin, tol=tol)


def check_clearance_arg(clearance, result) -> None:
    """A one-line RangeError for a ``clearance`` that is none of False, True, a trace."""
    if not (isinstance(clearance, (bool, ClearanceTrace)) or clearance is None):
        raise RangeError(
            f"clearance = {clearance!r} must be True, False or a ClearanceTrace (Clearance.along)"
        )
    if isinstance(clearance, ClearanceTrace) and result is None:
        raise RangeError("clearance: a ClearanceTrace needs the run it was computed on (result)")


# ---------------------------------------------------------------------- the page's overlay
_W, _H, _PAD = 340, 150, 34  # the plot [px] and its left/bottom margin


def _svg_plot(t: np.ndarray, d_mm: np.ndarray, t_end: float, worst: tuple[float, float]) -> str:
    """The clearance-vs-time plot: the trace, zero, the collisions in red, a time cursor."""
    lo, hi = min(float(d_mm.min()), 0.0), max(float(d_mm.max()), 1.0)
    span = hi - lo or 1.0
    lo, hi = lo - 0.05 * span, hi + 0.05 * span

    def x(v):
        return _PAD + (_W - _PAD - 6) * (v / t_end if t_end > 0 else 0.0)

    def y(v):
        return 6 + (_H - _PAD - 6) * (hi - v) / (hi - lo)

    pts = " ".join(f"{x(a):.1f},{y(b):.1f}" for a, b in zip(t, d_mm, strict=True))
    red = []
    for i in range(len(t) - 1):  # the stretches below zero (and single samples below it)
        if d_mm[i] < 0 or d_mm[i + 1] < 0:
            red.append(
                f"<line x1='{x(t[i]):.1f}' y1='{y(d_mm[i]):.1f}' x2='{x(t[i + 1]):.1f}' "
                f"y2='{y(d_mm[i + 1]):.1f}' stroke='#d62728' stroke-width='2.5'/>"
            )
    zero = y(0.0)
    tw, dw = worst
    return (
        f"<svg id='pin-snake-clearance-plot' width='{_W}' height='{_H}' "
        f"xmlns='http://www.w3.org/2000/svg' style='display:block'>"
        f"<rect x='{_PAD}' y='6' width='{_W - _PAD - 6}' height='{_H - _PAD - 6}' fill='white' "
        "stroke='#999'/>"
        f"<line x1='{_PAD}' y1='{zero:.1f}' x2='{_W - 6}' y2='{zero:.1f}' stroke='#d62728' "
        "stroke-dasharray='4 3'/>"
        f"<polyline points='{pts}' fill='none' stroke='#1f3a5f' stroke-width='1.5'/>"
        + "".join(red)
        + f"<circle cx='{x(tw):.1f}' cy='{y(dw):.1f}' r='3' fill='#d62728'/>"
        f"<line id='pin-snake-clearance-cursor' x1='{_PAD}' y1='6' x2='{_PAD}' "
        f"y2='{_H - _PAD}' stroke='#444'/>"
        f"<text x='{_PAD - 3}' y='{y(hi) + 8:.0f}' font-size='10' text-anchor='end'>"
        f"{hi:.0f}</text><text x='{_PAD - 3}' y='{zero + 3:.0f}' font-size='10' "
        "text-anchor='end'>0</text>"
        f"<text x='{_PAD - 3}' y='{y(lo):.0f}' font-size='10' text-anchor='end'>{lo:.0f}</text>"
        f"<text x='{_PAD}' y='{_H - _PAD + 13}' font-size='10'>0</text>"
        f"<text x='{_W - 6}' y='{_H - _PAD + 13}' font-size='10' text-anchor='end'>"
        f"{t_end:.2f} s</text>"
        f"<text x='{(_W + _PAD) / 2:.0f}' y='{_H - 6}' font-size='11' text-anchor='middle'>"
        "min clearance [mm] over time</text></svg>"
    )


_SCRIPT = """<script>
(function(){
var C = %s;
var now = document.getElementById('pin-snake-clearance-now');
var cur = document.getElementById('pin-snake-clearance-cursor');
function at(t){
  var T = C.t, D = C.d, n = T.length;
  if (t <= T[0]) return D[0];
  if (t >= T[n - 1]) return D[n - 1];
  var lo = 0, hi = n - 1;
  while (hi - lo > 1) { var m = (lo + hi) >> 1; if (T[m] <= t) lo = m; else hi = m; }
  return D[lo] + (D[hi] - D[lo]) * (t - T[lo]) / (T[hi] - T[lo]);
}
function tick(){
  var t = (viewer.animator && viewer.animator.time) || 0;
  var d = at(t), k = Math.min(C.pairs.length - 1, Math.max(0, Math.round(t * C.fps)));
  now.textContent = 't = ' + t.toFixed(2) + ' s: ' + d.toFixed(1) + ' mm (' + C.pairs[k] + ')';
  now.style.color = d < 0 ? '#d62728' : (d < C.margin ? '#b07800' : '#222');
  if (cur) { var x = C.x0 + C.w * (C.t_end > 0 ? t / C.t_end : 0);
             cur.setAttribute('x1', x); cur.setAttribute('x2', x); }
  window.requestAnimationFrame(tick);
}
tick();
})();
</script>"""


def overlay_html(
    trace: ClearanceTrace | None, colours: ClearanceColours, fps: float
) -> tuple[str, str]:
    """The clearance panel of the page and its script.

    The panel: the worst value, a live readout, the plot; the script moves the readout and
    the plot's cursor with the animation's clock.  Without a trace (a static scene) the
    panel gives the configuration's clearance only.
    """
    style = (
        "position:absolute;left:10px;top:10px;z-index:10;background:rgba(255,255,255,0.88);"
        "font:12px sans-serif;padding:6px 8px;border:1px solid #bbb;border-radius:4px"
    )
    if trace is None:
        d = min(float(v[0]) for v in colours.distance.values())
        pair = " / ".join(colours.pairs[0])
        colour = "#d62728" if d < 0 else "#222"
        return (
            f"<div id='pin-snake-clearance' data-worst-mm='{1e3 * d:.3f}' style='{style}'>"
            f"<b style='color:{colour}'>min clearance {1e3 * d:.1f} mm</b> ({_html.escape(pair)})"
            "</div>\n",
            "",
        )
    t = np.asarray(trace.t, float)
    d_mm = 1e3 * np.asarray(trace.min_distance_m, float)
    t_end = float(colours.times[-1])
    worst = 1e3 * trace.worst_m
    colour = "#d62728" if trace.worst_m < 0 else "#222"
    head = (
        f"<div id='pin-snake-clearance' data-worst-mm='{worst:.3f}' "
        f"data-t-worst-s='{trace.t_worst:.4f}' style='{style}'>"
        f"<b style='color:{colour}'>worst {worst:.1f} mm at t = {trace.t_worst:.2f} s "
        f"({_html.escape(' / '.join(trace.pair))})</b>"
        + (" in collision" if trace.in_collision else "")
        + f"<br>lower bound {1e3 * trace.lower_bound_m:.1f} mm"
        "<br><span id='pin-snake-clearance-now'></span>"
        + _svg_plot(t, d_mm, t_end, (trace.t_worst, worst))
        + "</div>\n"
    )
    data = {
        "t": [round(float(v), 5) for v in t],
        "d": [round(float(v), 4) for v in d_mm],
        "pairs": [" / ".join(p) for p in colours.pairs],
        "fps": fps,
        "margin": 1e3 * colours.margin,
        "t_end": t_end,
        "x0": _PAD,
        "w": _W - _PAD - 6,
    }
    return head, _SCRIPT % json.dumps(data)


# ---------------------------------------------------------------------- for export_html
@dataclass
class Extras:
    """What :func:`~pin_snake.viz.export_html` adds to the scene: colours, fasteners, panel."""

    colours: ClearanceColours | None = None
    trace: ClearanceTrace | None = None
    animated: bool = False
    fasteners: list | None = None
    reached: dict | None = None
    n_fasteners: int | None = None

    def draw(self, vis) -> None:
        """The static additions: the fasteners, a static scene's colours."""
        if self.colours is not None and not self.animated:
            self.colours.draw_static(vis)
        if self.fasteners is not None:
            self.n_fasteners = draw_fasteners(vis, self.fasteners, self.reached)

    def on_frame(self, frame, k: int) -> None:
        """The colour tracks of animation frame ``k``."""
        if self.colours is not None:
            self.colours.on_frame(frame, k)

    def report(self) -> dict:
        """The export report's clearance and fastener fields."""
        out: dict = {}
        if self.n_fasteners is not None:
            out["fasteners"] = self.n_fasteners
        c = self.colours
        if c is None:
            return out
        if self.trace is not None:
            tr = self.trace
            out.update(clearance_worst_m=tr.worst_m, clearance_t_worst_s=tr.t_worst)
            out["clearance_pair"] = list(tr.pair)
        else:
            body = min(c.distance, key=lambda b: c.distance[b][0])
            out.update(clearance_worst_m=float(c.distance[body][0]), clearance_t_worst_s=0.0)
            out["clearance_pair"] = list(c.pairs[0])
        out["collision_s"] = c.collision_times()
        return out

    def page(self, fps: float) -> tuple[str, str]:
        """The panel and the script of the page (empty without clearance)."""
        if self.colours is None:
            return "", ""
        return overlay_html(self.trace, self.colours, fps)


def playback_extras(
    arm: Arm, result, q, fps, clearance, fasteners, bay, reached, margin, tol
) -> Extras:
    """The :class:`Extras` that :func:`~pin_snake.viz.export_html`'s arguments ask for."""
    check_clearance_arg(clearance, result)
    out = Extras(animated=result is not None, reached=reached)
    if fasteners is True:
        out.fasteners = bay_fasteners(arm, bay)
    elif fasteners is not None and fasteners is not False:
        out.fasteners = list(fasteners)
    if clearance is not False and clearance is not None:
        if q is None:
            q = pin.neutral(arm.model)
        out.colours = ClearanceColours(arm, result, fps, bay=bay, margin=margin, q=q)
        out.trace = resolve_trace(clearance, out.colours, result, margin, tol)
    return out


# ---------------------------------------------------------------------- fasteners
def _octahedra(points: np.ndarray, r: float) -> mg.TriangularMeshGeometry:
    """One mesh of an octahedron of circumradius r at each point."""
    unit = np.array([[r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r], [0, 0, -r]])
    faces = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                      [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])  # fmt: skip
    verts = (points[:, None, :] + unit[None]).reshape(-1, 3)
    tris = (faces[None] + 6 * np.arange(len(points))[:, None, None]).reshape(-1, 3)
    return mg.TriangularMeshGeometry(verts, tris)


def fastener_groups(items, reached=None) -> dict[str, tuple[int, list]]:
    """{group: (colour, its fasteners)}: by joint type, or reached / unreachable / unchecked.

    ``reached`` maps a fastener's id to whether it is reached (a bool, or anything with a
    ``reached`` attribute); fasteners it does not name are "unchecked".
    """
    groups: dict[str, tuple[int, list]] = {}
    for f in items:
        if reached is None:
            key, colour = f.type, FASTENER_COLOURS.get(f.type, UNCHECKED)
        elif f.id not in reached:
            key, colour = "unchecked", UNCHECKED
        else:
            ok = bool(getattr(reached[f.id], "reached", reached[f.id]))
            key, colour = ("reached", REACHED) if ok else ("unreachable", UNREACHED)
        groups.setdefault(key, (colour, []))[1].append(f)
    return groups


def draw_fasteners(vis, items, reached=None, radius: float = 0.005, tick: float = 0.03) -> int:
    """Draw ``items`` (:class:`~pin_snake.task.Fastener`) under ``fasteners/<group>``.

    Each is an octahedron of ``radius`` [m] at its position with a line of ``tick`` [m]
    along its approach (into the bay).  Returns the number drawn.
    """
    n = 0
    for key, (colour, group) in fastener_groups(items, reached).items():
        p = np.array([f.position for f in group], float)
        a = np.array([f.approach for f in group], float)
        node = vis["fasteners"][key]
        node["points"].set_object(
            _octahedra(p, radius), mg.MeshLambertMaterial(color=colour, reflectivity=0.3)
        )
        seg = np.empty((2 * len(p), 3))
        seg[0::2], seg[1::2] = p, p + tick * a
        node["approach"].set_object(
            mg.LineSegments(mg.PointsGeometry(seg.T), mg.LineBasicMaterial(color=colour))
        )
        n += len(group)
    return n


def bay_fasteners(arm: Arm, bay: BaySpec | None):
    """The bay's fasteners (the default rows at 25 mm), placed at the arm's plane."""
    from ..task import fasteners

    return fasteners(bay_for(arm, bay))
