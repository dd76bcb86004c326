"""Tilt transitions between rest states: Lemma 9 and Theorem 16 (thesis
§3.3, §7.3, §7.4; docs/mechanics.md "Tilt transitions").

A tilt keeps the cone opening phi and turns the cone from one palm
horizontal to the other horizontal. From a rest state, the outcome depends
only on phi, and changes only at the critical openings phi_perp_k where the
far palm is perpendicular to the vector from the CG to vertex v_k.

Right-palm states are computed on the mirror image of the part (a
counterclockwise tilt from the right palm is the mirror of a clockwise tilt
from the left palm).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from plancc.mechanics.friction import FrictionRule
from plancc.model.geometry import PartGeometry, mirror_edge, resting_frame
from plancc.model.rig import Rig
from plancc.mechanics.stability import edge_support, roll_targets
from plancc.model.states import LEFT, RIGHT, State, other_palm, tilt_direction_from
from plancc.mechanics.tilting import Tilter, refine_bands

# Openings closer than this (rad) are the same opening: a band narrower than
# it is rounding noise (e.g. a breakpoint that falls on the rig's phi limit).
ANGLE_TOL = 1e-9


def critical_openings(geom: PartGeometry, edge: int) -> np.ndarray:
    """phi_perp_k for every hull vertex k, part resting on `edge` on the left palm.

    Lemma 9: phi_perp_k = pi/2 - atan2(v_k,y, v_k,x) (mod 2 pi), with v_k the
    vector from the CG to vertex k in the resting frame. This is the signed
    condition of docs/mechanics.md (the right palm's outward normal
    n(phi) = (sin phi, cos phi) points along v_k); values outside (0, pi) are
    NaN: no cone of that opening is perpendicular to v_k that way.
    """
    r = resting_frame(geom.hull, geom.cg, edge)
    phi = np.mod(np.pi / 2.0 - np.arctan2(r[:, 1], r[:, 0]), 2.0 * np.pi)
    phi[(phi <= 0.0) | (phi >= np.pi)] = np.nan
    return phi


@dataclass(frozen=True)
class Band:
    """One Lemma-9 interval: for phi_lo < phi < phi_hi the tilt from `start`
    lands the part on hull edge `landing` of the other palm, which (after any
    roll on the now horizontal palm) leaves it in rest state `to`.
    `sliding` marks the band in which the part slides across the hinge on its
    own resting edge (a sliding transfer)."""

    start: State
    phi_lo: float
    phi_hi: float
    landing: int
    to: State
    sliding: bool


def _left_bands(geom: PartGeometry, edge: int, targets: np.ndarray) -> list[tuple[float, float, int, int]]:
    """(phi_lo, phi_hi, landing edge, rest edge) for a clockwise tilt from (edge, left).

    As phi falls from pi the ray from the CG along n(phi) sweeps
    counterclockwise over the part's right side: it leaves through e_edge
    (sliding transfer), then e_edge+1, e_edge+2, ...; e_k is hit for
    phi_perp_{k+1} < phi < phi_perp_k.
    """
    n = geom.n
    phis = critical_openings(geom, edge)
    out = []
    hi = math.pi
    k = edge
    for _ in range(n):
        nxt = (k + 1) % n
        lo = phis[nxt]
        if np.isnan(lo):
            lo = 0.0
        if hi - lo > ANGLE_TOL:
            out.append((float(lo), float(hi), k, int(targets[k])))
        if lo <= 0.0:
            break
        hi = lo
        k = nxt
    return out


def lemma9_bands(geom: PartGeometry, state: State, _mirror: PartGeometry | None = None,
                 _targets: tuple[np.ndarray, np.ndarray] | None = None) -> list[Band]:
    """The thesis' model: Lemma 9 applied once, then a roll on the horizontal
    far palm. All bands of a tilt from rest state `state`, phi over (0, pi),
    for infinite palms, before any rig limit, from phi = pi down; adjacent
    bands with the same rest outcome are merged (their landing edge is the
    first one's).

    `_mirror` and `_targets` (the mirror image and the roll targets of the
    part and of its mirror) may be passed to avoid recomputing them per state.
    """
    n = geom.n
    if state.palm == LEFT:
        g, edge = geom, state.edge
        targets = roll_targets(g) if _targets is None else _targets[0]
    else:
        g = geom.mirrored() if _mirror is None else _mirror
        edge = mirror_edge(n, state.edge)
        targets = roll_targets(g) if _targets is None else _targets[1]
    to_palm = other_palm(state.palm)
    bands: list[Band] = []
    for lo, hi, landing, rest in _left_bands(g, edge, targets):
        if state.palm == RIGHT:
            landing, rest = mirror_edge(n, landing), mirror_edge(n, rest)
        sliding = landing == state.edge
        to = State(rest, to_palm)
        if bands and bands[-1].to == to and not bands[-1].sliding and not sliding:
            prev = bands[-1]
            bands[-1] = Band(state, lo, prev.phi_hi, prev.landing, to, False)
        else:
            bands.append(Band(state, lo, hi, landing, to, sliding))
    return bands


# Transition models: "lemma9" is the thesis' rule; "quasistatic" follows the
# frictionless quasi-static tilt to its end (plancc.mechanics.tilting), which also
# catches a part that reaches the far palm out of equilibrium and rotates on.
MODELS = ("quasistatic", "lemma9")
# Below this opening the quasi-static follow-through is not evaluated (the
# cone is so narrow that the part wedges in practice); Lemma 9 is used there.
QUASISTATIC_FLOOR = math.radians(5.0)


def all_breakpoints(geom: PartGeometry, mirror: PartGeometry | None = None) -> list[float]:
    """Every Lemma-9 breakpoint of every edge on either palm (sorted)."""
    mirror = geom.mirrored() if mirror is None else mirror
    out = set()
    for g in (geom, mirror):
        for e in range(geom.n):
            phis = critical_openings(g, e)
            out.update(float(x) for x in phis[~np.isnan(phis)])
    return sorted(out)


def tilt_bands(geom: PartGeometry, state: State, model: str = "quasistatic",
               phi_range: tuple[float, float] = (0.0, math.pi),
               tilter: Tilter | None = None, _mirror: PartGeometry | None = None,
               _targets: tuple[np.ndarray, np.ndarray] | None = None,
               _anchors: list[float] | None = None) -> list[Band]:
    """The bands of a tilt from rest state `state` in the given transition
    model, from phi = pi down. For "quasistatic", the outcome over
    phi_range (above QUASISTATIC_FLOOR) is the exact one of plancc.mechanics.tilting,
    found by refining the Lemma-9 bands; outside it the Lemma-9 bands are
    returned as they are."""
    l9 = lemma9_bands(geom, state, _mirror, _targets)
    if model == "lemma9":
        return l9
    if model != "quasistatic":
        raise ValueError(f"unknown transition model {model!r}")
    lo_q = max(phi_range[0], QUASISTATIC_FLOOR)
    hi_q = min(phi_range[1], math.pi)
    tilter = Tilter(geom) if tilter is None else tilter
    inside = [(max(b.phi_lo, lo_q), min(b.phi_hi, hi_q)) for b in l9
              if min(b.phi_hi, hi_q) - max(b.phi_lo, lo_q) > ANGLE_TOL]
    out: list[Band] = []
    to_palm = other_palm(state.palm)
    anchors = all_breakpoints(geom, _mirror) if _anchors is None else _anchors
    key = (state, tuple(sorted(inside)))
    if key not in tilter.bands:  # the refined bands do not depend on friction: keep them
        tilter.bands[key] = refine_bands(tilter, state, sorted(inside), anchors)
    for lo, hi, r in tilter.bands[key]:
        landing = next((s.edge for s in r.path if s.palm == to_palm), r.state.edge)
        out.append(Band(state, lo, hi, landing, r.state, r.sliding))
    # Lemma 9 outside the evaluated range
    for b in l9:
        for a, c in ((b.phi_lo, min(b.phi_hi, lo_q)), (max(b.phi_lo, hi_q), b.phi_hi)):
            if c - a > ANGLE_TOL:
                out.append(Band(state, a, c, b.landing, b.to, b.sliding))
    # join the pieces (the evaluation stops 1e-6 short of pi)
    merged: list[Band] = []
    for b in sorted(out, key=lambda b: b.phi_lo):
        if b.phi_hi - b.phi_lo < 1e-9:
            continue
        if merged and b.phi_lo - merged[-1].phi_hi < 2e-6 and \
                (merged[-1].to, merged[-1].sliding) == (b.to, b.sliding):
            p = merged[-1]
            merged[-1] = Band(state, p.phi_lo, b.phi_hi, p.landing, p.to, p.sliding)
        else:
            merged.append(b)
    if merged and math.pi - merged[-1].phi_hi < 2e-6:
        p = merged[-1]
        merged[-1] = Band(state, p.phi_lo, math.pi, p.landing, p.to, p.sliding)
    return merged[::-1]


@dataclass(frozen=True)
class Transition:
    """A tilt motion out of a rest state (one arc family of the transition graph).

    For phi_lo < phi < phi_hi, tilting in `direction` from `start` ends, in the
    frictionless model, in `to_frictionless`; `to` is the set the friction rule
    allows (thesis §5.2)."""

    start: State
    direction: str
    phi_lo: float
    phi_hi: float
    to_frictionless: State
    to: frozenset
    landing: int
    sliding: bool


def rest_states(geom: PartGeometry) -> list[State]:
    stable = np.flatnonzero(edge_support(geom).stable)
    return [State(int(e), p) for p in (LEFT, RIGHT) for e in stable]


def tilt_transitions(geom: PartGeometry, rig: Rig, rule: FrictionRule,
                     model: str = "quasistatic", tilter: Tilter | None = None) -> list[Transition]:
    """Every tilt transition out of every rest state, inside the rig's limits.

    Rig limits (thesis §3.4): phi within Rig.tilt_phi_range() (phi_min and the
    palm ranges), and no sliding transfer unless the rig allows it.
    """
    phi_lo_rig, phi_hi_rig = rig.tilt_phi_range()
    mirror = geom.mirrored()
    targets = (roll_targets(geom), roll_targets(mirror))
    if model == "quasistatic" and tilter is None:
        tilter = Tilter(geom)
    anchors = all_breakpoints(geom, mirror) if model == "quasistatic" else None
    out = []
    for s in rest_states(geom):
        for b in tilt_bands(geom, s, model, (phi_lo_rig, phi_hi_rig), tilter, mirror, targets, anchors):
            if b.sliding and not rig.sliding_transfer:
                continue
            lo, hi = max(b.phi_lo, phi_lo_rig), min(b.phi_hi, phi_hi_rig)
            if hi - lo <= ANGLE_TOL:
                continue
            out.append(Transition(s, tilt_direction_from(s.palm), lo, hi, b.to,
                                  rule(b.to), b.landing, b.sliding))
    return out


@dataclass(frozen=True)
class Motion:
    """One Theorem-16 motion: a tilt in `direction` at any phi in (phi_lo, phi_hi).

    `action` maps every rest state on the starting palm to the set of states
    it may end in; a state missing from it cannot make this motion (a
    forbidden sliding transfer, or the rig cuts its band). `omega`: the palm
    speed the action holds at and below (None: any the speed limits allow;
    a calibrated slower speed, plancc.calibration.motions)."""

    direction: str
    phi_lo: float
    phi_hi: float
    action: dict
    omega: float | None = None

    @property
    def phi_mid(self) -> float:
        return 0.5 * (self.phi_lo + self.phi_hi)


def critical_openings_by_direction(transitions: list[Transition], rig: Rig) -> dict[str, list[float]]:
    """Sorted interval ends of all tilt transitions, per direction (the zeta_i
    of Theorem 16, thesis §7.4), with the rig's phi range as outer ends."""
    lo_rig, hi_rig = rig.tilt_phi_range()
    out = {}
    for direction in ("cw", "ccw"):
        ends = {lo_rig, hi_rig}
        for t in transitions:
            if t.direction == direction:
                ends.add(t.phi_lo)
                ends.add(t.phi_hi)
        merged: list[float] = []
        for x in sorted(ends):
            if not merged or x - merged[-1] > ANGLE_TOL:
                merged.append(x)
        out[direction] = merged
    return out


def theorem16_motions(transitions: list[Transition], rig: Rig) -> list[Motion]:
    """The finite motion set of Theorem 16 (thesis §7.4).

    For each tilt direction, sort all interval ends of all rest states on the
    starting palm; between two consecutive ends every tilt acts the same on
    every set of states, so one motion per interval is complete. Its size
    grows as N^3 for an N-gon with every edge stable, so the planner builds it
    only when it needs it.
    """
    by_start: dict = {}
    for t in transitions:
        by_start.setdefault((t.direction, t.start), []).append(t)
    for ts in by_start.values():
        ts.sort(key=lambda t: t.phi_lo)
    motions = []
    for direction, ends in critical_openings_by_direction(transitions, rig).items():
        starts = [(s, ts, [t.phi_lo for t in ts]) for (d, s), ts in by_start.items() if d == direction]
        for a, b in zip(ends[:-1], ends[1:]):
            mid = 0.5 * (a + b)
            action = {}
            for s, ts, los in starts:
                i = bisect.bisect_right(los, mid) - 1
                if i >= 0 and ts[i].phi_lo < mid < ts[i].phi_hi:
                    action[s] = ts[i].to
            if action:
                motions.append(Motion(direction, a, b, action))
    return motions
