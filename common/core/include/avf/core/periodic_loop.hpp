// A periodic loop on absolute deadlines (CLOCK_MONOTONIC, clock_nanosleep with
// TIMER_ABSTIME), with overrun statistics, and the real-time set-up of a process.
#pragma once
#include <array>

#include <pthread.h>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace avf {

// Statistics of a periodic loop, pure bookkeeping (no clock in here, so it is tested
// with chosen numbers). Times in nanoseconds.
class LoopStatistics {
 public:
  struct Snapshot {
    std::uint64_t ticks = 0;          // ticks since start
    std::uint64_t overruns = 0;       // ticks that woke later than one period after their deadline
    std::uint64_t missed_periods = 0; // deadlines skipped entirely because of overruns
    double window_late_mean_ns = 0;   // mean wake-up lateness in the current window
    double window_late_max_ns = 0;    // worst wake-up lateness in the current window
    std::uint64_t window_ticks = 0;   // ticks in the current window
    double window_duration_ns = 0;    // time covered by the window
    double rate_hz() const {
      return window_duration_ns > 0 ? 1e9 * static_cast<double>(window_ticks) / window_duration_ns : 0.0;
    }
  };

  explicit LoopStatistics(std::int64_t period_ns) : period_ns_(period_ns) {}

  // One tick: the loop meant to wake at `deadline_ns` and woke at `wake_ns`.
  // `skipped` deadlines were dropped because the loop fell behind.
  void record(std::int64_t deadline_ns, std::int64_t wake_ns, std::uint64_t skipped = 0);

  // Current figures; the window (mean/max/rate) covers ticks since the last reset_window().
  Snapshot snapshot() const { return s_; }
  void reset_window();

 private:
  std::int64_t period_ns_;
  Snapshot s_;
  double window_late_sum_ns_ = 0;
  std::int64_t window_start_ns_ = -1;
  std::int64_t last_wake_ns_ = -1;
};

// Sleeps to absolute deadlines k * period after start(). If the loop falls behind by
// more than a period, the missed deadlines are skipped (counted) rather than run back
// to back, so a stall never turns into a burst of ticks.
class PeriodicLoop {
 public:
  explicit PeriodicLoop(std::int64_t period_ns);

  void start();               // first deadline = now + period
  // Sleeps until the next deadline; returns the deadline it woke for.
  std::int64_t wait_next();
  // A tick of a free-running loop (robot-driver in lockstep): counted at the current time
  // with no deadline and no sleep, so the heartbeat still shows the tick rate.
  std::int64_t mark_tick();
  std::int64_t period_ns() const { return period_ns_; }
  std::int64_t next_deadline_ns() const { return next_deadline_ns_; }

  // Thread-safe copy for the heartbeat thread; the window is reset by the reader.
  LoopStatistics::Snapshot take_window();
  LoopStatistics::Snapshot peek() const;

 private:
  void record(std::int64_t deadline, std::int64_t now, std::uint64_t skipped);

  std::int64_t period_ns_;
  std::int64_t next_deadline_ns_ = 0;
  LoopStatistics stats_;
  mutable std::mutex mutex_;  // taken by wait_next only with try_lock
  LoopStatistics::Snapshot published_;
  std::atomic<bool> reset_requested_{false};
};

std::int64_t monotonic_ns();
std::int64_t wall_clock_ns();

// Real-time set-up (STYLE: mlockall, SCHED_FIFO and CPU affinity when allowed, each
// failure reported). Returns one line per step saying what happened.
struct RealtimeOptions {
  bool lock_memory = false;
  int fifo_priority = 0;          // 0: keep SCHED_OTHER
  int cpu = -1;                   // -1: no affinity
  bool low_timer_slack = true;    // prctl(PR_SET_TIMERSLACK, 1)
};
struct RealtimeReport {
  std::vector<std::string> applied;
  std::vector<std::string> failed;
};
RealtimeReport apply_realtime(const RealtimeOptions& options);

// The real-time set-up of a thread the process does not start: the middleware's listener
// thread that runs a control law or hands a control input over. apply_here() is called
// at the top of every callback; it applies `options` to each new calling thread, once
// (after that: a few atomic loads, no lock, no system call). The first thread's report
// waits for take_report(), from a thread that may log. Up to kThreads threads are
// remembered; a further one is switched on each of its calls (the middleware uses one
// or two threads per reader).
class ThreadRealtime {
 public:
  static constexpr std::size_t kThreads = 4;
  explicit ThreadRealtime(const RealtimeOptions& options) : options_(options) {}
  void apply_here(const char* thread_name);
  // true once, when the first thread's report is there.
  bool take_report(RealtimeReport& out);
  std::size_t threads() const { return count_.load(std::memory_order_acquire); }

 private:
  RealtimeOptions options_;
  std::array<std::atomic<pthread_t>, kThreads> threads_{};
  std::atomic<std::size_t> count_{0};
  std::mutex mutex_;  // only while a new thread is switched, and in take_report()
  RealtimeReport report_;
  bool have_report_ = false, reported_ = false;
};

}  // namespace avf
