// Delay before restarting a process that exited: exponential backoff with a cap and a
// reset once a run has lasted long enough. Pure: it sees durations, never a clock.
#pragma once

#include <chrono>

#include "launch_file.hpp"

namespace avf::supervisor {

class RestartBackoff {
 public:
  // Precondition: 0 < settings.initial <= settings.max (parse_launch_text checks it).
  explicit RestartBackoff(BackoffSettings settings);

  // The process exited after running for `run_time`; returns how long to wait before
  // starting it again: `initial` for the first restart and after any run that lasted
  // at least `reset_after`, otherwise twice the previous delay, at most `max`.
  std::chrono::milliseconds next_delay(std::chrono::milliseconds run_time);

  // Forget the history (next_delay() returns `initial` next time).
  void reset();

 private:
  BackoffSettings settings_;
  std::chrono::milliseconds upcoming_;  // the delay next_delay() returns unless reset
};

}  // namespace avf::supervisor
