// The native trial engine of plancc.sim (docs/simulation.md, "The native
// trial engine"): the same trial as plancc.sim.runner.simulate, the whole
// loop in C++ over Chipmunk2D's C API.
//
// The engine knows no thresholds of its own: every constant of the model
// (palm thickness, slop, clearance, the check interval, the AT_REST
// thresholds) comes in the batch, from the Python modules that define them
// (plancc.sim.world, placement, runner, classify), so the two engines cannot
// drift apart on a number.
#pragma once

#include <Eigen/Core>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace plancc {

// Raised for any bad input; pybind11 turns it into ValueError.
struct BadInput : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

enum Palm { LEFT = 0, RIGHT = 1 };

const char* palm_name(Palm p);

// The model's constants (see the file comment); names as in the Python modules.
struct Model {
  double palm_thickness;   // world.PALM_THICKNESS, x palm_length
  double slop_rel;         // world.SLOP_REL, x part size
  double clearance_rel;    // placement.CLEARANCE_REL, x part size
  int check_every;         // runner.CHECK_EVERY, steps
  double rest_v, rest_w;   // classify.REST_V, REST_W
  double rest_hold;        // classify.REST_HOLD, s
  double flat_angle;       // classify.FLAT_ANGLE, rad
  double flat_dist;        // classify.FLAT_DIST, x part size
  double support_margin;   // classify.SUPPORT_MARGIN, x part size
  double load_share;       // classify.LOAD_SHARE
};

// The part as the simulation sees it: its hull around the CG.
struct Part {
  Eigen::Matrix<double, Eigen::Dynamic, 2> rel;  // hull vertices minus the CG, counterclockwise
  std::vector<double> normals;                   // outward normal angle of every hull edge
  double rho = 0.0;                              // radius of gyration (mass 1: moment rho^2)
  double size = 0.0;                             // largest CG-to-vertex distance
  int n() const { return static_cast<int>(rel.rows()); }
};

struct Rig {
  double palm_length, hinge_gap, gravity;   // in the part's units
};

struct Physics {
  double mu, restitution;
  double calib_left, calib_right;   // rad, added to the commanded palm angles
  double start_pos;
  double dt;
  int iterations;
  double settle_time;
};

struct Start {
  int edge;
  Palm palm;
  // a drop (plancc.sim.model.Drop): the part starts at this pose, at rest,
  // not flat on a palm; edge and palm are then unused
  bool has_pose = false;
  double x = 0.0, y = 0.0, theta = 0.0;
};

// The commanded trajectory: time and both palm angles of every sample row.
struct Samples {
  std::vector<double> t, psi_left, psi_right;
};

struct TrialSpec {
  Start start;
  Physics physics;
};

struct Outcome {
  std::string kind;        // rest, fell_off, jammed, moving; "error": the start does not fit;
                           // "failed": a check inside Chipmunk failed
  int edge = -1;           // the state of a rest
  Palm palm = LEFT;
  double t_end = 0.0;
  long steps = 0;          // physics steps taken
  std::vector<std::array<double, 6>> trace;   // (t, psi_left, psi_right, x, y, theta)
  std::string error;       // why ("error", "failed")
};

struct Batch {
  Model model;
  Part part;
  Rig rig;
  Samples samples;
  bool record = false;
  double record_every = 0.02;
  std::vector<TrialSpec> trials;
};

// One trial (plancc.sim.runner.simulate) of a checked batch (parse_batch).
// A start that does not fit is an Outcome of kind "error", a failed check
// inside Chipmunk one of kind "failed".
Outcome run_trial(const Batch& batch, const TrialSpec& trial);

// The JSON interchange (batch.cpp): parse and check a batch, run it, and the results as JSON.
Batch parse_batch(const std::string& text);
std::string results_json(const std::vector<Outcome>& outcomes);
std::string run_batch_json(const std::string& text);

}  // namespace plancc
