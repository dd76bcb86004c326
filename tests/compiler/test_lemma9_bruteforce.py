"""Lemma 9 tilt outcomes checked against an independent brute-force model.

tests/compiler/quasistatic.py follows the minimum of the part's potential
energy while the cone tilts in small steps (frictionless, quasi-static,
infinite palms; thesis §3.1). It shares nothing with plancc.mechanics.transitions,
plancc.mechanics.regions or plancc.mechanics.stability; from the library it only takes the hull
and the CG (plancc.model.geometry.part_geometry), and the hull is cross-checked with
scipy.

The library has two transition models. "quasistatic" (the default) follows
the tilt to its end and must agree with the brute force everywhere.
"lemma9" is the thesis' rule: Lemma 9, applied once from the start edge,
assumes that the part stops when it first gets to the landing edge on the far
palm (or to where that edge rolls on a horizontal palm). In some bands (KNOWN
below) the part gets there while the palms are still well short of their
final tilt, is not in equilibrium in that pose (checked by force balance,
independently of the energy grid) and rotates on: typically over its
hinge-side vertex back onto the next edge on the START palm, from where the
rest of the tilt follows that edge's own Lemma 9 bands; or, for an unstable
landing edge, it rolls on the still inclined far palm past the edge it would
stop on if that palm were horizontal. Those differences of the lemma9 model
are asserted to be exactly the diagnosed kind.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

import quasistatic as qs  # a sibling module: pytest puts this folder on the path

from plancc.model.geometry import part_geometry  # noqa: E402
from plancc.model.states import State  # noqa: E402
from plancc.mechanics.transitions import lemma9_bands, tilt_bands  # noqa: E402

DEG = math.pi / 180.0


class LibraryMismatch(AssertionError):
    """The library (or the mechanics.md table) and the brute force disagree."""


# -- parts --------------------------------------------------------------------
PARTS = {
    # mechanics.md house x2; edges a..e = e0..e4
    "house": [(-2, 0), (2, 0), (2, 4), (0, 6), (-2, 4)],
    # Table 4.3 rectangle
    "rect3x2": [(0, 0), (3, 0), (3, 2), (0, 2)],
    # our own pseudotriangle: triangle (0,0),(10,0),(5,8)-ish with two tips cut
    # obliquely -> edges 0, 2, 4 stable, 1 and 3 unstable
    "pseudotriangle": [(0, 0), (8, 0), (10, 1), (6, 7), (4, 8)],
    # non-convex L, uniform: CG (1.7, 1.05) off-centre; hull is a pentagon
    # (the inner corner (1, 1.5) is not on it); edge 3 (the top) unstable
    "L": [(0, 0), (4, 0), (4, 1.5), (1, 1.5), (1, 3), (0, 3)],
    "hexagon": [(math.cos(k * math.pi / 3), math.sin(k * math.pi / 3)) for k in range(6)],
    # an all-stable pentagon (a first try at the pseudotriangle) that shows
    # the same disagreement from the right palm in a narrow cone
    "pentagon": [(0, 0), (8.5, 0), (9.1, 1.2), (4.9, 6.8), (3.3, 6.6)],
}


@functools.lru_cache(maxsize=None)
def geom(name):
    return part_geometry(np.array(PARTS[name], dtype=float))


def stable_edges(hull, cg, margin=0.0):
    """Edges whose CG foot lies strictly inside (by `margin` of the edge length)."""
    hull = np.asarray(hull, float)
    n = len(hull)
    out = []
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        d = b - a
        t = float(np.dot(np.asarray(cg) - a, d) / np.dot(d, d))
        if margin + 1e-9 < t < 1.0 - margin - 1e-9:
            out.append(i)
    return out


@functools.lru_cache(maxsize=None)
def _model(name, phi):
    g = geom(name)
    return qs.ConeModel(g.hull, g.cg, phi)


def brute(name, edge, palm, phi):
    g = geom(name)
    return qs.tilt_outcome(g.hull, g.cg, edge, palm, phi, model=_model(name, phi))


def sample_points(lo, hi, n=5):
    """n points from 1 deg inside each end of (lo, hi) (radians in, radians out)."""
    return list(np.linspace(lo + 1 * DEG, hi - 1 * DEG, n))


# Known disagreements: (part, start edge, start palm) -> list of
# (phi_lo_deg, phi_hi_deg, brute-force outcome). Ends found by bisection
# (stable to ~0.02 deg between grids 0.05/0.01/0.005 deg).
KNOWN = {
    # house, right roof c on the left palm, sliding band 135-180 deg: the part
    # slides into the hinge, rotates ccw about v2 through c-on-right (not in
    # equilibrium: the right palm is still ~19 deg inclined, more than c's 8.7
    # deg tipping angle over v2), lands on b on the LEFT palm, and b's own
    # sliding transfer (b's top band starts at 143.7) takes it to b right.
    ("house", 2, "left"): [(143.75, 169.58, (1, "right"))],
    ("house", 3, "right"): [(143.75, 169.58, (4, "left"))],  # mirror image
    # L, right wall (edge 1) on the left palm, phi in band (0, 48.9) -> e4:
    # passes e4-on-right out of equilibrium, rests on e2 on the left palm, then
    # e2's band (< 31.73 deg) gives e0 on the right palm.
    ("L", 1, "left"): [(20.50, 31.73, (0, "right"))],
    # pentagon, edge 1 on the right palm, band (0, 56.1) -> e4 left: rolls to
    # e0 on the right palm first, whose band (< 17.68 deg) gives e3 left.
    ("pentagon", 1, "right"): [(12.71, 17.68, (3, "left"))],
}
KNOWN_MARGIN = 0.1  # deg: points this close to a KNOWN interval end are not sampled


def known_outcome(name, edge, palm, phi):
    for lo, hi, out in KNOWN.get((name, edge, palm), ()):
        if lo * DEG < phi < hi * DEG:
            return out
    return None


def _check_points(name, edge, palm, points, expected, what):
    """Brute force at each phi; KNOWN points must give the documented brute-force
    answer (plain AssertionError otherwise); other mismatches -> LibraryMismatch."""
    mismatches = []
    for phi in points:
        bf = brute(name, edge, palm, phi)
        k = known_outcome(name, edge, palm, phi)
        if k is not None:
            assert bf == k, f"{name} {edge}/{palm} phi={phi / DEG:.2f}: brute force {bf}, documented {k}"
        if bf != expected:
            mismatches.append(f"phi={phi / DEG:.2f} brute={bf} {what}={expected}")
    if mismatches:
        raise LibraryMismatch(f"{name} from ({edge}, {palm}): " + "; ".join(mismatches))


# -- 0. the model itself ------------------------------------------------------
@pytest.mark.parametrize("name", list(PARTS))
def test_hull_matches_scipy(name):
    g = geom(name)
    pts = np.array(PARTS[name], float)
    ch = ConvexHull(pts)
    want = {tuple(np.round(p, 9)) for p in pts[ch.vertices]}
    assert {tuple(np.round(p, 9)) for p in g.hull} == want
    # counterclockwise
    x, y = g.hull[:, 0], g.hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0


def test_house_frame():
    g = geom("house")
    assert np.allclose(g.hull, PARTS["house"])
    assert np.allclose(g.cg, [0.0, 2.5333333], atol=1e-6)
    assert stable_edges(g.hull, g.cg) == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("name", ["house", "L", "pseudotriangle"])
@pytest.mark.parametrize("phi_deg", [20.0, 75.0, 140.0])
def test_apex_curve_is_lowest_position(name, phi_deg):
    """c(alpha) equals the lowest feasible CG found by linear programming over
    the translation (all vertices inside both half-planes), for random alpha
    and random admissible tilts."""
    g = geom(name)
    phi = phi_deg * DEG
    m = qs.ConeModel(g.hull, g.cg, phi)
    n_l = np.array([math.cos(phi / 2), math.sin(phi / 2)])
    n_r = np.array([-math.cos(phi / 2), math.sin(phi / 2)])
    rng = np.random.default_rng(1)
    bmax = (math.pi - phi) / 2
    for idx in rng.integers(0, len(m.alpha), 6):
        a = m.alpha[idx]
        rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        p = (g.hull - g.cg) @ rot.T
        beta = rng.uniform(-bmax, bmax)
        up = np.array([math.sin(beta), math.cos(beta)])
        a_ub = -np.vstack([np.tile(n_l, (len(p), 1)), np.tile(n_r, (len(p), 1))])
        b_ub = np.concatenate([p @ n_l, p @ n_r])
        res = linprog(up, A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * 2)
        assert res.status == 0
        assert res.fun == pytest.approx(m.c[idx] @ up, abs=1e-9)


@pytest.mark.parametrize("name", ["house", "pseudotriangle", "L"])
def test_start_pose_is_exact_minimum(name):
    """The start pose (edge flush on the horizontal palm, at the apex) is a grid
    point, a local minimum of E, and in force balance."""
    g = geom(name)
    for phi in (30 * DEG, 100 * DEG):
        m = qs.ConeModel(g.hull, g.cg, phi)
        bmax = (math.pi - phi) / 2
        for e in stable_edges(g.hull, g.cg):
            for palm, beta in (("left", bmax), ("right", -bmax)):
                i = m.flush_index[(e, palm)]
                assert m.alpha[i] == pytest.approx(qs.flush_alpha(g.hull, e, palm, phi), abs=1e-12)
                assert m.descend(m.energy(beta), i) == (i, 0)
                assert qs.equilibrium_residual(g.hull, g.cg, phi, beta, e, palm) < 1e-12
        for e in set(range(g.n)) - set(stable_edges(g.hull, g.cg)):
            i = m.flush_index[(e, "left")]
            assert m.descend(m.energy(bmax), i)[1] != 0  # an unstable edge is no minimum


def _mirror(hull, cg):
    """x -> -x, kept counterclockwise; edge i maps to edge (n - 2 - i) mod n."""
    hull = np.asarray(hull, float)
    return (hull * [-1.0, 1.0])[::-1].copy(), np.asarray(cg, float) * [-1.0, 1.0]


@pytest.mark.parametrize("name", ["house", "L", "pseudotriangle"])
def test_mirror_symmetry(name):
    g = geom(name)
    n = g.n
    mh, mcg = _mirror(g.hull, g.cg)
    for phi in (25 * DEG, 70 * DEG, 120 * DEG, 160 * DEG):
        for e in stable_edges(g.hull, g.cg):
            a = qs.tilt_outcome(g.hull, g.cg, e, "left", phi)
            b = qs.tilt_outcome(mh, mcg, (n - 2 - e) % n, "right", phi)
            assert b == ((n - 2 - a[0]) % n, "left")


@pytest.mark.parametrize("name", list(PARTS))
def test_always_ends_on_a_stable_edge_of_the_far_palm(name):
    g = geom(name)
    stable = stable_edges(g.hull, g.cg)
    for phi_deg in (10, 45, 95, 150):
        for e in stable:
            for palm, far in (("left", "right"), ("right", "left")):
                out = brute(name, e, palm, phi_deg * DEG)
                assert out[1] == far and out[0] in stable


def test_resolution_independent():
    g = geom("house")
    for phi_deg in (30, 60, 100, 150):
        for e in range(5):
            coarse = qs.tilt_outcome(g.hull, g.cg, e, "left", phi_deg * DEG, grid_deg=0.05, step_deg=0.05)
            fine = qs.tilt_outcome(g.hull, g.cg, e, "left", phi_deg * DEG, grid_deg=0.005, step_deg=0.005)
            assert coarse == fine


# -- 1. the mechanics.md table for the house -----------------------------------
HOUSE_TABLE = {  # from edge on the left palm: (breakpoints, destinations low phi -> high phi)
    0: ([53.7, 141.7], [2, 1, 0]),
    1: ([36.3, 90.0, 143.7], [4, 3, 2, 1]),
    2: ([81.3, 135.0], [4, 3, 2]),
    3: ([6.7, 83.3, 171.3], [1, 0, 4, 3]),
    4: ([51.7, 128.3], [1, 0, 4]),
}


def _table_cases():
    for e, (bps, dests) in HOUSE_TABLE.items():
        ends = [0.0] + bps + [180.0]
        for k, dest in enumerate(dests):
            lo, hi = ends[k], ends[k + 1]
            pts = sorted({lo + 2.0, 0.5 * (lo + hi), hi - 2.0})
            for p in pts:
                if not 0.0 < p < 180.0:
                    continue
                yield pytest.param(e, p, dest, id=f"{'abcde'[e]}-{p:.2f}")


@pytest.mark.parametrize("edge,phi_deg,dest", list(_table_cases()))
def test_house_table_clockwise_from_left(edge, phi_deg, dest):
    """The table of docs/mechanics.md (the Lemma-9 model) holds except in KNOWN, where
    the brute force gives the documented answer and the table does not."""
    known = known_outcome("house", edge, "left", phi_deg * DEG)
    if known is not None:
        assert known != (dest, "right")
        dest = known[0]
    _check_points("house", edge, "left", [phi_deg * DEG], (dest, "right"), "table")


# -- 2. the library's bands ----------------------------------------------------
def _band_cases():
    for name in PARTS:
        g = geom(name)
        for e in stable_edges(g.hull, g.cg):
            for palm in ("left", "right"):
                for k, b in enumerate(tilt_bands(g, State(e, palm))):
                    if b.phi_hi - b.phi_lo < 3 * DEG:
                        continue
                    yield pytest.param(name, e, palm, k, id=f"{name}-{e}{palm[0]}-band{k}")


@pytest.mark.parametrize("name,edge,palm,k", list(_band_cases()))
def test_library_bands(name, edge, palm, k):
    g = geom(name)
    b = tilt_bands(g, State(edge, palm))[k]
    pts = [p for p in sample_points(b.phi_lo, b.phi_hi)
           if all(abs(p / DEG - x) > KNOWN_MARGIN for lo, hi, _ in KNOWN.get((name, edge, palm), ()) for x in (lo, hi))]
    _check_points(name, edge, palm, pts, (b.to.edge, b.to.palm), f"library[{b.phi_lo / DEG:.2f},{b.phi_hi / DEG:.2f}]")


# random convex polygons
@st.composite
def convex_parts(draw):
    n = draw(st.integers(4, 8))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    ang = 2 * np.pi * np.cumsum(gaps) / gaps.sum() + draw(st.floats(0, 2 * np.pi))
    rad = np.array(draw(st.lists(st.floats(0.5, 1.0), min_size=n, max_size=n)))
    pts = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
    try:
        ch = ConvexHull(pts)
    except Exception:
        assume(False)
    poly = pts[ch.vertices]
    assume(ch.volume > 0.3)
    d = np.roll(poly, -1, axis=0) - poly
    assume(np.min(np.hypot(*d.T)) > 0.1)
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    turn = np.arcsin(np.clip(cross / (np.hypot(*d.T) * np.hypot(*np.roll(d, -1, axis=0).T)), -1, 1))
    assume(np.min(turn) > 8 * DEG)  # no nearly straight vertices
    g0 = part_geometry(poly)
    off = np.array([draw(st.floats(-0.15, 0.15)), draw(st.floats(-0.15, 0.15))])
    g = part_geometry(poly, center_of_mass=g0.cg + off)
    # CG must stay well inside
    e = np.roll(g.hull, -1, axis=0) - g.hull
    inside = e[:, 0] * (g.cg[1] - g.hull[:, 1]) - e[:, 1] * (g.cg[0] - g.hull[:, 0])
    assume(np.all(inside > 0.05 * np.hypot(*e.T)))
    return g


RANDOM_SETTINGS = settings(max_examples=12, derandomize=True, deadline=None, database=None,
                           phases=(Phase.explicit, Phase.generate),
                           suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _random_mismatches(g, model):
    """All (state, band, phi, brute, library) mismatches of a random part."""
    want = {tuple(np.round(p, 9)) for p in g.hull}
    assert {tuple(np.round(p, 9)) for p in g.hull[ConvexHull(g.hull).vertices]} == want
    out = []
    models = {}
    for e in stable_edges(g.hull, g.cg, margin=0.03):
        for palm in ("left", "right"):
            for b in tilt_bands(g, State(e, palm), model):
                if b.phi_hi - b.phi_lo < 3 * DEG:
                    continue
                for phi in sample_points(b.phi_lo, b.phi_hi, 3):
                    m = models.setdefault(phi, qs.ConeModel(g.hull, g.cg, phi))
                    bf, events = qs.tilt_trace(g.hull, g.cg, e, palm, phi, model=m)
                    if bf != (b.to.edge, b.to.palm):
                        out.append((e, palm, b, phi, bf, events))
    return out


@RANDOM_SETTINGS
@given(convex_parts())
def test_random_convex_vs_library(g):
    """The default (quasistatic) model agrees with the brute force."""
    bad = _random_mismatches(g, "quasistatic")
    if bad:
        raise LibraryMismatch(
            f"hull={np.round(g.hull, 4).tolist()} cg={np.round(g.cg, 4).tolist()}: "
            + "; ".join(f"({e},{palm}) phi={phi / DEG:.2f} brute={bf} library={tuple(b.to)}"
                        for e, palm, b, phi, bf, _ in bad))


@RANDOM_SETTINGS
@given(convex_parts())
def test_random_convex_disagreements_are_the_diagnosed_kind(g):
    """Every disagreement is the known one: on the way, the part rotated without
    stopping through the library's landing pose (landing edge flush on the far
    palm) or through its rest pose `to` (when the landing edge is unstable and
    the part rolls on while the far palm is still inclined), and force balance
    confirms that pose was not an equilibrium at that tilt, while the pose where
    the part stopped was."""
    far = {"left": "right", "right": "left"}
    for e, palm, b, phi, bf, events in _random_mismatches(g, "lemma9"):
        found = False
        for target in ((b.landing, far[palm]), (b.to.edge, b.to.palm)):
            hits = [ev for ev in events if target in ev["passed"]]
            if not hits:
                continue
            ev = hits[0]
            if qs.equilibrium_residual(g.hull, g.cg, phi, ev["beta"], *target) > 1e-9:
                assert ev["to"] is not None
                assert min(qs.equilibrium_residual(g.hull, g.cg, phi, ev["beta"], *t) for t in ev["to"]) < 1e-9
                found = True
                break
        assert found, (f"undiagnosed disagreement hull={g.hull.tolist()} cg={g.cg.tolist()} ({e},{palm}) "
                       f"phi={phi / DEG:.3f} brute={bf} lib={tuple(b.to)} events={events}")


# -- the named disagreements of the lemma9 model, confirmed by force balance ----
@pytest.mark.parametrize("key", list(KNOWN))
def test_known_disagreements_confirmed_by_force_balance(key):
    name, edge, palm = key
    g = geom(name)
    far = {"left": "right", "right": "left"}[palm]
    for lo, hi, out in KNOWN[key]:
        phi = 0.5 * (lo + hi) * DEG
        (band,) = [b for b in lemma9_bands(g, State(edge, palm)) if b.phi_lo < phi < b.phi_hi]
        (qband,) = [b for b in tilt_bands(g, State(edge, palm)) if b.phi_lo < phi < b.phi_hi]
        assert (qband.to.edge, qband.to.palm) == out  # the default model gets it right
        bf, events = qs.tilt_trace(g.hull, g.cg, edge, palm, phi)
        assert bf == out != (band.to.edge, band.to.palm)
        landing = (band.landing, far)
        (ev,) = [ev for ev in events if landing in ev["passed"]]
        # the landing pose is no equilibrium when the part gets there ...
        assert qs.equilibrium_residual(g.hull, g.cg, phi, ev["beta"], *landing) > 1e-4
        # ... the pose it rolls on to is, and so was the start pose just before
        assert min(qs.equilibrium_residual(g.hull, g.cg, phi, ev["beta"], *t) for t in ev["to"]) < 1e-12
        assert ev["to"][0][1] == palm  # it went back to the start palm
        # the first fall started from the start pose, in equilibrium just before
        first = events[0]
        assert first["from"] == [(edge, palm)]
        step = 0.05 * DEG * (1 if palm == "left" else -1)
        assert qs.equilibrium_residual(g.hull, g.cg, phi, first["beta"] + step, edge, palm) < 1e-12
        assert qs.equilibrium_residual(g.hull, g.cg, phi, first["beta"] - step, edge, palm) > 1e-9


# -- 3. the brute force can tell bands apart -----------------------------------
@pytest.mark.parametrize("name", ["house", "L", "pseudotriangle", "hexagon"])
def test_brute_force_separates_adjacent_bands(name):
    """At the midpoints of adjacent library bands with different outcomes the
    brute force gives different answers, each equal to its own band's, so a
    band assignment shifted by one would be caught."""
    g = geom(name)
    checked = 0
    for e in stable_edges(g.hull, g.cg):
        for palm in ("left", "right"):
            bands = sorted(tilt_bands(g, State(e, palm)), key=lambda b: b.phi_lo)
            for b1, b2 in zip(bands, bands[1:]):
                if b1.to == b2.to or min(b1.phi_hi - b1.phi_lo, b2.phi_hi - b2.phi_lo) < 3 * DEG:
                    continue
                m1, m2 = 0.5 * (b1.phi_lo + b1.phi_hi), 0.5 * (b2.phi_lo + b2.phi_hi)
                if known_outcome(name, e, palm, m1) or known_outcome(name, e, palm, m2):
                    continue
                o1, o2 = brute(name, e, palm, m1), brute(name, e, palm, m2)
                assert o1 != o2
                assert o1 == tuple(b1.to) and o2 == tuple(b2.to)
                assert o1 != tuple(b2.to) and o2 != tuple(b1.to)
                checked += 1
    assert checked >= 3


def test_a_wrong_table_is_caught():
    """Mutation check: shift the house table's destinations by one band, or
    move a breakpoint by 5 deg, and the comparison fails."""
    for e, (bps, dests) in HOUSE_TABLE.items():
        ends = [0.0] + bps + [180.0]
        shifted = dests[1:] + dests[:1]
        k = 0 if e != 2 else 1  # avoid the KNOWN part of c's top band
        mid = 0.5 * (ends[k] + ends[k + 1]) * DEG
        with pytest.raises(LibraryMismatch):
            _check_points("house", e, "left", [mid], (shifted[k], "right"), "mutant")
        # a breakpoint moved up by 5 deg: the point 2.5 deg above the true one
        # would be assigned the lower band's destination
        p = (bps[0] + 2.5) * DEG
        with pytest.raises(LibraryMismatch):
            _check_points("house", e, "left", [p], (dests[0], "right"), "mutant")


def test_house_outcome_changes_at_breakpoints():
    """The brute force alone finds each table breakpoint to within 0.3 deg: the
    outcome 0.3 deg below differs from the one 0.3 deg above."""
    for e, (bps, _) in HOUSE_TABLE.items():
        for bp in bps:
            lo = brute("house", e, "left", (bp - 0.3) * DEG)
            hi = brute("house", e, "left", (bp + 0.3) * DEG)
            assert lo != hi, (e, bp)
