"""The Box2D world of the simulated rig: the same palms and part as the
pymunk space of plancc.sim.world, built on Box2D (pybox2d) instead of
Chipmunk (docs/simulation.md, "The Box2D engine").

What differs from Chipmunk, and how this module maps the model onto it:

- Units. Box2D is tuned for moving objects of 0.1-10 m (its tolerances are
  fixed lengths: b2_linearSlop 0.005 m, the polygon skin b2_polygonRadius
  0.01 m, restitution only above b2_velocityThreshold 1 m/s). Every length
  of the part's units is multiplied by `scale_of(geom)` = SIZE_M / S, so
  the part's size S (largest CG-to-vertex distance) is SIZE_M = 2 m;
  gravity and velocities are scaled by the same factor, time and angles
  are not. The caller converts back (positions and velocities / scale).
- The skin. Box2D keeps every polygon a skin of b2_polygonRadius around
  its vertices, so each shape here is the model's shape inset by that
  radius: its outer surface is the model's surface (with corners rounded
  by 0.01 m, 0.5 % of S).
- Friction and restitution. Box2D combines the two fixtures' values as
  sqrt(f_a f_b) and max(e_a, e_b) (b2MixFriction, b2MixRestitution), where
  Chipmunk multiplies them: both palms and the part get mu and e, so the
  contact has sqrt(mu mu) = mu and max(e, e) = e exactly.
- More than b2_maxPolygonVertices vertices: the hull is one body of several
  convex fixtures, a fan of the hull from its first vertex; mass 1 and
  moment rho^2 are set on the body (b2MassData), not from the fixtures.
- Sleeping is off (the rest test is the classifier's, plancc.sim.classify).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plancc.model.geometry import PartGeometry, outward_normal_angles
from plancc.model.rig import Rig
from plancc.model.states import LEFT, PALMS, RIGHT
from plancc.sim.world import PALM_THICKNESS

SIZE_M = 2.0          # the part's size S in Box2D's metres
MASS = 1.0            # as in world.py: nothing depends on it

_loaded: dict = {}    # "module": Box2D or None, "missing": why not (imported on first use)


def box2d():
    """The module Box2D (the PyPI package Box2D, pybox2d, in pyproject's
    dependencies), imported on first use so that the other engines never
    load it; None when it cannot be imported (missing() says why)."""
    if "module" not in _loaded:
        try:
            import Box2D
            _loaded.update(module=Box2D, missing=None)
        except ImportError as exc:
            _loaded.update(module=None, missing=f"{type(exc).__name__}: {exc}")
    return _loaded["module"]


def available() -> bool:
    return box2d() is not None


def missing() -> str | None:
    box2d()
    return _loaded["missing"]


def max_vertices() -> int:
    """Box2D's b2_maxPolygonVertices as built (8 in Box2D's own sources, 16 in the pybox2d wheel)."""
    return int(box2d().b2_maxPolygonVertices)


def skin() -> float:
    """Box2D's polygon skin b2_polygonRadius (m)."""
    return float(box2d().b2_polygonRadius)


def scale_of(geom: PartGeometry) -> float:
    """Box2D metres per unit of the part: its size S becomes SIZE_M."""
    return SIZE_M / geom.size


def inset(poly: np.ndarray, r: float) -> np.ndarray:
    """A counterclockwise convex polygon with every edge moved inward by r
    (each vertex where the two moved edges meet). ValueError if an edge
    vanishes or turns over (the polygon is too small for the skin)."""
    p = np.asarray(poly, dtype=float)
    d = np.roll(p, -1, axis=0) - p
    d /= np.hypot(d[:, 0], d[:, 1])[:, None]
    n = np.column_stack([-d[:, 1], d[:, 0]])          # inward (left) normals of a ccw polygon
    n_prev = np.roll(n, 1, axis=0)
    out = p + r * (n_prev + n) / (1.0 + np.sum(n_prev * n, axis=1))[:, None]
    d_out = np.roll(out, -1, axis=0) - out
    if np.any(np.sum(d_out * d, axis=1) <= 0.0):
        raise ValueError(f"the part is too small for Box2D's polygon skin ({r:g} m at the engine's scale)")
    return out


def fan(poly: np.ndarray, max_vertices: int) -> list[np.ndarray]:
    """A convex polygon as convex pieces of at most max_vertices vertices
    each, a fan from vertex 0: (v0, v1 .. v_{m-1}), (v0, v_{m-1} ..), ...;
    together they cover it exactly, and its boundary is theirs."""
    p = np.asarray(poly, dtype=float)
    n = len(p)
    if n <= max_vertices:
        return [p]
    pieces, j = [], 1
    while j < n - 1:
        last = min(j + max_vertices - 2, n - 1)
        pieces.append(p[[0] + list(range(j, last + 1))])
        j = last
    return pieces


