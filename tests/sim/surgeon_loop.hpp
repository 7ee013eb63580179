// Test helper: the simulated surgeon in closed loop with the robot-driver tick and the
// simulation plant, without DDS, in the order the processes run it:
//
//   driver.sense(k) -> RobotState(k) -> surgeon.update -> plant.set_hand_wrench
//                   -> fixture (VirtualFixture on the task path, or f_ve = 0) -> driver.act
//
// The EMG chain is stood in for by the intent-estimator's shape: the co-contraction,
// normalised between rest and 1, through a 0.5 s boxcar (paper Sec. III-A) gives gamma;
// the clutch is open while gamma >= the threshold (0.3, configs/intent-estimator.json).
#pragma once

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <deque>
#include <string>
#include <vector>

#include "avf/fixture/virtual_fixture.hpp"
#include "avf/logger/metrics.hpp"
#include "avf/path/tasks.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/sim_plant.hpp"
#include "avf/sim/surgeon.hpp"

namespace avf::sim::testing {

struct LoopResult {
  // Tracking error: in-plane distance of the tip to the curve while tracing in contact [m].
  std::vector<double> trace_errors;
  // The trial as experiment-logger scores it (every contact sample, marks from presses),
  // from the same per-tick samples it records.
  logger::TrialMetrics logged;
  std::size_t trace_ticks = 0, trace_contact_ticks = 0;
  double duration_s = 0;
  bool done = false;
  std::vector<Mark> marks;
  // Task 3: per transit, the drive when the tip left the path (first transit tick out of
  // contact) and at touch-down on the next target; the clutch as the fixture saw it.
  struct Transit {
    double co_contraction_at_lift = 0, min_channel_at_lift = 0;
    double co_contraction_at_touch = 1, max_channel_at_touch = 1;
    bool clutch_opened = false;
  };
  std::vector<Transit> transits;
  double max_hand_force = 0;
  double max_fixture_force = 0;
  std::uint64_t missed = 0;
  double mean() const {
    double s = 0;
    for (double e : trace_errors) s += e;
    return trace_errors.empty() ? 0 : s / static_cast<double>(trace_errors.size());
  }
  double max() const { return trace_errors.empty() ? 0 : *std::max_element(trace_errors.begin(), trace_errors.end()); }
  // Task 2 and 3: the mean abs. binormal error of the marks [m].
  double mean_abs_binormal() const {
    double s = 0;
    for (const auto& m : marks) s += std::abs(m.binormal_error);
    return marks.empty() ? 0.0 : s / static_cast<double>(marks.size());
  }
  double percentile(double q) const {
    if (trace_errors.empty()) return 0;
    std::vector<double> e = trace_errors;
    std::sort(e.begin(), e.end());
    return e[static_cast<std::size_t>(q * static_cast<double>(e.size() - 1))];
  }
};

inline robot::ModelParams miro() {
  robot::ModelParams p;
  p.urdf = AVF_ROBOT_URDF;
  return p;
}

struct LoopOptions {
  double max_s = 120.0;                // give up after this much simulated time
  fixture::FixtureParams fixture;      // with_fixture: its parameters
  std::string trace_file;              // every 10th tick as CSV ("": $AVF_SIM_TRACE if set)
  std::int64_t plant_seed = 1;         // the simulated robot's torque-noise stream
};

// Runs one trial of `task` until the surgeon is done or options.max_s of simulated time.
inline LoopResult run_trial(const path::TaskDefinition& task, const SurgeonParams& sp, bool with_fixture,
                            const LoopOptions& options = {}) {
  robot::SimPlant plant;
  robot::SimBackend backend(plant);
  robot::DriverParams dp;
  dp.model = miro();
  robot::SimParams sim;
  sim.period_s = dp.period_s;
  sim.seed = options.plant_seed;
  plant.configure(miro(), sim);
  plant.reset();
  robot::Driver driver;
  driver.configure(dp, backend);
  const std::string why = driver.start();
  if (!why.empty()) throw std::runtime_error(why);

  fixture::VirtualFixture vf;
  vf.configure(options.fixture);
  vf.set_path(&task.path);
  SimulatedSurgeon surgeon;
  surgeon.configure(sp);

  LoopResult r;
  SurgeonInput in;
  SurgeonOutput out;
  fixture::FixtureInput fin;
  fixture::FixtureOutput fout;
  const std::size_t window = static_cast<std::size_t>(0.5 / dp.period_s);
  std::deque<double> boxcar;
  double box_sum = 0;
  const double rest = sp.muscle.rest;
  bool started = false, was_transit = false, lifted = false;
  LoopResult::Transit current;
  std::vector<logger::TrialSample> samples;
  samples.reserve(static_cast<std::size_t>(options.max_s / dp.period_s));
  const auto max_ticks = static_cast<std::uint64_t>(options.max_s / dp.period_s);
  // A trace of the run, for looking at it.
  const char* env_trace = std::getenv("AVF_SIM_TRACE");
  const std::string trace_file = !options.trace_file.empty() ? options.trace_file : env_trace ? env_trace : "";
  std::FILE* trace = trace_file.empty() ? nullptr : std::fopen(trace_file.c_str(), "w");
  if (trace) std::fprintf(trace, "t,phase,tip_x,tip_y,tip_z,ref_x,ref_y,ref_z,xd_x,xd_y,xd_z,f_x,f_y,f_z,fve_x,fve_y,fve_z,contact,fc,c,vf_state,delta_b,dev_n,dev_b,s_vm,s_near,d_near,drift_u,drift_v,fve_t,fve_n,fve_b,fh_t,fh_n,fh_b\n");
  for (std::uint64_t k = 0; k < max_ticks; ++k) {
    driver.sense(k);
    const robot::DriverSnapshot& snap = driver.snapshot();
    in.stamp_ns = snap.stamp_ns;
    in.tip_position = snap.tip;
    in.tip_velocity = snap.tip_velocity;
    in.in_contact = snap.in_contact;
    in.contact_force = snap.contact_force;
    in.fixture_force = snap.applied_f_ve;
    if (!started) {
      surgeon.start(task, in);
      started = true;
    }
    surgeon.update(in, out);
    plant.set_hand_wrench(out.force);
    r.max_hand_force = std::max(r.max_hand_force, out.force.norm());

    // Stand-in for myo-bridge + intent-estimator: normalised drive, 0.5 s boxcar.
    const double level = std::clamp((out.co_contraction - rest) / (1.0 - rest), 0.0, 1.0);
    boxcar.push_back(level);
    box_sum += level;
    if (boxcar.size() > window) {
      box_sum -= boxcar.front();
      boxcar.pop_front();
    }
    const double gamma = box_sum / static_cast<double>(boxcar.size());

    robot::FixtureCommandInput cmd{.received = true, .seq = k, .f_ve = Eigen::Vector3d::Zero(), .engaged = false};
    if (with_fixture) {
      fin.stamp_ns = snap.stamp_ns;
      fin.x = snap.tip;
      fin.x_dot = snap.tip_velocity;
      fin.f_h = snap.f_h;
      fin.gamma = gamma;
      fin.clutch_open = gamma >= 0.3;
      fin.enabled = out.pedal;
      vf.update(fin, fout);
      cmd.f_ve = fout.f_ve;
      cmd.engaged = fout.engaged;
      r.max_fixture_force = std::max(r.max_fixture_force, fout.f_ve.norm());
      if (out.in_transit && fout.state == fixture::ClutchState::kWidening) current.clutch_opened = true;
    }

    // Metrics.
    const Eigen::Vector3d p_plane = task.plane.project(snap.tip);
    if (out.tracing) {
      ++r.trace_ticks;
      if (snap.in_contact) {
        ++r.trace_contact_ticks;
        r.trace_errors.push_back((task.path.position(task.path.project_global(p_plane)) - p_plane).norm());
      }
    }
    samples.push_back({.t = 1e-9 * static_cast<double>(snap.stamp_ns), .p_tip = snap.tip, .f_h = snap.f_h,
                       .in_contact = snap.in_contact, .contact_force = snap.contact_force});
    if (out.in_transit && !was_transit) {
      current = {};
      lifted = false;
    }
    if (out.in_transit && !lifted && !snap.in_contact) {
      lifted = true;
      current.co_contraction_at_lift = out.co_contraction;
      current.min_channel_at_lift = out.drive.minCoeff();
    }
    if (was_transit && !out.in_transit) {  // touched down on the next target: the mark begins
      current.co_contraction_at_touch = out.co_contraction;
      current.max_channel_at_touch = out.drive.maxCoeff();
      r.transits.push_back(current);
    }
    was_transit = out.in_transit;

    if (trace && k % 10 == 0) {
      const double s_near = task.path.project_global(p_plane);
      std::fprintf(trace, "%.3f,%s,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%d,%.3f,%.3f,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n",
                   out.t, to_string(out.phase), snap.tip.x(), snap.tip.y(), snap.tip.z(), out.reference.x(),
                   out.reference.y(), out.reference.z(), out.intended.x(), out.intended.y(), out.intended.z(),
                   out.force.x(), out.force.y(), out.force.z(), cmd.f_ve.x(), cmd.f_ve.y(), cmd.f_ve.z(),
                   snap.in_contact ? 1 : 0, snap.contact_force, out.co_contraction,
                   with_fixture ? static_cast<int>(fout.state) : -1, fout.delta_b, fout.deviation.y(),
                   fout.deviation.z(), fout.s, s_near, (task.path.position(s_near) - p_plane).norm(), out.drift.x(), out.drift.y(),
                   fout.f_ve_tnb.x(), fout.f_ve_tnb.y(), fout.f_ve_tnb.z(), fout.f_h_tnb.x(), fout.f_h_tnb.y(),
                   fout.f_h_tnb.z());
    }
    driver.act(cmd, out.pedal || !out.done);
    if (out.done) {
      r.done = true;
      r.duration_s = out.duration_s;
      break;
    }
  }
  if (trace) std::fclose(trace);
  logger::MetricsReference ref;
  ref.path = task.path;
  ref.plane_normal = task.plane.normal;
  for (const auto& target : task.targets) ref.targets.push_back(target.centre);
  r.logged = logger::compute_trial_metrics(samples, ref, {});
  r.marks = surgeon.marks();
  r.missed = driver.counters().missed_commands;
  return r;
}

inline path::TaskDefinition task(int k) {
  return path::load_task(std::string(AVF_SOURCE_DIR) + "/configs/tasks/task" + std::to_string(k) + ".json");
}

}  // namespace avf::sim::testing
