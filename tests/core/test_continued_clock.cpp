// ContinuedClock: a stamp stream continued across its source's restart, in numbers.
#include <gtest/gtest.h>

#include "avf/core/continued_clock.hpp"

namespace avf {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(ContinuedClock, AStreamThatGoesBackGoesOnOneStepAfterItsLastStamp) {
  ContinuedClock c;
  EXPECT_EQ(c.continue_stamp(40'000 * kMs), 40'000 * kMs);
  EXPECT_EQ(c.continue_stamp(40'001 * kMs), 40'001 * kMs);
  EXPECT_EQ(c.continue_stamp(40'002 * kMs), 40'002 * kMs);
  EXPECT_EQ(c.continue_stamp(40'002 * kMs), 40'002 * kMs);  // equal: unchanged
  EXPECT_EQ(c.restarts(), 0u);
  // The source restarts at 0: one step (1 ms) after the last stamp, and on from there.
  EXPECT_EQ(c.continue_stamp(0), 40'003 * kMs);
  EXPECT_EQ(c.continue_stamp(1 * kMs), 40'004 * kMs);
  EXPECT_EQ(c.continue_stamp(11 * kMs), 40'014 * kMs);
  EXPECT_EQ(c.restarts(), 1u);
  EXPECT_EQ(c.offset_ns(), 40'003 * kMs);
  // Again, now with a step of 10 ms.
  EXPECT_EQ(c.continue_stamp(2 * kMs), 40'024 * kMs);
  EXPECT_EQ(c.restarts(), 2u);
}

TEST(ContinuedClock, AStreamThatOnlyMovesOnPassesUnchanged) {
  ContinuedClock c;
  for (std::int64_t t = -5 * kMs; t < 5000 * kMs; t += 7 * kMs) ASSERT_EQ(c.continue_stamp(t), t);
  EXPECT_EQ(c.restarts(), 0u);
  EXPECT_EQ(c.offset_ns(), 0);
}

TEST(ContinuedClock, TheFirstRestartBeforeAStepIsSeenUsesOneMillisecond) {
  ContinuedClock c;
  EXPECT_EQ(c.continue_stamp(500 * kMs), 500 * kMs);
  EXPECT_EQ(c.continue_stamp(0), 501 * kMs);
}

}  // namespace
}  // namespace avf
