// The robot's 1 kHz path allocates nothing after a warm-up tick: model evaluation (KDL
// FK, Jacobians, M, C, g), the force observer, the safety stage, the controller and one
// simulation step. This file includes alloc_counter.hpp, which replaces the global
// operator new (and glibc's malloc, which Eigen's dynamic KDL arrays use), so it stands
// alone.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "../alloc_counter.hpp"
#include "avf/robot/driver.hpp"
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

}  // namespace
