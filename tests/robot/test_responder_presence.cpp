// ResponderPresence: when a robot-driver input's peer counts as gone, how long a tick then
// waits, and when the full wait comes back. No DDS: the matched-writer count and the
// mailbox's put() count are plain numbers here.
#include <gtest/gtest.h>

#include "avf/robot/responder_presence.hpp"
#include "avf/robot/service_params.hpp"

namespace avf::robot {
namespace {

constexpr std::int64_t kFull = 1'000'000'000;  // the simulated lab's lockstep_timeout_s = 1 s
constexpr std::int64_t kGone = 2'000'000;

ResponderPresence make(std::int64_t timeouts_to_gone = 2) {
  ResponderPresence r;
  r.configure({.full_wait_ns = kFull, .gone_wait_ns = kGone, .timeouts_to_gone = timeouts_to_gone});
  return r;
}

// A peer that answers every tick keeps the full wait; one that stops answering is gone
// after timeouts_to_gone full waits that heard nothing, and then costs kGone per tick.
TEST(ResponderPresence, SilentPeerIsGoneAfterTheConfiguredFullWaits) {
  ResponderPresence r = make(2);
  std::uint32_t events = 0;
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(r.begin_tick(1, events), kFull);
    r.end_tick(true, ++events);  // its answer for this tick
  }
  EXPECT_EQ(r.state(), ResponderPresence::State::kPresent);
  // Silent from here on (events stays put), the writer still matched (lease not run out).
  EXPECT_EQ(r.begin_tick(1, events), kFull);
  r.end_tick(false, events);
  EXPECT_FALSE(r.gone());
  EXPECT_EQ(r.begin_tick(1, events), kFull);
  r.end_tick(false, events);
  EXPECT_TRUE(r.gone());
  EXPECT_EQ(r.state(), ResponderPresence::State::kSilent);
  EXPECT_EQ(r.gone_entries(), 1u);
  for (int k = 0; k < 50; ++k) {
    EXPECT_EQ(r.begin_tick(1, events), kGone);
    r.end_tick(false, events);
  }
  EXPECT_EQ(r.gone_entries(), 1u);  // one outage, one entry
}

// What the watchdog then costs in wall clock: missed_ticks_to_safe = 20 missed ticks.
TEST(ResponderPresence, TwentyMissedTicksCostTwoFullWaitsAndEighteenShortOnes) {
  ResponderPresence r = make(2);
  std::int64_t waited = 0;
  for (int k = 0; k < 20; ++k) {
    waited += r.begin_tick(1, 7);
    r.end_tick(false, 7);
  }
  EXPECT_EQ(waited, 2 * kFull + 18 * kGone);  // 2.036 s instead of 20 s
  ResponderPresence fast = make(1);
  waited = 0;
  for (int k = 0; k < 20; ++k) {
    waited += fast.begin_tick(1, 7);
    fast.end_tick(false, 7);
  }
  EXPECT_EQ(waited, kFull + 19 * kGone);
}

// Misses that are not in a row (a loaded machine) never shorten the wait.
TEST(ResponderPresence, TimeoutsMustBeConsecutive) {
  ResponderPresence r = make(2);
  std::uint32_t events = 0;
  for (int k = 0; k < 100; ++k) {
    r.begin_tick(1, events);
    const bool answers = k % 2 == 0;
    if (answers) ++events;
    r.end_tick(answers, events);
    EXPECT_FALSE(r.gone()) << "tick " << k;
  }
  EXPECT_EQ(r.gone_entries(), 0u);
}

// Any sample of the input proves the peer alive, even one for an earlier tick: a late
// answer arriving before the next tick, or during a wait that ends without this tick's.
TEST(ResponderPresence, ALateSampleBringsTheFullWaitBack) {
  ResponderPresence r = make(1);
  r.begin_tick(1, 0);
  r.end_tick(false, 0);
  ASSERT_TRUE(r.gone());
  EXPECT_EQ(r.begin_tick(1, 1), kFull);  // a put() between the two ticks
  EXPECT_FALSE(r.gone());
  r.end_tick(false, 1);  // nothing since: gone again (timeouts_to_gone 1)
  ASSERT_TRUE(r.gone());
  EXPECT_EQ(r.begin_tick(1, 1), kGone);
  r.end_tick(false, 2);  // a late sample during the short wait
  EXPECT_FALSE(r.gone());
  EXPECT_EQ(r.begin_tick(1, 2), kFull);
  EXPECT_EQ(r.gone_entries(), 2u);
}

// Without a matched writer nobody can answer: the short wait from the first tick on,
// whatever the count of timeouts; a writer matching again restores the full wait.
TEST(ResponderPresence, NoMatchedWriterIsGoneAtOnceAndAMatchRestoresTheFullWait) {
  ResponderPresence r = make(5);
  EXPECT_EQ(r.begin_tick(0, 0), kGone);
  EXPECT_EQ(r.state(), ResponderPresence::State::kUnmatched);
  r.end_tick(false, 0);
  EXPECT_EQ(r.begin_tick(1, 0), kFull);  // the restarted peer's writer matched
  EXPECT_EQ(r.state(), ResponderPresence::State::kPresent);
  r.end_tick(true, 1);
  // Its lease ran out while ticks were answered: gone at the next tick.
  EXPECT_EQ(r.begin_tick(0, 1), kGone);
  EXPECT_EQ(r.gone_entries(), 2u);
}

// A second writer matching (the restarted peer, while the dead one's lease still runs)
// restores the full wait although the count never went to zero.
TEST(ResponderPresence, ANewWriterBesideTheDeadOneRestoresTheFullWait) {
  ResponderPresence r = make(1);
  r.begin_tick(1, 3);
  r.end_tick(false, 3);
  ASSERT_EQ(r.state(), ResponderPresence::State::kSilent);
  EXPECT_EQ(r.begin_tick(1, 3), kGone);
  r.end_tick(false, 3);
  EXPECT_EQ(r.begin_tick(2, 3), kFull);
  r.end_tick(false, 3);  // it has not answered yet: a full wait that heard nothing
  EXPECT_TRUE(r.gone());
  // The dead one's lease runs out (2 -> 1): no new writer, stays gone.
  EXPECT_EQ(r.begin_tick(1, 3), kGone);
}

// A stopped or killed peer: its writer's liveliness lapses (alive 1 -> 0) while it is
// still matched (the participant lease runs on). Gone at once, also in the middle of a
// wait; a slow peer that keeps its liveliness keeps the full wait however late it is.
TEST(ResponderPresence, ALapsedLivelinessIsGoneAtOnceAndItsReturnRestoresTheFullWait) {
  ResponderPresence r = make(1000);  // timeouts alone would take 1000 full waits
  std::uint32_t events = 0;
  r.observe_alive(0);  // matched before its first assertion: not a lapse
  EXPECT_EQ(r.begin_tick(1, events), kFull);
  EXPECT_FALSE(r.gone());
  r.end_tick(true, ++events);
  EXPECT_FALSE(r.observe_alive(1));
  for (int k = 0; k < 5; ++k) {  // slow, silent, but alive: the full wait every tick
    EXPECT_EQ(r.begin_tick(1, events), kFull);
    EXPECT_FALSE(r.observe_alive(1));
    r.end_tick(false, events);
  }
  EXPECT_EQ(r.begin_tick(1, events), kFull);
  EXPECT_TRUE(r.observe_alive(0));  // mid-wait: the lease ran out
  EXPECT_EQ(r.state(), ResponderPresence::State::kLapsed);
  EXPECT_EQ(r.wait_ns(), kGone);     // the wait in progress ends now
  r.end_tick(false, events);
  // The watchdog's 20 ticks then cost the one wait until the lapse and 19 short ones.
  std::int64_t waited = 0;
  for (int k = 0; k < 19; ++k) {
    r.observe_alive(0);
    waited += r.begin_tick(1, events);
    r.end_tick(false, events);
  }
  EXPECT_EQ(waited, 19 * kGone);
  EXPECT_EQ(r.gone_entries(), 1u);
  EXPECT_FALSE(r.observe_alive(1));  // SIGCONT: liveliness back
  EXPECT_EQ(r.begin_tick(1, events), kFull);
}

// Real time: robot-driver gives both waits the same value, so nothing changes.
TEST(ResponderPresence, EqualWaitsMakeItInert) {
  ResponderPresence r;
  r.configure({.full_wait_ns = 500'000, .gone_wait_ns = 500'000, .timeouts_to_gone = 2});
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(r.begin_tick(k % 3 == 0 ? 0 : 1, 0), 500'000);
    r.end_tick(false, 0);
  }
}

TEST(ResponderPresence, StatesHaveNames) {
  EXPECT_STREQ(to_string(ResponderPresence::State::kPresent), "present");
  EXPECT_STREQ(to_string(ResponderPresence::State::kUnmatched), "unmatched");
  EXPECT_STREQ(to_string(ResponderPresence::State::kSilent), "silent");
  EXPECT_STREQ(to_string(ResponderPresence::State::kLapsed), "lapsed");
}

TEST(ResponderPresenceDeathTest, ABadConfigurationIsABrokenInvariant) {
  ResponderPresence r;
  EXPECT_DEATH(r.configure({.full_wait_ns = 1000, .gone_wait_ns = 2000, .timeouts_to_gone = 1}), "");
  EXPECT_DEATH(r.configure({.full_wait_ns = 1000, .gone_wait_ns = 10, .timeouts_to_gone = 0}), "");
}

// The input listeners that hand the waited-for samples over run just below the control
// thread, on its CPU; without real-time settings they stay normal.
TEST(InputListenerRealtime, OneBelowTheControlThreadOnItsCpu) {
  const RealtimeOptions rt = input_listener_realtime({.lock_memory = true, .fifo_priority = 80, .cpu = 1});
  EXPECT_EQ(rt.fifo_priority, 79);
  EXPECT_EQ(rt.cpu, 1);
  EXPECT_FALSE(rt.lock_memory);
  EXPECT_EQ(input_listener_realtime({.fifo_priority = 1}).fifo_priority, 1);
  EXPECT_EQ(input_listener_realtime({.fifo_priority = 0, .cpu = -1}).fifo_priority, 0);
  EXPECT_EQ(input_listener_realtime({.fifo_priority = 0, .cpu = -1}).cpu, -1);
}

}  // namespace
}  // namespace avf::robot
