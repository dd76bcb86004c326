"""From a drawing's curves to one outline and its holes (plancc part import).

The readers (dxf, svg) turn every entity into pieces: point lists, flattened
so that no chord is farther than the flattening tolerance from the curve
(`arc_points`), each open or closed, labelled for messages ("LINE #2F (layer
0)"). Here open pieces are chained end to end into closed contours (ends
within the tolerance meet), every contour must be simple, no two may cross
or touch, and the nesting decides: the outermost contour is the outline,
the contours directly inside it are holes. `merge_collinear` then drops the
points that lie within the tolerance of a straight side, so a side drawn as
many segments is one side of the part.

Every problem is a PartError naming the file, the entity (or entities) and
the problem, in one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.validation import explain_validity

from plancc.errors import PartError


@dataclass(frozen=True, eq=False)
class Piece:
    """A flattened curve of the drawing: `points` (n x 2) from one end to the other."""

    points: np.ndarray
    closed: bool
    label: str


# millimetres per unit of the part-file units
MM_PER_UNIT = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}


@dataclass(frozen=True, eq=False)
class Drawing:
    """What a reader (dxf, svg) found: the pieces in `units` (a part-file unit),
    flattened to `flatten_tol` (in those units), and notes for the part's
    description ("mm from $INSUNITS", "layer CUT")."""

    pieces: list[Piece]
    units: str
    flatten_tol: float
    notes: tuple[str, ...]


def read_bytes(path, source: str) -> bytes:
    """The file's bytes; a missing, unreadable or empty file is a PartError."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except FileNotFoundError:
        raise PartError(source, "(file)", "no such file") from None
    except IsADirectoryError:
        raise PartError(source, "(file)", "is a directory, not a file") from None
    except PermissionError:
        raise PartError(source, "(file)", "permission denied") from None
    except OSError as e:
        raise PartError(source, "(file)", f"cannot read: {e.strerror or e}") from None
    if not data.strip():
        raise PartError(source, "(file)", "the file is empty")
    return data


@dataclass(frozen=True, eq=False)
class Contour:
    """A closed, simple contour: `ring` (n x 2, not repeating its first point)
    and the labels of the entities it is made of."""

    ring: np.ndarray
    labels: tuple[str, ...]

    @property
    def polygon(self) -> shapely.Polygon:
        return shapely.Polygon(self.ring)

    @property
    def name(self) -> str:
        return entity_list(self.labels)


def entity_list(labels) -> str:
    """'A', 'A and B', 'A, B and C', 'A, B, C and 4 more'."""
    labels = list(dict.fromkeys(labels))
    if len(labels) > 4:
        return f"{', '.join(labels[:3])} and {len(labels) - 3} more"
    if len(labels) == 1:
        return labels[0]
    return f"{', '.join(labels[:-1])} and {labels[-1]}"


def fmt_point(p) -> str:
    return f"({p[0]:.6g}, {p[1]:.6g})"


# ---------------------------------------------------------------- flattening

def arc_points(center, radius: float, start: float, sweep: float, tol: float) -> np.ndarray:
    """Points on a circular arc from angle `start` through `sweep` (rad, signed,
    counterclockwise positive), both ends included, so that every chord lies
    within `tol` of the arc: a chord of angle δ is r (1 - cos δ/2) from it."""
    if radius <= tol:
        step = math.pi / 2
    else:
        step = 2.0 * math.acos(1.0 - tol / radius)
    n = max(1, math.ceil(abs(sweep) / step - 1e-9))
    if abs(abs(sweep) - 2 * math.pi) < 1e-12:
        n = max(n, 4)    # a full circle: at least a square
    t = start + sweep * np.linspace(0.0, 1.0, n + 1)
    return np.column_stack([center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)])


