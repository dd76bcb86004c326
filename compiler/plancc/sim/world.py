"""The pymunk space of the simulated rig: two kinematic palms and the part
(docs/simulation.md, "Model").

Units are the part's: lengths in its units, gravity rig.gravity (already
converted by the caller, rig.in_units(part units)) along -y, time in
seconds. Mass is 1 (nothing depends on it), so the part's moment of inertia
about its CG is rho^2.

Each palm is a kinematic body turning about the hinge at the origin. Its
shape is a thin box in the palm's own frame (x along the palm's ray): the
box's inner face is the palm surface, the segment of the ray from
hinge_gap/2 to palm_length, and the box lies outside the cone, so the part
can only touch the surface, the two square ends and the gap between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from plancc.model.geometry import PartGeometry, outward_normal_angles
from plancc.model.rig import Rig
from plancc.model.states import LEFT, RIGHT
from plancc.sim.model import Physics

# Palm box thickness as a fraction of palm_length (the palm's material below
# its surface; only its inner face and ends can be reached by the part).
PALM_THICKNESS = 0.05
# Chipmunk's collision slop (allowed penetration) as a fraction of the part's
# size (largest CG-to-vertex distance). The default 0.1 is meant for pixels;
# 0.002 cm on the 4.8 cm house is what mattered in the engine findings of docs/mechanics.md.
SLOP_REL = 4e-4


def inward_normal_angle(palm: str, psi: float) -> float:
    """Angle of the palm's normal pointing into the cone (away from the palm's material)."""
    return psi + math.pi / 2.0 if palm == RIGHT else psi - math.pi / 2.0


@dataclass
class World:
    """The space and its bodies; `palms` maps "left"/"right" to the kinematic bodies."""

    space: pymunk.Space
    part: pymunk.Body
    part_shape: pymunk.Poly
    palms: dict
    geom: PartGeometry
    rig: Rig
    normals: np.ndarray     # outward normal angle of every hull edge, part frame
    rel: np.ndarray          # hull vertices minus the CG (the body's frame)

    def set_palms(self, psi_left: float, psi_right: float, w_left: float = 0.0,
                  w_right: float = 0.0) -> None:
        """Put the palms at these angles with these angular velocities (rad, rad/s)."""
        left, right = self.palms[LEFT], self.palms[RIGHT]
        left.angle = psi_left
        left.angular_velocity = w_left
        right.angle = psi_right
        right.angular_velocity = w_right

    def palm_loads(self, dt: float) -> dict:
        """Upward force each palm exerts on the part in the last step, as a
        fraction of the part's weight (from the contact impulses)."""
        loads = {LEFT: 0.0, RIGHT: 0.0}
        weight = self.part.mass * self.rig.gravity

        def add(arb):
            a, b = arb.shapes
            other = b.body if a.body is self.part else a.body
            for name, palm in self.palms.items():
                if other is palm:
                    # each_arbiter gives the impulse on the part
                    loads[name] += arb.total_impulse.y / dt / weight

        self.part.each_arbiter(add)
        return loads

    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of the part: CG position and rotation."""
        p = self.part.position
        return float(p.x), float(p.y), float(self.part.angle)


def _palm(space: pymunk.Space, palm: str, rig: Rig) -> pymunk.Body:
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    body.position = (0.0, 0.0)
    lo, hi = rig.hinge_gap / 2.0, rig.palm_length
    t = PALM_THICKNESS * rig.palm_length
    # The cone's inside is counterclockwise from the right palm's ray (local +y)
    # and clockwise from the left palm's ray (local -y): the box goes on the other side.
    y0, y1 = (-t, 0.0) if palm == RIGHT else (0.0, t)
    shape = pymunk.Poly(body, [(lo, y0), (hi, y0), (hi, y1), (lo, y1)])
    shape.friction = 1.0
    shape.elasticity = 1.0
    space.add(body, shape)
    return body


def build_world(geom: PartGeometry, rig: Rig, physics: Physics) -> World:
    """A fresh space with both palms (at angle 0, to be set) and the part (at the origin)."""
    space = pymunk.Space()
    space.gravity = (0.0, -float(rig.gravity))
    space.iterations = int(physics.iterations)
    space.collision_slop = SLOP_REL * geom.size
    space.damping = 1.0                    # no damping: energy is lost in contacts only
    space.sleep_time_threshold = math.inf  # no sleeping (the palms move)
    palms = {LEFT: _palm(space, LEFT, rig), RIGHT: _palm(space, RIGHT, rig)}
    rel = geom.hull - geom.cg
    mass = 1.0
    body = pymunk.Body(mass, mass * geom.rho ** 2)
    shape = pymunk.Poly(body, [tuple(map(float, v)) for v in rel])
    shape.friction = float(physics.mu)
    shape.elasticity = float(physics.restitution)
    space.add(body, shape)
    return World(space, body, shape, palms, geom, rig, outward_normal_angles(geom.hull), rel)
