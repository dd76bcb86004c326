// plancc.sim.runner.simulate: one trial. The palms follow the sampled
// trajectory (palm_schedule), the part starts flat on its start edge
// (placement), the state is checked every CHECK_EVERY steps, and the trial
// ends when the part falls off, when it has been at rest for REST_HOLD after
// the trajectory's end (classified), or settle_time after it ("moving").
#include "internal.hpp"

#include <cmath>
#include <memory>

namespace plancc {

namespace {

// runner.palm_schedule, one step start after the other: the commanded psi
// linearly interpolated at t0 + k dt (numpy.interp, same arithmetic) plus
// the calibration error. Times only grow, so the row index only moves on.
class Schedule {
 public:
  Schedule(const Samples& s, const Physics& ph) : s_(s), ph_(ph) {}

  std::array<double, 2> at(long k) {
    const std::vector<double>& t = s_.t;
    const double x = t[0] + ph_.dt * static_cast<double>(k);
    const size_t n = t.size();
    std::array<double, 2> out;
    if (x < t[0]) {
      out = {s_.psi_left[0], s_.psi_right[0]};
    } else {
      while (j_ + 1 < n && t[j_ + 1] <= x) ++j_;
      if (j_ == n - 1 || t[j_] == x) {
        out = {s_.psi_left[j_], s_.psi_right[j_]};
      } else {
        const double dx = t[j_ + 1] - t[j_];
        const double sl = (s_.psi_left[j_ + 1] - s_.psi_left[j_]) / dx;
        const double sr = (s_.psi_right[j_ + 1] - s_.psi_right[j_]) / dx;
        out = {sl * (x - t[j_]) + s_.psi_left[j_], sr * (x - t[j_]) + s_.psi_right[j_]};
      }
    }
    return {out[0] + ph_.calib_left, out[1] + ph_.calib_right};
  }

 private:
  const Samples& s_;
  const Physics& ph_;
  size_t j_ = 0;
};

}  // namespace

long trajectory_steps(const Samples& s, double dt) {
  const double k = std::ceil((s.t.back() - s.t.front()) / dt - 1e-9);
  return k > 0 ? static_cast<long>(k) : 0;
}

long settle_steps(double settle_time, double dt) {
  return static_cast<long>(std::ceil(settle_time / dt - 1e-9));
}

namespace {

// The trial from its start pose on (simulate's loop).
void run_loop(const Batch& b, const TrialSpec& trial, World& world, Schedule& schedule,
              std::array<double, 2> cur, std::array<double, 2> nxt, long n_traj, const Pose& pose,
              Outcome& out) {
  const Model& m = b.model;
  const Physics& ph = trial.physics;
  const double dt = ph.dt;
  cpBody* body = world.part;
  // The part starts moving with its palm (it rests on it); a drop starts at rest.
  const double w0 = trial.start.has_pose || !n_traj ? 0.0 : (nxt[trial.start.palm] - cur[trial.start.palm]) / dt;
  cpBodySetPosition(body, cpv(pose.x, pose.y));
  cpBodySetAngle(body, pose.theta);
  cpBodySetVelocity(body, cpv(-w0 * pose.y, w0 * pose.x));
  cpBodySetAngularVelocity(body, w0);
  world.set_palm(LEFT, cur[0], 0.0);
  world.set_palm(RIGHT, cur[1], 0.0);
  cpSpaceReindexShapesForBody(world.space, body);

  const long n_settle = settle_steps(ph.settle_time, dt);
  const long n_hold = static_cast<long>(std::ceil(m.rest_hold / dt - 1e-9));
  const RestMeter meter(m, b.part, b.rig);
  const double t0 = b.samples.t.front();
  double next_rec = t0;
  double psi_l = cur[0], psi_r = cur[1];
  auto row = [&](double t) {
    const cpVect p = cpBodyGetPosition(body);
    return std::array<double, 6>{t, psi_l, psi_r, p.x, p.y, cpBodyGetAngle(body)};
  };
  if (b.record) {
    out.trace.push_back(row(t0));
    next_rec += b.record_every;
  }
  out.kind = "moving";
  long still_since = -1;
  long k = 0;
  const long n_total = n_traj + n_settle;
  while (k < n_total) {
    if (k < n_traj) {   // cur = psi[k], nxt = psi[k + 1]
      world.set_palm(LEFT, cur[0], (nxt[0] - cur[0]) / dt);
      world.set_palm(RIGHT, cur[1], (nxt[1] - cur[1]) / dt);
    } else if (k == n_traj) {   // cur = psi[-1]: the palms stand still there
      world.set_palm(LEFT, cur[0], 0.0);
      world.set_palm(RIGHT, cur[1], 0.0);
    }
    cpSpaceStep(world.space, dt);
    ++k;
    const double t = t0 + static_cast<double>(k) * dt;
    if (k <= n_traj) {
      psi_l = nxt[0];
      psi_r = nxt[1];
      cur = nxt;
      if (k < n_traj) nxt = schedule.at(k + 1);
    }
    if (b.record && t >= next_rec - 0.5 * dt) {
      out.trace.push_back(row(t));
      next_rec += b.record_every;
    }
    if (k % m.check_every != 0 && k != n_total) continue;
    const cpVect p = cpBodyGetPosition(body);
    if (fell_off(m, b.part, b.rig, p.x, p.y, psi_l, psi_r)) {
      out.kind = "fell_off";
      break;
    }
    if (k < n_traj) continue;
    if (meter.still(cpBodyGetVelocity(body), cpBodyGetAngularVelocity(body))) {
      if (still_since < 0) still_since = k;
      if (k - still_since >= n_hold) {
        const std::optional<State> s = rest_state(m, b.part, b.rig, p.x, p.y, cpBodyGetAngle(body),
                                                  psi_l, psi_r, world.palm_loads(dt));
        if (s) {
          out.kind = "rest";
          out.edge = s->edge;
          out.palm = s->palm;
        } else {
          out.kind = "jammed";
        }
        break;
      }
    } else {
      still_since = -1;
    }
  }
  out.t_end = t0 + static_cast<double>(k) * dt;
  out.steps = k;
  if (b.record && out.trace.back()[0] < out.t_end - 0.5 * dt) out.trace.push_back(row(out.t_end));
}

}  // namespace

Outcome run_trial(const Batch& b, const TrialSpec& trial) {
  const Physics& ph = trial.physics;
  const long n_traj = trajectory_steps(b.samples, ph.dt);
  Schedule schedule(b.samples, ph);
  const std::array<double, 2> cur = schedule.at(0);
  const std::array<double, 2> nxt = n_traj ? schedule.at(1) : cur;
  Outcome out;
  Pose pose;
  try {
    pose = trial.start.has_pose ? Pose{trial.start.x, trial.start.y, trial.start.theta}
                                : start_pose(b.model, b.part, b.rig, trial.start, cur[0], cur[1], ph.start_pos);
  } catch (const NoFit& e) {
    out.kind = "error";
    out.error = e.what();
    return out;
  }
  std::unique_ptr<World> world;
  try {
    world = std::make_unique<World>(b.model, b.part, b.rig, ph);
    run_loop(b, trial, *world, schedule, cur, nxt, n_traj, pose, out);
  } catch (const ChipmunkError& e) {
    // after a failed check Chipmunk's state is unknown (the space may be
    // locked): the space is left as it is, not freed
    (void)world.release();
    out = Outcome{};
    out.kind = "failed";
    out.error = e.what();
  }
  return out;
}

}  // namespace plancc
