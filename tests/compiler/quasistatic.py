"""Independent brute-force quasi-static model of a tilt in the two-palm cone.

Purpose: check the library's Lemma 9 tilt outcomes (plancc.mechanics.transitions) by a
computation that shares nothing with it but the hull and the CG. It does not
use breakpoints, resting frames, roll tables or stability flags: it follows
the minimum of the part's potential energy while the cone tilts (thesis
§3.1, the configuration-space potential curve of Figure 3.3).

Model (frictionless contacts, quasi-static motion, infinite palms)
------------------------------------------------------------------
Cone frame: the hinge at the origin, the bisector along +y; the left palm is
the ray at angle pi/2 + phi/2, the right palm the ray at pi/2 - phi/2 (world
psi_L = (pi+phi)/2 + beta, psi_R = (pi-phi)/2 + beta: the world is the cone
frame turned counterclockwise by beta). Inward palm normals:

    n_L = ( cos(phi/2), sin(phi/2)),   n_R = (-cos(phi/2), sin(phi/2)).

World "up" seen in the cone frame is up(beta) = (sin beta, cos beta).

A part orientation alpha (relative to the cone; world orientation
theta = alpha + beta) and a CG position t are feasible when every hull vertex
p satisfies n_L.p >= 0 and n_R.p >= 0. For fixed alpha the feasible t form a
translated copy of the cone, {n_L.t >= s_L(alpha), n_R.t >= s_R(alpha)}, with
s = -min_i n.(R(alpha) h_i) (h_i = hull vertex minus CG). For
|beta| <= (pi-phi)/2, up(beta) is a non-negative combination of n_L and n_R,
so the lowest CG over that wedge is its apex, where the part touches both
palms:

    c_x(alpha) = (s_L - s_R) / (2 cos(phi/2)),
    c_y(alpha) = (s_L + s_R) / (2 sin(phi/2)),
    E(alpha; beta) = c(alpha) . up(beta)     (thesis: CG_x sin b + CG_y cos b).

c(alpha) is computed once per phi on a fine periodic alpha grid (vectorised).
E is a non-negative combination of two support functions (maxima of smooth
functions), so all its kinks are convex; they sit exactly at the 2N "flush"
orientations where a hull edge lies along a palm. Those 2N orientations are
inserted into the grid exactly, so a local minimum at a kink (a part resting
on an edge) is a grid point, not a neighbour of one.

Tilt: start at beta = +(pi-phi)/2 (left palm horizontal) with `start_edge`
flush on the left palm, the part at the apex (this is the exact local minimum
of E there when the edge is stable). beta decreases in small uniform steps to
-(pi-phi)/2 (clockwise tilt). At each step the part stays put while its grid
point is a local minimum of E (in the cone frame a resting part keeps alpha:
dtheta/dbeta = 1); once a neighbouring grid point is lower the part walks
downhill at that fixed beta to the next local minimum (it falls or rolls).
The minimum test for the current point is evaluated for all remaining beta
steps at once (E is linear in up(beta)), so a tilt costs a few full-grid
evaluations, one per fall. The mirror, a counterclockwise tilt from the right
palm, starts with `start_edge` flush on the right palm at beta = -(pi-phi)/2
and ends at +(pi-phi)/2.

Result: the (edge, palm) of the flush orientation the part rests in at the end
of the tilt. At the end the destination palm is horizontal and E is the CG's
height above it, whose minima are exactly the stable edges on that palm, so an
unstable landing edge rolls on automatically.

Falls are quasi-static too: the part stops at the first minimum downhill (no
kinetic energy carried over, the thesis' low-energy assumption).

Resolution and cost: alpha grid spacing `grid_deg` (default 0.01 deg, 36 000
points + the 2N flush points), beta step `step_deg` (default 0.01 deg). The
curve costs ~2 ms per (part, phi), a tilt on it < 1 ms. Outcome boundaries in
phi come out within ~0.02 deg of each other for grids of 0.05, 0.01 and
0.005 deg; the model is unreliable only that close to a boundary, and at
coincidences (4-point contacts at special phi, where coinciding flush
orientations share one grid point and the destination palm is reported).

Also here: tilt_trace (the falls on the way, with the flush poses passed
through without stopping) and equilibrium_residual, a force-balance test of a
flush pose that uses neither the energy curve nor the grid.
"""

