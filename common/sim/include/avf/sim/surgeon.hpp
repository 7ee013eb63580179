// The simulated surgeon (issue 7, sim-operator): a person guiding the tool tip through
// the paper's Tasks 1-3 (Sec. IV) with a hand impedance, physiological tremor, slow drift
// and a per-subject skill, co-contracting the forearm to open the EMG virtual clutch
// before each Task 3 transit. Pure computation: no DDS, no wall clock.
//
// Hand law (base frame, the force the hand applies on the tool at the tip):
//
//   f_hand = s_c K (x_d - x) + s_c D (x_d' - x') - m_h x'' + f_push  |f_hand| <= max_force
//
//   x, x'   measured tip position and velocity (RobotState.tip_position, tip_velocity)
//   x''     backward difference of x', low-passed (time constant accel_filter_s)
//   x_d     the intended point: the task's reference (moving at the chosen speed) plus
//           the subject's drift (Ornstein-Uhlenbeck, in the drawing plane), aiming error
//           (per target) and tremor (a resonant 2nd-order process, 3-D); below the
//           surface by press_force / K while the hand means to press, above it while
//           hovering or in transit
//   x_d'    backward difference of x_d
//   s_c     1 + cocontraction_stiffening * c: co-contraction stiffens the hand
//   f_push  the person's learned model of the tool: push_force along the planned motion
//           (the tool's joint and paper friction need about 1-3 N to move it), plus,
//           while tracing, an effort that builds up while the tool lags behind
// The person also corrects, slowly, the tip error they see beyond a dead band: fully while
// positioning for a touch-down, across the line (with a leak) while tracing; the drift and
// the tremor are what they do not see. A guiding force they feel (the fixture's, across
// the line in the plane of the paper) is information: the visual correction does not wind
// up against it (an integrating visual loop would otherwise push the tip through any
// corridor to wherever the person misjudges the target), and while it pushes, their
// misjudgement across the line fades (they know the line lies beyond the push), a lesson
// kept for guidance_memory_s. Without a fixture nothing of this acts.
//
// Time: dt comes from the input stamps (RobotState.stamp_ns, the simulation's clock), so
// runs repeat exactly; a jump is clamped to max_dt_s. Randomness: one std::mt19937_64
// seeded from (seed, task) at start(); the drift and the aiming errors from streams of
// their own.
//
// Real-time: update() allocates nothing and never throws; configure() and start() may
// allocate and throw config::ConfigError.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "avf/config.hpp"
#include "avf/path/path.hpp"
#include "avf/path/tasks.hpp"

