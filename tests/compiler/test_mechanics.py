"""Mechanics against numbers from the thesis and independent computations.

Thesis: Table 4.1 (house mu_crit), Table 4.3 (rectangle), §5.2 (h, w_r of the
left roof), §5.2.1 (two frictionally unstable states at mu = 0.2),
docs/mechanics.md's Lemma 9 table. Independent: scipy's qhull and linprog,
shapely's centroid, closed-form lamina moments.
"""

import math

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull
from shapely.geometry import Polygon

from plancc.mechanics.friction import frictionally_unstable, friction_roll_state, mu_crit, thesis_friction_rule
from plancc.model.geometry import convex_hull, part_geometry, polygon_centroid, polygon_gyration_sq
from plancc.mechanics.regions import beta_interval, cone_contains, is_stably_supported, shadow_pieces
from plancc.model.rig import Rig
from plancc.mechanics.stability import edge_support, roll_targets
from plancc.model.states import LEFT, RIGHT, State
from plancc.model.symmetry import symmetry_order
from plancc.mechanics.transitions import critical_openings, lemma9_bands, theorem16_motions, tilt_bands, tilt_transitions

HOUSE = [(-1, 0), (1, 0), (1, 2), (0, 3), (-1, 2)]  # thesis Figure 3.2 / 4.5 units
A, B, C, D, E = range(5)


def house(scale=1.0):
    return part_geometry(np.array(HOUSE, float) * scale)


def rectangle(w, h):
    return part_geometry(np.array([(0, 0), (w, 0), (w, h), (0, h)], float))


def regular(n, r=1.0):
    t = -math.pi / 2 - math.pi / n + 2 * math.pi * np.arange(n) / n
    return part_geometry(np.c_[r * np.cos(t), r * np.sin(t)])


# --- mass properties and hull ------------------------------------------------

def test_house_mass_properties():
    g = house()
    assert g.area == pytest.approx(5.0)
    assert g.cg == pytest.approx([0.0, 1.26667], abs=1e-5)
    assert g.rho ** 2 == pytest.approx(0.8622, abs=1e-4)
    assert g.edge_names == ("a", "b", "c", "d", "e")
    assert g.hull[0] == pytest.approx([-1, 0])  # e_0 = a, the bottom


def test_rectangle_gyration_closed_form():
    # uniform a x b lamina: rho^2 = (a^2 + b^2)/12; chapter 6's 6 x 4: 4.333
    assert rectangle(6, 4).rho ** 2 == pytest.approx(52 / 12)
    assert rectangle(3, 2).rho ** 2 == pytest.approx(13 / 12)


def test_centroid_matches_shapely_for_nonconvex():
    pts = np.array([(0, 0), (5, 0), (5, 1), (1, 1), (1, 4), (0, 4)], float)  # an L
    c = Polygon(pts).centroid
    assert polygon_centroid(pts) == pytest.approx([c.x, c.y])
    assert polygon_centroid(pts[::-1]) == pytest.approx([c.x, c.y])


def test_gyration_matches_numeric_integration():
    pts = np.array([(0, 0), (5, 0), (5, 1), (1, 1), (1, 4), (0, 4)], float)
    cg = polygon_centroid(pts)
    # midpoint-rule integration over a fine grid of the L (union of two boxes)
    xs = (np.arange(2000) + 0.5) / 2000 * 5
    ys = (np.arange(1600) + 0.5) / 1600 * 4
    X, Y = np.meshgrid(xs, ys)
    inside = (Y <= 1) | (X <= 1)
    r2 = ((X - cg[0]) ** 2 + (Y - cg[1]) ** 2)[inside]
    assert polygon_gyration_sq(pts, cg) == pytest.approx(r2.mean(), rel=1e-4)


