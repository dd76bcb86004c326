"""The quasi-static, frictionless tilt, followed exactly (thesis §3.1-3.2,
Lemma 9 and its proof, §7.3).

Lemma 9 applied once says where a tilt lands the part. Its proof assumes
the part stops when it first reaches the far palm; it can get there while the
far palm is still inclined and not be in equilibrium there, then rotate on
(often back onto the next edge of the start palm, from where the rest of the
tilt acts as on that edge). This module follows the part the whole way:

1. the part rests in state s; the tilt goes on until beta leaves s's stable
   interval (regions.beta_interval, Lemma 3) or the tilt ends;
2. when it loses stability it rotates, at that fixed cone pose, in the
   direction in which its potential falls (the potential along the
   two-contact curve has no interior minima, §3.1), through the poses in
   which a hull edge lies flat on a palm, and stops at the first one that is
   a stable equilibrium at that pose;
3. repeat from that state until the tilt ends.

At a degenerate opening (a cut of the shadow, Theorem 6) the far palm is
flush with a hull edge while the part rests on its state's edge: a two-edge
contact, which is also a state of the other palm. That pose is met first
whichever way the part turns, both ends of the flush edge can carry the far
palm's push (regions.ShadowCache.contact_intervals), and when the edge is
only nearly flush the rotation probe stays inside the small gap to it.

Everything is in the cone frame: hinge at the origin, left palm along angle
(pi + phi)/2, right palm along (pi - phi)/2; the tilt beta turns gravity, so
the potential of the part at orientation alpha is c(alpha) . (sin b, cos b),
c(alpha) being its CG when it touches both palms.
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple

import numpy as np

from plancc.model.geometry import PartGeometry, rotation
from plancc.mechanics.regions import ShadowCache, beta_max
from plancc.model.states import LEFT, RIGHT, State

_EPS_BETA = 1e-9     # how far past the loss of stability the direction is probed
_EPS_ALPHA = 1e-7    # rotation probe (rad)
_TIE_ALPHA = 1e-12   # edge-flat poses this close (rad) are the same pose
SLIVER = 1e-6        # bands narrower than this (rad) are not real
SNAP = 1e-7          # a change this close to a Lemma-9 breakpoint is at it


class Fall(NamedTuple):
    """One loss of stability on the way: at tilt `beta` the part left state
    `frm` (orientation alpha_from in the cone frame), turning in direction
    `turn` (+1 counterclockwise), and came to rest in `to` (alpha_to)."""

    frm: State
    to: State
    beta: float
    turn: float
    alpha_from: float
    alpha_to: float


class TiltResult(NamedTuple):
    """Where a tilt ends, and whether on the way the part slid across the hinge
    on an edge (a sliding transfer, impossible with a gap at the hinge)."""

    state: State
    sliding: bool
    path: tuple
    falls: tuple = ()


def _palm_normals(phi: float) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals of the left and right palm in the cone frame."""
    a_l = 0.5 * (math.pi + phi) + 0.5 * math.pi
    a_r = 0.5 * (math.pi - phi) - 0.5 * math.pi
    return np.array([math.cos(a_l), math.sin(a_l)]), np.array([math.cos(a_r), math.sin(a_r)])


def _inv2(o_l: np.ndarray, o_r: np.ndarray) -> np.ndarray:
    """Inverse of the 2x2 matrix with rows o_l, o_r (the palms' normals)."""
    a, b, c, d = o_l[0], o_l[1], o_r[0], o_r[1]
    det = a * d - b * c
    return np.array([[d, -b], [-c, a]]) / det


def _edge_normal_angles(geom: PartGeometry) -> np.ndarray:
    d = np.roll(geom.hull, -1, axis=0) - geom.hull
    return np.arctan2(-d[:, 0], d[:, 1])


def flush_orientation(geom: PartGeometry, state: State, phi: float,
                      nu: np.ndarray | None = None) -> float:
    """Part orientation alpha (cone frame) at which the edge of `state` lies flat on its palm."""
    nu = _edge_normal_angles(geom) if nu is None else nu
    o_l, o_r = _palm_normals(phi)
    o = o_l if state.palm == LEFT else o_r
    return float(np.mod(math.atan2(o[1], o[0]) - nu[state.edge], 2 * math.pi))


