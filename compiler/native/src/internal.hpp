// The pieces of one trial, each the port of one Python module of plancc.sim.
#pragma once

#include "engine.hpp"

#include <chipmunk/chipmunk.h>

#include <array>
#include <optional>

namespace plancc {

constexpr double PI = 3.14159265358979323846;

// Python's (a + pi) % (2 pi) - pi (classify._wrap): the result of % has the divisor's sign.
double wrap_angle(double a);

// world.inward_normal_angle: the palm's normal pointing into the cone.
inline double inward_normal_angle(Palm palm, double psi) {
  return palm == RIGHT ? psi + PI / 2.0 : psi - PI / 2.0;
}

inline Eigen::Vector2d unit(double a) { return {std::cos(a), std::sin(a)}; }

// A check inside Chipmunk failed (messages.cpp): the trial is lost, the process is not.
struct ChipmunkError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

extern const bool CATCHES_CHIPMUNK_CHECKS;

// ---- runner.py: step counts (runner.palm_schedule, simulate) ----

long trajectory_steps(const Samples& s, double dt);    // K: the steps of the trajectory
long settle_steps(double settle_time, double dt);      // at most this many after it

// ---- classify.py (AT_REST only: the outcome of a trial) ----

struct RestMeter {
  double v_tol, w_tol;
  RestMeter(const Model& m, const Part& part, const Rig& rig);
  bool still(cpVect v, double w) const;
};

bool fell_off(const Model& m, const Part& part, const Rig& rig, double x, double y,
              double psi_left, double psi_right);

// The hull edge lying flat on `palm` at angle psi and carrying the part there, or -1.
int flat_edge(const Model& m, const Part& part, const Rig& rig, double x, double y, double theta,
              Palm palm, double psi);

struct State {
  int edge;
  Palm palm;
};

// rest_state with the palm-load test: the one (edge, palm) that lies flat,
// supports the CG and carries LOAD_SHARE of the weight, if exactly one does.
std::optional<State> rest_state(const Model& m, const Part& part, const Rig& rig, double x,
                                double y, double theta, double psi_left, double psi_right,
                                const std::array<double, 2>& loads);

// ---- placement.py ----

struct Pose {
  double x, y, theta;
};

// The part does not fit on its palm at this pose: an outcome, not bad input.
struct NoFit : std::runtime_error {
  using std::runtime_error::runtime_error;
};

Pose start_pose(const Model& m, const Part& part, const Rig& rig, const Start& start,
                double psi_left, double psi_right, double start_pos);

// ---- world.py ----

class World {
 public:
  World(const Model& m, const Part& part, const Rig& rig, const Physics& physics);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  void set_palm(Palm p, double angle, double w);
  // Upward force each palm exerted on the part in the last step, as a
  // fraction of the part's weight (World.palm_loads).
  std::array<double, 2> palm_loads(double dt) const;

  cpSpace* space;
  cpBody* part;
  cpBody* palms[2];

 private:
  cpShape* part_shape_;
  cpShape* palm_shapes_[2];
  double weight_;
};

}  // namespace plancc
