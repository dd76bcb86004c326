"""Reading an STL solid (trimesh) and the planar part of each resting face
(plancc part import).

Thesis §8.1: a 3-D part lying on one of its faces on a horizontal support
is a planar problem. The faces it can lie on are the facets of its convex
hull (coplanar hull triangles merged); one is stable when the centre of
mass projects strictly inside it. The planar part on face F is the solid's
projection onto F's plane (its outline, and the holes that go right through
in that direction), seen from above; its CG is the solid's CG projected,
its ρ the solid's radius of gyration about the axis through the CG normal
to F (uniform density): not the outline's, which would treat the part as
a lamina of uniform thickness.

The mesh must be one closed solid: every edge in exactly two triangles, the
triangles consistently oriented. Facets are numbered as in the file from 0,
resting faces by decreasing area from 0. STL has no units: mm unless
--units says otherwise.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
import shapely

from plancc.errors import PartError
from plancc.formats.cad.contours import read_bytes


@dataclass(frozen=True, eq=False)
class RestingFace:
    """A facet of the convex hull: outward unit `normal`, `area`, the CG's
    `height` above it, whether the CG projects inside it, the (u, v) axes of
    the part's plane seen from above (y of the part is v) and the size of
    the outline it gives (its bounding box, width x height)."""

    index: int
    normal: np.ndarray
    area: float
    height: float
    stable: bool
    axes: np.ndarray
    extent: tuple[float, float]


@dataclass(frozen=True, eq=False)
class Solid:
    vertices: np.ndarray
    triangles: np.ndarray
    volume: float
    cg: np.ndarray
    inertia: np.ndarray          # about the CG, density 1 (mass = volume)
    faces: tuple[RestingFace, ...]
    units: str
    note: str

    @property
    def default_face(self) -> int:
        """The stable face with the lowest CG (ties: the larger face, the lower index)."""
        stable = [f for f in self.faces if f.stable]
        return min(stable, key=lambda f: (round(f.height / self.size, 9), -f.area, f.index)).index

    @property
    def size(self) -> float:
        return float(np.max(np.ptp(self.vertices, axis=0)))


@dataclass(frozen=True, eq=False)
class Resting:
    """The planar part of `face`: outline and holes (n x 2), CG and ρ."""

    face: RestingFace
    outline: np.ndarray
    holes: tuple[np.ndarray, ...]
    cg: np.ndarray
    rho: float


def _load(data: bytes, source: str):
    import trimesh

    try:
        mesh = trimesh.load(io.BytesIO(data), file_type="stl", force="mesh", process=False)
    except Exception as e:   # trimesh's parsers raise many kinds
        raise PartError(source, "(file)", f"not a readable STL file: {type(e).__name__}: {e}") from None
    faces = getattr(mesh, "faces", None)
    if faces is None or len(faces) == 0:
        raise PartError(source, "(file)", "no triangles: an empty or non-STL file")
    # one vertex per corner in the file: merge equal corners (the facet order stays)
    return trimesh.Trimesh(vertices=np.asarray(mesh.vertices, dtype=float), faces=np.asarray(mesh.faces),
                           process=True)


def _check_closed(mesh, source: str) -> None:
    """Every edge in exactly two triangles, in opposite directions."""
    f = np.asarray(mesh.faces)
    directed = f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    undirected = np.sort(directed, axis=1)
    keys, inverse, counts = np.unique(undirected, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    bad = np.flatnonzero(counts[inverse] != 2)
    v = mesh.vertices
    if len(bad):
        e = bad[0]
        a, b = directed[e]
        n = counts[inverse[e]]
        raise PartError(source, f"facet {e // 3}",
                        f"its edge {fmt3(v[a])}-{fmt3(v[b])} belongs to {n} triangle{'s' if n > 1 else ''}, "
                        "not 2: the mesh is not a closed (watertight) solid")
    _, d_inv, d_counts = np.unique(directed, axis=0, return_inverse=True, return_counts=True)
    d_inv = d_inv.reshape(-1)
    twice = np.flatnonzero(d_counts[d_inv] > 1)
    if len(twice):
        # two facets run along their common edge the same way: one is turned over
        e = twice[0]
        other = next(int(k) for k in twice if d_inv[k] == d_inv[e] and k != e)
        raise PartError(source, f"facets {e // 3} and {other // 3}",
                        "are turned opposite ways (their common edge runs the same direction in both): the "
                        "triangles are not consistently oriented")
    bodies = int(mesh.body_count)
    if bodies > 1:
        raise PartError(source, "(solid)", f"the file holds {bodies} separate solids; a part is one")


def fmt3(p) -> str:
    return f"({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g})"


def face_axes(normal: np.ndarray) -> np.ndarray:
    """(u, v), the part's x and y axes in the plane of a face with outward
    `normal`, seen from above (u x v = -normal, the upward direction): u is
    the first of x, y, z not close to the normal, made perpendicular to it.
    A face whose normal is -z gives u = x, v = y."""
    up = -normal
    for axis in np.eye(3):
        if abs(axis @ normal) < 0.9:
            u = axis - (axis @ normal) * normal
            u /= np.linalg.norm(u)
            return np.array([u, np.cross(up, u)])
    raise AssertionError("unreachable: some axis is at most 0.58 along a unit normal")


def _faces(v: np.ndarray, cg: np.ndarray, tol: float) -> tuple[RestingFace, ...]:
    """The facets of the convex hull of `v`, coplanar triangles merged."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(v)
    simplices, eq = hull.simplices, hull.equations
    tri = v[simplices]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    group = -np.ones(len(simplices), dtype=int)
    groups = []
    # grow each facet from its largest triangle, taking every neighbour whose
    # corners lie within tol of the seed's plane (not of the neighbour's: a
    # finely tessellated curve must not merge into one face)
    for seed in np.argsort(-areas, kind="stable"):
        if group[seed] >= 0:
            continue
        g = len(groups)
        normal, offset = eq[seed, :3], eq[seed, 3]
        members, todo = [], [int(seed)]
        group[seed] = g
        while todo:
            s = todo.pop()
            members.append(s)
            for nb in hull.neighbors[s]:
                if group[nb] < 0 and np.all(np.abs(v[simplices[nb]] @ normal + offset) <= tol):
                    group[nb] = g
                    todo.append(int(nb))
        groups.append((normal / np.linalg.norm(normal), offset, members))
    size = float(np.max(np.ptp(v, axis=0)))
    faces = []
    for normal, offset, members in groups:
        axes = face_axes(normal)
        corners = np.unique(simplices[members].reshape(-1))
        poly = shapely.MultiPoint(v[corners] @ axes.T).convex_hull
        c2 = shapely.Point(cg @ axes.T)
        stable = bool(poly.contains(c2) and poly.exterior.distance(c2) > 1e-9 * size)
        proj = v @ axes.T
        ext = tuple(float(x) for x in np.ptp(proj, axis=0))
        faces.append((float(areas[members].sum()), float(-(cg @ normal + offset)), stable, normal, axes, ext))
    faces.sort(key=lambda f: (-round(f[0] / size ** 2, 9), round(f[1] / size, 9), *np.round(f[3], 9)))
    return tuple(RestingFace(i, f[3], f[0], f[1], f[2], f[4], f[5]) for i, f in enumerate(faces))


