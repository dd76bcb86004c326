"""What every picture shares: the output format, figures without pyplot, the
palms at (psi_L, psi_R) and the part at a pose (docs/pictures.md).

Poses follow the simulator's trace convention (docs/simulation.md, "Interface"):
a pose is (x, y, theta) and a point p of the part file's frame is drawn at
R(theta) @ (p - geom.cg) + (x, y), world frame (hinge at the origin,
gravity -y, the part's units).
"""

from __future__ import annotations

import math
import os
from typing import NamedTuple

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from plancc.errors import ArgumentError
from plancc.model.geometry import PartGeometry, rotation
from plancc.model.states import LEFT, State

# output file extension -> matplotlib format
FORMATS = {".svg": "svg", ".png": "png"}
DPI = 110

PALM_COLOR = "#444444"
PART_FACE = "#9ecae1"
PART_EDGE = "#08519c"
CG_COLOR = "#d62728"


def picture_format(path: str) -> str:
    """'svg' or 'png' from the file's extension (any case); ArgumentError otherwise."""
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in FORMATS:
        shown = f"'{ext}'" if ext else "none"
        raise ArgumentError(str(path), "", f"unknown picture format (extension {shown}): "
                                           f"use {' or '.join(FORMATS)}")
    return FORMATS[ext]


def new_figure(width: float, height: float) -> Figure:
    """A figure with an Agg canvas, not registered with pyplot (no GUI, no global state)."""
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str) -> None:
    """Write `fig` as SVG or PNG by the extension of `path`. Text stays text in
    SVG; no dates or software names are embedded, so the same picture gives
    the same file. A write error is an ArgumentError naming the file."""
    fmt = picture_format(path)
    meta = {"Date": None} if fmt == "svg" else {"Software": None}
    try:
        with rc_context({"svg.fonttype": "none", "svg.hashsalt": "plancc"}):
            fig.savefig(path, format=fmt, metadata=meta, dpi=DPI)
    except OSError as e:
        raise ArgumentError.cannot_write(path, e) from None


class Pose(NamedTuple):
    """Where the part is: its CG at (x, y) and its rotation theta (rad)."""

    x: float
    y: float
    theta: float


def place(points, geom: PartGeometry, pose) -> np.ndarray:
    """Points of the part file's frame at `pose`: R(theta) @ (p - cg) + (x, y)."""
    p = np.asarray(points, dtype=float)
    x, y, theta = pose
    return (p - geom.cg) @ rotation(float(theta)).T + np.array([float(x), float(y)])


def palm_direction(psi: float) -> np.ndarray:
    return np.array([math.cos(psi), math.sin(psi)])


def rest_pose(geom: PartGeometry, state: State, psi_left: float, psi_right: float,
              hinge_gap: float = 0.0) -> Pose:
    """The pose of the part resting on the edge of `state` on its palm, with
    the palms at (psi_left, psi_right), slid along its palm towards the hinge
    until its hull touches the other palm (the thesis' frictionless picture:
    the part slides into the corner as soon as its palm tilts towards the
    hinge) or its edge reaches the palm's inner end (hinge_gap / 2).

    The edge's left end v_e is the end farther from the hinge on the left
    palm and the nearer one on the right palm (docs/mechanics.md).
    """
    n = geom.n
    a, b = geom.hull[state.edge], geom.hull[(state.edge + 1) % n]
    edge_angle = math.atan2(b[1] - a[1], b[0] - a[0])
    if state.palm == LEFT:
        psi, psi_other = psi_left, psi_right
        theta = psi - math.pi - edge_angle
        inward = np.array([math.sin(psi), -math.cos(psi)])
    else:
        psi, psi_other = psi_right, psi_left
        theta = psi - edge_angle
        inward = np.array([-math.sin(psi), math.cos(psi)])
    u = palm_direction(psi)
    # the part with its edge on the palm's line, CG above the hinge's foot
    body = (geom.hull - geom.cg) @ rotation(theta).T
    h = -float(np.min(body @ inward))  # CG height above the palm line
    body = body + h * inward
    edge_pts = body[[state.edge, (state.edge + 1) % n]] @ u
    s = hinge_gap / 2.0 - float(np.min(edge_pts))
    # Stay inside the other palm: with g(p) = cross(p, u_other) and
    # k = cross(u, u_other), the inside is sign(k) * g >= 0 (the resting
    # palm's own ray is inside), and sliding by s along u adds s * k to g.
    uo = palm_direction(psi_other)
    g = body[:, 0] * uo[1] - body[:, 1] * uo[0]
    k = u[0] * uo[1] - u[1] * uo[0]
    if abs(k) > 1e-12:
        s = max(s, -float(np.min(math.copysign(1.0, k) * g)) / abs(k))
    cg = h * inward + s * u
    return Pose(float(cg[0]), float(cg[1]), theta)


def draw_palms(ax, psi_left: float, psi_right: float, length: float, hinge_gap: float = 0.0,
               **style) -> None:
    """The two palms as thick segments from hinge_gap/2 to `length` along their rays, and the hinge."""
    kw = {"color": PALM_COLOR, "lw": 3.0, "solid_capstyle": "butt", "zorder": 3}
    kw.update(style)
    for psi in (psi_left, psi_right):
        u = palm_direction(psi)
        p0, p1 = u * hinge_gap / 2.0, u * length
        ax.plot([p0[0], p1[0]], [p0[1], p1[1]], **kw)
    ax.plot([0.0], [0.0], marker="o", ms=3, color=kw["color"], zorder=4)


def draw_part(ax, geom: PartGeometry, pose, outline=None, *, alpha: float = 1.0,
              face: str = PART_FACE, edge: str = PART_EDGE, linestyle: str = "-",
              cg: bool = True, zorder: int = 5):
    """The part at `pose`: its outline (the part file's vertices; the hull if
    not given) filled, and its CG. Returns the polygon patch."""
    from matplotlib.patches import Polygon

    pts = place(geom.hull if outline is None else outline, geom, pose)
    patch = Polygon(pts, closed=True, facecolor=face, edgecolor=edge, lw=1.2, alpha=alpha,
                    linestyle=linestyle, zorder=zorder)
    ax.add_patch(patch)
    if cg:
        ax.plot([pose[0]], [pose[1]], marker="+", ms=6, mew=1.2, color=CG_COLOR, alpha=alpha,
                zorder=zorder + 1)
    return patch


def display_length(geom: PartGeometry, palm_length: float, factor: float = 3.0) -> float:
    """How much of each palm to draw: `factor` times the part's size (largest
    CG-to-vertex distance), at most the rig's palm length."""
    return min(float(palm_length), factor * 2.0 * geom.size)
