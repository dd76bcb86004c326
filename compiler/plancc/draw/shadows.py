"""`plancc draw shadows`: the shadows of the equivalence regions in the
(phi, beta) plane, like the thesis' Figures 3.6 and 3.7 (docs/pictures.md).

One small plot per rest state (left-palm states in the top row, right-palm
states below): its shadow {(phi, beta): beta_lo(phi) <= beta <= beta_hi(phi)}
(plancc.mechanics.regions.beta_interval), cut into its vertex-equivalent pieces
(shadow_pieces, Theorem 6; each piece is labelled with the hull vertex that
touches the other palm), inside the triangle |beta| <= (pi - phi)/2 of the
cones that hold a part at all; openings below the rig's tilt range are
greyed. With a plan, its (phi, beta) path (plancc.plan.trajectory.waypoints) is
drawn on every plot, waypoints numbered (0 = loading pose); a waypoint is
filled where the plan's model expects the part possibly in that plot's
state.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from plancc.draw.common import new_figure
from plancc.model.geometry import PartGeometry
from plancc.mechanics.regions import ShadowCache, shadow_pieces
from plancc.model.states import LEFT

PIECE_COLORS = ("#6baed6", "#9ecae1", "#4292c6", "#c6dbef")
MAX_DBETA = math.radians(0.5)  # refine the sampling where beta moves more than this per sample
MAX_REFINE = 10                # ... halving the phi step at most this many times
PHI_EDGE = 1e-6   # the shadows are sampled inside (0, pi): at 0 and pi a cone holds nothing
# ... and just inside each piece: at a cut the far palm is parallel to a hull
# edge, two vertices touch it, and the shadow's boundary jumps there
PIECE_EDGE = 1e-9


class ShadowPolygon(NamedTuple):
    """One vertex-equivalent piece of a shadow (or a part of one, where the
    shadow is empty in between): phi, beta_lo, beta_hi sampled (rad) and the
    polygon (phi, beta) going up the upper edge and back along the lower one."""

    state: object
    contact_vertex: int
    phi: np.ndarray
    beta_lo: np.ndarray
    beta_hi: np.ndarray

    @property
    def polygon(self) -> np.ndarray:
        return np.vstack([np.column_stack([self.phi, self.beta_hi]),
                          np.column_stack([self.phi[::-1], self.beta_lo[::-1]])])


def shadow_polygons(geom: PartGeometry, state, step: float = math.radians(0.5),
                    cache: ShadowCache | None = None) -> list[ShadowPolygon]:
    """The shadow of `state` as polygons, one per vertex-equivalent piece
    (split where the shadow is empty), sampled at most `step` apart in phi,
    at every piece's ends, and more densely where a boundary is steep (at
    most MAX_DBETA of beta between samples, down to step / 2^MAX_REFINE)."""
    cache = ShadowCache(geom) if cache is None else cache
    out = []
    for p in shadow_pieces(geom, state):
        lo, hi = max(p.phi_lo + PIECE_EDGE, PHI_EDGE), min(p.phi_hi - PIECE_EDGE, math.pi - PHI_EDGE)
        if hi <= lo:
            continue
        n = max(2, int(math.ceil((hi - lo) / step)) + 1)
        run: list[tuple[float, float, float]] = []
        prev = None
        for phi in np.linspace(lo, hi, n):
            got = cache.interval(state, float(phi))
            if got is None:
                if len(run) > 1:
                    out.append(_polygon(state, p.contact_vertex, run))
                run, prev = [], None
                continue
            cur = (float(phi), got[0], got[1])
            if prev is not None:
                run += _refine(cache, state, prev, cur, MAX_REFINE)
            run.append(cur)
            prev = cur
        if len(run) > 1:
            out.append(_polygon(state, p.contact_vertex, run))
    return out


def _refine(cache: ShadowCache, state, a, b, depth: int) -> list:
    """Samples strictly between a and b (phi, beta_lo, beta_hi) where the
    boundary turns faster than MAX_DBETA per sample (steep flanks of a shadow)."""
    if depth <= 0 or (abs(b[1] - a[1]) <= MAX_DBETA and abs(b[2] - a[2]) <= MAX_DBETA):
        return []
    phi = 0.5 * (a[0] + b[0])
    got = cache.interval(state, phi)
    if got is None:
        return []
    m = (phi, got[0], got[1])
    return _refine(cache, state, a, m, depth - 1) + [m] + _refine(cache, state, m, b, depth - 1)


def _polygon(state, vertex: int, run) -> ShadowPolygon:
    a = np.array(run)
    return ShadowPolygon(state, vertex, a[:, 0], a[:, 1], a[:, 2])


def shadows_figure(geom: PartGeometry, states, tilt_phi_lo: float, title: str = "",
                   waypoints=None, expected=None):
    """The figure of `plancc draw shadows`. `waypoints`: rows (phi, beta) of a
    plan (plancc.plan.trajectory.waypoints) or None; `expected`: per waypoint the
    set of states the plan's model expects there (or None)."""
    from matplotlib.patches import Polygon

    states = sorted(states, key=lambda s: (s.palm != LEFT, s.edge))
    rows_of = [[s for s in states if s.palm == LEFT], [s for s in states if s.palm != LEFT]]
    rows_of = [r for r in rows_of if r]
    cols = max(len(r) for r in rows_of)
    fig = new_figure(2.9 * cols + 0.4, 2.7 * len(rows_of) + (0.4 if title else 0.0))
    cache = ShadowCache(geom)
    names = geom.edge_names
    deg = np.degrees
    axes = []
    for r, row in enumerate(rows_of):
        for c, s in enumerate(row):
            ax = fig.add_subplot(len(rows_of), cols, r * cols + c + 1)
            axes.append(ax)
            ax.fill_between([0.0, math.degrees(tilt_phi_lo)], -95, 95, color="#eeeeee", zorder=0, lw=0)
            ax.plot([0, 180, 0], [90, 0, -90], color="#999999", lw=0.8, zorder=1)
            for k, poly in enumerate(shadow_polygons(geom, s, cache=cache)):
                ax.add_patch(Polygon(deg(poly.polygon), closed=True, zorder=2, lw=0.6,
                                     facecolor=PIECE_COLORS[k % len(PIECE_COLORS)], edgecolor="#08519c"))
                mid = len(poly.phi) // 2
                if poly.phi[-1] - poly.phi[0] > math.radians(12):
                    ax.text(deg(poly.phi[mid]), deg(0.5 * (poly.beta_lo[mid] + poly.beta_hi[mid])),
                            f"v{poly.contact_vertex}", fontsize=6, ha="center", va="center",
                            color="#08306b", zorder=3)
            if waypoints is not None:
                w = deg(np.asarray(waypoints, dtype=float))
                ax.plot(w[:, 0], w[:, 1], color="#d62728", lw=0.9, zorder=4)
                for j, (x, y) in enumerate(w):
                    here = expected is not None and s in expected[j]
                    ax.plot([x], [y], marker="o", ms=3.5, zorder=5, color="#d62728",
                            mfc="#d62728" if here else "white", mew=0.8)
                    ax.text(x + 1.5, y + 2.0, str(j), fontsize=5, color="#a50f15", zorder=6)
            ax.set_xlim(0, 180)
            ax.set_ylim(-92, 92)
            ax.set_xticks([0, 45, 90, 135, 180])
            ax.set_yticks([-90, -45, 0, 45, 90])
            ax.tick_params(labelsize=6)
            ax.set_title(s.label(names), fontsize=9)
            if c == 0:
                ax.set_ylabel("β (deg)", fontsize=7)
            if r == len(rows_of) - 1:
                ax.set_xlabel("φ (deg)", fontsize=7)
            ax.grid(True, lw=0.3, alpha=0.5)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
