// plancc.sim.world: the Chipmunk space of the rig, two kinematic palms and
// the part, built call for call as pymunk builds it there (same bodies,
// shapes and settings, added in the same order), so that both engines run
// the same scene.
#include "internal.hpp"

#include <cmath>

namespace plancc {

namespace {

cpShape* palm_shape(cpBody* body, Palm palm, const Model& m, const Rig& rig) {
  const double lo = rig.hinge_gap / 2.0, hi = rig.palm_length;
  const double t = m.palm_thickness * rig.palm_length;
  // the box lies outside the cone: below the right palm's ray, above the left one's
  const double y0 = palm == RIGHT ? -t : 0.0;
  const double y1 = palm == RIGHT ? 0.0 : t;
  const cpVect verts[4] = {cpv(lo, y0), cpv(hi, y0), cpv(hi, y1), cpv(lo, y1)};
  cpShape* shape = cpPolyShapeNew(body, 4, verts, cpTransformIdentity, 0.0);
  cpShapeSetFriction(shape, 1.0);
  cpShapeSetElasticity(shape, 1.0);
  return shape;
}

struct LoadSum {
  const World* world;
  double dt, weight;
  std::array<double, 2> loads;
};

void add_load(cpBody* part, cpArbiter* arb, void* data) {
  auto* sum = static_cast<LoadSum*>(data);
  cpBody *a, *b;
  cpArbiterGetBodies(arb, &a, &b);
  cpBody* other = a == part ? b : a;
  for (Palm p : {LEFT, RIGHT})
    if (other == sum->world->palms[p])
      // cpBodyEachArbiter gives the impulse on the part
      sum->loads[p] += cpArbiterTotalImpulse(arb).y / sum->dt / sum->weight;
}

}  // namespace

World::World(const Model& m, const Part& part_geom, const Rig& rig, const Physics& physics) {
  space = cpSpaceNew();
  cpSpaceSetGravity(space, cpv(0.0, -rig.gravity));
  cpSpaceSetIterations(space, physics.iterations);
  cpSpaceSetCollisionSlop(space, m.slop_rel * part_geom.size);
  cpSpaceSetDamping(space, 1.0);                  // no damping: energy is lost in contacts only
  cpSpaceSetSleepTimeThreshold(space, INFINITY);  // no sleeping (the palms move)
  for (Palm p : {LEFT, RIGHT}) {
    palms[p] = cpBodyNewKinematic();
    cpBodySetPosition(palms[p], cpvzero);
    palm_shapes_[p] = palm_shape(palms[p], p, m, rig);
    cpSpaceAddBody(space, palms[p]);
    cpSpaceAddShape(space, palm_shapes_[p]);
  }
  const double mass = 1.0;
  part = cpBodyNew(mass, mass * part_geom.rho * part_geom.rho);
  std::vector<cpVect> verts(part_geom.n());
  for (int i = 0; i < part_geom.n(); ++i) verts[i] = cpv(part_geom.rel(i, 0), part_geom.rel(i, 1));
  part_shape_ = cpPolyShapeNew(part, part_geom.n(), verts.data(), cpTransformIdentity, 0.0);
  cpShapeSetFriction(part_shape_, physics.mu);
  cpShapeSetElasticity(part_shape_, physics.restitution);
  cpSpaceAddBody(space, part);
  cpSpaceAddShape(space, part_shape_);
  weight_ = mass * rig.gravity;
}

World::~World() {
  cpSpaceRemoveShape(space, part_shape_);
  cpSpaceRemoveBody(space, part);
  cpShapeFree(part_shape_);
  cpBodyFree(part);
  for (Palm p : {LEFT, RIGHT}) {
    cpSpaceRemoveShape(space, palm_shapes_[p]);
    cpSpaceRemoveBody(space, palms[p]);
    cpShapeFree(palm_shapes_[p]);
    cpBodyFree(palms[p]);
  }
  cpSpaceFree(space);
}

void World::set_palm(Palm p, double angle, double w) {
  cpBodySetAngle(palms[p], angle);
  cpBodySetAngularVelocity(palms[p], w);
}

std::array<double, 2> World::palm_loads(double dt) const {
  LoadSum sum{this, dt, weight_, {0.0, 0.0}};
  cpBodyEachArbiter(part, add_load, &sum);
  return sum.loads;
}

}  // namespace plancc