def read_stl(path, source: str, *, units: str | None, tolerance: float) -> Solid:
    """The closed solid in the file, its mass properties and resting faces.
    `tolerance` (in the part's units) decides which hull triangles are one face."""
    data = read_bytes(path, source)
    mesh = _load(data, source)
    _check_closed(mesh, source)
    volume = float(mesh.volume)
    size = float(np.max(np.ptp(mesh.vertices, axis=0)))
    if abs(volume) <= 1e-12 * size ** 3:
        raise PartError(source, "(solid)", "the solid has no volume (flat or degenerate triangles)")
    if volume < 0:   # every triangle turned inward: the same solid, turned out
        mesh.invert()
        volume = float(mesh.volume)
    cg = np.asarray(mesh.center_mass, dtype=float)
    inertia = np.asarray(mesh.moment_inertia, dtype=float)
    v = np.asarray(mesh.vertices, dtype=float)
    unit = units or "mm"
    note = f"{unit} from --units (STL has no units)" if units else "mm assumed (STL has no units)"
    return Solid(v, np.asarray(mesh.faces), volume, cg, inertia, _faces(v, cg, tolerance), unit, note)


def rest_on(solid: Solid, index: int, tolerance: float, source: str) -> Resting:
    """The planar part of the solid lying on face `index` (thesis §8.1)."""
    from plancc.formats.cad.contours import merge_collinear

    if not 0 <= index < len(solid.faces):
        raise PartError(source, "--face", f"{index} names no face: the convex hull has {len(solid.faces)} "
                                          f"(0..{len(solid.faces) - 1}, by decreasing area)")
    face = solid.faces[index]
    if not face.stable:
        stable = ", ".join(str(f.index) for f in solid.faces if f.stable)
        raise PartError(source, f"face {index}", f"the centre of mass does not project inside it, so the part "
                                                 f"tips off it; the stable faces are {stable}")
    tri = solid.vertices[solid.triangles] @ face.axes.T            # (n, 3, 2)
    polys = shapely.polygons(tri)
    size = solid.size
    keep = shapely.area(polys) > 1e-12 * size * size              # edge-on triangles add nothing
    shadow = shapely.union_all(polys[keep])
    if shadow.geom_type != "Polygon":
        pieces = len(getattr(shadow, "geoms", []))
        raise PartError(source, f"face {index}", f"the projection falls apart into {pieces} pieces: the file holds "
                                                 "several separate solids")
    ring = np.asarray(shadow.exterior.coords)[:-1]
    holes = tuple(merge_collinear(np.asarray(r.coords)[:-1], tolerance) for r in shadow.interiors
                  if shapely.Polygon(r).area > tolerance * tolerance)
    n = face.normal
    rho = float(np.sqrt(n @ solid.inertia @ n / solid.volume))
    return Resting(face, merge_collinear(ring, tolerance), holes, solid.cg @ face.axes.T, rho)
