"""Deciding a trial's outcome from the part's pose and motion
(docs/simulation.md, "Classification").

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

from plancc.model.geometry import PartGeometry, rotation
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


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class RestMeter:
    """Scales of the rest test for one part and rig."""

    def __init__(self, geom: PartGeometry, rig: Rig):
        s, g = geom.size, rig.gravity
        self.v_tol = REST_V * math.sqrt(g * s)
        self.w_tol = REST_W * math.sqrt(g / s)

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
              theta: float, palm: str, psi: float) -> int | None:
    """The hull edge lying flat on `palm` (at angle psi) and carrying the part
    there on its own, or None."""
    into = inward_normal_angle(palm, psi) + math.pi
    diff = np.abs([_wrap(theta + nu - into) for nu in normals])
    e = int(np.argmin(diff))
    if diff[e] > FLAT_ANGLE:
        return None
    u = np.array([math.cos(psi), math.sin(psi)])
    n_in = np.array([math.cos(into - math.pi), math.sin(into - math.pi)])
    pts = (geom.hull - geom.cg) @ rotation(theta).T + (x, y)
    ends = pts[[e, (e + 1) % geom.n]]
    s = geom.size
    if np.any(np.abs(ends @ n_in) > FLAT_DIST * s):
        return None
    a = np.sort(ends @ u)
    lo, hi = max(a[0], rig.hinge_gap / 2.0), min(a[1], rig.palm_length)
    if abs(u[0]) < 1e-9:        # a vertical palm carries nothing
        return None
    foot = x / u[0]             # where the vertical through the CG meets the palm line
    margin = SUPPORT_MARGIN * s
    if not (lo + margin < foot < hi - margin):
        return None
    return e


def rest_state(geom: PartGeometry, rig: Rig, normals: np.ndarray, x: float, y: float,
               theta: float, psi_left: float, psi_right: float,
               loads: dict | None = None) -> State | None:
    """State(edge, palm) if the part lies flat on exactly one palm edge that
    carries it; None otherwise (jammed: wedged, on a vertex, in the gap).
    Leaning on the other palm as well does not matter. `loads` (palm ->
    upward force as a fraction of the weight, World.palm_loads) adds the
    LOAD_SHARE test; without it the test is geometric only."""
    found = []
    for palm in PALMS:
        e = flat_edge(geom, rig, normals, x, y, theta, palm,
                      psi_left if palm == LEFT else psi_right)
        if e is not None and (loads is None or loads[palm] >= LOAD_SHARE):
            found.append(State(e, palm))
    return found[0] if len(found) == 1 else None