def test_hull_matches_qhull():
    rng = np.random.default_rng(1)
    for _ in range(20):
        pts = rng.normal(size=(40, 2))
        ours = convex_hull(pts, 1e-12)
        ref = ConvexHull(pts).vertices  # counterclockwise
        assert sorted(ours) == sorted(ref)
        k = list(ref).index(ours[0])
        assert list(ours) == list(np.roll(ref, -k))


def test_hull_drops_collinear_and_inner_points():
    pts = np.array([(0, 0), (1, 0), (2, 0), (2, 1), (1, 0.5), (0, 1)], float)
    assert sorted(convex_hull(pts, 1e-12)) == [0, 2, 3, 5]


# --- stability and friction (chapter 4) -------------------------------------

def test_house_all_edges_stable():
    assert edge_support(house()).stable.all()


def test_table_4_1_house_right_palm():
    mc = mu_crit(house())[RIGHT]
    assert mc == pytest.approx([0.79, 1.27, 0.15, 1.0, 0.73], abs=0.006)


def test_house_left_palm_is_mirror_of_right():
    mc = mu_crit(house())
    assert mc[LEFT] == pytest.approx([0.789, 0.733, 1.000, 0.154, 1.267], abs=6e-4)


def test_section_5_2_left_roof_on_left_palm():
    sup = edge_support(house())
    assert sup.h[D] == pytest.approx(1.226, abs=5e-4)
    assert sup.w_right[D] == pytest.approx(0.1886, abs=5e-5)
    assert mu_crit(house())[LEFT][D] == pytest.approx(0.154, abs=5e-4)


def test_scale_does_not_change_mu_crit():
    a, b = mu_crit(house()), mu_crit(house(7.5))
    assert a[LEFT] == pytest.approx(b[LEFT]) and a[RIGHT] == pytest.approx(b[RIGHT])


def test_table_4_3_rectangle():
    g = rectangle(3, 2)
    mc = mu_crit(g)[RIGHT]
    assert mc[0] == pytest.approx(1.5)   # long side down
    assert mc[1] == pytest.approx(2 / 3)  # short side down


def test_exactly_two_frictionally_unstable_states_at_0_2():
    g = house()
    assert set(frictionally_unstable(g, 0.2)) == {State(C, RIGHT), State(D, LEFT)}
    # they roll over their downhill vertex: c on the right palm onto b, d on the left onto e
    assert friction_roll_state(g, State(C, RIGHT)) == State(B, RIGHT)
    assert friction_roll_state(g, State(D, LEFT)) == State(E, LEFT)


def test_frictionally_unstable_counts_follow_mu_crit():
    g = house()
    assert frictionally_unstable(g, 0.1) == []
    # below 0.74: b and d on the left palm (0.733, 0.154), c and e on the right (0.154, 0.733)
    assert set(frictionally_unstable(g, 0.74)) == {State(B, LEFT), State(D, LEFT), State(C, RIGHT), State(E, RIGHT)}
    assert len(frictionally_unstable(g, 10.0)) == 10


def test_thesis_friction_rule():
    rule = thesis_friction_rule(house(), 0.2)
    assert rule(State(D, LEFT)) == {State(D, LEFT), State(E, LEFT)}
    assert rule(State(A, LEFT)) == {State(A, LEFT)}


def test_unstable_edges_roll_to_a_stable_edge():
    # a triangle with two tips cut: the short cut edges are unstable
    pts = np.array([(0, 0), (10, 0), (10.5, 0.8), (5.6, 8.0), (4.4, 8.0), (-0.5, 0.8)])
    g = part_geometry(pts)
    sup = edge_support(g)
    tgt = roll_targets(g)
    assert not sup.stable.all()
    for e in range(g.n):
        assert sup.stable[tgt[e]]
        if sup.stable[e]:
            assert tgt[e] == e
        else:
            # it rolls over the vertex on the side of the CG's foot, to a neighbour first
            side = -1 if sup.w_left[e] <= 0 else 1
            nxt = (e + side) % g.n
            assert tgt[e] == (nxt if sup.stable[nxt] else tgt[nxt])


