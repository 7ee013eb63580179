#include "avf/core/periodic_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace avf {

void LoopStatistics::record(std::int64_t deadline_ns, std::int64_t wake_ns, std::uint64_t skipped) {
  const double late = static_cast<double>(std::max<std::int64_t>(0, wake_ns - deadline_ns));
  ++s_.ticks;
  s_.missed_periods += skipped;
  if (late > static_cast<double>(period_ns_)) ++s_.overruns;
  if (window_start_ns_ < 0) window_start_ns_ = last_wake_ns_ >= 0 ? last_wake_ns_ : wake_ns - period_ns_;
  ++s_.window_ticks;
  window_late_sum_ns_ += late;
  s_.window_late_max_ns = std::max(s_.window_late_max_ns, late);
  s_.window_late_mean_ns = window_late_sum_ns_ / static_cast<double>(s_.window_ticks);
  s_.window_duration_ns = static_cast<double>(wake_ns - window_start_ns_);
  last_wake_ns_ = wake_ns;
}

void LoopStatistics::reset_window() {
  s_.window_ticks = 0;
  s_.window_late_max_ns = 0;
  s_.window_late_mean_ns = 0;
  s_.window_duration_ns = 0;
  window_late_sum_ns_ = 0;
  window_start_ns_ = last_wake_ns_;
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t wall_clock_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

PeriodicLoop::PeriodicLoop(std::int64_t period_ns) : period_ns_(period_ns), stats_(period_ns) {}

void PeriodicLoop::start() { next_deadline_ns_ = monotonic_ns() + period_ns_; }

std::int64_t PeriodicLoop::wait_next() {
  timespec ts{};
  ts.tv_sec = next_deadline_ns_ / 1'000'000'000;
  ts.tv_nsec = next_deadline_ns_ % 1'000'000'000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  const std::int64_t now = monotonic_ns();
  const std::int64_t deadline = next_deadline_ns_;
  std::uint64_t skipped = 0;
  next_deadline_ns_ += period_ns_;
  if (now >= next_deadline_ns_) {
    // Fell behind by at least a whole period: skip to the first deadline in the future.
    const std::int64_t behind = now - next_deadline_ns_;
    const std::int64_t k = behind / period_ns_ + 1;
    skipped = static_cast<std::uint64_t>(k);
    next_deadline_ns_ += k * period_ns_;
  }
  record(deadline, now, skipped);
  return deadline;
}

std::int64_t PeriodicLoop::mark_tick() {
  const std::int64_t now = monotonic_ns();
  record(now, now, 0);
  return now;
}

void PeriodicLoop::record(std::int64_t deadline, std::int64_t now, std::uint64_t skipped) {
  if (reset_requested_.exchange(false)) stats_.reset_window();
  stats_.record(deadline, now, skipped);
  if (mutex_.try_lock()) {  // never block the loop on the heartbeat reader
    published_ = stats_.snapshot();
    mutex_.unlock();
  }
}

LoopStatistics::Snapshot PeriodicLoop::take_window() {
  std::lock_guard lock(mutex_);
  reset_requested_ = true;
  return published_;
}

LoopStatistics::Snapshot PeriodicLoop::peek() const {
  std::lock_guard lock(mutex_);
  return published_;
}

RealtimeReport apply_realtime(const RealtimeOptions& o) {
  RealtimeReport r;
  auto outcome = [&r](bool ok, const std::string& what) {
    (ok ? r.applied : r.failed).push_back(ok ? what : what + ": " + std::strerror(errno));
  };
  if (o.low_timer_slack) outcome(prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0, "timer slack 1 ns");
  if (o.lock_memory) outcome(mlockall(MCL_CURRENT | MCL_FUTURE) == 0, "mlockall");
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(o.cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    errno = rc;
    outcome(rc == 0, "affinity to CPU " + std::to_string(o.cpu));
  }
  if (o.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = o.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    errno = rc;
    outcome(rc == 0, "SCHED_FIFO priority " + std::to_string(o.fifo_priority));
  }
  return r;
}

void ThreadRealtime::apply_here(const char* thread_name) {
  const pthread_t self = pthread_self();
  const std::size_t n = count_.load(std::memory_order_acquire);
  for (std::size_t i = 0; i < n; ++i) {
    if (pthread_equal(threads_[i].load(std::memory_order_relaxed), self)) return;
  }
  std::lock_guard lock(mutex_);
  const std::size_t m = count_.load(std::memory_order_relaxed);
  for (std::size_t i = n; i < m; ++i) {
    if (pthread_equal(threads_[i].load(std::memory_order_relaxed), self)) return;
  }
  if (thread_name != nullptr) pthread_setname_np(self, thread_name);
  RealtimeReport r = apply_realtime(options_);
  if (!have_report_) {
    report_ = std::move(r);
    have_report_ = true;
  }
  if (m < kThreads) {
    threads_[m].store(self, std::memory_order_relaxed);
    count_.store(m + 1, std::memory_order_release);
  }
}

bool ThreadRealtime::take_report(RealtimeReport& out) {
  std::lock_guard lock(mutex_);
  if (!have_report_ || reported_) return false;
  reported_ = true;
  out = report_;
  return true;
}

}  // namespace avf
