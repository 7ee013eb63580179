// ModeSignal: the driver's mode from the control thread to the service thread.
#include <gtest/gtest.h>

#include <thread>

#include "avf/robot/mode_signal.hpp"

namespace avf::robot {
namespace {

TEST(ModeSignal, ReportsEachChangeOnce) {
  ModeSignal s;
  DriverMode m = DriverMode::kFault;
  EXPECT_FALSE(s.changed(m));  // IDLE at start, as the driver
  s.publish(DriverMode::kActive);
  EXPECT_TRUE(s.changed(m));
  EXPECT_EQ(m, DriverMode::kActive);
  EXPECT_FALSE(s.changed(m));
  s.publish(DriverMode::kSafe);
  s.publish(DriverMode::kActive);  // came and went between two looks: not seen
  EXPECT_FALSE(s.changed(m));
  s.publish(DriverMode::kIdle);
  EXPECT_TRUE(s.changed(m));
  EXPECT_EQ(m, DriverMode::kIdle);
  EXPECT_EQ(s.current(), DriverMode::kIdle);
}

TEST(ModeSignal, TheReaderEndsOnTheLastMode) {
  ModeSignal s;
  std::thread control([&] {
    for (int i = 0; i < 100000; ++i) s.publish(i % 2 ? DriverMode::kActive : DriverMode::kSafe);
    s.publish(DriverMode::kFault);
  });
  DriverMode seen = DriverMode::kIdle, m{};
  while (seen != DriverMode::kFault) {
    if (s.changed(m)) seen = m;
  }
  control.join();
  EXPECT_EQ(seen, DriverMode::kFault);
}

}  // namespace
}  // namespace avf::robot
