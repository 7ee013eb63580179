// PedalGate: robot-driver's enable rule (pressed, heard within the timeout, and the
// lockstep same-stamp rule).
#include <gtest/gtest.h>

#include "avf/robot/pedal_gate.hpp"

namespace avf::robot {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

TEST(PedalGate, AlwaysHeldWithoutAPedal) {
  PedalGate g;
  g.configure({.use_pedal = false, .lockstep = false, .timeout_ns = kS});
  EXPECT_TRUE(g.update(nullptr, 0, 0));
  const PedalSample released{.pressed = false, .received_ns = 1, .stamp_ns = 1};
  EXPECT_TRUE(g.update(&released, 0, 10 * kS));
}

TEST(PedalGate, PressedWhileHeardWithinTheTimeout) {
  PedalGate g;
  g.configure({.use_pedal = true, .lockstep = false, .timeout_ns = kS});
  EXPECT_FALSE(g.update(nullptr, 0, 5 * kS));  // never heard: released
  const PedalSample pressed{.pressed = true, .received_ns = 5 * kS, .stamp_ns = 123};
  EXPECT_TRUE(g.update(&pressed, 0, 5 * kS));
  EXPECT_TRUE(g.update(&pressed, 0, 6 * kS));      // exactly the timeout: still heard
  EXPECT_FALSE(g.update(&pressed, 0, 6 * kS + 1)); // silent longer: released
  EXPECT_TRUE(g.pressed());                        // ... though its last word was "pressed"
  const PedalSample again{.pressed = true, .received_ns = 7 * kS, .stamp_ns = 124};
  EXPECT_TRUE(g.update(&again, 0, 7 * kS));
  const PedalSample up{.pressed = false, .received_ns = 7 * kS + 10, .stamp_ns = 125};
  EXPECT_FALSE(g.update(&up, 0, 7 * kS + 10));
  // A real pedal's sample takes effect at once, whatever its stamp.
  const PedalSample same_stamp{.pressed = true, .received_ns = 8 * kS, .stamp_ns = 42};
  EXPECT_TRUE(g.update(&same_stamp, 42, 8 * kS));
}

TEST(PedalGate, LockstepASampleStampedWithThisTickCountsFromTheNext) {
  PedalGate g;
  g.configure({.use_pedal = true, .lockstep = true, .timeout_ns = kS});
  const std::int64_t tick_ns = 1'000'000;  // simulated time of tick k
  const PedalSample pressed_k{.pressed = true, .received_ns = 100, .stamp_ns = tick_ns};
  EXPECT_FALSE(g.update(&pressed_k, tick_ns, 100));            // tick k: not yet
  EXPECT_TRUE(g.update(&pressed_k, tick_ns + 1'000'000, 200)); // tick k+1: the same sample counts
  // Released in answer to tick k+2: pressed through tick k+2, released from k+3.
  const PedalSample up{.pressed = false, .received_ns = 300, .stamp_ns = tick_ns + 2'000'000};
  EXPECT_TRUE(g.update(&up, tick_ns + 2'000'000, 300));
  EXPECT_FALSE(g.update(&up, tick_ns + 3'000'000, 400));
  // An older stamp counts at once.
  const PedalSample old{.pressed = true, .received_ns = 500, .stamp_ns = tick_ns};
  EXPECT_TRUE(g.update(&old, tick_ns + 4'000'000, 500));
  g.reset();
  EXPECT_FALSE(g.update(nullptr, 0, 600));
}

}  // namespace
}  // namespace avf::robot