namespace avf::sim {

inline constexpr int kChannels = 8;  // muscle-drive channels (Myo armband electrodes)
using DriveVector = Eigen::Matrix<double, kChannels, 1>;

struct HandParams {
  double stiffness = 250.0;           // K [N/m]
  double damping = 12.0;              // D [N*s/m]
  double mass = 0.2;                  // m_h riding on the tool [kg]
  double cocontraction_stiffening = 1.0;  // K, D scale by 1 + this * c
  double max_force = 15.0;            // |f_hand| saturation [N]
  double accel_filter_s = 0.01;       // low-pass of the measured acceleration [s]
};

struct TremorParams {
  double frequency_hz = 9.5;          // centre of the resonant tremor process [Hz]
  double damping_ratio = 0.1;         // bandwidth about 2 * ratio * frequency
  double amplitude_rms = 0.3e-3;      // rms per axis of the tremor offset at skill 0.5 [m]
};

// The drift is where the person believes the line (or the tip) is, wrong by a slowly
// varying amount: a function of the place on the path the person works at (an
// Ornstein-Uhlenbeck process along the arc length, drawn per (seed, task) at start()), so
// the same subject misjudges the same place alike in both conditions, however fast each
// trial went (at the tracing speed, length_scale 18 mm is a correlation time of 1.5 s).
struct DriftParams {
  double sigma = 1.2e-3;              // stationary std per in-plane axis at skill 0.5 [m]
  double length_scale = 0.018;        // correlation length along the path [m]
  double max_offset = 5e-3;           // |drift| is clamped to this [m]
};

struct MotionParams {
  double trace_speed = 0.012;         // tracing speed along the curve at skill 0.5 [m/s]
  double move_speed = 0.025;          // mean speed of point-to-point moves in the air [m/s]
  double max_lead = 0.004;            // the intended point runs at most this far ahead of the tip [m]
  double corner_radius_ref = 0.02;    // slower where the radius of curvature is below this (2/3 power law) [m]
  double hover_height = 0.003;        // lift between targets (Task 2) and before touching down [m]
  double transit_height = 0.008;      // lift in a Task 3 transit (beyond the normal corridor) [m]
  double press_force = 1.5;           // normal force while tracing [N]
  double mark_force = 2.0;            // normal force aimed at while marking [N]
  double mark_force_threshold = 1.0;  // a mark counts while the contact force is above this [N]
  double mark_dwell_s = 0.3;          // for this long [s]
  double aim_error_sd = 0.6e-3;       // per target, per in-plane axis, at skill 0.5 [m]
  double push_force = 1.5;            // learned feed-forward along the motion against the tool's friction [N]
  double extra_push_max = 4.0;        // tracing: up to this much more while the tool lags [N]
  double extra_push_rate = 3.0;       // ... built up at this rate while lagging by more than max_lead / 2 [N/s]
  double visual_time_constant_s = 0.4;  // positioning on a target: visual correction of the tip error [s]
  double visual_dead_band = 1.0e-3;   // errors below this are not seen (about the line width) [m]
  double visual_max_correction = 0.008;  // |correction| limit [m]
  double placement_tolerance = 1.0e-3;  // press a target once the tip is this close to the aim point [m]
  double phase_timeout_s = 5.0;       // a touch-down or mark that does not happen in this time is given up [s]
  bool reverse = false;               // Task 1: trace from the curve's end to its start
  // Felt guidance (the fixture's force on the tool across the line, in the plane of the
  // paper): the person stops pushing against it and learns from it where the line is.
  double guidance_filter_s = 0.3;     // low-pass of the felt force [s]
  double guidance_felt = 0.3;         // above this the visual correction stops pushing against it [N]
  double guidance_recentre_s = 0.3;   // ... and the misjudgement across the line fades at this rate [s]
  double guidance_memory_s = 3.0;     // what was learnt from the push fades over this once it stops [s]
};

struct MuscleParams {
  double rest = 0.05;                 // drive at rest [MVC]
  double trace = 0.08;                // drive while holding the tool on the paper [MVC]
  double clutch = 0.7;                // co-contraction to open the clutch [MVC]
  double channel_spread = 0.1;        // per-channel gain 1 +- this (uniform, per subject)
  double noise = 0.01;                // std of a slow per-channel fluctuation [MVC]
  double rise_time_s = 0.08;          // first-order time constant of contraction [s]
  double relax_time_s = 0.15;         // ... and of relaxation [s]
  double clutch_lead_s = 0.7;         // contraction held before lifting (the EMG chain's delay) [s]
  double relax_distance = 0.006;      // relax once the tool is this close to the transit's target (in plane) [m]
};

struct SurgeonParams {
  std::uint64_t seed = 1;
  double skill = 0.5;                 // 0 novice .. 1 expert: scales tremor, drift, aim (1.5 - skill) and speed (0.8 + 0.4 skill)
  double max_dt_s = 0.01;             // clamp of the step from the stamps [s]
  // Pedal: false: held for the whole trial; true: pressed once the tool is on the path
  // (the first trace, hover or mark), as a surgeon places the tool before enabling.
  bool pedal_on_path = false;
  HandParams hand;
  TremorParams tremor;
  DriftParams drift;
  MotionParams motion;
  MuscleParams muscle;

  // Declares every key (type, default, unit, bounds) except seed and skill, which
  // sim-operator takes from its subject table.
  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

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

enum class Phase {
  kIdle,       // no trial: the hand holds the tool where it was
  kMove,       // point-to-point move in the air
  kTouchDown,  // descending onto the paper
  kTrace,      // tracing the curve in contact
  kHoverTrace, // following the curve a little above the paper (Task 2, between targets)
  kMark,       // pressing on a target centre
  kCoContract, // Task 3: contracting before a transit
  kDone,       // task finished: holding
};
const char* to_string(Phase p);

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

  // The noise processes on their own, for tests: advance the tremor by dt [s], the drift
  // by a distance ds along the path [m].
  Eigen::Vector3d step_tremor(double dt);
  Eigen::Vector2d step_drift(double ds);
  // The drift the person has at arc length s of the running task's path (u, v) [m].
  Eigen::Vector2d drift_at(double s) const;

