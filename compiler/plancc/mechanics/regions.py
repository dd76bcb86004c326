"""Equivalence regions and their shadows in the (phi, beta) plane (thesis
§3.2, §7.1-7.2: Lemma 3, Theorem 6; the cone-containment test of §2.4).

For a state (edge e on palm P) and a cone opening phi, the part rests on e on
P and, once P tilts down towards the hinge, slides against the other palm
(frictionless, §3), touching it at the vertex of the hull farthest along that
palm's outward normal. It stays put while the weight is balanced by
nonnegative contact forces: two on the ends of e, one at the touching vertex.
The set of tilts beta where that holds is an interval (Lemma 3); the touching
vertex depends on phi only, and changes where the other palm is parallel to
a hull edge (vertex-equivalent subregions, Theorem 6).

Right-palm states are computed on the mirror image (beta -> -beta).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from plancc.model.geometry import PartGeometry, mirror_edge, mirror_indices, resting_frame
from plancc.model.states import LEFT, RIGHT, State


def cone_contains(columns: np.ndarray, x: np.ndarray, tol: float = 1e-9) -> bool:
    """Is x a nonnegative combination of the columns of `columns` (thesis §2.4)?

    By Caratheodory's theorem a vector in a cone of R^d lies in the cone of
    some d of its generators, so every subset of at most d columns is tried
    with a least-squares solve. The planner's cones have 3 or 4 generators.
    """
    d, m = columns.shape
    scale = max(1.0, float(np.linalg.norm(x)))
    if np.linalg.norm(x) <= tol:
        return True
    for size in range(1, min(d, m) + 1):
        for sub in itertools.combinations(range(m), size):
            a = columns[:, sub]
            c, *_ = np.linalg.lstsq(a, x, rcond=None)
            if np.all(c >= -tol) and np.linalg.norm(a @ c - x) <= tol * scale:
                return True
    return False


def beta_max(phi: float) -> float:
    """Tilt at which the left palm is horizontal: (pi - phi)/2 (Lemma 4)."""
    return 0.5 * (math.pi - phi)


def _frame(geom: PartGeometry, state: State):
    """(geometry, edge) in which `state` is a left-palm state, and whether mirrored."""
    if state.palm == LEFT:
        return geom, state.edge, False
    return geom.mirrored(), mirror_edge(geom.n, state.edge), True


def _contact_vertex(r: np.ndarray, phi: float) -> int:
    """Vertex of the part (resting frame) touching the far palm at opening phi."""
    n = np.array([math.sin(phi), math.cos(phi)])
    return int(np.argmax(r @ n))


def _tied_contact_vertices(r: np.ndarray, phi: float, tie: float) -> list[int]:
    """The vertex touching the far palm (as _contact_vertex) and, where that
    palm is within angle `tie` (rad) of parallel to a hull edge at it, the
    other end of that edge: both touch (a two-edge contact)."""
    n = np.array([math.sin(phi), math.cos(phi)])
    k = _contact_vertex(r, phi)
    out = [k]
    for j in ((k - 1) % len(r), (k + 1) % len(r)):
        d = r[k] - r[j]
        if abs(float(d @ n)) <= tie * math.hypot(d[0], d[1]):
            out.append(j)
    return out


def _left_tilt_range(r: np.ndarray, edge: int, phi: float,
                     k: int | None = None) -> tuple[float, float, int] | None:
    """Stable range [delta_lo, delta_hi] of the palm tilt delta = beta_max - beta.

    Closed form of the containment test: with delta the clockwise tilt of the
    resting palm, force balance gives lambda_k = sin(delta)/sin(phi) at the
    touching vertex and S = sin(phi + delta)/sin(phi) shared by the two ends
    of the edge; torque balance splits S, and both shares are nonnegative iff
    w_right*u + tau_k >= 0 and w_left*u - tau_k >= 0, where
    u = S/lambda_k = sin(phi) cot(delta) + cos(phi) falls monotonically
    from +inf (delta = 0) to 0 (delta = pi - phi, far palm horizontal).
    `k` forces the vertex touching the far palm (default: _contact_vertex).
    """
    nv = len(r)
    k = _contact_vertex(r, phi) if k is None else k
    w_left = -r[edge, 0]
    w_right = r[(edge + 1) % nv, 0]
    # torque about the CG of the far palm's push -n(phi) at vertex k
    tau = -r[k, 0] * math.cos(phi) + r[k, 1] * math.sin(phi)
    u_lo, u_hi = 0.0, math.inf
    for a, b in ((w_right, tau), (w_left, -tau)):  # a*u + b >= 0
        if a > 0:
            u_lo = max(u_lo, -b / a)
        elif a < 0:
            u_hi = min(u_hi, -b / a)
        elif b < 0:
            return None
    if u_lo > u_hi:
        return None
    s, c = math.sin(phi), math.cos(phi)
    d_lo = 0.0 if math.isinf(u_hi) else math.atan2(s, u_hi - c)
    d_hi = math.atan2(s, u_lo - c)
    return d_lo, d_hi, k


@dataclass(frozen=True)
class BetaInterval:
    """Stable tilts beta_lo <= beta <= beta_hi at one opening phi, and the
    vertex touching the other palm (for beta inside, off the baseline)."""

    phi: float
    beta_lo: float
    beta_hi: float
    contact_vertex: int


def beta_interval(geom: PartGeometry, state: State, phi: float) -> BetaInterval | None:
    """The phi cross-section of the shadow of `state` (Lemma 3), or None if empty.

    Infinite palms; rig limits are the planner's business. For a stable
    edge the interval always contains the baseline (the resting palm
    horizontal: beta = +beta_max on the left palm, -beta_max on the right).
    """
    g, edge, mirrored = _frame(geom, state)
    got = _beta_range(resting_frame(g.hull, g.cg, edge), edge, phi, mirrored)
    if got is None:
        return None
    lo, hi, k = got
    return BetaInterval(phi, lo, hi, int(mirror_indices(geom.n)[k]) if mirrored else k)


def _beta_range(r: np.ndarray, edge: int, phi: float, mirrored: bool, k: int | None = None):
    """(beta_lo, beta_hi, touching vertex in the frame r) of a state resting
    on `edge` of the (possibly mirrored) frame r, or None."""
    if not 0.0 < phi < math.pi:
        return None
    got = _left_tilt_range(r, edge, phi, k)
    if got is None:
        return None
    d_lo, d_hi, k = got
    bm = beta_max(phi)
    lo, hi = bm - d_hi, bm - d_lo
    return (-hi, -lo, k) if mirrored else (lo, hi, k)


@dataclass(frozen=True)
class ShadowPiece:
    """A phi range of a shadow in which the same vertex touches the other
    palm (a vertex-equivalent subregion, Theorem 6)."""

    phi_lo: float
    phi_hi: float
    contact_vertex: int


def shadow_pieces(geom: PartGeometry, state: State) -> list[ShadowPiece]:
    """The shadow of `state` cut where the touching vertex changes.

    The far palm's outward normal n(phi) = (sin phi, cos phi) (resting frame)
    turns clockwise with phi; the touching vertex changes when n(phi) is the
    outward normal of a hull edge, i.e. at phi = pi/2 - angle(normal).
    """
    g, edge, mirrored = _frame(geom, state)
    r = resting_frame(g.hull, g.cg, edge)
    d = np.roll(r, -1, axis=0) - r
    normal_angle = np.arctan2(-d[:, 0], d[:, 1])
    cuts = np.mod(np.pi / 2.0 - normal_angle, 2.0 * np.pi)
    cuts = np.sort(cuts[(cuts > 1e-12) & (cuts < np.pi - 1e-12)])
    ends = [0.0, *cuts.tolist(), math.pi]
    vmap = mirror_indices(geom.n) if mirrored else np.arange(geom.n)
    pieces = []
    for a, b in zip(ends[:-1], ends[1:]):
        if b - a <= 1e-12:
            continue
        k = _contact_vertex(r, 0.5 * (a + b))
        pieces.append(ShadowPiece(a, b, int(vmap[k])))
    return pieces


def is_stably_supported(geom: PartGeometry, state: State, phi: float, beta: float) -> bool:
    """Pointwise test of §2.4: is minus gravity in the cone of contact normals?

    Builds the configuration-space wrenches (force, torque about the CG) of
    the contacts at the two ends of the resting edge and at the vertex
    touching the other palm, all in the resting palm's frame, and tests the
    containment directly. Independent of the closed form in beta_interval;
    used to check it.
    """
    g, edge, mirrored = _frame(geom, state)
    if mirrored:
        beta = -beta
    r = resting_frame(g.hull, g.cg, edge)
    delta = beta_max(phi) - beta
    if delta < -1e-12 or delta > math.pi - phi + 1e-12:
        return False
    k = _contact_vertex(r, phi)
    up = np.array([0.0, 1.0])
    push = -np.array([math.sin(phi), math.cos(phi)])

    def wrench(p, f):
        return np.array([f[0], f[1], p[0] * f[1] - p[1] * f[0]])

    cols = [wrench(r[edge], up), wrench(r[(edge + 1) % len(r)], up)]
    if delta > 1e-12:
        cols.append(wrench(r[k], push))
    weight = np.array([math.sin(delta), -math.cos(delta), 0.0])
    return cone_contains(np.array(cols).T, -weight, tol=1e-9)


class ShadowCache:
    """beta_interval for many states and openings of one part, with the
    resting frames of every (edge, palm) computed once."""

    def __init__(self, geom: PartGeometry):
        self.geom = geom
        self.mirror = geom.mirrored()
        self.vmap = mirror_indices(geom.n)
        n = geom.n
        self.frames = {
            LEFT: [resting_frame(geom.hull, geom.cg, e) for e in range(n)],
            RIGHT: [resting_frame(self.mirror.hull, self.mirror.cg, mirror_edge(n, e)) for e in range(n)],
        }

    def interval(self, state: State, phi: float) -> tuple[float, float] | None:
        """(beta_lo, beta_hi) of beta_interval(geom, state, phi), or None."""
        left = state.palm == LEFT
        edge = state.edge if left else mirror_edge(self.geom.n, state.edge)
        got = _beta_range(self.frames[state.palm][state.edge], edge, phi, not left)
        return None if got is None else got[:2]

    def contact_intervals(self, state: State, phi: float, tie: float) -> list:
        """interval(state, phi) for each vertex that touches the far palm: one
        unless that palm is within `tie` (rad) of parallel to a hull edge,
        when both ends of that edge touch and each gives its own interval
        (None where empty; the interval() one first)."""
        left = state.palm == LEFT
        edge = state.edge if left else mirror_edge(self.geom.n, state.edge)
        r = self.frames[state.palm][state.edge]
        if not 0.0 < phi < math.pi:
            return [None]
        out = []
        for k in _tied_contact_vertices(r, phi, tie):
            got = _beta_range(r, edge, phi, not left, k)
            out.append(None if got is None else got[:2])
        return out
