"""Static stability of a part resting on one edge of its hull (thesis §3.2,
Definition 3.4; §4.2 for h and w).

Pure functions of a PartGeometry.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from plancc.model.geometry import PartGeometry


class EdgeSupport(NamedTuple):
    """Per hull edge, arrays of length N.

    h: distance from the CG to the edge's line (thesis §4.2).
    w_left, w_right: signed distances from the CG's perpendicular foot to the
      left and right end of the edge as it rests on a palm; both positive for
      a stable edge, one negative when the foot falls outside the edge.
    stable: the foot lies strictly inside the edge (Definition 3.4).
    """

    h: np.ndarray
    w_left: np.ndarray
    w_right: np.ndarray
    stable: np.ndarray


def edge_support(geom: PartGeometry) -> EdgeSupport:
    """h, w_left, w_right and stability of every hull edge (thesis §3.2, §4.2)."""
    a = geom.hull
    b = np.roll(a, -1, axis=0)
    d = b - a
    length = np.hypot(d[:, 0], d[:, 1])
    t = d / length[:, None]
    rel = geom.cg - a
    s = rel[:, 0] * t[:, 0] + rel[:, 1] * t[:, 1]  # foot position along the edge
    h = t[:, 0] * rel[:, 1] - t[:, 1] * rel[:, 0]  # CG is left of a ccw edge
    w_left = s
    w_right = length - s
    tol = geom.tol
    stable = (w_left > tol) & (w_right > tol)
    return EdgeSupport(h=h, w_left=w_left, w_right=w_right, stable=stable)


def stable_edges(geom: PartGeometry) -> np.ndarray:
    """Indices of the stable edges (thesis Definition 3.4)."""
    return np.flatnonzero(edge_support(geom).stable)


def roll_targets(geom: PartGeometry, support: EdgeSupport | None = None) -> np.ndarray:
    """For every edge, the stable edge the part ends on when put on it on a
    horizontal palm: itself if stable, else it rolls over the vertex on the
    side of the CG's foot to the adjacent edge, and on until a stable edge
    (docs/mechanics.md "Part"; thesis §7.3, the arcs of the circle C_P).

    A foot exactly at a vertex (within tolerance) counts as outside the edge;
    the part rolls over that vertex.
    """
    sup = edge_support(geom) if support is None else support
    n = geom.n
    step = np.where(sup.w_left <= geom.tol, -1, 1)
    target = np.arange(n)
    for e in range(n):
        cur = e
        seen = 0
        while not sup.stable[cur]:
            cur = (cur + step[cur]) % n
            seen += 1
            if seen > n:  # cannot happen for a convex hull with the CG inside
                raise ArithmeticError("no stable edge reached while rolling")
        target[e] = cur
    return target


def next_stable_edge(stable: np.ndarray, edge: int, step: int) -> int:
    """First stable edge after `edge` going in index direction `step` (+1 or -1)."""
    n = len(stable)
    cur = edge
    for _ in range(n):
        cur = (cur + step) % n
        if stable[cur]:
            return cur
    return edge
