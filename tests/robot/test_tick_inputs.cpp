// TickInputs: what a robot-driver tick waits for and what it missed, with real mailboxes
// and a producer thread for the waits.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "avf/robot/hand_wrench_hold.hpp"
#include "avf/robot/tick_inputs.hpp"

namespace avf::robot {
namespace {

constexpr std::int64_t kMs = 1'000'000;

FixtureCommandSample command(std::uint64_t seq, double fx = 1.0) {
  return {.seq = seq, .f_ve = {fx, 2.0, 3.0}, .engaged = true};
}
HandWrenchSample wrench(std::uint64_t seq) { return {.seq = seq, .force = {0.5, 0, 0}, .torque = {}}; }

TEST(TickInputs, OnlyThisTicksSamplesCount) {
  TickInputs in;
  in.begin(7, true);
  EXPECT_FALSE(in.complete());
  EXPECT_EQ(in.next(), TickInputs::Next::kCommand);
  EXPECT_EQ(in.missed_inputs(), kMissedCommand | kMissedHandWrench);
  EXPECT_FALSE(in.offer_command(6));  // late: tick 6's
  EXPECT_FALSE(in.offer_command(8));
  EXPECT_TRUE(in.offer_command(7));
  EXPECT_TRUE(in.offer_command(6));   // once in, it stays in
  EXPECT_EQ(in.next(), TickInputs::Next::kHandWrench);
  EXPECT_EQ(in.missed_inputs(), kMissedHandWrench);
  EXPECT_FALSE(in.complete());
  EXPECT_TRUE(in.offer_wrench(7));
  EXPECT_TRUE(in.complete());
  EXPECT_EQ(in.next(), TickInputs::Next::kNothing);
  EXPECT_EQ(in.missed_inputs(), 0u);
  // Without a hand-wrench publisher the command alone completes the tick.
  in.begin(8, false);
  EXPECT_TRUE(in.offer_command(8));
  EXPECT_TRUE(in.complete());
  EXPECT_FALSE(in.wrench_missed());
  EXPECT_EQ(in.missed_inputs(), 0u);
  // The bits are RobotState.missed_inputs' (idl/Robot.idl).
  EXPECT_EQ(kMissedCommand, 1u);
  EXPECT_EQ(kMissedHandWrench, 2u);
}

TEST(TickInputs, TheDriverGetsTheCommandOnlyIfItIsThisTicks) {
  TickInputs in;
  in.begin(3, false);
  const FixtureCommandSample c = command(3, -4.0);
  EXPECT_FALSE(in.command_input(c).received);
  in.offer_command(c.seq);
  const FixtureCommandInput got = in.command_input(c);
  EXPECT_TRUE(got.received);
  EXPECT_EQ(got.seq, 3u);
  EXPECT_EQ(got.f_ve, Eigen::Vector3d(-4.0, 2.0, 3.0));
  EXPECT_TRUE(got.engaged);
}

TEST(TickInputs, WaitReturnsAsSoonAsBothInputsAreIn) {
  Mailbox<FixtureCommandSample> commands;
  Mailbox<HandWrenchSample> wrenches;
  commands.put(command(4));  // the previous tick's, still in the mailbox
  std::thread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    wrenches.put(wrench(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    commands.put(command(5, 9.0));
  });
  TickInputs in;
  in.begin(5, true);
  FixtureCommandSample c;
  HandWrenchSample w;
  const std::int64_t t0 = monotonic_ns();
  in.wait(commands, c, wrenches, w, t0 + 5000 * kMs);
  const std::int64_t took = monotonic_ns() - t0;
  producer.join();
  EXPECT_TRUE(in.complete());
  EXPECT_EQ(c.seq, 5u);
  EXPECT_EQ(c.f_ve[0], 9.0);
  EXPECT_EQ(w.seq, 5u);
  EXPECT_GE(took, 35 * kMs);
  EXPECT_LT(took, 2000 * kMs);  // woken by the put, not by the deadline
}

TEST(TickInputs, WaitGivesUpAtTheDeadlineAndSaysWhatIsMissing) {
  Mailbox<FixtureCommandSample> commands;
  Mailbox<HandWrenchSample> wrenches;
  commands.put(command(9));
  wrenches.put(wrench(8));  // late
  TickInputs in;
  in.begin(9, true);
  FixtureCommandSample c;
  HandWrenchSample w;
  const std::int64_t t0 = monotonic_ns();
  in.wait(commands, c, wrenches, w, t0 + 30 * kMs);
  const std::int64_t took = monotonic_ns() - t0;
  EXPECT_TRUE(in.have_command());
  EXPECT_FALSE(in.have_wrench());
  EXPECT_EQ(in.missed_inputs(), kMissedHandWrench);
  EXPECT_GE(took, 30 * kMs);
  EXPECT_LT(took, 1000 * kMs);
  // Nothing at all, and no wrench expected: the command is missed.
  Mailbox<FixtureCommandSample> empty;
  in.begin(10, false);
  in.wait(empty, c, wrenches, w, monotonic_ns() + 5 * kMs);
  EXPECT_EQ(in.missed_inputs(), kMissedCommand);
}

TEST(TickInputs, TickZeroHandshakeReadsAfreshAndAsksForTheWrenchEachTime) {
  Mailbox<FixtureCommandSample> commands;
  Mailbox<HandWrenchSample> wrenches;
  TickInputs in;
  FixtureCommandSample c;
  HandWrenchSample w;
  bool expected = false;
  const auto wrench_expected = [&] { return expected; };
  EXPECT_FALSE(in.wait_tick_zero(commands, c, wrenches, w, wrench_expected, monotonic_ns() + 5 * kMs));
  commands.put(command(0));
  EXPECT_TRUE(in.wait_tick_zero(commands, c, wrenches, w, wrench_expected, monotonic_ns() + 5 * kMs));
  // A hand-wrench publisher matched meanwhile: its wrench for tick 0 is needed too.
  expected = true;
  EXPECT_FALSE(in.wait_tick_zero(commands, c, wrenches, w, wrench_expected, monotonic_ns() + 5 * kMs));
  EXPECT_EQ(in.missed_inputs(), kMissedHandWrench);
  wrenches.put(wrench(0));
  EXPECT_TRUE(in.wait_tick_zero(commands, c, wrenches, w, wrench_expected, monotonic_ns() + 5 * kMs));
  // A command for another tick does not answer tick 0.
  commands.put(command(1));
  EXPECT_FALSE(in.wait_tick_zero(commands, c, wrenches, w, wrench_expected, monotonic_ns() + 5 * kMs));
}

// One deadline per input (robot-driver, a peer known to be gone): the wait ends once the
// deadline of every input still missing has passed, not at the first one.
TEST(TickInputs, WaitWithADeadlinePerInputEndsAtTheLastDeadlineOfWhatIsMissing) {
  Mailbox<FixtureCommandSample> commands;
  Mailbox<HandWrenchSample> wrenches;
  FixtureCommandSample c;
  HandWrenchSample w;
  TickInputs in;
  // The command's publisher is gone (2 ms), the hand wrench comes after 30 ms.
  std::thread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    wrenches.put(wrench(11));
  });
  in.begin(11, true);
  std::int64_t t0 = monotonic_ns();
  in.wait(commands, c, wrenches, w, t0 + 2 * kMs, t0 + 5000 * kMs);
  std::int64_t took = monotonic_ns() - t0;
  producer.join();
  EXPECT_FALSE(in.have_command());
  EXPECT_TRUE(in.have_wrench());
  EXPECT_EQ(in.missed_inputs(), kMissedCommand);
  EXPECT_GE(took, 25 * kMs);
  EXPECT_LT(took, 2000 * kMs);  // woken by the wrench, not by its deadline
  // The wrench's publisher is gone (2 ms), the command comes after 30 ms: waited for.
  std::thread producer2([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    commands.put(command(12));
  });
  in.begin(12, true);
  t0 = monotonic_ns();
  in.wait(commands, c, wrenches, w, t0 + 5000 * kMs, t0 + 2 * kMs);
  took = monotonic_ns() - t0;
  producer2.join();
  EXPECT_TRUE(in.have_command());
  EXPECT_EQ(in.missed_inputs(), kMissedHandWrench);
  EXPECT_GE(took, 25 * kMs);
  EXPECT_LT(took, 2000 * kMs);
  // Both gone: the short deadlines, however long the other would have been.
  in.begin(13, true);
  t0 = monotonic_ns();
  in.wait(commands, c, wrenches, w, t0 + 3 * kMs, t0 + 3 * kMs);
  took = monotonic_ns() - t0;
  EXPECT_EQ(in.missed_inputs(), kMissedCommand | kMissedHandWrench);
  EXPECT_GE(took, 3 * kMs);
  EXPECT_LT(took, 500 * kMs);
}