def potential(geom: PartGeometry, alpha: float, phi: float, beta: float) -> float:
    """Height of the CG (per unit weight) with the part at orientation alpha
    touching both palms, the cone tilted by beta (§3.1)."""
    r = (geom.hull - geom.cg) @ rotation(alpha).T
    o_l, o_r = _palm_normals(phi)
    h = np.array([np.max(r @ o_l), np.max(r @ o_r)])
    c = np.linalg.solve(np.array([o_l, o_r]), -h)
    return float(c[0] * math.sin(beta) + c[1] * math.cos(beta))


class Tilter:
    """tilt_outcome for one part, with its frames and edge normals cached."""

    def __init__(self, geom: PartGeometry):
        self.geom = geom
        self.shadows = ShadowCache(geom)
        self.nu = _edge_normal_angles(geom)
        self.r = geom.hull - geom.cg
        self.states = [State(j, p) for p in (LEFT, RIGHT) for j in range(geom.n)]
        self._intervals: dict = {}  # phi -> {state: stable beta interval}
        self.bands: dict = {}  # (state, phi ranges) -> refine_bands result (transitions.tilt_bands)

    def _potential(self, alpha: float, o_l, o_r, m_inv, beta: float) -> float:
        r = self.r @ rotation(alpha).T
        c = m_inv @ -np.array([np.max(r @ o_l), np.max(r @ o_r)])
        return float(c[0] * math.sin(beta) + c[1] * math.cos(beta))

    def _potentials(self, alphas: np.ndarray, o_l, o_r, m_inv, beta: float) -> np.ndarray:
        """_potential for many orientations at once."""
        c, s = np.cos(alphas), np.sin(alphas)
        x, y = self.r[:, 0], self.r[:, 1]
        rx = c[:, None] * x - s[:, None] * y  # (M, N) rotated vertices
        ry = s[:, None] * x + c[:, None] * y
        h = np.stack([np.max(rx * o_l[0] + ry * o_l[1], axis=1),
                      np.max(rx * o_r[0] + ry * o_r[1], axis=1)])
        cg = m_inv @ -h
        return cg[0] * math.sin(beta) + cg[1] * math.cos(beta)

    def outcome(self, state: State, phi: float, max_steps: int | None = None,
                overshoot: int | None = None) -> TiltResult:
        """Follow a full tilt away from `state.palm` at opening phi (clockwise
        from the left palm, counterclockwise from the right) and return where
        the part ends with the other palm horizontal.

        `overshoot=i`: at the i-th fall the part rolls past the first
        equilibrium it meets and stops at the next one (what too much kinetic
        energy does, chapter 6)."""
        cw = state.palm == LEFT
        end = -beta_max(phi) if cw else beta_max(phi)
        sign = -1.0 if cw else 1.0  # the direction beta moves in
        o_l, o_r = _palm_normals(phi)
        m_inv = _inv2(o_l, o_r)
        flush = {LEFT: np.mod(math.atan2(o_l[1], o_l[0]) - self.nu, 2 * math.pi),
                 RIGHT: np.mod(math.atan2(o_r[1], o_r[0]) - self.nu, 2 * math.pi)}
        cur = state
        sliding = False
        path = [state]
        falls = []
        ivs = self._intervals.setdefault(phi, {})  # stable intervals at this phi

        def interval(x: State):
            if x not in ivs:
                ivs[x] = _merged(self.shadows.contact_intervals(x, phi, _TIE_ALPHA))
            return ivs[x]

        def stable_at(x: State, b: float) -> bool:
            iv = interval(x)
            return iv is not None and iv[0] - 1e-9 <= b <= iv[1] + 1e-9

        def holds_past(x: State, b: float) -> bool:
            iv = interval(x)
            return ((iv[0] if cw else iv[1]) - b) * sign > 0

        flush_all = np.concatenate([flush[LEFT], flush[RIGHT]])
        for _ in range(4 * self.geom.n + 16 if max_steps is None else max_steps):
            iv = interval(cur)
            if iv is None:
                raise ArithmeticError(f"state {cur} has no stable tilt at phi={phi}")
            loss = iv[0] if cw else iv[1]
            if (loss - end) * -sign <= 1e-12:
                return TiltResult(cur, sliding, tuple(path), tuple(falls))
            beta = loss + sign * _EPS_BETA
            a0 = float(flush[cur.palm][cur.edge])
            # Near an opening where another edge is (almost) flat on the far
            # palm at this very pose, the potential has a second kink within
            # _EPS_ALPHA of a0: probe inside it, or the probe straddles it
            # and can point uphill. Closer than _TIE_ALPHA it is the same pose
            # (a two-edge contact), met first whichever way the part turns.
            gap = np.mod(flush_all - a0, 2 * math.pi)
            gap = np.minimum(gap, 2 * math.pi - gap)
            gap[cur.edge + (0 if cur.palm == LEFT else self.geom.n)] = math.inf
            near = float(gap.min())
            probe = _EPS_ALPHA if near < _TIE_ALPHA else min(_EPS_ALPHA, 0.5 * near)
            e_plus, e_minus = self._potentials(np.array([a0 + probe, a0 - probe]),
                                               o_l, o_r, m_inv, beta)
            turn = 1.0 if e_plus < e_minus else -1.0
            # every other edge-flat pose, in the order the rotation meets them
            ahead = np.mod(turn * (flush_all - a0), 2 * math.pi)
            ahead[gap < _TIE_ALPHA] = 0.0
            order = np.argsort(ahead, kind="stable")
            # (at a two-edge contact the other state only holds the part if
            # it stays stable beyond beta: when both lose stability at the same
            # tilt, the pose does, and the part rotates away)
            stable = (self.states[i] for i in order
                      if self.states[i] != cur and stable_at(self.states[i], beta)
                      and (gap[i] >= _TIE_ALPHA or holds_past(self.states[i], beta)))
            nxt = next(stable, None)
            if overshoot == len(falls) and nxt is not None:
                nxt = next(stable, nxt)
            if nxt is None:
                raise ArithmeticError(f"no equilibrium reached from {cur} at phi={phi}")
            if nxt.edge == cur.edge and nxt.palm != cur.palm:
                sliding = True
            falls.append(Fall(cur, nxt, beta, turn, a0, float(flush[nxt.palm][nxt.edge])))
            cur = nxt
            path.append(cur)
        raise ArithmeticError(f"tilt from {state} at phi={phi} did not settle")


    def well(self, fall: Fall, phi: float, samples: int = 96) -> tuple[float, float, float, float]:
        """Potentials (per unit weight) of a fall: (at the start, at the rest
        pose, the barrier out of the rest pose in the direction the part was
        turning, squared CG distance from the hinge at the start).

        The barrier is the highest point of the potential between the rest
        pose and the next pose with an edge flat on a palm (thesis §3.1: in
        between, the potential has no interior minimum)."""
        o_l, o_r = _palm_normals(phi)
        m_inv = _inv2(o_l, o_r)
        flush_all = np.concatenate([
            np.mod(math.atan2(o_l[1], o_l[0]) - self.nu, 2 * math.pi),
            np.mod(math.atan2(o_r[1], o_r[0]) - self.nu, 2 * math.pi)])
        d = np.mod(fall.turn * (flush_all - fall.alpha_to), 2 * math.pi)
        d = d[d > 1e-9]
        span = float(d.min()) if len(d) else 2 * math.pi
        b = fall.beta
        e_from = self._potential(fall.alpha_from, o_l, o_r, m_inv, b)
        e_to = self._potential(fall.alpha_to, o_l, o_r, m_inv, b)
        alphas = fall.alpha_to + fall.turn * span * np.arange(1, samples + 1) / samples
        barrier = float(np.max(self._potentials(alphas, o_l, o_r, m_inv, b)))
        r = self.r @ rotation(fall.alpha_from).T
        c = m_inv @ -np.array([np.max(r @ o_l), np.max(r @ o_r)])
        return e_from, e_to, barrier, float(c @ c)


