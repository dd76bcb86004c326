"""Which state the part is in: the one classifier of the simulated rig, for
the outcome of a calibration trial or a verify trial and for the per-step
diagnosis of `plancc verify` (docs/simulation.md, "Classification").

It has two strictnesses (`Strictness`), because two questions are asked:
- `AT_REST`, the outcome: is the part at rest on one edge that carries it?
  (the thresholds below);
- `IN_MOTION`, a pose in a trace row at the end of a plan step: which edge
  lies flat on a palm, within 5 % of S and 8 deg, the part possibly leaning
  on the other palm (the thesis' equivalence regions) and still moving a
  little. No support or load test: the edge only has to overlap the palm;
  and "still" is 20x looser (a part that has not yet settled counts as
  jammed, not moving, only when it hardly moves).

Every threshold is relative to the part's size S (largest CG-to-vertex
distance) and to g, so the classification does not depend on the units:

- at rest: |v| < REST_V * sqrt(g S) and |omega| < REST_W * sqrt(g / S),
  continuously for REST_HOLD seconds with the palms standing still;
- flat on an edge: the edge's outward normal is within FLAT_ANGLE of the
  palm surface's normal pointing into the palm, and both its ends are within
  FLAT_DIST * S of the palm's surface;
- supported by that edge: the vertical through the CG meets the palm inside
  the part of the edge that lies on the palm (between hinge_gap/2 and
  palm_length), by more than SUPPORT_MARGIN * S;
- carried by that palm: the palm's contacts push the part up with at least
  LOAD_SHARE of its weight (from the contact impulses of the last step);
  leaning on the other palm is allowed, being squeezed against it is not;
- fell off: the CG is farther than palm_length + S from the hinge (beyond a
  free end), or lower than S below the lowest point of the palms (it went
  through the gap or over an end).
"""

from __future__ import annotations

import math

import numpy as np

from dataclasses import dataclass

from plancc.model.geometry import PartGeometry, outward_normal_angles, rotation
from plancc.model.rig import Rig
from plancc.model.states import LEFT, PALMS, State
from plancc.sim.world import PALM_THICKNESS, inward_normal_angle

REST_V = 1e-3
REST_W = 1e-3
REST_HOLD = 0.2       # s
FLAT_ANGLE = math.radians(1.0)
FLAT_DIST = 5e-3
SUPPORT_MARGIN = 1e-3
LOAD_SHARE = 0.75


@dataclass(frozen=True)
class Strictness:
    """The thresholds of one use of the classifier (see the module text)."""

    rest_v: float          # still: |v| < rest_v sqrt(g S)
    rest_w: float          #        |omega| < rest_w sqrt(g / S)
    flat_angle: float      # rad
    flat_dist: float       # x S
    support_margin: float | None   # x S; None: the edge only has to overlap the palm


AT_REST = Strictness(REST_V, REST_W, FLAT_ANGLE, FLAT_DIST, SUPPORT_MARGIN)
IN_MOTION = Strictness(0.02, 0.02, math.radians(8.0), 0.05, None)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class RestClock:
    """How long the part has been still, counted in steps of dt: `held(k,
    still)` (at step k) is True once it has been still for REST_HOLD s
    without a break. The trial loops of every engine end a trial with it."""

    def __init__(self, dt: float):
        self.n_hold = int(math.ceil(REST_HOLD / dt - 1e-9))
        self.since: int | None = None

    def held(self, k: int, still: bool) -> bool:
        if not still:
            self.since = None
            return False
        if self.since is None:
            self.since = k
        return k - self.since >= self.n_hold


def closed_trace(rows: list, row, t_end: float, dt: float) -> np.ndarray:
    """The trace rows of a trial, with a last one at t_end (`row(t_end)`)
    unless the last recorded row is already there."""
    if rows[-1][0] < t_end - 0.5 * dt:
        rows.append(row(t_end))
    return np.array(rows, dtype=float)


class RestMeter:
    """Scales of the rest test for one part and rig."""

    def __init__(self, geom: PartGeometry, rig: Rig, strictness: Strictness = AT_REST):
        s, g = geom.size, rig.gravity
        self.v_tol = strictness.rest_v * math.sqrt(g * s)
        self.w_tol = strictness.rest_w * math.sqrt(g / s)

    def still(self, v: tuple[float, float], w: float) -> bool:
        return math.hypot(v[0], v[1]) < self.v_tol and abs(w) < self.w_tol


