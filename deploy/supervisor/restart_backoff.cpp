#include "restart_backoff.hpp"

#include <algorithm>
#include <cassert>

namespace avf::supervisor {

RestartBackoff::RestartBackoff(BackoffSettings settings)
    : settings_(settings), upcoming_(settings.initial) {
  assert(settings_.initial.count() > 0 && settings_.initial <= settings_.max);
}

std::chrono::milliseconds RestartBackoff::next_delay(std::chrono::milliseconds run_time) {
  if (run_time >= settings_.reset_after) upcoming_ = settings_.initial;
  const auto delay = upcoming_;
  // Doubling saturates at max, so upcoming_ never overflows however long the crash loop.
  upcoming_ = std::min(settings_.max, upcoming_ * 2);
  return delay;
}

void RestartBackoff::reset() { upcoming_ = settings_.initial; }

}  // namespace avf::supervisor
