// The robot's FAULT as experiment-logger sees it in RobotState.mode (docs/logger.md, "A
// trial in FAULT"). A trial whose robot enters FAULT is aborted, and no trial starts while
// the robot is in FAULT: in FAULT the trocar hold is off and only gravity compensation and
// damping act, so what the subject does then is no trial of the fixture (issue 15: a soak
// recorded 25 trials "completed", with metrics, in a FAULT that never cleared).
//
//   observe(fault, tick)   the RobotState listener, every sample (two relaxed atomics)
//   take_entry(tick)       the logger's main thread: true once per FAULT entry
//   in_fault()             any thread: the newest RobotState said FAULT
//
// One listener thread, one main thread. Header only, nothing allocates.
#pragma once

#include <atomic>
#include <cstdint>

namespace avf::logger {

class RobotFaultWatch {
 public:
  void observe(bool fault, std::uint64_t tick) {
    const bool was = fault_.exchange(fault, std::memory_order_relaxed);
    if (fault && !was) {
      entry_tick_.store(tick, std::memory_order_relaxed);
      entries_.fetch_add(1, std::memory_order_release);
    }
  }

  bool in_fault() const { return fault_.load(std::memory_order_relaxed); }
  std::uint64_t entry_tick() const { return entry_tick_.load(std::memory_order_relaxed); }

  // True (with the tick of the newest entry) if FAULT was entered since the last call.
  bool take_entry(std::uint64_t& tick) {
    const std::uint64_t n = entries_.load(std::memory_order_acquire);
    if (n == taken_) return false;
    taken_ = n;
    tick = entry_tick();
    return true;
  }

 private:
  std::atomic<bool> fault_{false};
  std::atomic<std::uint64_t> entry_tick_{0};
  std::atomic<std::uint64_t> entries_{0};
  std::uint64_t taken_ = 0;  // main thread's side
};

}  // namespace avf::logger
