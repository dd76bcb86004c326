// The batch and result interchange of the native engine (JSON, nlohmann):
// docs/simulation.md, "The native trial engine". A batch is checked whole
// before its first trial runs, and anything the engine cannot simulate
// (not JSON, a missing or mistyped field, NaN or infinity, an empty
// trajectory, times that go back, a degenerate or non-convex part, a
// trajectory of more than MAX_STEPS steps) is a BadInput with one line
// naming the field, never a crash inside Chipmunk.
#include "internal.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

namespace plancc {

using nlohmann::json;

const char* palm_name(Palm p) { return p == LEFT ? "left" : "right"; }

namespace {

constexpr int FORMAT_VERSION = 1;
constexpr double BIG = 1e9;             // no number of a batch is larger (lengths, times, angles)
constexpr long MAX_STEPS = 100000000;   // steps of one trial (28 simulated hours at 1 ms)
constexpr size_t MAX_VERTICES = 1000;

[[noreturn]] void bad(const std::string& where, const std::string& why) {
  throw BadInput("bad batch: " + where + ": " + why);
}

const json& field(const json& obj, const char* key, const std::string& where) {
  if (!obj.is_object()) bad(where, "must be an object");
  auto it = obj.find(key);
  if (it == obj.end()) bad(where, std::string("missing \"") + key + "\"");
  return *it;
}

std::string sub(const std::string& where, const char* key) {
  return where.empty() ? std::string(key) : where + "." + key;
}

// A number. plancc.sim.native writes a NaN or an infinity, which JSON cannot
// hold, as the string "NaN", "Infinity" or "-Infinity", so that it is
// refused here by name.
double number(const json& j, const std::string& where, double lo, double hi, bool open_lo = false) {
  if (j.is_string() && (j == "NaN" || j == "Infinity" || j == "-Infinity"))
    bad(where, "must be finite, not " + j.get<std::string>());
  if (!j.is_number()) bad(where, "must be a number");
  const double x = j.get<double>();
  if (!std::isfinite(x)) bad(where, "must be finite (not NaN or infinity)");
  if (x < lo || x > hi || (open_lo && x == lo)) {
    std::ostringstream s;
    s << "must lie in " << (open_lo ? "(" : "[") << lo << ", " << hi << "], not " << x;
    bad(where, s.str());
  }
  return x;
}

double number(const json& obj, const char* key, const std::string& where, double lo, double hi,
              bool open_lo = false) {
  return number(field(obj, key, where), sub(where, key), lo, hi, open_lo);
}

long integer(const json& obj, const char* key, const std::string& where, long lo, long hi) {
  const json& j = field(obj, key, where);
  const std::string w = sub(where, key);
  if (!j.is_number_integer()) bad(w, "must be an integer");
  const long x = j.get<long>();
  if (x < lo || x > hi) bad(w, "must lie in " + std::to_string(lo) + " .. " + std::to_string(hi));
  return x;
}

const json& array(const json& obj, const char* key, const std::string& where, size_t min_len,
                  size_t max_len) {
  const json& j = field(obj, key, where);
  const std::string w = sub(where, key);
  if (!j.is_array()) bad(w, "must be an array");
  if (j.size() < min_len) bad(w, j.empty() ? "must not be empty" : "too short");
  if (j.size() > max_len) bad(w, "too long (at most " + std::to_string(max_len) + ")");
  return j;
}

Eigen::Vector2d point(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2) bad(where, "must be [x, y]");
  return {number(j[0], where + "[0]", -BIG, BIG), number(j[1], where + "[1]", -BIG, BIG)};
}

Model parse_model(const json& j) {
  const std::string w = "model";
  Model m;
  m.palm_thickness = number(j, "palm_thickness", w, 0.0, 1.0, true);
  m.slop_rel = number(j, "slop_rel", w, 0.0, 1.0, true);
  m.clearance_rel = number(j, "clearance_rel", w, 0.0, 1.0);
  m.check_every = static_cast<int>(integer(j, "check_every", w, 1, 1000000));
  m.rest_v = number(j, "rest_v", w, 0.0, 1.0, true);
  m.rest_w = number(j, "rest_w", w, 0.0, 1.0, true);
  m.rest_hold = number(j, "rest_hold", w, 0.0, BIG);
  m.flat_angle = number(j, "flat_angle", w, 0.0, PI, true);
  m.flat_dist = number(j, "flat_dist", w, 0.0, 1.0, true);
  m.support_margin = number(j, "support_margin", w, 0.0, 1.0);
  m.load_share = number(j, "load_share", w, 0.0, BIG);
  return m;
}

// The part: a strictly convex counterclockwise hull (plancc.model.geometry's
// PartGeometry.hull), its CG and radius of gyration. A hull Chipmunk would
// change (collinear or repeated vertices, clockwise, self-overlapping) is
// refused: the classification counts edges by their index in it.
Part parse_part(const json& j) {
  const std::string w = "part";
  const json& hull = array(j, "hull", w, 3, MAX_VERTICES);
  const Eigen::Vector2d cg = point(field(j, "cg", w), "part.cg");
  const int n = static_cast<int>(hull.size());
  Eigen::Matrix<double, Eigen::Dynamic, 2> v(n, 2);
  for (int i = 0; i < n; ++i) v.row(i) = point(hull[i], "part.hull[" + std::to_string(i) + "]");
  Part p;
  p.rel.resize(n, 2);
  p.rel.col(0) = v.col(0).array() - cg.x();
  p.rel.col(1) = v.col(1).array() - cg.y();
  p.size = p.rel.rowwise().norm().maxCoeff();
  if (!(p.size > 0.0)) bad("part.hull", "all vertices are at the CG (a degenerate part)");
  for (int i = 0; i < n; ++i)
    if ((v.row((i + 1) % n) - v.row(i)).norm() <= 1e-12 * p.size)
      bad("part.hull", "vertices " + std::to_string(i) + " and " + std::to_string((i + 1) % n) +
                           " coincide (a degenerate part)");
  double turning = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d d0 = v.row((i + 1) % n) - v.row(i);
    const Eigen::Vector2d d1 = v.row((i + 2) % n) - v.row((i + 1) % n);
    const double cross = d0.x() * d1.y() - d0.y() * d1.x();
    if (!(cross > 0.0))
      bad("part.hull", "not strictly convex and counterclockwise at vertex " +
                           std::to_string((i + 1) % n) + " (a degenerate part)");
    turning += std::atan2(cross, d0.dot(d1));
  }
  if (std::abs(turning - 2.0 * PI) > 1e-6) bad("part.hull", "winds more than once (not a convex polygon)");
  // outward normals, as plancc.model.geometry.outward_normal_angles (from the hull, not the CG frame)
  p.normals.resize(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d d = v.row((i + 1) % n) - v.row(i);
    p.normals[i] = std::atan2(-d.x(), d.y());
  }
  p.rho = number(j, "rho", w, 1e-6 * p.size, 1e6 * p.size);
  return p;
}

