"""Plane geometry of a part: polygon mass properties, convex hull, edge
numbering and the resting frame.

Pure functions of numpy arrays. Conventions (docs/mechanics.md, "Part"):
hull vertices v_0..v_{N-1} counterclockwise, edge e_i runs from v_i to
v_{i+1}; when e_i rests on a horizontal palm, v_i is its left end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Relative tolerance for geometric predicates: lengths are compared against
# REL_TOL times the part's size (the largest CG-to-vertex distance).
REL_TOL = 1e-9


def signed_area(poly: np.ndarray) -> float:
    """Shoelace area, positive for a counterclockwise outline."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_centroid(poly: np.ndarray) -> np.ndarray:
    """Centroid of the uniform lamina bounded by a simple polygon (either winding).

    Thesis §2.1: the CG is the origin of the part's frame. Computed about the
    first vertex to keep the sums well conditioned far from the origin.
    """
    p = poly - poly[0]
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6.0 * a)
    cy = ((y + yn) * cross).sum() / (6.0 * a)
    return np.array([cx, cy]) + poly[0]


def polygon_gyration_sq(poly: np.ndarray, about: np.ndarray) -> float:
    """Squared radius of gyration rho^2 = J/A of the uniform lamina about `about`.

    Thesis §2.1: m*rho^2 is the moment of inertia about the CG. J is the polar
    second moment of area (the standard polygon formula), taken about `about`.
    """
    p = poly - about
    x, y = p[:, 0], p[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * cross.sum()
    jx = (cross * (y * y + y * yn + yn * yn)).sum() / 12.0
    jy = (cross * (x * x + x * xn + xn * xn)).sum() / 12.0
    return float((jx + jy) / a)


def convex_hull(points: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the convex hull of `points`, counterclockwise, no collinear vertices.

    Thesis §3.1: only the convex hull touches flat palms. Andrew's monotone
    chain; a point within `tol` of the line through its neighbours is dropped,
    so a hull edge is one flat side of the part however many input vertices
    lie on it.
    """
    order = np.lexsort((points[:, 1], points[:, 0]))
    # Drop exact duplicates so they cannot produce zero-length edges.
    keep = [order[0]]
    for i in order[1:]:
        if np.any(np.abs(points[i] - points[keep[-1]]) > 0):
            keep.append(i)
    if len(keep) < 3:
        return np.array(keep, dtype=int)

    def half(idx):
        chain: list[int] = []
        for i in idx:
            while len(chain) >= 2:
                a, b = points[chain[-2]], points[chain[-1]]
                c = points[i]
                cross = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
                base = np.hypot(c[0] - a[0], c[1] - a[1])
                # Keep b only if it lies strictly left of a->c by more than tol.
                if cross <= tol * base:
                    chain.pop()
                else:
                    break
            chain.append(i)
        return chain

    lower = half(keep)
    upper = half(keep[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=int)


def outward_normal_angles(hull: np.ndarray) -> np.ndarray:
    """Angle (rad, in (-pi, pi]) of each hull edge's outward normal."""
    d = np.roll(hull, -1, axis=0) - hull
    # Counterclockwise hull: the outward normal is the edge direction turned clockwise.
    return np.arctan2(-d[:, 0], d[:, 1])


def starting_edge(hull: np.ndarray) -> int:
    """Index of the hull edge that is numbered e_0.

    Rule (docs/part-format.md): e_0 is the edge the part rests on as drawn,
    i.e. the edge whose outward normal points straight down (-y) or, if none
    does, the first edge counterclockwise after straight down.
    """
    a = outward_normal_angles(hull)
    off = np.mod(a + np.pi / 2.0, 2.0 * np.pi)
    off[off > 2.0 * np.pi - 1e-9] = 0.0
    return int(np.argmin(off))


def rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def resting_frame(hull: np.ndarray, cg: np.ndarray, edge: int) -> np.ndarray:
    """Vectors from the CG to every hull vertex with edge `edge` horizontal at the bottom.

    This is the frame of Lemma 9 (thesis §3.3, §7.3): the part rests on e_edge
    on a horizontal palm, CG at the origin, so e_edge runs left to right below
    the CG. Row k is v_k - CG (not re-indexed).
    """
    n = len(hull)
    d = hull[(edge + 1) % n] - hull[edge]
    return (hull - cg) @ rotation(-np.arctan2(d[1], d[0])).T


def mirror_indices(n: int) -> np.ndarray:
    """Vertex map of the mirror image (x -> -x) of an N-gon, kept counterclockwise.

    Mirrored vertex m is the image of original vertex (-m) mod N; mirrored edge
    m is the image of original edge (-m-1) mod N (see mirror_edge).
    """
    return (-np.arange(n)) % n


def mirror_edge(n: int, edge: int) -> int:
    """Edge index in the mirrored part of original edge `edge` (an involution)."""
    return (-edge - 1) % n


@dataclass(frozen=True, eq=False)
class PartGeometry:
    """What the mechanics need of a part: its hull, CG and radius of gyration.

    `hull` is counterclockwise in the input's coordinates, starting with the
    vertex v_0 of edge e_0 (starting_edge). `hull_index[k]` is the index of
    v_k in the input outline.
    """

    hull: np.ndarray
    hull_index: np.ndarray
    cg: np.ndarray
    rho: float
    area: float
    edge_names: tuple[str, ...]

    @property
    def n(self) -> int:
        return len(self.hull)

    @property
    def size(self) -> float:
        """Largest CG-to-hull-vertex distance: the length scale for tolerances."""
        return float(np.max(np.hypot(*(self.hull - self.cg).T)))

    @property
    def tol(self) -> float:
        return REL_TOL * self.size

    def edge_ends(self, edge: int) -> tuple[np.ndarray, np.ndarray]:
        """(left end, right end) of an edge resting on a palm."""
        return self.hull[edge], self.hull[(edge + 1) % self.n]

    def edge_index(self, key: str | int) -> int:
        """Edge by name or index; raises KeyError or IndexError."""
        if isinstance(key, (int, np.integer)):
            if not 0 <= key < self.n:
                raise IndexError(key)
            return int(key)
        return self.edge_names.index(key)

    def mirrored(self) -> "PartGeometry":
        """The mirror image (x -> -x), counterclockwise, vertex m = image of v_(-m).

        Used to get the right-palm mechanics from the left-palm ones.
        """
        idx = mirror_indices(self.n)
        m = np.array([-1.0, 1.0])
        names = tuple(self.edge_names[mirror_edge(self.n, e)] for e in range(self.n))
        return PartGeometry(
            hull=self.hull[idx] * m,
            hull_index=self.hull_index[idx],
            cg=self.cg * m,
            rho=self.rho,
            area=self.area,
            edge_names=names,
        )


def default_edge_names(n: int) -> tuple[str, ...]:
    """a, b, c, ... as in the thesis' figures; e0, e1, ... past 26 edges."""
    if n <= 26:
        return tuple(chr(ord("a") + i) for i in range(n))
    return tuple(f"e{i}" for i in range(n))


def part_geometry(
    vertices: np.ndarray,
    center_of_mass: np.ndarray | None = None,
    radius_of_gyration: float | None = None,
    edge_names: list[str] | tuple[str, ...] | None = None,
) -> PartGeometry:
    """Build the PartGeometry of a simple polygon (either winding).

    Defaults (thesis §2.1): CG = centroid of the uniform lamina, rho = that
    lamina's radius of gyration about the CG. The caller validates the input
    (plancc.formats.partfile); this function assumes a simple polygon of nonzero area.
    """
    v = np.asarray(vertices, dtype=float)
    if signed_area(v) < 0:
        v_ccw = v[::-1]
        back = np.arange(len(v))[::-1]
    else:
        v_ccw = v
        back = np.arange(len(v))
    area = abs(signed_area(v))
    cg = polygon_centroid(v_ccw) if center_of_mass is None else np.asarray(center_of_mass, float)
    if radius_of_gyration is None:
        rho = float(np.sqrt(polygon_gyration_sq(v_ccw, cg)))
    else:
        rho = float(radius_of_gyration)
    size = float(np.max(np.hypot(*(v - cg).T)))
    h_idx = convex_hull(v_ccw, REL_TOL * size)
    hull = v_ccw[h_idx]
    start = starting_edge(hull)
    hull = np.roll(hull, -start, axis=0)
    h_idx = np.roll(h_idx, -start)
    n = len(hull)
    names = tuple(edge_names) if edge_names is not None else default_edge_names(n)
    return PartGeometry(
        hull=hull,
        hull_index=back[h_idx],
        cg=cg,
        rho=rho,
        area=area,
        edge_names=names,
    )