// wait_watching: a command peer whose liveliness lapses in the middle of a long (lockstep)
// wait ends it at the next slice, not at its 10 s timeout; the wrench, from a live peer,
// is still taken.
TEST(TickInputs, AWaitWatchingLivelinessEndsWhenTheCommandPeerLapses) {
  Mailbox<FixtureCommandSample> commands;
  Mailbox<HandWrenchSample> wrenches;
  FixtureCommandSample c;
  HandWrenchSample w;
  ResponderPresence command_peer, wrench_peer;
  const ResponderPresenceParams params{.full_wait_ns = 10'000 * kMs, .gone_wait_ns = 1 * kMs, .timeouts_to_gone = 2};
  command_peer.configure(params);
  wrench_peer.configure(params);
  std::atomic<std::size_t> command_alive{1};
  command_peer.observe_alive(1);
  wrench_peer.observe_alive(1);
  TickInputs in;
  in.begin(5, true);
  wrenches.put(wrench(5));
  const std::int64_t t0 = monotonic_ns();
  command_peer.begin_tick(1, commands.events());
  wrench_peer.begin_tick(1, wrenches.events());
  std::thread stopper([&] {  // the peer's process is stopped: its lease runs out after 30 ms
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    command_alive.store(0);
  });
  int looks = 0;
  in.wait_watching(commands, c, wrenches, w, t0, command_peer, wrench_peer,
                   [&] {
                     ++looks;
                     return command_alive.load();
                   },
                   [] { return std::size_t{1}; }, 5 * kMs);
  const std::int64_t took = monotonic_ns() - t0;
  stopper.join();
  EXPECT_EQ(command_peer.state(), ResponderPresence::State::kLapsed);
  EXPECT_FALSE(wrench_peer.gone());
  EXPECT_FALSE(in.have_command());
  EXPECT_TRUE(in.have_wrench());
  EXPECT_EQ(in.missed_inputs(), kMissedCommand);
  EXPECT_GE(looks, 2);             // looked between slices, before and after the lapse
  EXPECT_GE(took, 25 * kMs);
  EXPECT_LT(took, 5'000 * kMs);    // not the 10 s timeout
}

}  // namespace
}  // namespace avf::robot
