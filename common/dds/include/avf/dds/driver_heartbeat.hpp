// What robot-driver shows in its heartbeat: the counters (docs/robot.md, "Heartbeat
// counters") and, per driver mode, the process state and status text.
//
// The listeners and the wait bump their counters directly; the control thread stores
// the driver's totals once per tick (relaxed atomic stores, nothing else); set_mode()
// formats and takes the context's lock, so only the normal-priority service thread
// calls it.
#pragma once

#include <atomic>
#include <cstdint>

#include "avf/dds/service.hpp"
#include "avf/robot/driver.hpp"

namespace avf {

class DriverHeartbeat {
 public:
  using Counter = std::atomic<std::int64_t>;

  // Registers the counters, in the order `vfctl status` lists them.
  explicit DriverHeartbeat(ServiceContext& ctx) : ctx_(ctx) {
    late_commands = &ctx.counter("late_commands");
    missed_commands_ = &ctx.counter("missed_commands");
    rejected_commands_ = &ctx.counter("rejected_commands");
    safe_mode_entries_ = &ctx.counter("safe_mode_entries");
    fault_entries_ = &ctx.counter("fault_entries");
    fault_clears_ = &ctx.counter("fault_clears");
    rejected_hand_wrenches = &ctx.counter("rejected_hand_wrenches");
    missed_hand_wrenches = &ctx.counter("missed_hand_wrenches");
    backend_failures_ = &ctx.counter("backend_failures");
    force_saturated_ = &ctx.counter("force_saturated_ticks");
    late_hand_wrenches = &ctx.counter("late_hand_wrenches");
    torque_rate_limited_ = &ctx.counter("torque_rate_limited_ticks");
    joint_limit_ = &ctx.counter("joint_limit_ticks");
  }

  // Counted where they happen.
  Counter* late_commands;
  Counter* rejected_hand_wrenches;
  Counter* missed_hand_wrenches;
  Counter* late_hand_wrenches;

  // Control thread, once per tick: the driver's totals.
  void store(const robot::DriverCounters& c) {
    put(missed_commands_, c.missed_commands);
    put(rejected_commands_, c.rejected_commands);
    put(safe_mode_entries_, c.safe_mode_entries);
    put(fault_entries_, c.fault_entries);
    put(fault_clears_, c.fault_clears);
    put(backend_failures_, c.backend_read_failures + c.backend_write_failures);
    put(force_saturated_, c.force_saturated);
    put(torque_rate_limited_, c.torque_rate_limited);
    put(joint_limit_, c.position_limit_ticks);
  }

  // Service thread: DEGRADED while in SAFE or FAULT, with the mode in the status text.
  void set_mode(robot::DriverMode m) {
    switch (m) {
      case robot::DriverMode::kIdle: ctx_.set_state(msg::PROCESS_RUNNING, "idle"); break;
      case robot::DriverMode::kActive: ctx_.set_state(msg::PROCESS_RUNNING, "active"); break;
      case robot::DriverMode::kSafe: ctx_.set_state(msg::PROCESS_DEGRADED, "safe: no fresh fixture commands"); break;
      case robot::DriverMode::kFault: ctx_.set_state(msg::PROCESS_DEGRADED, "fault"); break;
    }
  }
  // Service thread: a FAULT's cause in the status text (robot::fault_text()).
  void set_fault(const std::string& cause) { ctx_.set_state(msg::PROCESS_DEGRADED, "fault: " + cause); }

 private:
  static void put(Counter* c, std::uint64_t v) { c->store(static_cast<std::int64_t>(v), std::memory_order_relaxed); }

  ServiceContext& ctx_;
  Counter* missed_commands_;
  Counter* rejected_commands_;
  Counter* safe_mode_entries_;
  Counter* fault_entries_;
  Counter* fault_clears_;
  Counter* backend_failures_;
  Counter* force_saturated_;
  Counter* torque_rate_limited_;
  Counter* joint_limit_;
};

}  // namespace avf