from __future__ import annotations

import math

import numpy as np

LEFT = "left"
RIGHT = "right"


class QuasiStaticError(RuntimeError):
    """The model ended somewhere it cannot classify (not a flush orientation)."""


def _edge_angles(hull: np.ndarray) -> np.ndarray:
    d = np.roll(hull, -1, axis=0) - hull
    return np.arctan2(d[:, 1], d[:, 0])


def _wrap(a):
    """Angle(s) into [-pi, pi)."""
    return np.mod(np.asarray(a) + np.pi, 2.0 * np.pi) - np.pi


def flush_alpha(hull: np.ndarray, edge: int, palm: str, phi: float) -> float:
    """Cone-frame part orientation at which hull edge `edge` lies flush on `palm`
    (part on the inner side): the edge's outward normal, turned by alpha,
    equals minus the palm's inward normal."""
    g = _edge_angles(hull)[edge]
    # Outward normal of a ccw edge: direction - pi/2. -n_L at phi/2 + pi, -n_R at -phi/2.
    if palm == LEFT:
        return float(_wrap(phi / 2.0 - np.pi / 2.0 - g))
    if palm == RIGHT:
        return float(_wrap(np.pi / 2.0 - phi / 2.0 - g))
    raise ValueError(palm)


class ConeModel:
    """The apex-contact CG curve c(alpha) of one part in one cone opening phi."""

    def __init__(self, hull, cg, phi: float, grid_deg: float = 0.01):
        hull = np.asarray(hull, dtype=float)
        cg = np.asarray(cg, dtype=float)
        if not 0.0 < phi < np.pi:
            raise ValueError("phi must be in (0, pi)")
        self.hull, self.cg, self.phi = hull, cg, float(phi)
        n = len(hull)
        m = int(round(360.0 / grid_deg))
        uniform = -np.pi + 2.0 * np.pi * np.arange(m) / m
        flush = []
        tags = []
        for palm in (LEFT, RIGHT):
            for e in range(n):
                flush.append(flush_alpha(hull, e, palm, phi))
                tags.append((e, palm))
        flush = np.array(flush)
        # Flush orientations that coincide (4-point contacts at special phi)
        # share one grid point carrying all their tags.
        reps: list[float] = []
        rep_of = []
        for f in flush:
            for j, r in enumerate(reps):
                if abs(_wrap(f - r)) < 1e-9:
                    rep_of.append(j)
                    break
            else:
                rep_of.append(len(reps))
                reps.append(float(f))
        reps_arr = np.array(reps)
        # Drop uniform points that nearly coincide with a flush point, then merge.
        h = 2.0 * np.pi / m
        keep = np.ones(m, dtype=bool)
        kf = (reps_arr + np.pi) / h
        for near in (np.floor(kf), np.ceil(kf)):
            close = np.abs(kf - near) <= 0.05
            keep[near[close].astype(int) % m] = False
        alpha = np.concatenate([uniform[keep], reps_arr])
        order = np.argsort(alpha, kind="stable")
        self.alpha = alpha[order]
        pos = np.empty(len(order), dtype=int)
        pos[order] = np.arange(len(order))
        rep_pos = pos[len(alpha) - len(reps):]
        self.flush_index = {tag: int(rep_pos[j]) for tag, j in zip(tags, rep_of)}
        self.tags_at = {}
        for tag, i in self.flush_index.items():
            self.tags_at.setdefault(int(i), []).append(tag)

        rel = hull - cg  # vertices relative to the CG
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        ch, sh = math.cos(phi / 2.0), math.sin(phi / 2.0)
        # n.(R(alpha) h) = cos(alpha) (n.h) + sin(alpha) (n_y h_x - n_x h_y),
        # n_L = ( cos phi/2, sin phi/2), n_R = (-cos phi/2, sin phi/2).
        def support(nx, ny):
            low = None
            for hx, hy in rel:
                proj = ca * (nx * hx + ny * hy) + sa * (ny * hx - nx * hy)
                low = proj if low is None else np.minimum(low, proj)
            return -low

        s_l = support(ch, sh)
        s_r = support(-ch, sh)
        self.c = np.stack([(s_l - s_r) / (2.0 * ch), (s_l + s_r) / (2.0 * sh)], axis=1)

    # -- energy -------------------------------------------------------------
    def energy(self, beta: float) -> np.ndarray:
        """E(alpha; beta) on the grid: the CG height (world up) at the apex contact."""
        return self.c[:, 0] * math.sin(beta) + self.c[:, 1] * math.cos(beta)

    @staticmethod
    def descend(E: np.ndarray, i: int) -> tuple[int, int]:
        """Walk downhill on the periodic grid from index i to the first local
        minimum. Returns (index, signed number of grid steps walked; > 0 means
        increasing alpha, i.e. a counterclockwise rotation of the part)."""
        m = len(E)
        el, er = E[(i - 1) % m], E[(i + 1) % m]
        if el >= E[i] and er >= E[i]:
            return i, 0
        if er < el:  # increasing alpha
            d = np.diff(np.roll(E, -i))  # d[k] = E[i+k+1] - E[i+k]
            k = int(np.argmax(d >= 0.0))
            if d[k] < 0.0:
                raise QuasiStaticError("no minimum on the grid")
            return (i + k) % m, k
        r = np.roll(E[::-1], i + 1)  # r[k] = E[i-k]
        d = np.diff(r)  # d[k] = E[i-k-1] - E[i-k]
        k = int(np.argmax(d >= 0.0))
        if d[k] < 0.0:
            raise QuasiStaticError("no minimum on the grid")
        return (i - k) % m, -k

    def passed(self, i: int, steps: int) -> list[tuple[int, str]]:
        """Flush tags strictly between grid index i and i + steps (walk order)."""
        m = len(self.alpha)
        out = []
        sgn = 1 if steps > 0 else -1
        for k in range(1, abs(steps)):
            out.extend(self.tags_at.get((i + sgn * k) % m, ()))
        return out

    def tilt(self, start_index: int, beta0: float, beta1: float, step_deg: float = 0.01):
        """Follow the local minimum from grid index start_index while beta runs
        from beta0 to beta1 in uniform steps of at most step_deg.

        Returns (final index, events); each event is a dict with the tilt
        `beta` at which the part left its minimum, the flush tags `from` and
        `to` (None for a non-flush grid point), `steps` (signed grid steps) and
        `passed`, the flush orientations it rotated through without stopping."""
        nsteps = max(1, int(math.ceil(abs(beta1 - beta0) / math.radians(step_deg))))
        betas = np.linspace(beta0, beta1, nsteps + 1)
        ups = np.stack([np.sin(betas), np.cos(betas)], axis=1)
        m = len(self.alpha)
        events = []

        def fall(i, k):
            j, steps = self.descend(self.energy(betas[k]), i)
            if steps:
                events.append({
                    "beta": float(betas[k]),
                    "from": self.tags_at.get(i),
                    "to": self.tags_at.get(j),
                    "steps": steps,
                    "passed": self.passed(i, steps),
                })
            return j

        i = fall(start_index, 0)
        k = 0
        while k < nsteps:
            # The part stays at grid point i while both neighbours are higher;
            # E is linear in up(beta), so test all remaining steps at once.
            ci = self.c[i]
            dl = (self.c[(i - 1) % m] - ci) @ ups[k + 1:].T
            dr = (self.c[(i + 1) % m] - ci) @ ups[k + 1:].T
            bad = (dl < 0.0) | (dr < 0.0)
            if not bad.any():
                break
            k = k + 1 + int(np.argmax(bad))
            i = fall(i, k)
        return i, events

    def classify(self, i: int, prefer_palm: str | None = None) -> tuple[int, str]:
        tags = self.tags_at.get(int(i))
        if not tags:
            raise QuasiStaticError(
                f"final orientation alpha={math.degrees(self.alpha[i]):.4f} deg is not a flush orientation"
            )
        if prefer_palm is not None:
            for t in tags:
                if t[1] == prefer_palm:
                    return t
        return tags[0]