# --- symmetry -----------------------------------------------------------------

@pytest.mark.parametrize("geom, order", [
    (regular(6), 6), (regular(3), 3), (regular(4), 4), (rectangle(3, 2), 2),
    (house(), 1), (regular(24), 24),
])
def test_symmetry_order(geom, order):
    assert symmetry_order(geom) == order


def test_offset_cg_breaks_symmetry():
    sq = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    assert symmetry_order(part_geometry(sq, center_of_mass=[0.5, 0.4])) == 1
    assert symmetry_order(part_geometry(sq)) == 4


# --- Lemma 9 (docs/mechanics.md table) ----------------------------------------

LEMMA9_HOUSE = {  # from edge on the left palm: breakpoints (deg), destinations from phi = 0 up
    A: ([53.7, 141.7], [C, B, A]),
    B: ([36.3, 90.0, 143.7], [E, D, C, B]),
    C: ([81.3, 135.0], [E, D, C]),
    D: ([6.7, 83.3, 171.3], [B, A, E, D]),
    E: ([51.7, 128.3], [B, A, E]),
}


@pytest.mark.parametrize("edge", list(LEMMA9_HOUSE))
def test_lemma9_house_left_palm(edge):
    """The thesis' model (Lemma 9 once) reproduces the table of docs/mechanics.md."""
    ends, dest = LEMMA9_HOUSE[edge]
    bands = sorted(lemma9_bands(house(2.0), State(edge, LEFT)), key=lambda b: b.phi_lo)
    assert [round(math.degrees(b.phi_hi), 1) for b in bands[:-1]] == ends
    assert [b.to for b in bands] == [State(d, RIGHT) for d in dest]
    assert [b.sliding for b in bands] == [False] * (len(bands) - 1) + [True]


def test_quasistatic_model_differs_from_lemma9_only_in_c_top_band():
    """Followed to the end, the tilt agrees with the table except from c at
    wide openings: the part reaches the right palm on c out of equilibrium
    (the right palm still steeper than c's tipping angle) and rotates on to b
    on the LEFT palm, from where the rest of the tilt acts as on b."""
    g = house(2.0)
    for edge in range(5):
        q = sorted(tilt_bands(g, State(edge, LEFT), phi_range=(math.radians(5), math.pi)),
                   key=lambda b: b.phi_lo)
        l9 = sorted(lemma9_bands(g, State(edge, LEFT)), key=lambda b: b.phi_lo)
        if edge != C:
            assert [(round(b.phi_lo, 6), round(b.phi_hi, 6), b.to, b.sliding) for b in q] == \
                   [(round(b.phi_lo, 6), round(b.phi_hi, 6), b.to, b.sliding) for b in l9]
            continue
        top = [(round(math.degrees(b.phi_lo), 2), b.to, b.sliding) for b in q if b.phi_lo > math.radians(130)]
        # 135-136.67: c slides across the hinge; 136.67-143.75: c rolls onto b
        # (left) and b's own tilt lands c on the right palm, no sliding;
        # 143.75-169.58: b then slides across; above: c slides across
        assert top == [(135.0, State(C, RIGHT), True), (136.67, State(C, RIGHT), False),
                       (143.75, State(B, RIGHT), True), (169.58, State(C, RIGHT), True)]


def test_lemma9_house_right_palm_is_the_mirror():
    # the house is mirror symmetric: a<->a, b<->e, c<->d
    mirror = {A: A, B: E, C: D, D: C, E: B}
    g = house()
    for edge in range(5):
        left = tilt_bands(g, State(edge, LEFT))
        right = tilt_bands(g, State(mirror[edge], RIGHT))
        assert len(left) == len(right)
        assert np.allclose([(b.phi_lo, b.phi_hi) for b in left], [(b.phi_lo, b.phi_hi) for b in right])
        assert [State(mirror[b.to.edge], LEFT) for b in left] == [b.to for b in right]


