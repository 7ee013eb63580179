// The robot's 1 kHz path allocates nothing after a warm-up tick: model evaluation (KDL
// FK, Jacobians, M, C, g), the force observer, the safety stage, the controller and one
// simulation step. This file includes alloc_counter.hpp, which replaces the global
// operator new (and glibc's malloc, which Eigen's dynamic KDL arrays use), so it stands
// alone. Also what robot-driver's control thread does around the tick: the input wait,
// the pedal and hand-wrench rules, the sim reset between ticks, the mode hand-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "../support/alloc_counter.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/hand_wrench_hold.hpp"
#include "avf/robot/mode_signal.hpp"
#include "avf/robot/pedal_gate.hpp"
#include "avf/robot/responder_presence.hpp"
#include "avf/robot/sim_reset_request.hpp"
#include "avf/robot/tick_inputs.hpp"
#include "closed_loop.hpp"

namespace {

using namespace avf::robot;
using avf::robot::testing::ClosedLoop;
using avf::robot::testing::miro_params;
using avf::test::AllocationCounter;

TEST(RobotAllocation, TheCounterSeesAllocations) {
  AllocationCounter c;
  int* volatile p = new int(1);
  delete p;
  EXPECT_EQ(c.count(), 1);
#ifdef AVF_COUNTS_MALLOC
  void* volatile m = std::malloc(32);
  std::free(m);
  EXPECT_EQ(c.count(), 2);
#endif
}

TEST(RobotAllocation, TheWholeTickAllocatesNothing) {
  ClosedLoop loop;  // noise on, plane on, both integrator paths below
  loop.plant.set_hand_wrench(Eigen::Vector3d(1.0, 0.5, -2.0));
  loop.f_ve_command = Eigen::Vector3d(0.0, 0.0, -3.0);
  loop.tick();  // warm-up
  long n = 0;
  {
    AllocationCounter c;
    for (int i = 0; i < 2000; ++i) loop.tick();  // pivots, touches the plane
    n = c.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(loop.plant.state().in_contact);
}

TEST(RobotAllocation, SemiImplicitStepAndSafetyFallbacksAllocateNothing) {
  SimParams s;
  s.integrator = "semi_implicit";
  s.substeps = 4;
  ClosedLoop loop(s);
  loop.tick();
  long n = 0;
  {
    AllocationCounter c;
    for (int i = 0; i < 500; ++i) {
      loop.f_ve_command = (i % 7 == 0) ? Eigen::Vector3d(std::nan(""), 0, 0) : Eigen::Vector3d(30, 0, 0);
      loop.enable = (i % 50) < 40;
      loop.tick();
    }
    n = c.count();
  }
  EXPECT_EQ(n, 0);
}

TEST(RobotAllocation, TheDriverTickAllocatesNothingInAnyMode) {
  // robot-driver's sense()/act() through watchdog, SAFE, IDLE, rejected commands and a
  // FAULT (injected joint speed), on the simulation backend.
  SimPlant plant;
  plant.configure(miro_params(), SimParams{});
  plant.reset();
  SimBackend backend(plant);
  DriverParams p;
  p.model = miro_params();
  p.fault_clear_s = 0.05;
  Driver d;
  d.configure(p, backend);
  ASSERT_EQ(d.start(), "");
  std::uint64_t seq = 0;
  auto tick = [&](bool cmd, const Eigen::Vector3d& f, bool enable) {
    d.sense(seq);
    d.act({.received = cmd, .seq = seq, .f_ve = f, .engaged = true}, enable);
    ++seq;
  };
  tick(true, Eigen::Vector3d(1, 0, 0), true);  // warm-up
  long n = 0;
  {
    AllocationCounter c;
    for (int i = 0; i < 300; ++i) tick(true, Eigen::Vector3d(2, 1, -1), true);
    for (int i = 0; i < 100; ++i) tick(false, Eigen::Vector3d::Zero(), true);   // -> SAFE
    for (int i = 0; i < 50; ++i) tick(true, Eigen::Vector3d(std::nan(""), 0, 0), true);
    for (int i = 0; i < 50; ++i) tick(true, Eigen::Vector3d(0, 0, 1e6), false);  // IDLE, rejected
    VectorJ qd = VectorJ::Zero();
    qd(6) = 3.0;
    plant.reset(plant.state().q, qd);                                            // -> FAULT
    for (int i = 0; i < 200; ++i) tick(true, Eigen::Vector3d(1, 0, 0), i > 150);
    n = c.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_EQ(d.counters().safe_mode_entries, 1u);
  EXPECT_EQ(d.counters().fault_entries, 1u);
  EXPECT_EQ(d.counters().rejected_commands, 100u);
}

TEST(RobotAllocation, TheControlThreadsInputRulesAllocateNothing) {
  SimPlant plant;
  plant.configure(miro_params(), SimParams{});
  plant.reset();
  SimBackend backend(plant);
  DriverParams p;
  p.model = miro_params();
  Driver d;
  d.configure(p, backend);
  ASSERT_EQ(d.start(), "");
  avf::Mailbox<FixtureCommandSample> commands;
  avf::Mailbox<HandWrenchSample> wrenches;
  TickInputs inputs;
  // The waits as robot-driver's main sets them: per input, shorter while its peer is gone.
  ResponderPresence command_presence, wrench_presence;
  command_presence.configure({.full_wait_ns = 100'000, .gone_wait_ns = 20'000, .timeouts_to_gone = 1});
  wrench_presence.configure({.full_wait_ns = 100'000, .gone_wait_ns = 20'000, .timeouts_to_gone = 1});
  HandWrenchHold hand;
  hand.configure({.timeout_ticks = 5, .max_force = 200.0});
  PedalGate pedal;
  pedal.configure({.use_pedal = true, .lockstep = true, .timeout_ns = 1'000'000'000});
  SimResetRequest reset;
  ModeSignal mode;
  FixtureCommandSample cmd{};
  HandWrenchSample wrench{};
  std::uint32_t missed = 0;
  auto tick = [&](std::uint64_t seq) {
    d.sense(seq);
    if (seq % 3 != 0) commands.put({.seq = seq, .f_ve = {1.0, 0.0, 0.0}, .engaged = true});
    if (seq % 4 != 0) wrenches.put({.seq = seq, .force = {0.5, 0.0, 0.0}, .torque = {}});
    inputs.begin(seq, true);
    const std::int64_t t0 = avf::monotonic_ns();
    const std::int64_t command_wait = command_presence.begin_tick(seq % 7 == 0 ? 0 : 1, commands.events());
    const std::int64_t wrench_wait = wrench_presence.begin_tick(1, wrenches.events());
    inputs.wait(commands, cmd, wrenches, wrench, t0 + command_wait, t0 + wrench_wait);  // 0.1 ms or 0.02 ms
    command_presence.end_tick(inputs.have_command(), commands.events());
    wrench_presence.end_tick(!inputs.wrench_missed(), wrenches.events());
    const bool ok = hand.accept(wrench);
    if (hand.update(inputs.have_wrench(), seq) == HandWrenchHold::Action::kApply && ok)
      plant.set_hand_wrench(Eigen::Vector3d(wrench.force));
    missed |= inputs.missed_inputs();
    const PedalSample ps{.pressed = seq % 100 < 50, .received_ns = avf::monotonic_ns(), .stamp_ns = 0};
    d.act(inputs.command_input(cmd), pedal.update(&ps, d.snapshot().stamp_ns, avf::monotonic_ns()));
    if (seq % 60 == 59) reset.request(seq);
    reset.perform_pending(true, d.mode(), d.snapshot().enabled, [&] {
      plant.reposition();
      return d.restart();
    });
    mode.publish(d.mode());
  };
  tick(0);  // warm-up
  long n = 0;
  {
    AllocationCounter c;
    for (std::uint64_t seq = 1; seq < 400; ++seq) tick(seq);
    n = c.count();
  }
  EXPECT_EQ(n, 0);
  EXPECT_EQ(missed, kMissedCommand | kMissedHandWrench);  // both kinds happened
  EXPECT_GT(reset.pose_resets(), 0u);                       // and resets were performed
}

}  // namespace
