"""The analysis does not depend on where or how the part is drawn: rotation,
translation, uniform scaling and the order of the input vertices (either
winding, any starting vertex) change edge numbers, never the mechanics.
Property tests on random convex polygons (hypothesis)."""

import math

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from plancc.mechanics.friction import mu_crit
from plancc.model.geometry import part_geometry
from plancc.mechanics.stability import edge_support
from plancc.model.states import LEFT, RIGHT, State
from plancc.model.symmetry import symmetry_order
from plancc.mechanics.transitions import tilt_bands


@st.composite
def convex_polygons(draw):
    n = draw(st.integers(3, 10))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=n, max_size=n, unique=True)))
    radii = draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n))
    pts = np.c_[np.cos(angles) * radii, np.sin(angles) * radii]
    assume(len(pts) >= 3)
    try:
        hull = ConvexHull(pts)
    except Exception:
        assume(False)
    poly = pts[hull.vertices]
    assume(hull.volume > 0.05)
    # drop near-degenerate outlines: tiny edges, nearly straight angles
    d = np.roll(poly, -1, axis=0) - poly
    assume(np.min(np.hypot(*d.T)) > 0.02)
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    assume(np.min(cross) > 1e-3)
    return poly


QS_RANGE = (math.radians(25.0), math.pi)


def bands_of(g, state, model):
    return tilt_bands(g, state, model, phi_range=QS_RANGE)


def summary(g, model):
    """Mechanics keyed by vertex position, independent of edge numbering."""
    sup = edge_support(g)
    mc = mu_crit(g, sup)
    size = g.size
    edges = {}
    for i in range(g.n):
        edges[i] = (bool(sup.stable[i]), sup.h[i] / size, sup.w_left[i] / size, sup.w_right[i] / size,
                    mc[LEFT][i], mc[RIGHT][i])
    bands = {}
    for i in np.flatnonzero(sup.stable):
        for palm in (LEFT, RIGHT):
            bands[(int(i), palm)] = [(b.phi_lo, b.phi_hi, b.to.edge, b.to.palm, b.sliding)
                                     for b in bands_of(g, State(int(i), palm), model)]
    return sup, edges, bands


def nondegenerate(g, model):
    sup = edge_support(g)
    tol = 1e-4 * g.size
    if np.any(np.abs(sup.w_left) < tol) or np.any(np.abs(sup.w_right) < tol):
        return False
    for i in np.flatnonzero(sup.stable):
        for palm in (LEFT, RIGHT):
            for b in bands_of(g, State(int(i), palm), model):
                if b.phi_hi - b.phi_lo < 1e-5:
                    return False
    return True


STRATEGY = dict(poly=convex_polygons(), angle=st.floats(-math.pi, math.pi), scale=st.floats(0.01, 100.0),
       shift=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)), start=st.integers(0, 20),
       reverse=st.booleans(), cg_frac=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)))


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much])
@given(**STRATEGY)
def test_analysis_is_invariant_lemma9(poly, angle, scale, shift, start, reverse, cg_frac):
    check_invariance(poly, angle, scale, shift, start, reverse, cg_frac, "lemma9")


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much])
@given(**STRATEGY)
def test_analysis_is_invariant_quasistatic(poly, angle, scale, shift, start, reverse, cg_frac):
    check_invariance(poly, angle, scale, shift, start, reverse, cg_frac, "quasistatic")


def check_invariance(poly, angle, scale, shift, start, reverse, cg_frac, model):
    cg = poly.mean(axis=0) + np.array(cg_frac) * 0.5
    # the CG must lie inside the hull (the part loader rejects anything else)
    d = np.roll(poly, -1, axis=0) - poly
    rel = cg - poly
    assume(np.all((d[:, 0] * rel[:, 1] - d[:, 1] * rel[:, 0]) / np.hypot(*d.T) > 0.02))
    g0 = part_geometry(poly, center_of_mass=cg)
    assume(nondegenerate(g0, model))
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])

    def transform(p):
        return scale * (p @ rot.T) + np.array(shift)

    pts = transform(poly)
    if reverse:
        pts = pts[::-1]
    pts = np.roll(pts, -(start % len(pts)), axis=0)
    g1 = part_geometry(pts, center_of_mass=transform(cg[None, :])[0])
    assert g1.n == g0.n
    # edge map: edge i of g0 is the edge of g1 whose left end is the image of g0's left end
    img = transform(g0.hull)
    emap = {i: int(np.argmin(np.hypot(*(g1.hull - img[i]).T))) for i in range(g0.n)}
    assert sorted(emap.values()) == list(range(g0.n))

    sup0, e0, b0 = summary(g0, model)
    sup1, e1, b1 = summary(g1, model)
    for i, j in emap.items():
        assert e0[i][0] == e1[j][0]
        assert np.allclose(e0[i][1:], e1[j][1:], rtol=1e-6, atol=1e-9, equal_nan=True)
    assert {(emap[i], p) for i, p in b0} == set(b1)
    for (i, p), bands in b0.items():
        other = b1[(emap[i], p)]
        assert len(bands) == len(other)
        for x, y in zip(bands, other):
            assert math.isclose(x[0], y[0], abs_tol=1e-7) and math.isclose(x[1], y[1], abs_tol=1e-7)
            assert (emap[x[2]], x[3], x[4]) == y[2:]
    assert symmetry_order(g0) == symmetry_order(g1)