@dataclass
class Box2DWorld:
    """The world, the part's body, the palms ("left"/"right" -> kinematic body) and the scale."""

    world: object
    part: object
    palms: dict
    scale: float
    weight: float            # the part's weight in Box2D's units (N)
    normals: np.ndarray      # outward normal angle of every hull edge, part frame

    def palm_loads(self, dt: float) -> dict:
        """Upward force each palm exerted on the part in the last step, as a
        fraction of its weight: the solver's normal and tangent impulses of
        every touching contact (world.World.palm_loads in Chipmunk)."""
        loads = {LEFT: 0.0, RIGHT: 0.0}
        for edge in self.part.contacts:
            c = edge.contact
            if not c.touching:
                continue
            a, b = c.fixtureA.body, c.fixtureB.body
            palm = a.userData if b.userData == "part" else b.userData
            if palm not in loads:
                continue
            m = c.manifold
            nx, ny = contact_normal(m.type_, m.localNormal, a.angle, b.angle)
            jy = sum(p.normalImpulse * ny - p.tangentImpulse * nx for p in m.points)
            # the impulse P acts on B (+P) and on A (-P); tangent = cross(n, 1) = (ny, -nx)
            loads[palm] += (jy if b.userData == "part" else -jy) / dt / self.weight
        return loads


def contact_normal(kind: int, local_normal, angle_a: float, angle_b: float) -> tuple[float, float]:
    """The world normal of a polygon manifold, from body A to body B, as
    b2WorldManifold::Initialize computes it (pybox2d's worldManifold.normal
    is not usable: it reads freed memory). kind 1 (e_faceA): the normal is
    A's face normal; 2 (e_faceB): B's, turned round."""
    lx, ly = float(local_normal[0]), float(local_normal[1])
    ang = angle_a if kind == 1 else angle_b
    c, s = math.cos(ang), math.sin(ang)
    nx, ny = c * lx - s * ly, s * lx + c * ly
    return (nx, ny) if kind == 1 else (-nx, -ny)


def _palm(world, palm: str, rig: Rig, k: float, mu: float, e: float, r: float):
    """A kinematic palm: the box of world._palm (inner face on the palm's ray
    from hinge_gap/2 to palm_length, PALM_THICKNESS of palm_length outside
    the cone), scaled by k and inset by the skin r."""
    body = world.CreateKinematicBody(position=(0.0, 0.0), angle=0.0)
    body.userData = palm
    lo, hi = k * rig.hinge_gap / 2.0, k * rig.palm_length
    t = k * PALM_THICKNESS * rig.palm_length
    y0, y1 = (-t, 0.0) if palm == RIGHT else (0.0, t)
    box = inset(np.array([(lo, y0), (hi, y0), (hi, y1), (lo, y1)]), r)
    body.CreateFixture(shape=box2d().b2PolygonShape(vertices=[tuple(map(float, v)) for v in box]),
                       friction=mu, restitution=e)
    return body


def build_world(geom: PartGeometry, rig: Rig, mu: float, restitution: float) -> Box2DWorld:
    """A fresh Box2D world with both palms (at angle 0, to be set) and the part
    (at the origin), at the scale scale_of(geom)."""
    B = box2d()
    if B is None:
        raise RuntimeError(f"plancc: the Box2D engine needs the Python package Box2D ({missing()})")
    k = scale_of(geom)
    r = skin()
    world = B.b2World(gravity=(0.0, -k * float(rig.gravity)), doSleep=False)
    palms = {p: _palm(world, p, rig, k, mu, restitution, r) for p in PALMS}
    body = world.CreateDynamicBody(position=(0.0, 0.0), angle=0.0)
    body.userData = "part"
    body.sleepingAllowed = False
    core = inset(k * (geom.hull - geom.cg), r)
    for piece in fan(core, max_vertices()):
        body.CreateFixture(shape=box2d().b2PolygonShape(vertices=[tuple(map(float, v)) for v in piece]),
                           density=1.0, friction=mu, restitution=restitution)
    body.massData = B.b2MassData(mass=MASS, center=(0.0, 0.0), I=MASS * (k * geom.rho) ** 2)
    return Box2DWorld(world, body, palms, k, MASS * k * float(rig.gravity),
                      outward_normal_angles(geom.hull))


def polygon_area(poly: np.ndarray) -> float:
    x, y = np.asarray(poly, dtype=float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def is_convex_ccw(poly: np.ndarray, tol: float) -> bool:
    """Every turn strictly counterclockwise (cross products above tol)."""
    p = np.asarray(poly, dtype=float)
    d = np.roll(p, -1, axis=0) - p
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross > tol))


def min_edge(poly: np.ndarray) -> float:
    d = np.roll(poly, -1, axis=0) - poly
    return float(np.min(np.hypot(d[:, 0], d[:, 1])))