def fell_off(geom: PartGeometry, rig: Rig, x: float, y: float, psi_left: float,
             psi_right: float) -> bool:
    """The part has left the palms for good (see the module docstring)."""
    if math.hypot(x, y) > rig.palm_length + geom.size:
        return True
    low = min(0.0, rig.palm_length * math.sin(psi_left), rig.palm_length * math.sin(psi_right))
    low -= PALM_THICKNESS * rig.palm_length
    return y < low - geom.size


def flat_edge(geom: PartGeometry, rig: Rig, normals: np.ndarray, x: float, y: float,
              theta: float, palm: str, psi: float, strictness: Strictness = AT_REST) -> int | None:
    """The hull edge lying flat on `palm` (at angle psi) and, AT_REST,
    carrying the part there on its own (IN_MOTION: overlapping the palm), or None."""
    into = inward_normal_angle(palm, psi) + math.pi
    diff = np.abs([_wrap(theta + nu - into) for nu in normals])
    e = int(np.argmin(diff))
    if diff[e] > strictness.flat_angle:
        return None
    u = np.array([math.cos(psi), math.sin(psi)])
    n_in = np.array([math.cos(into - math.pi), math.sin(into - math.pi)])
    pts = (geom.hull - geom.cg) @ rotation(theta).T + (x, y)
    ends = pts[[e, (e + 1) % geom.n]]
    s = geom.size
    if np.any(np.abs(ends @ n_in) > strictness.flat_dist * s):
        return None
    a = np.sort(ends @ u)
    lo, hi = max(a[0], rig.hinge_gap / 2.0), min(a[1], rig.palm_length)
    if strictness.support_margin is None:   # on the palm at all
        tol = strictness.flat_dist * s
        return e if lo < hi + tol else None
    if abs(u[0]) < 1e-9:        # a vertical palm carries nothing
        return None
    foot = x / u[0]             # where the vertical through the CG meets the palm line
    margin = strictness.support_margin * s
    if not (lo + margin < foot < hi - margin):
        return None
    return e


def rest_state(geom: PartGeometry, rig: Rig, normals: np.ndarray, x: float, y: float,
               theta: float, psi_left: float, psi_right: float,
               loads: dict | None = None, strictness: Strictness = AT_REST) -> State | None:
    """State(edge, palm) if the part lies flat on exactly one palm edge that
    carries it; None otherwise (jammed: wedged, on a vertex, in the gap).
    Leaning on the other palm as well does not matter. `loads` (palm ->
    upward force as a fraction of the weight, World.palm_loads) adds the
    LOAD_SHARE test; without it the test is geometric only."""
    found = []
    for palm in PALMS:
        e = flat_edge(geom, rig, normals, x, y, theta, palm,
                      psi_left if palm == LEFT else psi_right, strictness)
        if e is not None and (loads is None or loads[palm] >= LOAD_SHARE):
            found.append(State(e, palm))
    return found[0] if len(found) == 1 else None


def pose_state(geom: PartGeometry, rig: Rig, row, strictness: Strictness = IN_MOTION) -> State | None:
    """The state of a trace row (t, psi_left, psi_right, x, y, theta), geometric only."""
    _t, psi_l, psi_r, x, y, theta = (float(v) for v in row[:6])
    return rest_state(geom, rig, part_normals(geom), x, y, theta, psi_l, psi_r, strictness=strictness)


def moved_little(geom: PartGeometry, rig: Rig, row0, row1, strictness: Strictness = IN_MOTION) -> bool:
    """Whether the part hardly moved between two trace rows."""
    dt = float(row1[0] - row0[0])
    if dt <= 0:
        return False
    v = (float(row1[3] - row0[3]) / dt, float(row1[4] - row0[4]) / dt)
    w = float(row1[5] - row0[5]) / dt
    return RestMeter(geom, rig, strictness).still(v, w)


def part_normals(geom: PartGeometry) -> np.ndarray:
    """The outward normal angle of every hull edge in the part's frame (World.normals)."""
    return outward_normal_angles(geom.hull)