def tilt_trace(hull, cg, start_edge: int, start_palm: str, phi: float,
               grid_deg: float = 0.01, step_deg: float = 0.01, model: ConeModel | None = None):
    """Like tilt_outcome, but returns (outcome, events): the falls on the way
    (see ConeModel.tilt)."""
    if model is None:
        model = ConeModel(hull, cg, phi, grid_deg)
    bmax = (np.pi - phi) / 2.0
    if start_palm == LEFT:
        b0, b1, dest = bmax, -bmax, RIGHT
    elif start_palm == RIGHT:
        b0, b1, dest = -bmax, bmax, LEFT
    else:
        raise ValueError(start_palm)
    i0 = model.flush_index[(int(start_edge), start_palm)]
    i, events = model.tilt(i0, b0, b1, step_deg)
    return model.classify(i, prefer_palm=dest), events


def tilt_outcome(hull, cg, start_edge: int, start_palm: str, phi: float,
                 grid_deg: float = 0.01, step_deg: float = 0.01,
                 model: ConeModel | None = None) -> tuple[int, str]:
    """Rest state (edge, palm) after a slow frictionless tilt in a cone of opening phi.

    hull: counterclockwise hull vertices (edge e_i = v_i -> v_{i+1}); cg: the CG.
    start_palm 'left': the part rests on `start_edge` on the horizontal left palm
    and the cone tilts clockwise (beta from +(pi-phi)/2 to -(pi-phi)/2);
    'right': the mirror (counterclockwise tilt from the horizontal right palm).
    Pass `model` (a ConeModel of the same part and phi) to reuse c(alpha).
    Raises QuasiStaticError if the part does not end flush on an edge.
    """
    return tilt_trace(hull, cg, start_edge, start_palm, phi, grid_deg, step_deg, model)[0]