def bulge_points(p, q, bulge: float, tol: float) -> np.ndarray:
    """A polyline segment from p to q with a DXF bulge (tan of a quarter of the
    arc's included angle, positive counterclockwise), flattened; p and q included."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    d = q - p
    chord = math.hypot(*d)
    if bulge == 0.0 or chord == 0.0:
        return np.array([p, q])
    theta = 4.0 * math.atan(bulge)
    left = np.array([-d[1], d[0]]) / chord
    center = 0.5 * (p + q) + left * (0.5 * chord / math.tan(theta / 2.0))
    radius = math.hypot(*(p - center))
    start = math.atan2(p[1] - center[1], p[0] - center[0])
    pts = arc_points(center, radius, start, theta, tol)
    pts[0], pts[-1] = p, q
    return pts


# ---------------------------------------------------------------- chaining

def _clusters(points: np.ndarray, tol: float) -> np.ndarray:
    """Label of each point; points within `tol` of each other share one."""
    from scipy.spatial import cKDTree

    parent = np.arange(len(points))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in cKDTree(points).query_pairs(tol):
        ri, rj = root(i), root(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    return np.array([root(i) for i in range(len(points))])


def _chain(pieces: list[Piece], tol: float, source: str, units: str) -> list[Contour]:
    """Closed contours from open pieces whose ends meet within `tol`."""
    ends = np.array([p.points[k] for p in pieces for k in (0, -1)])
    node = _clusters(ends, tol)
    at: dict[int, list[tuple[int, int]]] = {}
    for e, n in enumerate(node):
        at.setdefault(int(n), []).append((e // 2, e % 2))
    for n, here in sorted(at.items()):
        if len(here) == 1:
            k, end = here[0]
            raise PartError(source, pieces[k].label,
                            f"its {'start' if end == 0 else 'end'} {fmt_point(ends[2 * k + end])} meets no other "
                            f"entity's end within {tol:.3g} {units}: the contour is open")
        if len(here) > 2:
            names = entity_list(pieces[k].label for k, _ in here)
            raise PartError(source, names, f"meet at {fmt_point(ends[n])}: {len(here)} ends at one point, "
                                           "so the contours branch there (a contour passes a point once)")
    used = [False] * len(pieces)
    out = []
    for first in range(len(pieces)):
        if used[first]:
            continue
        k, forward = first, True
        start_node = node[2 * first]
        rings, labels = [], []
        while True:
            used[k] = True
            pts = pieces[k].points if forward else pieces[k].points[::-1]
            rings.append(pts[:-1])
            labels.append(pieces[k].label)
            end_node = node[2 * k + (1 if forward else 0)]
            if end_node == start_node:
                break
            (k2, e2), = [(j, e) for j, e in at[int(end_node)] if (j, e) != (k, 1 if forward else 0)]
            k, forward = k2, e2 == 0
        out.append(Contour(np.vstack(rings), tuple(labels)))
    return out


def _clean(ring: np.ndarray) -> np.ndarray:
    """Drop points equal to the one before (cyclically) up to rounding."""
    span = float(np.max(np.ptp(ring, axis=0))) if len(ring) else 0.0
    step = np.hypot(*(ring - np.roll(ring, 1, axis=0)).T)
    keep = step > 1e-12 * max(span, 1e-300)
    return ring[keep] if keep.any() else ring[:1]


def _checked(c: Contour, source: str) -> Contour:
    ring = _clean(c.ring)
    if len(ring) < 3:
        raise PartError(source, c.name, "the contour encloses no area")
    if not shapely.LinearRing(ring).is_simple:
        why = explain_validity(shapely.Polygon(ring))
        where = ""
        if "[" in why:
            xy = why[why.index("[") + 1:why.index("]")].split()
            where = f" near {fmt_point([float(v) for v in xy[:2]])}"
        raise PartError(source, c.name, f"the contour crosses or touches itself{where}")
    if abs(shapely.Polygon(ring).area) <= 1e-18 * max(np.ptp(ring, axis=0).max(), 1e-300) ** 2:
        raise PartError(source, c.name, "the contour encloses no area")
    return Contour(ring, c.labels)


def closed_contours(pieces: list[Piece], tol: float, source: str, units: str = "") -> list[Contour]:
    """Every closed contour of a drawing: its closed pieces, and its open pieces
    chained end to end (ends within `tol` meet). Each contour is simple."""
    closed, open_ = [], []
    for p in pieces:
        if len(p.points) < 2:
            continue
        gap = math.hypot(*(p.points[-1] - p.points[0]))
        length = float(np.sum(np.hypot(*np.diff(p.points, axis=0).T)))
        if p.closed or (gap <= tol and length > 2 * tol):
            closed.append(Contour(p.points[:-1] if gap <= tol else p.points, (p.label,)))
        elif length > tol:
            open_.append(p)
    if open_:
        closed += _chain(open_, tol, source, units)
    return [_checked(c, source) for c in closed]


# ---------------------------------------------------------------- nesting

@dataclass(frozen=True, eq=False)
class Outline:
    """The outline and its holes, and what was chosen among several outlines."""

    outline: Contour
    holes: tuple[Contour, ...]
    outlines: int       # how many separate outlines the drawing has
    picked: int | None


def outline_and_holes(contours: list[Contour], pick: int | None, source: str,
                      pick_option: str = "--pick") -> Outline:
    """The outermost contour is the outline, the contours directly inside it its
    holes. Contours that cross or touch, an island inside a hole, several
    separate outlines without `pick` (their index by decreasing area) are errors."""
    if not contours:
        raise PartError(source, "(drawing)", "no closed contour in the drawing")
    contours = sorted(contours, key=lambda c: -c.polygon.area)
    polys = [c.polygon for c in contours]
    for p in polys:
        shapely.prepare(p)
    inside: list[list[int]] = [[] for _ in contours]   # inside[j]: the contours that contain j
    for i in range(len(contours)):
        for j in range(i + 1, len(contours)):
            if polys[i].boundary.intersects(polys[j].boundary):
                meet = shapely.intersection(polys[i].boundary, polys[j].boundary)
                where = fmt_point(shapely.get_coordinates(meet)[0])
                raise PartError(source, entity_list([contours[i].name, contours[j].name]),
                                f"the contours cross, touch or overlap each other (at {where})")
            if polys[i].contains(polys[j]):
                inside[j].append(i)
    outers = [i for i in range(len(contours)) if not inside[i]]
    if len(outers) > 1 and pick is None:
        listed = "; ".join(f"{n}: {contours[i].name} (area {polys[i].area:.4g})" for n, i in enumerate(outers))
        raise PartError(source, "(drawing)", f"{len(outers)} separate outlines, none inside another ({listed}); "
                                             f"choose one with {pick_option} N")
    if pick is not None and not 0 <= pick < len(outers):
        raise PartError(source, pick_option, f"{pick} picks no outline: the drawing has {len(outers)} "
                                             f"(0..{len(outers) - 1}, by decreasing area)")
    chosen = outers[0 if pick is None else pick]
    holes = []
    for j in range(len(contours)):
        if chosen not in inside[j]:
            continue
        if len(inside[j]) == 1:
            holes.append(contours[j])
        else:
            hole = max(inside[j], key=lambda i: len(inside[i]))
            raise PartError(source, contours[j].name,
                            f"lies inside the hole {contours[hole].name}: an island, a separate piece "
                            "(a part is one piece)")
    return Outline(contours[chosen], tuple(holes), len(outers), pick)


# ---------------------------------------------------------------- simplification

def _within(points: np.ndarray, a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Every point within `tol` of the segment a-b."""
    d = b - a
    L2 = float(d @ d)
    t = np.clip(((points - a) @ d) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(points))
    gap = points - (a + t[:, None] * d)
    return bool(np.all(gap[:, 0] ** 2 + gap[:, 1] ** 2 <= tol * tol))


def merge_collinear(ring: np.ndarray, tol: float) -> np.ndarray:
    """The ring with every point dropped that lies within `tol` of the side
    that replaces it: greedily, from a vertex of the convex hull (the point
    farthest from the mean, which stays), each side runs as far as every point
    it skips stays within `tol` of it. A flattened arc keeps its points (each
    is about 4 x its chord tolerance off the longer chord)."""
    n = len(ring)
    if n <= 3:
        return ring
    start = int(np.argmax(np.hypot(*(ring - ring.mean(axis=0)).T)))
    pts = np.vstack([np.roll(ring, -start, axis=0), ring[start:start + 1]])
    keep = [0]
    i = 0
    while i < n:
        j = i + 1
        while j < n and _within(pts[i + 1:j + 1], pts[i], pts[j + 1], tol):
            j += 1
        keep.append(j)
        i = j
    out = pts[keep[:-1]]
    return out if len(out) >= 3 else ring
