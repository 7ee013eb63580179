// sim-operator's trials without DDS: what happens on each RobotState (TrialRunner) and
// the two waits on other processes' answers that the service's main thread runs on the
// wall clock (ResetWait for robot-driver's reset, StopRetry for experiment-logger's
// trial stop). The service converts messages, owns the threads and calls these.
//
// A trial (TrialRunner::update, once per RobotState, in its order):
//   1. a request taken this tick starts or stops a trial. With reset_robot a start asks
//      robot-driver to put the robot back at its start pose (reset_wanted) and waits for
//      the first RobotState whose pose_resets changed; there the hand takes hold afresh
//      (SimulatedSurgeon::rest_at) and the task starts settle_s of simulated time later.
//      Without an answer (reset_failed) the task starts at once, where the tool is.
//   2. the surgeon's update: the hand wrench of this tick;
//   3. during an EMG MVC calibration the forearm contracts fully (drive 1 = its MVC): from
//      the tick that took intent-estimator's prompt (MvcPrompt, from the latched
//      avf/calibration, never from vfctl's command: sim-operator may not have matched vfctl
//      yet) until the prompt says the recording ended, at most its lead-in + window +
//      kMvcOverrun_s of simulated time (an estimator that died mid-recording leaves its
//      prompt latched);
//   4. the pedal is due on every change and every pedal_period_s of simulated time, the
//      muscle drive on the first tick and every drive_period_s of simulated time;
//   5. a task done is reported once (completed_task) and the hand goes idle.
// Everything is computed from the RobotState stamps and the seeded surgeon: in lockstep
// a trial does not depend on when its command arrived on the wall clock. The stamps are
// continued across a restart of robot-driver (ContinuedClock): the plan goes on rather
// than waiting for the new driver's clock to catch up with the old one.
//
// Real-time: update() allocates only when a task starts (the surgeon's plan); it never
// throws (the subjects' seed and skill were validated with the configuration).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include "avf/core/continued_clock.hpp"
#include "avf/path/tasks.hpp"
#include "avf/sim/operator_params.hpp"
#include "avf/sim/surgeon.hpp"

namespace avf::sim {

// The session's wish: a trial of `task` by the subject (seed, skill), or none.
struct TrialRequest {
  bool active = false;
  int task = 0;  // 1..3
  std::uint64_t seed = 1;
  double skill = 0.5;
};

// intent-estimator's announcement of its calibration recording (avf/calibration, latched):
// while `contract`, recording `command_id` wants the subject's full contraction; its window
// opens lead_in_s after the prompt and lasts window_s (of the EMG stream's time, which is
// simulated time with myo-bridge's sim clock). Not contract: no recording, or a rest one.
struct MvcPrompt {
  std::uint64_t command_id = 0;
  bool contract = false;
  double lead_in_s = 0;
  double window_s = 0;
};

// One RobotState as the runner needs it, and what reached the control side since the last.
struct TrialTick {
  SurgeonInput state;
  std::uint32_t pose_resets = 0;          // RobotState.pose_resets
  const TrialRequest* request = nullptr;  // a new request, taken this tick (else null)
  const MvcPrompt* prompt = nullptr;      // a new calibration prompt, taken this tick (else null)
  bool reset_failed = false;              // robot-driver refused the reset or did not answer in time
};

// What to publish for this tick (the surgeon's output is TrialRunner::output()).
struct TrialTickOutput {
  bool pedal_due = false;     // publish the pedal (output().pedal), before the hand wrench
  bool drive_due = false;     // publish the muscle drive (output().drive, co_contraction)
  bool reset_wanted = false;  // ask robot-driver to reset the simulated robot now
  int completed_task = 0;     // the task completed on this tick (0: none) ...
  double completed_duration_s = 0;  // ... in this much simulated time
  int completed_marks = 0;          // ... with this many marks
};

// Loads task1.json .. task3.json from `dir` (index k - 1); throws config::ConfigError
// under "sim_operator.tasks_dir".
std::array<path::TaskDefinition, 3> load_tasks(const std::filesystem::path& dir);

class TrialRunner {
 public:
  // How long past the announced window the contraction may last when the end of the
  // recording is not heard (the stream lags simulated time by its frames' delivery) [s].
  static constexpr double kMvcOverrun_s = 1.5;

  enum class Start { kNone, kAwaitReset, kSettle };

  // Throws config::ConfigError for invalid surgeon parameters. The tasks are kept.
  void configure(const OperatorParams& params, std::array<path::TaskDefinition, 3> tasks);
  void update(const TrialTick& in, TrialTickOutput& out);

  // The surgeon's output of the last update (kept between ticks: a tick with a
  // non-finite tip state only zeroes the force).
  const SurgeonOutput& output() const { return out_; }
  const SimulatedSurgeon& surgeon() const { return surgeon_; }
  const TrialRequest& current() const { return current_; }
  Start starting() const { return starting_; }
  std::uint64_t ticks() const { return ticks_; }  // RobotStates seen
  std::int64_t pedal_period_ns() const { return pedal_period_ns_; }
  // The surgeon's status ("task 2: target 3/6 (mark)"); allocates.
  std::string status() const { return surgeon_.status(); }
  double trial_time_s() const { return surgeon_.trial_time_s(); }
  // Times robot-driver's clock went back (a restarted driver) and the runner went on.
  std::uint64_t clock_restarts() const { return clock_.restarts(); }

