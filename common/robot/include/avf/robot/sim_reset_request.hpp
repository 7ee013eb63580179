// COMMAND_SIM_RESET_ROBOT (simulation: the robot back at its start pose between two
// ticks; docs/robot.md, "Back to the start pose") across three threads, without a lock:
//
//   request(id)         the command listener: a reset was asked for
//   perform_pending()   the control thread, between two ticks: refused unless the
//                       backend is the simulation and the driver is IDLE or in FAULT
//                       (checked before the plant moves: Driver::restart() would refuse
//                       only after it), else performed by the caller's reset function;
//                       the outcome is handed on. In FAULT this is the simulation's way
//                       out: the tool may have left the trocar, and a FAULT clears by
//                       itself only with the tool through it again (docs/robot.md,
//                       "FAULT").
//   take_outcome()      the reply thread: the command id and outcome to answer
//
// The control thread only swaps atomics; the reply thread formats and publishes. A
// request that comes while another is pending replaces it (the newest is answered), as
// does an outcome the reply thread has not taken yet.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>

#include "avf/robot/driver.hpp"

namespace avf::robot {

class SimResetRequest {
 public:
  enum class Outcome : int {
    kDone = 0,           // the robot is at its start pose
    kNotIdle = 1,        // refused: the pedal is pressed (ACTIVE), or SAFE
    kNotSimulation = 2,  // refused: the backend is not the simulation
    kRestartFailed = 3,  // refused: Driver::restart() did not take the new pose (message())
    kFaultEnabled = 4,   // refused: in FAULT with the enable (pedal) pressed
  };
  // The reply's text for an outcome (static storage); kRestartFailed without its reason.
  static const char* text(Outcome outcome);
  // Reply thread, after take_outcome(): the text with the restart's reason where there is one.
  std::string message(Outcome outcome) const;

  // Listener thread. A command id of 0 is answered as 1 (0 means "none" here).
  void request(std::uint64_t command_id);

  // Control thread, between two ticks. If a reset is pending, decides it: `simulation`
  // false -> kNotSimulation; `mode` ACTIVE or SAFE -> kNotIdle; FAULT with `enabled` (the
  // enable of the last tick) -> kFaultEnabled; else `reset()` is called
  // (it repositions the plant and restarts the driver, returning "" on success or the
  // restart's reason, a string literal) -> kDone or kRestartFailed. Returns true if a
  // request was handled. No allocation, no throw (unless `reset` does).
  template <class Reset>
  bool perform_pending(bool simulation, DriverMode mode, bool enabled, Reset&& reset) {
    const std::uint64_t id = requested_id_.exchange(0);
    if (id == 0) return false;
    Outcome o = Outcome::kDone;
    if (!simulation) {
      o = Outcome::kNotSimulation;
    } else if (mode != DriverMode::kIdle && mode != DriverMode::kFault) {
      o = Outcome::kNotIdle;
    } else if (mode == DriverMode::kFault && enabled) {
      o = Outcome::kFaultEnabled;
    } else if (const std::string_view why = reset(); why.empty()) {
      ++pose_resets_;
    } else {
      o = Outcome::kRestartFailed;
      reason_.store(why.data());
    }
    outcome_.store(static_cast<int>(o));
    done_id_.store(id);
    return true;
  }

  // Control thread: successful resets so far (RobotState.pose_resets; those that cleared
  // a FAULT are the driver's fault_clears).
  std::uint32_t pose_resets() const { return pose_resets_; }

  // Reply thread: false if nothing is to be answered.
  bool take_outcome(std::uint64_t& command_id, Outcome& outcome);

 private:
  std::atomic<std::uint64_t> requested_id_{0};
  std::atomic<std::uint64_t> done_id_{0};
  std::atomic<int> outcome_{0};
  std::atomic<const char*> reason_{""};  // kRestartFailed: Driver::restart()'s literal
  std::uint32_t pose_resets_ = 0;
};

}  // namespace avf::robot
