"""`plancc draw part`: the part as the mechanics see it (docs/pictures.md).

The outline of the part file and its holes, its convex hull with every hull
edge labelled by name (stable edges drawn solid, unstable ones dashed, after
plancc.mechanics.stability), the hull vertex indices v_k, the CG and, on each stable
edge, the CG's perpendicular foot.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from plancc.draw.common import CG_COLOR, PART_EDGE, PART_FACE, new_figure
from plancc.model.geometry import PartGeometry
from plancc.mechanics.stability import edge_support, roll_targets

STABLE_COLOR = "#2ca02c"
UNSTABLE_COLOR = "#d62728"


class EdgeLabel(NamedTuple):
    index: int
    name: str
    stable: bool
    rolls_to: int
    ends: tuple           # (left end, right end) as the edge rests on a palm
    foot: tuple | None    # the CG's perpendicular foot, for a stable edge
    label_at: tuple       # where the name goes (outside the hull)


def edge_labels(geom: PartGeometry) -> list[EdgeLabel]:
    """Per hull edge: its name, stability, roll target, ends, foot and label position."""
    sup = edge_support(geom)
    rolls = roll_targets(geom, sup)
    out = []
    off = 0.08 * geom.size
    for i in range(geom.n):
        a, b = geom.edge_ends(i)
        d = b - a
        length = math.hypot(*d)
        t = d / length
        normal = np.array([t[1], -t[0]])  # outward for a counterclockwise hull
        mid = 0.5 * (a + b)
        foot = tuple(a + t * sup.w_left[i]) if sup.stable[i] else None
        out.append(EdgeLabel(i, geom.edge_names[i], bool(sup.stable[i]), int(rolls[i]),
                             (tuple(a), tuple(b)), foot, tuple(mid + off * normal)))
    return out


def part_figure(geom: PartGeometry, outline=None, name: str = "", units: str = "", holes=()):
    """The figure of `plancc draw part`. `outline`: the part file's vertices
    (the hull if None); `holes`: its holes (vertex arrays), drawn white."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Polygon

    fig = new_figure(6.0, 5.6)
    ax = fig.add_subplot(1, 1, 1)
    pts = geom.hull if outline is None else np.asarray(outline, dtype=float)
    ax.add_patch(Polygon(pts, closed=True, facecolor=PART_FACE, edgecolor=PART_EDGE, lw=1.0, zorder=2))
    for hole in holes:
        ax.add_patch(Polygon(np.asarray(hole, dtype=float), closed=True, facecolor="white",
                             edgecolor=PART_EDGE, lw=0.8, zorder=2.2))
    labels = edge_labels(geom)
    for e in labels:
        (ax_, ay), (bx, by) = e.ends
        ax.plot([ax_, bx], [ay, by], color=STABLE_COLOR if e.stable else UNSTABLE_COLOR,
                lw=2.6 if e.stable else 1.6, ls="-" if e.stable else "--", zorder=3)
        text = e.name if e.stable else f"{e.name} (rolls to {geom.edge_names[e.rolls_to]})"
        ax.text(*e.label_at, text, ha="center", va="center", fontsize=11, fontweight="bold",
                color=STABLE_COLOR if e.stable else UNSTABLE_COLOR, zorder=6,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
        if e.foot is not None:
            ax.plot([geom.cg[0], e.foot[0]], [geom.cg[1], e.foot[1]], color="#888888", lw=0.6,
                    ls=":", zorder=2.5)
            ax.plot(*e.foot, marker="|", ms=8, color="#555555", zorder=4)
    off = 0.05 * geom.size
    for k, v in enumerate(geom.hull):
        r = v - geom.cg
        r = r / max(math.hypot(*r), 1e-12)
        ax.plot(*v, marker="o", ms=4, color=PART_EDGE, zorder=5)
        ax.text(v[0] + off * r[0], v[1] + off * r[1], f"v{k}", fontsize=8, color=PART_EDGE,
                ha="left" if r[0] >= 0 else "right", va="bottom" if r[1] >= 0 else "top", zorder=6)
    ax.plot(*geom.cg, marker="+", ms=12, mew=2, color=CG_COLOR, zorder=6)
    ax.text(geom.cg[0] + off, geom.cg[1] + off, f"CG ({geom.cg[0]:.3g}, {geom.cg[1]:.3g})",
            fontsize=8, color=CG_COLOR, zorder=6)
    ax.set_aspect("equal")
    lo = np.min(np.vstack([pts, geom.hull]), axis=0)
    hi = np.max(np.vstack([pts, geom.hull]), axis=0)
    pad = 0.25 * geom.size
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.grid(True, lw=0.3, alpha=0.5)
    if units:
        ax.set_xlabel(f"x ({units})")
        ax.set_ylabel(f"y ({units})")
    n_stable = sum(e.stable for e in labels)
    ax.set_title(f"{name or 'part'}: {geom.n} hull edges, {n_stable} stable", fontsize=11)
    # the legend below the axes: inside, it covered vertex labels
    handles = [Line2D([], [], color=STABLE_COLOR, lw=2.6, label="stable edge"),
               Line2D([], [], color=UNSTABLE_COLOR, lw=1.6, ls="--", label="unstable edge"),
               Line2D([], [], color=CG_COLOR, marker="+", ls="none", ms=10, mew=2, label="CG"),
               Line2D([], [], color="#555555", marker="|", ls="none", ms=8,
                      label="CG's foot on a stable edge")]
    if len(holes):
        handles.append(Polygon([[0, 0]], closed=True, facecolor="white", edgecolor=PART_EDGE, lw=0.8,
                               label=f"hole{'s' if len(holes) > 1 else ''} ({len(holes)})"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0.0, 0.05, 1.0, 1.0))
    return fig
