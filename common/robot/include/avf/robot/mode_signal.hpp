// The driver's mode from the control thread to a normal-priority thread (robot-driver's
// service thread turns it into the heartbeat's state and text). The control thread only
// stores an atomic enum: it never formats, allocates or takes a lock the other side may
// hold (issue 14, defect 4: it used to copy the status text under the heartbeat's mutex).
//
// One writer thread, one reader thread. Header only, nothing allocates.
#pragma once

#include <atomic>

#include "avf/robot/driver.hpp"

namespace avf::robot {

class ModeSignal {
 public:
  // Control thread, every tick (one relaxed store: the mode is a value on its own, it
  // orders nothing else).
  void publish(DriverMode mode) { mode_.store(mode, std::memory_order_relaxed); }

  // Reader thread: true, with the mode in `mode`, when the mode differs from the last one
  // this returned (at first: from IDLE, the driver's mode at start). A mode that comes
  // and goes between two calls is not seen; the heartbeat shows the current one.
  bool changed(DriverMode& mode) {
    const DriverMode m = mode_.load(std::memory_order_relaxed);
    if (m == last_seen_) return false;
    last_seen_ = m;
    mode = m;
    return true;
  }

  DriverMode current() const { return mode_.load(std::memory_order_relaxed); }

 private:
  static_assert(std::atomic<DriverMode>::is_always_lock_free);
  std::atomic<DriverMode> mode_{DriverMode::kIdle};
  DriverMode last_seen_ = DriverMode::kIdle;  // reader's side
};

}  // namespace avf::robot