 private:
  struct Step {
    Phase phase = Phase::kMove;
    int segment = -1;
    int target = -1;
    Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();  // kMove, kTouchDown
    double s_from = 0, s_to = 0;  // kTrace, kHoverTrace; the other phases: where on the path (from, to) it works
    double duration = 0;          // kMove, kTouchDown: min-jerk duration; kCoContract: hold [s]
    bool transit = false;         // part of a Task 3 transit
    bool relax_near_end = false;  // muscles relax once within relax_distance of `to`
  };

  void reseed(std::uint64_t task_salt);
  void draw_drift();
  double path_s(const Eigen::Vector3d& p) const;  // arc length of p's nearest path point
  // Where the person misplaces the line (u, v): drift + aim, less what felt guidance taught.
  Eigen::Vector2d misjudgement() const { return drift_ + aim_ + calib_; }
  void plan(const SurgeonInput& measured);
  void add_move(int segment, int target, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                Phase phase, bool transit, bool relax_near_end);
  void begin_step();
  double speed_at(double s) const;
  Eigen::Vector3d above(const Eigen::Vector3d& p, double height) const;  // along the plane normal
  void finish(SurgeonOutput& out);
  void record_mark(const SurgeonInput& in, bool given_up);

  SurgeonParams p_;
  double noise_scale_ = 1.0, speed_scale_ = 1.0;
  const path::TaskDefinition* task_ = nullptr;
  std::vector<Step> plan_;
  std::vector<Mark> marks_;
  std::size_t step_ = 0;
  bool running_ = false, done_ = false;
  bool pedal_down_ = false;  // latched from the first phase on the path to the end

  std::mt19937_64 rng_{1};
  std::normal_distribution<double> normal_{0.0, 1.0};

  // Clock.
  bool have_stamp_ = false;
  std::int64_t start_ns_ = 0, last_ns_ = 0;
  double t_ = 0, step_t_ = 0, duration_ = 0;

  // Processes.
  Eigen::Vector3d tremor_x_ = Eigen::Vector3d::Zero(), tremor_v_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d drift_ = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> drift_table_;  // drift every kDriftStep of arc length from drift_s0_
  double drift_s0_ = 0;
  double s_here_ = 0;       // where on the path the person works now (drift)
  double s_felt_ = 0;       // the tip's nearest path point (warm-started): across the line there is felt guidance
  Eigen::Vector2d aim_ = Eigen::Vector2d::Zero();  // aiming error in use (u, v), blended
  Eigen::Vector2d aim_target_ = Eigen::Vector2d::Zero();  // ... toward this one
  int aim_for_ = -1;        // the target aim_target_ was drawn for
  double c_ = 0.05, c_target_ = 0.05;
  DriveVector channel_gain_ = DriveVector::Ones(), channel_noise_ = DriveVector::Zero();

  // Step state.
  double s_ref_ = 0;        // intended arc length on the curve (trace / hover trace)
  double s_tip_ = 0;        // the tip's projection (warm-started)
  double s_dot_ = 0;
  double dwell_ = 0;        // mark: time above the force threshold
  bool relaxed_ = false;
  bool placed_ = false;     // touch-down: positioned, now pressing
  double press_t_ = 0;

  // Hand.
  Eigen::Vector3d hold_ = Eigen::Vector3d::Zero();  // idle / done hold point
  bool have_hold_ = false;
  Eigen::Vector3d base_ = Eigen::Vector3d::Zero();  // the planned point (no noise, no press)
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero();  // tremor + drift + aim of the last update
  Eigen::Vector3d correction_ = Eigen::Vector3d::Zero();  // visual correction, base frame [m]
  Eigen::Vector3d push_ = Eigen::Vector3d::Zero();  // feed-forward force [N]
  Eigen::Vector3d guidance_ = Eigen::Vector3d::Zero();  // felt fixture force, in plane, low-passed [N]
  Eigen::Vector2d calib_ = Eigen::Vector2d::Zero();     // misjudgement corrected by felt guidance (u, v) [m]
  double effort_ = 0;       // extra push while the tool lags along the curve [N]
  bool hover_waiting_ = false;  // hovering, the intended point waits for the lagging tool
  Eigen::Vector3d base_prev_ = Eigen::Vector3d::Zero();
  double press_ = 0;        // normal force the hand currently means to press with [N]
  Eigen::Vector3d x_d_prev_ = Eigen::Vector3d::Zero();
  bool have_x_d_ = false;
  Eigen::Vector3d v_prev_ = Eigen::Vector3d::Zero(), accel_ = Eigen::Vector3d::Zero();
  bool have_v_ = false;
  int total_targets_ = 0;
};

}  // namespace avf::sim
