// plancc.sim.classify at its AT_REST strictness: is the part at rest on one
// edge that carries it, has it fallen off (docs/simulation.md,
// "How a trial ends and is classified"). Line by line the Python functions
// of the same names; the thresholds come in the batch (Model).
#include "internal.hpp"

#include <algorithm>
#include <cmath>

namespace plancc {

double wrap_angle(double a) {
  const double m = 2.0 * PI;
  double r = std::fmod(a + PI, m);
  if (r != 0.0 && r < 0.0) r += m;   // Python's float %: the sign of the divisor
  if (r == 0.0) r = 0.0;             // (and +0.0, not -0.0)
  return r - PI;
}

RestMeter::RestMeter(const Model& m, const Part& part, const Rig& rig)
    : v_tol(m.rest_v * std::sqrt(rig.gravity * part.size)),
      w_tol(m.rest_w * std::sqrt(rig.gravity / part.size)) {}

bool RestMeter::still(cpVect v, double w) const {
  return std::hypot(v.x, v.y) < v_tol && std::abs(w) < w_tol;
}

bool fell_off(const Model& m, const Part& part, const Rig& rig, double x, double y,
              double psi_left, double psi_right) {
  if (std::hypot(x, y) > rig.palm_length + part.size) return true;
  double low = std::min({0.0, rig.palm_length * std::sin(psi_left),
                         rig.palm_length * std::sin(psi_right)});
  low -= m.palm_thickness * rig.palm_length;
  return y < low - part.size;
}

int flat_edge(const Model& m, const Part& part, const Rig& rig, double x, double y, double theta,
              Palm palm, double psi) {
  const double into = inward_normal_angle(palm, psi) + PI;
  // the edge whose outward normal points most nearly into the palm (the first, on a tie)
  int e = 0;
  double best = 0.0;
  for (int i = 0; i < part.n(); ++i) {
    const double d = std::abs(wrap_angle(theta + part.normals[i] - into));
    if (i == 0 || d < best) {
      best = d;
      e = i;
    }
  }
  if (best > m.flat_angle) return -1;
  const Eigen::Vector2d u = unit(psi);
  const Eigen::Vector2d n_in = unit(into - PI);
  Eigen::Matrix2d rot;
  rot << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  const Eigen::Vector2d c(x, y);
  const Eigen::Vector2d end0 = rot * part.rel.row(e).transpose() + c;
  const Eigen::Vector2d end1 = rot * part.rel.row((e + 1) % part.n()).transpose() + c;
  const double s = part.size;
  if (std::abs(end0.dot(n_in)) > m.flat_dist * s || std::abs(end1.dot(n_in)) > m.flat_dist * s)
    return -1;
  const double a0 = std::min(end0.dot(u), end1.dot(u));
  const double a1 = std::max(end0.dot(u), end1.dot(u));
  const double lo = std::max(a0, rig.hinge_gap / 2.0);
  const double hi = std::min(a1, rig.palm_length);
  if (std::abs(u.x()) < 1e-9) return -1;   // a vertical palm carries nothing
  const double foot = x / u.x();           // where the vertical through the CG meets the palm line
  const double margin = m.support_margin * s;
  if (!(lo + margin < foot && foot < hi - margin)) return -1;
  return e;
}

std::optional<State> rest_state(const Model& m, const Part& part, const Rig& rig, double x,
                                double y, double theta, double psi_left, double psi_right,
                                const std::array<double, 2>& loads) {
  std::optional<State> found;
  int count = 0;
  for (Palm palm : {LEFT, RIGHT}) {
    const int e = flat_edge(m, part, rig, x, y, theta, palm, palm == LEFT ? psi_left : psi_right);
    if (e >= 0 && loads[palm] >= m.load_share) {
      if (count == 0) found = State{e, palm};
      ++count;
    }
  }
  if (count != 1) return std::nullopt;
  return found;
}

}  // namespace plancc