Rig parse_rig(const json& j) {
  const std::string w = "rig";
  Rig r;
  r.palm_length = number(j, "palm_length", w, 0.0, BIG, true);
  r.hinge_gap = number(j, "hinge_gap", w, 0.0, BIG);
  if (r.hinge_gap >= r.palm_length) bad("rig.hinge_gap", "must be smaller than palm_length");
  r.gravity = number(j, "gravity", w, 0.0, BIG, true);
  return r;
}

Samples parse_samples(const json& rows) {
  Samples s;
  s.t.reserve(rows.size());
  s.psi_left.reserve(rows.size());
  s.psi_right.reserve(rows.size());
  auto row_name = [](size_t i) { return "samples[" + std::to_string(i) + "]"; };
  for (size_t i = 0; i < rows.size(); ++i) {
    const json& r = rows[i];
    if (!r.is_array() || r.size() < 5) bad(row_name(i), "must be a row (t, phi, beta, psi_left, psi_right)");
    for (size_t c = 0; c < r.size(); ++c) {
      if (r[c].is_number()) {   // the usual case, without building the field's name
        const double x = r[c].get<double>();
        if (std::isfinite(x) && std::abs(x) <= BIG) continue;
      }
      number(r[c], row_name(i) + "[" + std::to_string(c) + "]", -BIG, BIG);   // says what is wrong
    }
    const double t = r[0].get<double>();
    if (i > 0 && t < s.t.back()) bad(row_name(i), "time goes back");
    s.t.push_back(t);
    s.psi_left.push_back(r[3].get<double>());
    s.psi_right.push_back(r[4].get<double>());
  }
  return s;
}

