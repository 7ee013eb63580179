// InputDrop: the fault injection's window of discarded input samples (simulation only),
// requested by the command listener, started and ended by the control thread, tested by
// the input listeners, answered by the reply thread.
#include <gtest/gtest.h>

#include "avf/robot/input_drop.hpp"

namespace avf::robot {
namespace {

TEST(InputDrop, DiscardsOnlyTheNamedInputForTheWindowFromTheNextTick) {
  InputDrop d;
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 10));  // nothing requested
  ASSERT_TRUE(d.request(7, DriverInput::kFixtureCommand, 3));
  EXPECT_FALSE(d.request(8, DriverInput::kHandWrench, 3));  // one window at a time
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 10));  // pending: not started yet
  d.begin_tick(100);  // starts at this tick: its state is not out yet
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 99));  // a late one of before: kept
  EXPECT_TRUE(d.discard(DriverInput::kFixtureCommand, 100));
  EXPECT_FALSE(d.discard(DriverInput::kHandWrench, 100));     // another input: kept
  EXPECT_FALSE(d.discard(DriverInput::kPedal, 101));
  d.begin_tick(101);
  EXPECT_TRUE(d.discard(DriverInput::kFixtureCommand, 101));
  d.begin_tick(102);
  EXPECT_TRUE(d.discard(DriverInput::kFixtureCommand, 102));
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 103));  // after the window
  InputDrop::Done done;
  EXPECT_FALSE(d.take_done(done));  // still running until tick 103 begins
  d.begin_tick(103);
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 102));  // ended: a late one is kept
  ASSERT_TRUE(d.take_done(done));
  EXPECT_EQ(done.command_id, 7u);
  EXPECT_EQ(done.input, DriverInput::kFixtureCommand);
  EXPECT_EQ(done.from_tick, 100u);
  EXPECT_EQ(done.until_tick, 103u);
  EXPECT_EQ(done.discarded, 3u);
  EXPECT_FALSE(d.take_done(done));  // answered once
  EXPECT_TRUE(d.request(9, DriverInput::kPedal, 1));  // free again
}

TEST(InputDrop, AZeroWindowIsRefusedAndNamesParse) {
  InputDrop d;
  EXPECT_FALSE(d.request(1, DriverInput::kPedal, 0));
  DriverInput in{};
  for (const auto i : {DriverInput::kFixtureCommand, DriverInput::kHandWrench, DriverInput::kPedal}) {
    ASSERT_TRUE(parse_driver_input(to_string(i), in));
    EXPECT_EQ(in, i);
  }
  EXPECT_FALSE(parse_driver_input("robot_state", in));
  EXPECT_FALSE(parse_driver_input("", in));
}

}  // namespace
}  // namespace avf::robot
