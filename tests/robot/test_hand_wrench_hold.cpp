// HandWrenchHold: the simulated hand's wrench checked, applied on its own tick, held
// while missing, dropped when too old.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "avf/robot/hand_wrench_hold.hpp"

namespace avf::robot {
namespace {

using Action = HandWrenchHold::Action;

TEST(HandWrenchHold, RejectsNonFiniteAndTooLargeWrenches) {
  HandWrenchHold h;
  h.configure({.timeout_ticks = 100, .max_force = 200.0});
  EXPECT_TRUE(h.accept({.seq = 0, .force = {120.0, 160.0, 0.0}, .torque = {1, 2, 3}}));   // |f| = 200
  EXPECT_FALSE(h.accept({.seq = 0, .force = {120.0, 160.1, 0.0}, .torque = {}}));
  EXPECT_FALSE(h.accept({.seq = 0, .force = {std::nan(""), 0, 0}, .torque = {}}));
  EXPECT_FALSE(h.accept({.seq = 0, .force = {}, .torque = {0, std::numeric_limits<double>::infinity(), 0}}));
}

TEST(HandWrenchHold, HeldUntilTooOldThenReleased) {
  HandWrenchHold h;
  h.configure({.timeout_ticks = 3, .max_force = 200.0});
  EXPECT_EQ(h.update(false, 0), Action::kHold);  // nothing ever applied: nothing to release
  EXPECT_FALSE(h.holding());
  EXPECT_EQ(h.update(true, 10), Action::kApply);
  EXPECT_TRUE(h.holding());
  EXPECT_EQ(h.update(false, 11), Action::kHold);
  EXPECT_EQ(h.update(false, 13), Action::kHold);     // 3 ticks old: still held
  EXPECT_EQ(h.update(false, 14), Action::kRelease);  // 4 ticks old: the hand lets go
  EXPECT_FALSE(h.holding());
  EXPECT_EQ(h.update(false, 15), Action::kHold);     // released once
  EXPECT_EQ(h.update(true, 16), Action::kApply);
  EXPECT_EQ(h.update(true, 17), Action::kApply);
  EXPECT_EQ(h.update(false, 20), Action::kHold);
  EXPECT_EQ(h.update(false, 21), Action::kRelease);
}

}  // namespace
}  // namespace avf::robot