 private:
  void start_task(const SurgeonInput& measured);

  OperatorParams p_;
  std::array<path::TaskDefinition, 3> tasks_;
  SimulatedSurgeon surgeon_;
  SurgeonParams sp_;
  SurgeonOutput out_;
  TrialRequest current_;
  Start starting_ = Start::kNone;
  std::uint32_t resets_seen_ = 0;
  std::int64_t settle_until_ns_ = 0;
  std::int64_t mvc_until_ns_ = 0;
  std::uint64_t mvc_command_ = 0;  // the recording contracted for (a prompt taken twice acts once)
  bool pedal_out_ = false;
  std::int64_t next_pedal_ns_ = 0, pedal_period_ns_ = 0;
  std::int64_t next_drive_ns_ = 0;
  std::uint64_t ticks_ = 0;
  bool reported_done_ = false;
  ContinuedClock clock_;
};

// The wall-clock fill-in of the pedal while no RobotState arrives: due once period_ns
// passed since the last pedal written by either thread.
inline bool pedal_fill_in_due(std::int64_t now_ns, std::int64_t last_written_ns, std::int64_t period_ns) {
  return now_ns - last_written_ns >= period_ns;
}

// The answer to one command, matched by its command_id: expected by the thread that sends
// the command, offered every CommandReply by the reply listener. Locks (not for the
// control path).
class ReplySlot {
 public:
  struct Reply {
    bool ok = false;
    std::string message;
  };
  void expect(std::uint64_t command_id) {
    std::lock_guard lock(mutex_);
    id_ = command_id;
    reply_.reset();
  }
  void offer(std::uint64_t command_id, bool ok, std::string message) {
    std::lock_guard lock(mutex_);
    if (id_ != 0 && command_id == id_) reply_ = Reply{ok, std::move(message)};
  }
  std::optional<Reply> reply() const {
    std::lock_guard lock(mutex_);
    return reply_;
  }

 private:
  mutable std::mutex mutex_;
  std::uint64_t id_ = 0;
  std::optional<Reply> reply_;
};

// robot-driver's answer to COMMAND_SIM_RESET_ROBOT, awaited for timeout_s of wall time.
class ResetWait {
 public:
  enum class Result { kIdle, kWaiting, kReset, kRefused, kTimedOut };
  void configure(double timeout_s) { timeout_ns_ = static_cast<std::int64_t>(timeout_s * 1e9); }
  void begin(std::int64_t now_ns) {
    deadline_ns_ = now_ns + timeout_ns_;
    waiting_ = true;
  }
  // kRefused and kTimedOut: the trial starts where the tool is (TrialTick.reset_failed).
  Result poll(std::int64_t now_ns, bool answered, bool ok);
  bool waiting() const { return waiting_; }

 private:
  std::int64_t timeout_ns_ = 3'000'000'000, deadline_ns_ = 0;
  bool waiting_ = false;
};

// The simulated staff's answer to a FAULT between trials (docs/sim-operator.md, "A
// FAULT"): while the robot is in FAULT, no trial runs (experiment-logger aborted it and
// starts none) and no trial's reset is awaited, COMMAND_SIM_RESET_ROBOT is due at once
// and again every period_s until the FAULT is gone (a reset refused, e.g. with the pedal
// still pressed, is asked again). Each request's answer is reported once.
class FaultReset {
 public:
  void configure(double period_s) { period_ns_ = static_cast<std::int64_t>(period_s * 1e9); }
  // True if a reset is to be sent now (then it counts as sent at `now_ns`).
  bool due(std::int64_t now_ns, bool robot_fault, bool trial_running, bool trial_reset_waiting);
  // True once per request sent, when its answer has come (`answered`): report it.
  bool take_report(bool answered);

 private:
  std::int64_t period_ns_ = 2'000'000'000, last_sent_ns_ = 0;
  bool sent_ = false;       // a request was ever sent (the first is due at once)
  bool reported_ = true;    // the last request's answer was reported
};

// COMMAND_TRIAL_STOP to experiment-logger, sent at once and again every retry_s until it
// answers (a logger that has just been restarted may not hear the first), at most
// kMaxSends times; given up when the session moved on (the trial is no longer the active
// one: never stop another).
class StopRetry {
 public:
  static constexpr int kMaxSends = 10;
  enum class Action { kIdle, kWait, kSend, kAnswered, kMovedOn, kGaveUp };
  void configure(double retry_s) { retry_ns_ = static_cast<std::int64_t>(retry_s * 1e9); }
  // A stop of `trial` (SessionState.trial_id; 0: not known, e.g. autostart) to send.
  void begin(std::int64_t now_ns, std::uint32_t trial);
  // `answered`: the logger's reply arrived; `session_trial`: the active trial now (0: none).
  Action poll(std::int64_t now_ns, bool answered, std::uint32_t session_trial);
  int sends() const { return sends_; }
  bool active() const { return active_; }

 private:
  std::int64_t retry_ns_ = 2'000'000'000, next_ns_ = 0;
  std::uint32_t trial_ = 0;
  int sends_ = 0;
  bool active_ = false;
};

}  // namespace avf::sim
