// SimResetRequest: the reset of the simulated robot, requested by the listener,
// performed between ticks only when allowed, answered by the reply thread.
#include <gtest/gtest.h>

#include <cstring>
#include <string_view>
#include <thread>

#include "avf/robot/sim_reset_request.hpp"

namespace avf::robot {
namespace {

using Outcome = SimResetRequest::Outcome;

TEST(SimResetRequest, PerformedOnlyForTheSimulationWhileIdle) {
  SimResetRequest r;
  int resets = 0;
  const auto reset = [&] {
    ++resets;
    return std::string_view();
  };
  std::uint64_t id = 0;
  Outcome o{};
  EXPECT_FALSE(r.perform_pending(true, DriverMode::kIdle, false, reset));  // nothing requested
  EXPECT_FALSE(r.take_outcome(id, o));

  r.request(41);
  EXPECT_TRUE(r.perform_pending(true, DriverMode::kActive, true, reset));
  EXPECT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(id, 41u);
  EXPECT_EQ(o, Outcome::kNotIdle);
  EXPECT_FALSE(r.take_outcome(id, o));  // answered once
  r.request(42);
  r.perform_pending(true, DriverMode::kSafe, false, reset);
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(o, Outcome::kNotIdle);
  r.request(42);
  r.perform_pending(true, DriverMode::kFault, true, reset);  // FAULT, pedal still pressed
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(o, Outcome::kFaultEnabled);
  r.request(43);
  r.perform_pending(false, DriverMode::kIdle, false, reset);
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(o, Outcome::kNotSimulation);
  EXPECT_EQ(resets, 0);  // the plant was never touched
  EXPECT_EQ(r.pose_resets(), 0u);

  r.request(44);
  r.perform_pending(true, DriverMode::kIdle, false, reset);
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(id, 44u);
  EXPECT_EQ(o, Outcome::kDone);
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(r.pose_resets(), 1u);

  r.request(45);
  r.perform_pending(true, DriverMode::kIdle, false, [] { return std::string_view("the backend gave no joint state"); });
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(o, Outcome::kRestartFailed);
  EXPECT_EQ(r.message(o), "refused: the restart failed: the backend gave no joint state");
  EXPECT_EQ(r.pose_resets(), 1u);
}

// FAULT with the pedal released is the simulation's way out of a fault (the tool may have
// left the trocar): the reset is performed (the driver counts it in fault_clears).
TEST(SimResetRequest, ClearsAFaultOnceThePedalIsReleased) {
  SimResetRequest r;
  int resets = 0;
  r.request(7);
  r.perform_pending(true, DriverMode::kFault, false, [&] {
    ++resets;
    return std::string_view();
  });
  std::uint64_t id = 0;
  Outcome o{};
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(o, Outcome::kDone);
  EXPECT_EQ(resets, 1);
  EXPECT_EQ(r.pose_resets(), 1u);
}

TEST(SimResetRequest, CommandIdZeroIsAnsweredAsOneAndEveryOutcomeHasItsText) {
  SimResetRequest r;
  r.request(0);
  r.perform_pending(true, DriverMode::kIdle, false, [] { return std::string_view(); });
  std::uint64_t id = 0;
  Outcome o{};
  ASSERT_TRUE(r.take_outcome(id, o));
  EXPECT_EQ(id, 1u);
  EXPECT_STREQ(SimResetRequest::text(Outcome::kDone), "robot at its start pose");
  EXPECT_NE(std::strstr(SimResetRequest::text(Outcome::kNotIdle), "not idle"), nullptr);
  EXPECT_NE(std::strstr(SimResetRequest::text(Outcome::kNotSimulation), "not the simulation"), nullptr);
  EXPECT_NE(std::strstr(SimResetRequest::text(Outcome::kRestartFailed), "restart failed"), nullptr);
  EXPECT_NE(std::strstr(SimResetRequest::text(Outcome::kFaultEnabled), "release the pedal"), nullptr);
}

TEST(SimResetRequest, AcrossThreads) {
  // Listener, control and reply thread at once: every request handled is answered with
  // its own id, none twice.
  SimResetRequest r;
  std::atomic<bool> done{false};
  std::thread listener([&] {
    for (std::uint64_t id = 1; id <= 2000; ++id) {
      r.request(id);
      std::this_thread::yield();
    }
  });
  std::thread control([&] {
    while (!done.load()) {
      r.perform_pending(true, DriverMode::kIdle, false, [] { return std::string_view(); });
      std::this_thread::yield();
    }
  });
  std::uint64_t last = 0, answered = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (last != 2000 && std::chrono::steady_clock::now() < until) {
    std::uint64_t id = 0;
    Outcome o{};
    if (r.take_outcome(id, o)) {
      EXPECT_GT(id, last);  // newer each time: nothing answered twice
      EXPECT_EQ(o, Outcome::kDone);
      last = id;
      ++answered;
    }
    std::this_thread::yield();
  }
  listener.join();
  done.store(true);
  control.join();
  EXPECT_EQ(last, 2000u);
  EXPECT_GT(answered, 0u);
}

}  // namespace
}  // namespace avf::robot
