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
  d.begin_tick(102);  // tick 102's sample is late: it comes while tick 103 runs
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 103));  // after the window
  InputDrop::Done done;
  EXPECT_FALSE(d.take_done(done));  // still running until tick 103 begins
  d.begin_tick(103);
  // Issue 15 (fault_matrix_short read 199 discarded against 200 ticks missed): a sample
  // of the window later than its tick's wait came after the window and was kept as a
  // late command. It is the window's: discarded and counted, until the peer's first
  // sample past the window shows that nothing of the window is still on its way.
  EXPECT_FALSE(d.take_done(done));  // draining
  d.begin_tick(104);
  EXPECT_TRUE(d.discard(DriverInput::kFixtureCommand, 102));
  EXPECT_FALSE(d.take_done(done));
  EXPECT_FALSE(d.discard(DriverInput::kHandWrench, 104));     // another input: no news of this one
  EXPECT_FALSE(d.take_done(done));
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 103));  // past the window: kept, and done
  EXPECT_FALSE(d.discard(DriverInput::kFixtureCommand, 101));  // done: a later one is kept
  ASSERT_TRUE(d.take_done(done));
  EXPECT_EQ(done.command_id, 7u);
  EXPECT_EQ(done.input, DriverInput::kFixtureCommand);
  EXPECT_EQ(done.from_tick, 100u);
  EXPECT_EQ(done.until_tick, 103u);
  EXPECT_EQ(done.discarded, 3u);  // ticks 100, 101 and 102 (late)
  EXPECT_FALSE(d.take_done(done));  // answered once
  EXPECT_TRUE(d.request(9, DriverInput::kPedal, 1));  // free again
}

TEST(InputDrop, APeerThatSendsNothingMoreEndsTheDrainAfterTheWindowsLength) {
  InputDrop d;
  ASSERT_TRUE(d.request(3, DriverInput::kFixtureCommand, 5));
  for (std::uint64_t t = 10; t < 15; ++t) {
    d.begin_tick(t);
    EXPECT_TRUE(d.discard(DriverInput::kFixtureCommand, t));
  }
  InputDrop::Done done;
  for (std::uint64_t t = 15; t < 20; ++t) {  // drains for 5 ticks, hearing nothing
    d.begin_tick(t);
    EXPECT_FALSE(d.take_done(done)) << t;
  }
  d.begin_tick(20);
  ASSERT_TRUE(d.take_done(done));
  EXPECT_EQ(done.from_tick, 10u);
  EXPECT_EQ(done.until_tick, 15u);
  EXPECT_EQ(done.discarded, 5u);
  // The pedal's samples carry the current tick: the first after the window ends the drain.
  ASSERT_TRUE(d.request(4, DriverInput::kPedal, 2));
  d.begin_tick(30);
  EXPECT_TRUE(d.discard(DriverInput::kPedal, 30));
  d.begin_tick(31);
  d.begin_tick(32);
  EXPECT_FALSE(d.take_done(done));
  EXPECT_FALSE(d.discard(DriverInput::kPedal, 32));
  ASSERT_TRUE(d.take_done(done));
  EXPECT_EQ(done.discarded, 1u);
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
