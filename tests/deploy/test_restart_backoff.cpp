// Restart backoff (deploy/supervisor/restart_backoff.hpp).
#include <gtest/gtest.h>

#include "restart_backoff.hpp"

namespace avf::supervisor {
namespace {

using namespace std::chrono_literals;

TEST(RestartBackoff, DoublesFromInitialUpToMax) {
  RestartBackoff backoff({200ms, 5000ms, 10000ms});
  const std::chrono::milliseconds expected[] = {200ms,  400ms,  800ms,  1600ms,
                                                3200ms, 5000ms, 5000ms, 5000ms};
  for (const auto delay : expected) EXPECT_EQ(backoff.next_delay(50ms), delay);
}

TEST(RestartBackoff, MaxThatIsNotAPowerOfTwoOfInitialIsStillTheCap) {
  RestartBackoff backoff({100ms, 250ms, 10000ms});
  EXPECT_EQ(backoff.next_delay(0ms), 100ms);
  EXPECT_EQ(backoff.next_delay(0ms), 200ms);
  EXPECT_EQ(backoff.next_delay(0ms), 250ms);
  EXPECT_EQ(backoff.next_delay(0ms), 250ms);
}

TEST(RestartBackoff, ALongEnoughRunStartsOver) {
  RestartBackoff backoff({200ms, 5000ms, 10000ms});
  backoff.next_delay(0ms);
  backoff.next_delay(0ms);
  EXPECT_EQ(backoff.next_delay(9999ms), 800ms);  // just short of reset_after: no reset
  EXPECT_EQ(backoff.next_delay(10000ms), 200ms);
  EXPECT_EQ(backoff.next_delay(0ms), 400ms);
}

TEST(RestartBackoff, ResetForgetsTheHistory) {
  RestartBackoff backoff({200ms, 5000ms, 10000ms});
  backoff.next_delay(0ms);
  backoff.next_delay(0ms);
  backoff.reset();
  EXPECT_EQ(backoff.next_delay(0ms), 200ms);
}

TEST(RestartBackoff, DoesNotOverflowInALongCrashLoop) {
  RestartBackoff backoff({1ms, 3'600'000ms, 3'600'000ms});
  std::chrono::milliseconds last{0};
  for (int i = 0; i < 200; ++i) last = backoff.next_delay(0ms);
  EXPECT_EQ(last, 3'600'000ms);
}

}  // namespace
}  // namespace avf::supervisor
