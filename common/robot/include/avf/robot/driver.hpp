// The robot-driver tick without DDS and without a clock (ARCHITECTURE.md, Timing; issue 4):
// the service owns the 1 kHz clock, the topics and the backend's construction, and calls
//
//   sense(seq)   read the backend, evaluate model and force observer; the snapshot is
//                then RobotState(seq), to publish before waiting for the command
//   act(cmd, enable)
//                the FixtureCommand that arrived for this tick (or none), the operator's
//                enable; runs the watchdog, the safety stage, the hierarchical
//                controller, and writes the torque to the backend
//
// Watchdog (per tick): a valid command carrying this tick's seq is fresh. Without one
// the last valid force is used and the tick counts as missed; after
// missed_ticks_to_safe consecutive missed ticks the driver is in SAFE mode: the fixture
// force ramps to zero within safety.release_time_s, the trocar constraint and gravity
// compensation stay. The first fresh command leaves SAFE. A command with a non-finite
// force or |f_ve| > max_fixture_force is rejected (counted) and treated as missing.
// Every torque leaves through the safety stage (safety_stage.hpp: finite check, joint
// position limits, rate and magnitude limits), in every mode.
//
// Modes: ACTIVE (enable held, fixture force rendered), IDLE (enable released: force
// ramped to zero, trocar and gravity kept), SAFE (above), FAULT (a joint faster than its
// limit, a non-finite state, or the backend failing for backend_failures_to_fault
// ticks: no fixture force, torque = g(q) - fault_damping_rate M(q) qd, which brakes every
// joint with the same time constant; a fixed joint damping held over a period would be
// unstable on the light wrist joints). FAULT clears once the cause
// has been gone for fault_clear_s, the enable is released and the tool still passes
// through the trocar (within trocar.max_start_error); the rotation about the tool axis,
// the joint-3 set point and the flange depth are then re-seeded at the current pose.
//
// Deterministic: the same backend, commands and enables give the same torques, whatever
// the wall clock does (dt is the configured period). Real-time: sense()/act() allocate
// nothing and never throw.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/robot/backend.hpp"
#include "avf/robot/force_estimator.hpp"
#include "avf/robot/hierarchical_controller.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/safety_stage.hpp"
#include "avf/robot/types.hpp"

namespace avf::robot {

struct DriverParams {
  double period_s = 0.001;                 // control period = dt of every tick [s]
  std::int64_t missed_ticks_to_safe = 20;  // consecutive ticks without a fresh command
  double max_fixture_force = 50.0;         // a command with a larger |f_ve| is rejected [N]
  bool trocar_from_start_pose = false;     // true: trocar controller.trocar_depth above the start tip
  double trocar_point[3] = {0.50, 0.0, 0.25};  // base frame [m]
  double trocar_max_start_error = 0.01;    // refuse to start if the tool axis passes farther [m]
  std::int64_t backend_failures_to_fault = 10;
  double fault_damping_rate = 10.0;        // FAULT: tau = g - rate M qd [1/s]
  double fault_clear_s = 1.0;
  ModelParams model;
  ControllerParams controller;
  ForceEstimatorParams estimator;
  SafetyParams safety;

