// LoopStatistics with chosen numbers, and the loop against the real clock only for
// properties that hold on a noisy machine (no timing thresholds).
#include <gtest/gtest.h>

#include <sys/prctl.h>

#include <atomic>
#include <thread>

#include "avf/core/periodic_loop.hpp"

namespace avf {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(LoopStatistics, LatenessMeanMaxAndOverruns) {
  LoopStatistics s(kMs);
  // Deadlines at 1, 2, 3, 4 ms; wake-ups 10 us, 30 us, 1.5 ms (overrun), 0 late.
  s.record(1 * kMs, 1 * kMs + 10'000);
  s.record(2 * kMs, 2 * kMs + 30'000);
  s.record(3 * kMs, 3 * kMs + 1'500'000);
  s.record(4 * kMs, 4 * kMs);
  const auto snap = s.snapshot();
  EXPECT_EQ(snap.ticks, 4u);
  EXPECT_EQ(snap.overruns, 1u);
  EXPECT_DOUBLE_EQ(snap.window_late_max_ns, 1'500'000.0);
  EXPECT_DOUBLE_EQ(snap.window_late_mean_ns, (10'000.0 + 30'000.0 + 1'500'000.0) / 4.0);
}

TEST(LoopStatistics, EarlyWakeIsNotNegativeLateness) {
  LoopStatistics s(kMs);
  s.record(5 * kMs, 5 * kMs - 20'000);
  EXPECT_DOUBLE_EQ(s.snapshot().window_late_mean_ns, 0.0);
}

TEST(LoopStatistics, WindowResetKeepsTotals) {
  LoopStatistics s(kMs);
  for (int k = 1; k <= 10; ++k) s.record(k * kMs, k * kMs + 5'000);
  s.record(11 * kMs, 11 * kMs + 2 * kMs, 1);  // overrun with one skipped deadline
  s.reset_window();
  for (int k = 13; k <= 1012; ++k) s.record(k * kMs, k * kMs + 1'000);
  const auto snap = s.snapshot();
  EXPECT_EQ(snap.ticks, 1011u);
  EXPECT_EQ(snap.overruns, 1u);
  EXPECT_EQ(snap.missed_periods, 1u);
  EXPECT_EQ(snap.window_ticks, 1000u);
  EXPECT_DOUBLE_EQ(snap.window_late_max_ns, 1'000.0);
  // 1000 ticks from the last wake of the previous window (13 ms) to 1012.001 ms.
  EXPECT_NEAR(snap.rate_hz(), 1000.0 / 0.999001, 1e-6);
}

TEST(PeriodicLoop, DeadlinesAreAbsoluteAndStrictlyIncreasing) {
  PeriodicLoop loop(2 * kMs);
  loop.start();
  const std::int64_t first_deadline = loop.next_deadline_ns();
  std::int64_t previous = 0;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t d = loop.wait_next();
    EXPECT_GE(monotonic_ns(), d);  // never wakes before its deadline
    EXPECT_GT(d, previous);
    // Every deadline sits on the grid first + k * period, however late the wake-up.
    EXPECT_EQ((d - first_deadline) % (2 * kMs), 0);
    previous = d;
  }
  const auto snap = loop.peek();
  EXPECT_EQ(snap.ticks, 20u);
  EXPECT_EQ(snap.ticks + snap.missed_periods,
            static_cast<std::uint64_t>((previous - first_deadline) / (2 * kMs) + 1));
}

TEST(PeriodicLoop, StallSkipsMissedDeadlinesInsteadOfBursting) {
  PeriodicLoop loop(kMs);
  loop.start();
  loop.wait_next();
  // Stall for ~10 periods.
  const std::int64_t until = monotonic_ns() + 10 * kMs;
  while (monotonic_ns() < until) {
  }
  const std::uint64_t missed_before = loop.peek().missed_periods;
  const std::int64_t stall_end = monotonic_ns();
  const std::int64_t late_deadline = loop.wait_next();
  const std::uint64_t skipped = loop.peek().missed_periods - missed_before;
  EXPECT_GE(skipped, 8u);
  // The late tick is served once and the next deadline lies in the future, on the grid
  // just past the skipped ones: no burst of back-to-back ticks for the slept-through ones.
  EXPECT_EQ(loop.next_deadline_ns() - late_deadline, static_cast<std::int64_t>(skipped + 1) * kMs);
  EXPECT_GT(loop.next_deadline_ns(), stall_end);
}

}  // namespace
}  // namespace avf

namespace avf {
namespace {

unsigned long timer_slack_here() { return static_cast<unsigned long>(prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0)); }

// Issue 17: the middleware's listener thread that runs fixture-controller's law (and
// robot-driver's input listeners) gets the real-time options on its first callback.
TEST(ThreadRealtime, EachNewThreadIsSwitchedOnceAndTheFirstReportIsTakenOnce) {
  RealtimeOptions o;
  o.low_timer_slack = true;  // the one step an unprivileged test can see take effect
  ThreadRealtime rt(o);
  RealtimeReport report;
  EXPECT_FALSE(rt.take_report(report));  // nothing applied yet
  unsigned long slack_a = 0, slack_b = 0, slack_other = 0;
  // Thread a stays alive while b runs: a thread id is reused once its thread has ended.
  std::atomic<int> step{0};
  std::thread a([&] {
    rt.apply_here("rt-test-a");
    rt.apply_here("rt-test-a");  // the same thread again: nothing more
    slack_a = timer_slack_here();
    step.store(1);
    while (step.load() != 2) std::this_thread::yield();
  });
  while (step.load() != 1) std::this_thread::yield();
  EXPECT_EQ(rt.threads(), 1u);
  std::thread b([&] {
    rt.apply_here(nullptr);
    slack_b = timer_slack_here();
  });
  b.join();
  step.store(2);
  a.join();
  std::thread other([&] { slack_other = timer_slack_here(); });
  other.join();
  EXPECT_EQ(rt.threads(), 2u);
  EXPECT_EQ(slack_a, 1u);
  EXPECT_EQ(slack_b, 1u);
  EXPECT_GT(slack_other, 1u);  // a thread that never called it keeps the default (50 us)
  ASSERT_TRUE(rt.take_report(report));
  ASSERT_EQ(report.applied.size(), 1u);
  EXPECT_EQ(report.applied[0], "timer slack 1 ns");
  EXPECT_TRUE(report.failed.empty());
  EXPECT_FALSE(rt.take_report(report));  // once
}

}  // namespace
}  // namespace avf