# -- a second, force-based check (no energy, no grid) --------------------------
def equilibrium_residual(hull, cg, phi: float, beta: float, edge: int, palm: str) -> float:
    """Frictionless force balance of the part with `edge` flush on `palm` at the
    apex contact, cone tilted by beta: the residual of the best fit of gravity
    by non-negative normal forces at the touching vertices (forces and moment
    about the CG). 0 means the pose is in equilibrium; > 0 that it cannot be
    (the part must move). Independent of the energy curve and its grid."""
    from scipy.optimize import nnls

    hull = np.asarray(hull, dtype=float)
    a = flush_alpha(hull, edge, palm, phi)
    ca, sa = math.cos(a), math.sin(a)
    rel = (hull - np.asarray(cg, dtype=float)) @ np.array([[ca, sa], [-sa, ca]])
    n_l = np.array([math.cos(phi / 2.0), math.sin(phi / 2.0)])
    n_r = np.array([-math.cos(phi / 2.0), math.sin(phi / 2.0)])
    s_l, s_r = -(rel @ n_l).min(), -(rel @ n_r).min()
    tol = 1e-9 * float(np.abs(rel).max())
    cols = []
    for n, s in ((n_l, s_l), (n_r, s_r)):
        for r in rel[np.abs(rel @ n + s) < tol]:
            cols.append([n[0], n[1], r[0] * n[1] - r[1] * n[0]])
    A = np.array(cols).T
    up = np.array([math.sin(beta), math.cos(beta), 0.0])  # contact forces must cancel gravity
    _, res = nnls(A, up)
    return float(res)