  // Declares the driver's keys on `s`, with sections model, controller, estimator, safety.
  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

enum class DriverMode { kIdle, kActive, kSafe, kFault };
const char* to_string(DriverMode m);

// A FixtureCommand as the driver needs it (not fixture::FixtureInput, the fixture law's
// input).
struct FixtureCommandInput {
  bool received = false;   // a command carrying the current tick's seq arrived in time
  std::uint64_t seq = 0;
  Eigen::Vector3d f_ve = Eigen::Vector3d::Zero();  // robot force at the tip, base frame [N]
  bool engaged = false;    // false: the fixture renders no force
};

// Everything RobotState(seq) carries, as of sense(seq).
struct DriverSnapshot {
  std::int64_t stamp_ns = 0;               // backend clock
  std::uint64_t seq = 0;
  DriverMode mode = DriverMode::kIdle;     // mode the previous act() left
  bool enabled = false;                    // enable of the previous act()
  VectorJ q = VectorJ::Zero(), qd = VectorJ::Zero(), tau_measured = VectorJ::Zero();
  VectorJ tau_commanded = VectorJ::Zero(); // written by the previous act()
  Eigen::Vector3d tip = Eigen::Vector3d::Zero(), tip_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d tool_axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d f_h = Eigen::Vector3d::Zero();          // estimated force on the tip
  Eigen::Vector3d trocar_error = Eigen::Vector3d::Zero(); // shaft point - trocar point
  double trocar_rotation_error = 0;        // of the previous act()
  bool in_contact = false;
  double contact_force = 0;
  Eigen::Vector3d applied_f_ve = Eigen::Vector3d::Zero(); // rendered by the previous act()
};

struct DriverCounters {
  std::uint64_t ticks = 0;
  std::uint64_t missed_commands = 0;     // ticks without a fresh command (last valid one used)
  std::uint64_t rejected_commands = 0;   // non-finite or absurd force
  std::uint64_t safe_mode_entries = 0;
  std::uint64_t fault_entries = 0;
  std::uint64_t fault_clears = 0;        // FAULT left: by itself (act()) or by restart()
  std::uint64_t backend_read_failures = 0;
  std::uint64_t backend_write_failures = 0;
  std::uint64_t force_saturated = 0;     // ticks with |f_ve| saturated or rate-limited
  std::uint64_t torque_saturated = 0;
  std::uint64_t torque_rate_limited = 0; // ticks with a joint torque rate-limited
  std::uint64_t position_limit_ticks = 0;   // ticks with a joint within the margin of a limit
  std::uint64_t position_push_removed = 0;  // ... and a torque into that limit removed
};

// Why the driver entered FAULT (the tick it entered; the first cause found, in the order
// below). Trivially copyable: handed from the control thread through a Mailbox.
struct FaultCause {
  enum class Kind : std::uint8_t {
    kNone,           // not in FAULT since the last start or clear
    kStateInvalid,   // the joint state was not finite or the model could not be evaluated
    kBackendReads,   // backend_failures_to_fault reads in a row gave no state
    kJointVelocity,  // a joint faster than safety.velocity_scale times its URDF limit
  };
  Kind kind = Kind::kNone;
  std::uint64_t tick = 0;  // the tick that entered FAULT
  int joint = -1;          // kJointVelocity: the joint furthest over its limit, 0-based
  double value = 0;        // its speed [rad/s, m/s for the prismatic last joint]
  double limit = 0;        // its limit, same unit
};
// A sentence for the diagnostic and the log: the cause with its figures, what the robot
// does in FAULT and how it clears (`simulation`: also the reset). Allocates: not for the
// control thread.
std::string fault_text(const FaultCause& c, bool simulation);

class Driver {
 public:
  // Loads the model, configures the stages. Throws config::ConfigError or
  // std::runtime_error (URDF) with the reason.
  void configure(const DriverParams& params, Backend& backend);
  const DriverParams& params() const { return p_; }

  // Reads the first state and sets the references (trocar point, orientation, joint 3).
  // Returns "" or why the driver cannot start (no state, state not finite, the tool not
  // in the trocar).
  std::string start();
  // After the backend moved the robot while the driver ran (the simulation put it back
  // at its start pose): the references, the force estimate and the limits start again
  // from the pose it reads now; counters are kept, the trocar point stays (the tool must
  // still pass through it). Only while IDLE, or in FAULT with the enable released (the
  // simulation's way out of a fault: the robot back at a pose through the trocar and at
  // rest; a real robot's FAULT clears by itself, see act()). Returns "" or why not (then
  // nothing changed). Formats nothing: callable from the control thread.
  std::string_view restart();

  bool sense(std::uint64_t seq);   // false: the backend gave no state (previous one kept)
  const DriverSnapshot& snapshot() const { return snap_; }
  void act(const FixtureCommandInput& command, bool enable);

  DriverMode mode() const { return mode_; }
  // The cause of the current or the last FAULT (kind kNone before the first).
  const FaultCause& fault_cause() const { return fault_cause_; }
  const DriverCounters& counters() const { return counters_; }
  std::uint32_t last_flags() const { return flags_; }      // SafetyFlag bits of the last act()
  const Kinematics& kinematics() const { return k_; }
  const ControllerOutput& controller_output() const { return out_; }
  const Eigen::Vector3d& trocar_point() const { return controller_.trocar_point(); }
  const RobotModel& model() const { return model_; }

  // Checks a command's force: finite and |f| <= max_fixture_force.
  bool command_valid(const Eigen::Vector3d& f_ve) const;
  // Distance of `trocar` from the tool axis line at the last sensed state [m].
  double trocar_miss(const Eigen::Vector3d& trocar) const;

 private:
  DriverParams p_;
  Backend* backend_ = nullptr;
  RobotModel model_;
  HierarchicalController controller_;
  ForceEstimator estimator_;
  SafetyStage safety_;
  BackendState bs_;
  Kinematics k_;
  ControllerOutput out_;
  ForceEstimate estimate_;
  DriverSnapshot snap_;
  DriverCounters counters_;
  DriverMode mode_ = DriverMode::kIdle;
  VectorJ tau_ = VectorJ::Zero();
  Eigen::Vector3d f_last_valid_ = Eigen::Vector3d::Zero();
  bool have_valid_ = false;
  bool safe_ = false;
  bool state_ok_ = false;
  std::uint32_t flags_ = 0;
  std::int64_t consecutive_missed_ = 0;
  std::int64_t consecutive_read_failures_ = 0;
  std::int64_t fault_quiet_ticks_ = 0;
  FaultCause fault_cause_;
  std::uint64_t seq_ = 0;

  // The estimate, the limits and the mode from the current pose (start and restart);
  // the applied fixture force ramps on from `f_ramping` (restart: an IDLE force still
  // ramping out), zero at start.
  void reset_stages(const Eigen::Vector3d& f_ramping = Eigen::Vector3d::Zero());
};

}  // namespace avf::robot