def _merged(ivs: list):
    """The stable interval of a state from regions.ShadowCache.contact_intervals:
    at a two-edge contact (the far palm flush with an edge too) the part is
    held while either end of that edge can carry the far palm's push, so the
    intervals of both are joined (they overlap when both are stable ones);
    otherwise, or if they do not overlap, the first (the usual one)."""
    first = ivs[0]
    if len(ivs) == 1:
        return first
    got = sorted(iv for iv in ivs if iv is not None)
    if not got:
        return None
    lo, hi = got[0]
    for a, b in got[1:]:
        if a > hi + 1e-12:
            return first
        hi = max(hi, b)
    return (lo, hi)


def tilt_outcome(geom: PartGeometry, state: State, phi: float) -> TiltResult:
    """Where a full tilt at opening phi leaves the part (see Tilter.outcome)."""
    return Tilter(geom).outcome(state, phi)


def _same(a: TiltResult, b: TiltResult) -> bool:
    return a.state == b.state and a.sliding == b.sliding


def refine_bands(tilter: Tilter, state: State, bands: list[tuple[float, float]],
                 anchors: list[float] | None = None, step: float = math.radians(5.0),
                 tol: float = 1e-10) -> list[tuple[float, float, TiltResult]]:
    """Piecewise-constant outcome of Tilter.outcome over the given phi ranges.

    Each range (normally a Lemma-9 band, whose ends are where outcomes
    usually change) is sampled just inside its ends and at least every
    `step`. A change of outcome between neighbouring samples is first looked
    for at the `anchors` in between (the Lemma-9 breakpoints of every state:
    when the part rolls on to another state, that state's breakpoints
    matter), then located by bisection to `tol`; several changes between two
    samples are found one after the other. A sub-band narrower than `step`
    whose outcome equals that of both neighbouring samples can be missed; the
    brute-force tests (tests/compiler/test_lemma9_bruteforce.py) measure how
    the result agrees with an independent computation.
    """
    inset = 1e-6
    anchors = sorted(anchors or [])
    out: list[tuple[float, float, TiltResult]] = []

    def at(x):
        for dx in (0.0, 10 * tol, -10 * tol, 1e-7, -1e-7):
            try:
                return tilter.outcome(state, x + dx)
            except ArithmeticError:  # on a degenerate opening: look beside it
                continue
        raise ArithmeticError(f"no tilt outcome from {state} near phi={x}")

    def next_change(a0, ra, x1):
        """The first phi in (a0, x1) where the outcome stops being ra."""
        i = bisect.bisect_right(anchors, a0)
        while i < len(anchors) and anchors[i] < x1:
            c = anchors[i]
            if not _same(at(c + 1e-9), ra):
                # the change is at or before c: at c if just below is still ra
                if c - 1e-9 <= a0 or _same(at(c - 1e-9), ra):
                    return c
                x1 = c
                break
            i += 1
        a, b = a0, x1
        while b - a > tol:
            m = 0.5 * (a + b)
            if _same(at(m), ra):
                a = m
            else:
                b = m
        # next to a breakpoint the outcome is numerically ambiguous over ~1e-9:
        # a change that close to one is at the breakpoint
        j = bisect.bisect_left(anchors, b)
        for c in anchors[max(0, j - 1):j + 1]:
            if abs(c - b) < SNAP and c > a0:
                return c
        return b

    for lo, hi in bands:
        hi = min(hi, math.pi - 1e-6)
        if hi - lo <= 2 * inset:
            continue
        n = max(2, int(math.ceil((hi - lo) / step)) + 1)
        xs = [lo + inset + (hi - lo - 2 * inset) * i / (n - 1) for i in range(n)]
        res = [at(x) for x in xs]
        start = lo
        for (x0, r0), (x1, r1) in zip(zip(xs, res), zip(xs[1:], res[1:])):
            # there may be several changes between two samples: find them in turn
            a0, ra = x0, r0
            while not _same(ra, r1):
                cut = next_change(a0, ra, x1)
                out.append((start, cut, ra))
                start = cut
                # skip the numerically ambiguous neighbourhood of the cut
                # (strictly increasing, so the loop ends)
                a0 = cut + SLIVER
                ra = at(a0) if a0 < x1 else r1
        out.append((start, hi, res[-1]))
    # Slivers narrower than SLIVER are rounding artefacts at a breakpoint (an
    # opening where the contact normal passes through the CG): give them to
    # the band below. Then merge neighbours with the same outcome.
    kept: list[tuple[float, float, TiltResult]] = []
    for lo, hi, r in out:
        if hi - lo < SLIVER and kept and abs(kept[-1][1] - lo) < 1e-12:
            kept[-1] = (kept[-1][0], hi, kept[-1][2])
        elif hi - lo > 1e-12:
            kept.append((lo, hi, r))
    merged: list[tuple[float, float, TiltResult]] = []
    for lo, hi, r in kept:
        if merged and _same(merged[-1][2], r) and abs(merged[-1][1] - lo) < 1e-12:
            merged[-1] = (merged[-1][0], hi, merged[-1][2])
        else:
            merged.append((lo, hi, r))
    return merged