TrialSpec parse_trial(const json& j, const std::string& w, const Part& part, const Samples& s) {
  TrialSpec tr;
  const json& st = field(j, "start", w);
  if (st.is_object() && st.contains("pose")) {
    const json& pose = st["pose"];
    if (!pose.is_array() || pose.size() != 3) bad(w + ".start.pose", "must be [x, y, theta]");
    tr.start.has_pose = true;
    tr.start.x = number(pose[0], w + ".start.pose[0]", -BIG, BIG);
    tr.start.y = number(pose[1], w + ".start.pose[1]", -BIG, BIG);
    tr.start.theta = number(pose[2], w + ".start.pose[2]", -BIG, BIG);
    tr.start.edge = 0;
    tr.start.palm = LEFT;
  } else {
    tr.start.edge = static_cast<int>(integer(st, "edge", w + ".start", 0, part.n() - 1));
    const json& palm = field(st, "palm", w + ".start");
    if (palm == "left") tr.start.palm = LEFT;
    else if (palm == "right") tr.start.palm = RIGHT;
    else bad(w + ".start.palm", "must be \"left\" or \"right\"");
  }
  Physics& ph = tr.physics;
  ph.mu = number(j, "mu", w, 0.0, 1e3);
  ph.restitution = number(j, "restitution", w, 0.0, 1.0);
  const json& cal = field(j, "calib_error", w);
  if (!cal.is_array() || cal.size() != 2) bad(w + ".calib_error", "must be [left, right]");
  ph.calib_left = number(cal[0], w + ".calib_error[0]", -1e3, 1e3);
  ph.calib_right = number(cal[1], w + ".calib_error[1]", -1e3, 1e3);
  ph.start_pos = number(j, "start_pos", w, -BIG, BIG);
  ph.dt = number(j, "dt", w, 0.0, 1.0, true);
  ph.iterations = static_cast<int>(integer(j, "iterations", w, 1, 1000000));
  ph.settle_time = number(j, "settle_time", w, 0.0, BIG);
  const double steps = std::ceil((s.t.back() - s.t.front()) / ph.dt) + std::ceil(ph.settle_time / ph.dt);
  if (steps > static_cast<double>(MAX_STEPS))
    bad(w, "the trial would take more than " + std::to_string(MAX_STEPS) + " steps (trajectory and settle_time over dt)");
  return tr;
}

json outcome_json(const Outcome& o) {
  json r = {{"kind", o.kind}, {"t_end", o.t_end}, {"steps", o.steps}};
  r["state"] = o.kind == "rest" ? json{{"edge", o.edge}, {"palm", palm_name(o.palm)}} : json(nullptr);
  if (!o.error.empty()) r["error"] = o.error;
  if (!o.trace.empty()) r["trace"] = o.trace;
  return r;
}

}  // namespace

Batch parse_batch(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    std::string why = e.what();   // one printable line, whatever the text held
    for (char& c : why)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    throw BadInput("bad batch: not JSON: " + why);
  }
  if (!j.is_object()) bad("batch", "must be an object");
  if (field(j, "format", "batch") != "plancc-native-batch") bad("format", "must be \"plancc-native-batch\"");
  integer(j, "version", "", FORMAT_VERSION, FORMAT_VERSION);
  Batch b;
  b.model = parse_model(field(j, "model", "batch"));
  b.part = parse_part(field(j, "part", "batch"));
  b.rig = parse_rig(field(j, "rig", "batch"));
  b.samples = parse_samples(array(j, "samples", "", 1, 100000000));
  const json& rec = field(j, "record", "batch");
  if (!rec.is_boolean()) bad("record", "must be true or false");
  b.record = rec.get<bool>();
  if (b.record) b.record_every = number(j, "record_every", "", 0.0, BIG, true);
  const json& trials = array(j, "trials", "", 0, 100000000);
  b.trials.reserve(trials.size());
  for (size_t i = 0; i < trials.size(); ++i)
    b.trials.push_back(parse_trial(trials[i], "trials[" + std::to_string(i) + "]", b.part, b.samples));
  return b;
}

std::string results_json(const std::vector<Outcome>& outcomes) {
  json out = {{"format", "plancc-native-results"}, {"version", FORMAT_VERSION}};
  json& rs = out["results"] = json::array();
  for (const Outcome& o : outcomes) rs.push_back(outcome_json(o));
  return out.dump();
}

std::string run_batch_json(const std::string& text) {
  const Batch b = parse_batch(text);
  std::vector<Outcome> outcomes;
  outcomes.reserve(b.trials.size());
  for (const TrialSpec& t : b.trials) outcomes.push_back(run_trial(b, t));
  return results_json(outcomes);
}

}  // namespace plancc