def test_critical_openings_are_where_the_palm_is_perpendicular():
    g = house()
    phis = critical_openings(g, A)
    # the right palm's outward normal n(phi) = (sin phi, cos phi) must point along v_k
    for k, phi in enumerate(phis):
        if math.isnan(phi):
            continue
        v = g.hull[k] - g.cg  # edge a is already horizontal at the bottom
        n = np.array([math.sin(phi), math.cos(phi)])
        assert n[0] * v[1] - n[1] * v[0] == pytest.approx(0.0, abs=1e-12) and n @ v > 0


def test_rig_limits_clip_transitions():
    g = house(2.0)
    rule = thesis_friction_rule(g, 0.2)
    thesis = tilt_transitions(g, Rig(), rule)
    lo = max(0.5, math.radians(30))
    assert all(t.phi_lo >= lo - 1e-12 and not t.sliding for t in thesis)
    with_slide = tilt_transitions(g, Rig(sliding_transfer=True), rule, model="lemma9")
    slides = [t for t in with_slide if t.sliding]
    assert len(slides) == 10 and all(t.to_frictionless.edge == t.start.edge for t in slides)
    # followed to the end, c (left) and d (right) have three sliding bands each
    q = [t for t in tilt_transitions(g, Rig(sliding_transfer=True), rule) if t.sliding]
    assert len(q) == 14
    # from d on the left palm the band 6.7-83.3 deg (to a) is cut at 30 deg
    t = [t for t in thesis if t.start == State(D, LEFT) and t.to_frictionless == State(A, RIGHT)]
    assert len(t) == 1 and t[0].phi_lo == pytest.approx(lo)


def test_friction_rule_branches_arrivals():
    g = house(2.0)
    ts = tilt_transitions(g, Rig(), thesis_friction_rule(g, 0.2))
    for t in ts:
        if t.to_frictionless in (State(C, RIGHT), State(D, LEFT)):
            assert len(t.to) == 2
        else:
            assert t.to == {t.to_frictionless}


@pytest.mark.parametrize("model", ["lemma9", "quasistatic"])
def test_theorem16_motions_partition_and_agree_with_bands(model):
    g = house(2.0)
    rig = Rig()
    ts = tilt_transitions(g, rig, thesis_friction_rule(g, 0.2), model)
    motions = theorem16_motions(ts, rig)
    for direction in ("cw", "ccw"):
        ms = sorted((m for m in motions if m.direction == direction), key=lambda m: m.phi_lo)
        assert ms[0].phi_lo == pytest.approx(rig.tilt_phi_range()[0])
        for m1, m2 in zip(ms, ms[1:]):
            assert m1.phi_hi == pytest.approx(m2.phi_lo)
        for m in ms:
            for s, to in m.action.items():
                bands = [b for b in tilt_bands(g, s) if b.phi_lo < m.phi_mid < b.phi_hi]
                assert len(bands) == 1 and bands[0].to in to and not bands[0].sliding
    # the house's clockwise breakpoints from 30 deg (the rig) up; above 171.3 deg
    # every state would make a sliding transfer, so no motion is left there
    cw = sorted((m for m in motions if m.direction == "cw"), key=lambda m: m.phi_lo)
    ends = [round(math.degrees(m.phi_lo), 1) for m in cw] + [round(math.degrees(cw[-1].phi_hi), 1)]
    expected = [30.0, 36.3, 51.7, 53.7, 81.3, 83.3, 90.0, 128.3, 135.0, 141.7, 143.7, 171.3]
    if model == "quasistatic":  # c's roll onto b and b's tilt to c: 136.7-143.7
        expected = sorted(expected + [136.7])
    assert ends == expected


# --- equivalence-region shadows (Lemma 3, Theorem 6, §2.4) ---------------------

