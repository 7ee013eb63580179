// The simulated surgeon (issue 7, sim-operator): a person guiding the tool tip through
// the paper's Tasks 1-3 (Sec. IV) with a hand impedance, physiological tremor, slow drift
// and a per-subject skill, co-contracting the forearm to open the EMG virtual clutch
// before each Task 3 transit. Pure computation: no DDS, no wall clock.
//
// SimulatedSurgeon composes its parts, each a unit of its own:
//   plan.hpp        the task as steps (move, touch-down, trace, hover, mark, co-contract)
//   motion.hpp      the reference of each step (speed law, feed-forward push) and the
//                   hand impedance that turns the intended point into a force
//   noise.hpp       tremor, drift and aiming errors (seeded)
//   perception.hpp  the visual correction and what felt guidance teaches
//   muscle.hpp      the muscle drive (levels per step, co-contraction, clutch lead)
// Per tick: the step's reference and muscle level; the plan advances; tremor, drift
// and aim; what is seen and felt; the intended point
//   x_d = reference + tremor + visual correction + misjudgement (u, v) - press / K n
// and the hand force (motion.hpp); the muscle drive.
//
// Time: dt comes from the input stamps (RobotState.stamp_ns, the simulation's clock), so
// runs repeat exactly; a jump is clamped to max_dt_s. Randomness: one std::mt19937_64
// seeded from (seed, task) at start() (tremor, then muscle noise, in this order every
// tick); the drift and the aiming errors from streams of their own.
//
// Real-time: update() allocates nothing and never throws; configure() and start() may
// allocate and throw config::ConfigError.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/path/path.hpp"
#include "avf/path/tasks.hpp"
#include "avf/sim/motion.hpp"
#include "avf/sim/muscle.hpp"
#include "avf/sim/noise.hpp"
#include "avf/sim/params.hpp"
#include "avf/sim/perception.hpp"
#include "avf/sim/plan.hpp"

namespace avf::sim {

// What the surgeon measures: RobotState's tip state and the simulated time.
struct SurgeonInput {
  std::int64_t stamp_ns = 0;
  Eigen::Vector3d tip_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_velocity = Eigen::Vector3d::Zero();
  bool in_contact = false;
  double contact_force = 0;
  // The fixture's force on the tool as the robot rendered it (RobotState.applied_f_ve);
  // the hand feels it. Zero in free motion.
  Eigen::Vector3d fixture_force = Eigen::Vector3d::Zero();
};

struct Mark {
  int target = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // tip at the end of the dwell [m]
  double in_plane_error = 0;  // distance to the target centre in the drawing plane [m]
  double binormal_error = 0;  // signed, along the path's e_b at the target [m]
  double t = 0;               // since the trial start [s]
  bool given_up = false;      // no press above the threshold within phase_timeout_s
};

struct SurgeonOutput {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();     // hand force on the tip, base frame [N]
  Eigen::Vector3d intended = Eigen::Vector3d::Zero();  // x_d [m]
  Eigen::Vector3d reference = Eigen::Vector3d::Zero(); // x_d without tremor, drift, aim [m]
  Eigen::Vector3d tremor = Eigen::Vector3d::Zero();    // the tremor offset [m]
  Eigen::Vector2d drift = Eigen::Vector2d::Zero();     // the drift offset in plane (u, v) [m]
  Eigen::Vector2d misjudgement = Eigen::Vector2d::Zero();  // drift + aim less what felt guidance taught (u, v) [m]
  double co_contraction = 0;                           // [0, 1]
  DriveVector drive = DriveVector::Zero();             // per channel, [0, 1] of MVC
  Phase phase = Phase::kIdle;
  int segment = -1;           // index into the task's segments (-1: approach / none)
  int target = -1;            // target being approached or marked (-1: none)
  int marks_done = 0;
  bool mark_done_now = false; // a mark was completed on this update
  bool tracing = false;       // a trace segment is running (the error metric applies)
  bool in_transit = false;    // Task 3: between leaving the path and touching down again
  bool pedal = false;         // the trial runs: the enable pedal is held
  bool done = false;          // the task is finished
  double t = 0;               // since start() [s]
  double duration_s = 0;      // trial duration once done [s]
  double progress = 0;        // [0, 1]
};

class SimulatedSurgeon {
 public:
  // Throws config::ConfigError naming the invalid keys.
  void configure(const SurgeonParams& params);
  const SurgeonParams& params() const { return p_; }

  // Starts a trial of `task` (kept by pointer: the caller keeps it alive while it runs)
  // from the measured state. Reseeds from (seed, task.task). Allocates (the plan).
  void start(const path::TaskDefinition& task, const SurgeonInput& measured);
  // Ends the trial (or never started one): the hand holds the tool where it is,
  // muscles at rest, pedal released.
  void stop(const SurgeonInput& measured);
  // The simulation moved the robot under the hand (put it back at its start pose): the
  // hand takes hold of the tool where it is now with nothing carried over (filters,
  // pressing, feed-forward, muscles at rest, noise processes from the seed), so what
  // follows depends only on that pose. Ends a running trial as stop() does.
  void rest_at(const SurgeonInput& measured);

  // One step at in.stamp_ns. No allocation, no exceptions.
  void update(const SurgeonInput& in, SurgeonOutput& out);

  bool running() const { return running_; }
  const std::vector<Mark>& marks() const { return marks_; }
  // "task 2: target 3/6 (mark)" and the like; allocates (not for the control path).
  std::string status() const;
  // Simulated seconds since the running trial's first state (its duration once done; 0
  // before a trial).
  double trial_time_s() const { return !running_ ? 0.0 : done_ ? duration_ : t_; }

  // The noise processes on their own, for tests: advance the tremor by dt [s], the drift
  // by a distance ds along the path [m] (both from the main stream).
  Eigen::Vector3d step_tremor(double dt);
  Eigen::Vector2d step_drift(double ds);
  // The drift the person has at arc length s of the running task's path (u, v) [m].
  Eigen::Vector2d drift_at(double s) const { return drift_.at(s); }

 private:
  void reseed(std::uint64_t task_salt);
  // Where the person misplaces the line (u, v): drift + aim, less what felt guidance taught.
  Eigen::Vector2d misjudgement() const { return perception_.misjudgement(drift_.current(), aim_.value()); }
  void begin_step();
  void finish(SurgeonOutput& out);
  void record_mark(const SurgeonInput& in, bool given_up);
  void write_progress(SurgeonOutput& out);

  SurgeonParams p_;
  const path::TaskDefinition* task_ = nullptr;
  std::vector<Step> plan_;
  std::vector<Mark> marks_;
  std::size_t step_ = 0;
  bool running_ = false, done_ = false;
  bool pedal_down_ = false;  // latched from the first phase on the path to the end
  int total_targets_ = 0;

  // Clock.
  bool have_stamp_ = false;
  std::int64_t start_ns_ = 0, last_ns_ = 0;
  double t_ = 0, duration_ = 0;

  // The parts.
  RandomStream stream_;  // tremor, then muscle noise, every tick
  Tremor tremor_;
  Drift drift_;
  AimError aim_;
  MuscleDrive muscle_;
  ReferenceMotion motion_;
  Perception perception_;
  HandImpedance hand_;

  // Hand.
  Eigen::Vector3d hold_ = Eigen::Vector3d::Zero();  // idle / done hold point
  bool have_hold_ = false;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();  // tremor + drift + aim + correction of the last update
};

}  // namespace avf::sim
