// plancc.sim.placement: where the part starts, flat on its start edge on its
// start palm, at start_pos along the palm (docs/simulation.md, "Start").
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace plancc {

namespace {

// placement.flat_angle: the rotation at which edge `edge` lies flat on the palm at psi.
double flat_angle(const Part& part, const Start& start, double psi) {
  const double nu = part.normals[start.edge];
  const double a = inward_normal_angle(start.palm, psi) + PI - nu;
  return std::remainder(a, 2.0 * PI);   // Python's math.remainder: IEEE, in [-pi, pi]
}

}  // namespace

Pose start_pose(const Model& m, const Part& part, const Rig& rig, const Start& start,
                double psi_left, double psi_right, double start_pos) {
  const double psi = start.palm == LEFT ? psi_left : psi_right;
  const double psi_o = start.palm == LEFT ? psi_right : psi_left;
  const Palm other = start.palm == LEFT ? RIGHT : LEFT;
  const double theta = flat_angle(part, start, psi);
  Eigen::Matrix2d rot;
  rot << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  const Eigen::Matrix<double, Eigen::Dynamic, 2> r = part.rel * rot.transpose();
  const Eigen::Vector2d u = unit(psi);
  const Eigen::Vector2d n_in = unit(inward_normal_angle(start.palm, psi));
  const Eigen::Vector2d n_o = unit(inward_normal_angle(other, psi_o));
  const double clear = m.clearance_rel * part.size;
  const Eigen::VectorXd a = r * u;
  const double lift = -(r * n_in).minCoeff();   // CG height above the palm surface
  double s_lo = rig.hinge_gap / 2.0 - a.minCoeff() + clear;
  const double s_hi = rig.palm_length - a.maxCoeff() - clear;
  // keep the part on the inner side of the other palm's line:
  // (s u + lift n_in + r_k) . n_o >= clear for all k, linear in s
  const double un = u.dot(n_o);
  const double c0 = (r * n_o).minCoeff() + lift * n_in.dot(n_o);
  // (in a flat or reflex cone the other palm is not in the way)
  if (un > 1e-9 && psi_left - psi_right < PI - 1e-9) s_lo = std::max(s_lo, (clear - c0) / un);
  if (s_lo > s_hi) {
    char why[200];
    std::snprintf(why, sizeof why,
                  "the part does not fit on the %s palm at this pose (needs %.4g <= s <= %.4g)",
                  palm_name(start.palm), s_lo, s_hi);
    throw NoFit(why);
  }
  const double f = std::min(std::max(start_pos, 0.0), 1.0);
  const double s = s_lo + f * (s_hi - s_lo);
  const Eigen::Vector2d c = s * u + lift * n_in;
  return {c.x(), c.y(), theta};
}

}  // namespace plancc
