"""An animated GIF of one simulated run (docs/pictures.md): the palms and the
part at every row of a simulator trace (docs/simulation.md, "Interface").

    write_gif(geom, rig, trace, path, fps=25)

`trace` rows are (t, psi_left, psi_right, x, y, theta): the palm angles
(rad) and the part's pose, a point p of the part file's frame being at
R(theta) @ (p - geom.cg) + (x, y) (world frame, hinge at the origin, the
part's units; `rig` in the same units, rig.in_units(part units)). One GIF
frame per row, shown 1/fps s each; every frame carries its t, so no two
consecutive frames are identical (Pillow would merge those). To shorten a
long run, pass every k-th row (trace[::k]) and a matching fps.
"""

from __future__ import annotations

import math

import numpy as np

from plancc.draw.common import new_figure, palm_direction, place
from plancc.draw.common import CG_COLOR, PALM_COLOR, PART_EDGE, PART_FACE
from plancc.errors import ArgumentError
from plancc.model.geometry import PartGeometry
from plancc.model.rig import Rig

TRACE_COLUMNS = ("t", "psi_left", "psi_right", "x", "y", "theta")
MAX_FRAMES = 20_000


def check_trace(trace) -> np.ndarray:
    """The trace as an (n, 6) float array; ValueError if it is not one."""
    a = np.asarray(trace, dtype=float)
    if a.ndim != 2 or a.shape[1] != len(TRACE_COLUMNS) or len(a) == 0:
        raise ValueError(f"a trace has rows {', '.join(TRACE_COLUMNS)}; got an array of shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("the trace holds a NaN or an infinity")
    if len(a) > MAX_FRAMES:
        raise ValueError(f"{len(a)} rows is more than {MAX_FRAMES} frames; pass every k-th row")
    return a


def view_box(geom: PartGeometry, rig: Rig, trace: np.ndarray, outline=None):
    """(palm length drawn, (xmin, xmax), (ymin, ymax)): the palms out to just
    past the farthest the part gets (at least three part sizes, at most the
    rig's palm length), and everything the palms and the part reach."""
    pts = np.asarray(geom.hull if outline is None else outline, dtype=float)
    reach = float(np.max(np.hypot(trace[:, 3], trace[:, 4]))) + geom.size
    length = min(float(rig.palm_length), max(3.0 * geom.size, 1.15 * reach))
    xs, ys = [0.0], [0.0]
    for row in trace:
        for psi in (row[1], row[2]):
            u = palm_direction(psi) * length
            xs.append(u[0])
            ys.append(u[1])
    body = np.vstack([place(pts, geom, (r[3], r[4], r[5])) for r in trace[:: max(1, len(trace) // 400)]]
                     + [place(pts, geom, (trace[-1, 3], trace[-1, 4], trace[-1, 5]))])
    xs += [float(body[:, 0].min()), float(body[:, 0].max())]
    ys += [float(body[:, 1].min()), float(body[:, 1].max())]
    pad = 0.05 * length
    return length, (min(xs) - pad, max(xs) + pad), (min(ys) - pad, max(ys) + pad)


def write_gif(geom: PartGeometry, rig: Rig, trace, path, fps: float = 25.0, *, outline=None,
              title: str | None = None, size_inches: float = 4.0, dpi: int = 80) -> int:
    """Write the run as an animated GIF at `path`, one frame per trace row;
    returns the number of frames. `outline`: the part file's vertices (the
    hull if None). ValueError for a malformed trace or fps; ArgumentError
    (exit code 2 in the CLI) if the file cannot be written."""
    from matplotlib.animation import PillowWriter
    from matplotlib.patches import Polygon

    a = check_trace(trace)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, not {fps!r}")
    pts = np.asarray(geom.hull if outline is None else outline, dtype=float)
    length, xlim, ylim = view_box(geom, rig, a, pts)
    w = xlim[1] - xlim[0]
    h = ylim[1] - ylim[0]
    fig = new_figure(size_inches, max(1.5, size_inches * h / w) + 0.3)
    fig.set_dpi(dpi)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.96 * (1 - 0.3 / fig.get_figheight())))
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.axis("off")
    gap = rig.hinge_gap / 2.0
    palms = [ax.plot([], [], color=PALM_COLOR, lw=3.0, solid_capstyle="butt")[0] for _ in range(2)]
    ax.plot([0.0], [0.0], marker="o", ms=3, color=PALM_COLOR)
    body = Polygon(pts, closed=True, facecolor=PART_FACE, edgecolor=PART_EDGE, lw=1.2, zorder=5)
    ax.add_patch(body)
    cg, = ax.plot([], [], marker="+", ms=6, mew=1.2, color=CG_COLOR, zorder=6)
    label = fig.text(0.03, 0.97, "", fontsize=8, va="top", ha="left", family="monospace")

    def frame(row):
        t, psi_l, psi_r, x, y, theta = row
        for line, psi in zip(palms, (psi_l, psi_r)):
            u = palm_direction(psi)
            line.set_data([u[0] * gap, u[0] * length], [u[1] * gap, u[1] * length])
        body.set_xy(place(pts, geom, (x, y, theta)))
        cg.set_data([x], [y])
        head = f"{title}  " if title else ""
        label.set_text(f"{head}t {t:8.3f} s  ψL {math.degrees(psi_l):6.1f}°  ψR {math.degrees(psi_r):6.1f}°")

    writer = PillowWriter(fps=fps)
    try:
        with writer.saving(fig, str(path), dpi):
            for row in a:
                frame(row)
                writer.grab_frame()
    except OSError as e:
        raise ArgumentError.cannot_write(path, e) from None
    return len(a)


__all__ = ["write_gif", "check_trace", "view_box", "TRACE_COLUMNS"]