def _supported_lp(g, state, phi, beta):
    """Independent of plancc.mechanics.regions: build the contact wrenches in the WORLD
    frame from palm angles and test -gravity with scipy's linprog."""
    psi_l = (math.pi + phi) / 2 + beta
    psi_r = (math.pi - phi) / 2 + beta
    n = g.n
    i = state.edge
    palm_angle = psi_l if state.palm == LEFT else psi_r
    other_angle = psi_r if state.palm == LEFT else psi_l
    # inward normals (pointing into the wedge): left palm psi_L - 90 deg, right psi_R + 90 deg
    def inward(angle, palm):
        a = angle - math.pi / 2 if palm == LEFT else angle + math.pi / 2
        return np.array([math.cos(a), math.sin(a)])

    other = RIGHT if state.palm == LEFT else LEFT
    n_rest = inward(palm_angle, state.palm)
    n_other = inward(other_angle, other)
    # part orientation: edge i flush with the resting palm, part on the inward side
    d = g.hull[(i + 1) % n] - g.hull[i]
    rest_dir = np.array([math.cos(palm_angle), math.sin(palm_angle)]) * (1 if state.palm == RIGHT else -1)
    ang = math.atan2(rest_dir[1], rest_dir[0]) - math.atan2(d[1], d[0])
    R = np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]])
    r = (g.hull - g.cg) @ R.T
    k = int(np.argmax(r @ -n_other))  # vertex farthest towards the other palm

    def w(p, f):
        return [f[0], f[1], p[0] * f[1] - p[1] * f[0]]

    cols = np.array([w(r[i], n_rest), w(r[(i + 1) % n], n_rest), w(r[k], n_other)]).T
    res = linprog(np.zeros(3), A_eq=cols, b_eq=[0.0, 1.0, 0.0], bounds=[(0, None)] * 3, method="highs")
    return res.status == 0


@pytest.mark.parametrize("state", [State(A, LEFT), State(D, LEFT), State(C, RIGHT), State(E, RIGHT)])
def test_beta_interval_matches_linprog(state):
    g = house()
    for phi in np.radians([20, 35, 50, 70, 89, 100, 130, 160]):
        bi = beta_interval(g, state, phi)
        assert bi is not None
        bm = (math.pi - phi) / 2
        base = bm if state.palm == LEFT else -bm
        assert (bi.beta_hi if state.palm == LEFT else bi.beta_lo) == pytest.approx(base)
        for beta in np.linspace(-bm, bm, 41)[1:-1]:
            inside = bi.beta_lo + 1e-7 < beta < bi.beta_hi - 1e-7
            outside = beta < bi.beta_lo - 1e-7 or beta > bi.beta_hi + 1e-7
            if inside or outside:
                assert _supported_lp(g, state, phi, beta) == inside, (phi, beta)
                assert is_stably_supported(g, state, phi, beta) == inside, (phi, beta)


def test_shadow_pieces_change_contact_where_palm_is_parallel_to_an_edge():
    g = house()
    pieces = shadow_pieces(g, State(A, LEFT))
    # resting on a, the right palm is parallel to b at 90 deg and to c at 45 deg
    assert [round(math.degrees(p.phi_hi), 6) for p in pieces[:-1]] == [45.0, 90.0]
    assert [p.contact_vertex for p in pieces] == [3, 2, 1]
    for p in pieces:
        bi = beta_interval(g, State(A, LEFT), 0.5 * (p.phi_lo + p.phi_hi))
        assert bi.contact_vertex == p.contact_vertex


def test_cone_contains_matches_linprog():
    rng = np.random.default_rng(7)
    for _ in range(300):
        m = rng.integers(2, 5)
        cols = rng.normal(size=(3, m))
        x = rng.normal(size=3)
        res = linprog(np.zeros(m), A_eq=cols, b_eq=x, bounds=[(0, None)] * m, method="highs")
        assert cone_contains(cols, x) == (res.status == 0)
