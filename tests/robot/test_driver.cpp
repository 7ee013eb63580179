// The robot-driver tick (avf::robot::Driver) on the simulation backend: watchdog and safe
// mode, command rejection, enable (pedal), faults, determinism. Fault injection through
// the command stream and a backend wrapper; every written torque is checked finite.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "avf/robot/driver.hpp"
#include "avf/robot/sim_plant.hpp"

namespace avf::robot {
namespace {

ModelParams miro() {
  ModelParams p;
  p.urdf = AVF_ROBOT_URDF;
  return p;
}

// Passes through to the simulation; can refuse reads, and records every torque written.
class RecordingBackend final : public Backend {
 public:
  explicit RecordingBackend(SimPlant& plant) : sim_(plant) {}
  const char* name() const override { return "recording-sim"; }
  bool read(BackendState& s) override { return fail_reads ? false : sim_.read(s); }
  bool write(const VectorJ& tau) override {
    if (!tau.allFinite()) ++non_finite_writes;
    if (writes > 0) max_step = max_step.cwiseMax((tau - last_tau).cwiseAbs());
    ++writes;
    last_tau = tau;
    return sim_.write(tau);
  }
  bool fail_reads = false;
  int non_finite_writes = 0;
  int writes = 0;
  VectorJ max_step = VectorJ::Zero();  // largest change of each joint torque between two writes
  VectorJ last_tau = VectorJ::Zero();

 private:
  SimBackend sim_;
};

struct DriverTest : ::testing::Test {
  SimPlant plant;
  RecordingBackend backend{plant};
  Driver driver;
  DriverParams params;
  std::uint64_t seq = 0;

  void SetUp() override {
    params.model = miro();
    SimParams sim;
    sim.period_s = params.period_s;
    sim.torque_noise = 0.0;
    sim.plane.enabled = false;
    plant.configure(miro(), sim);
    plant.reset();
  }
  void start() {
    driver.configure(params, backend);
    ASSERT_EQ(driver.start(), "");
  }
  FixtureCommandInput command(const Eigen::Vector3d& f, bool engaged = true) const {
    return {.received = true, .seq = seq, .f_ve = f, .engaged = engaged};
  }
  // One tick; `cmd` null: no command arrived for this tick.
  void tick(const FixtureCommandInput* cmd, bool enable = true) {
    driver.sense(seq);
    driver.act(cmd ? *cmd : FixtureCommandInput{}, enable);
    ++seq;
  }
  void ticks(int n, const Eigen::Vector3d* f, bool enable = true) {
    for (int i = 0; i < n; ++i) {
      if (f) {
        const FixtureCommandInput c = command(*f);
        tick(&c, enable);
      } else {
        tick(nullptr, enable);
      }
    }
  }
  Eigen::Vector3d applied() const { return driver.snapshot().applied_f_ve; }
  // The plant at its pose with only joint `j` (0-based) moving at `speed`: a fault injected.
  void spin_joint(int j, double speed) {
    VectorJ qd = VectorJ::Zero();
    qd(j) = speed;
    plant.reset(plant.state().q, qd);
  }
  // After one FAULT has cleared: 300 ticks with the enable and force `f` make the driver
  // ACTIVE again, rendering `f` with the trocar held, and no torque was ever non-finite.
  void expect_back_in_control(const Eigen::Vector3d& f) {
    ticks(300, &f, true);
    EXPECT_EQ(driver.mode(), DriverMode::kActive);
    EXPECT_NEAR((applied() - f).norm(), 0.0, 1e-12);
    EXPECT_LT(driver.snapshot().trocar_error.norm(), 0.002);
    EXPECT_EQ(driver.counters().fault_entries, 1u);
    EXPECT_EQ(backend.non_finite_writes, 0);
  }
};

TEST_F(DriverTest, StartsOnlyWithTheToolInTheTrocar) {
  params.trocar_point[0] = 0.55;  // 5 cm beside the vertical tool
  driver.configure(params, backend);
  const std::string why = driver.start();
  EXPECT_NE(why.find("50.2 mm from the trocar point"), std::string::npos) << why;
  params.trocar_point[0] = 0.50;
  driver.configure(params, backend);
  EXPECT_EQ(driver.start(), "");
}

TEST_F(DriverTest, FreshCommandsAreRenderedAfterTheRateLimit) {
  start();
  const Eigen::Vector3d f(3.0, 0.0, 0.0);
  ticks(1, &f);
  // First tick: limited to f_ve_rate_limit * dt = 0.5 N.
  EXPECT_NEAR(applied().norm(), params.safety.f_ve_rate_limit * params.period_s, 1e-12);
  ticks(20, &f);
  EXPECT_NEAR((applied() - f).norm(), 0.0, 1e-12);
  EXPECT_EQ(driver.mode(), DriverMode::kActive);
  EXPECT_EQ(driver.counters().missed_commands, 0u);
  // The snapshot published at the next sense() carries the mode and force.
  driver.sense(seq);
  EXPECT_EQ(driver.snapshot().mode, DriverMode::kActive);
  EXPECT_TRUE(driver.snapshot().enabled);
  EXPECT_NEAR((driver.snapshot().applied_f_ve - f).norm(), 0.0, 1e-12);
}

TEST_F(DriverTest, WatchdogEntersSafeModeRampsTheForceAwayAndRecovers) {
  params.missed_ticks_to_safe = 20;
  params.safety.release_time_s = 0.05;
  start();
  const Eigen::Vector3d f(0.0, 4.0, 0.0);
  ticks(100, &f);
  ASSERT_NEAR((applied() - f).norm(), 0.0, 1e-12);

  // Commands stop. Until safe mode, the last valid force is held.
  ticks(19, nullptr);
  EXPECT_NE(driver.mode(), DriverMode::kSafe);
  EXPECT_NEAR((applied() - f).norm(), 0.0, 1e-12);
  ticks(1, nullptr);
  EXPECT_EQ(driver.mode(), DriverMode::kSafe);
  EXPECT_EQ(driver.counters().safe_mode_entries, 1u);
  // Within release_time_s (50 ticks) the force is zero, and it only decreases.
  double previous = applied().norm();
  int zero_after = -1;
  for (int i = 0; i < 60; ++i) {
    ticks(1, nullptr);
    const double n = applied().norm();
    EXPECT_LE(n, previous + 1e-12);
    previous = n;
    if (zero_after < 0 && n == 0.0) zero_after = i + 1;
  }
  ASSERT_GT(zero_after, 0);
  EXPECT_LE(zero_after, 50);
  // The trocar is still held: the shaft stays on the trocar point.
  EXPECT_LT(driver.snapshot().trocar_error.norm(), 0.002);
  EXPECT_EQ(driver.counters().missed_commands, 80u);

  // Commands return: the first fresh one leaves safe mode, the force ramps back.
  ticks(1, &f);
  EXPECT_EQ(driver.mode(), DriverMode::kActive);
  ticks(30, &f);
  EXPECT_NEAR((applied() - f).norm(), 0.0, 1e-12);
  EXPECT_EQ(driver.counters().safe_mode_entries, 1u);
  EXPECT_EQ(backend.non_finite_writes, 0);
}

TEST_F(DriverTest, CommandsWithNaNOrAbsurdForcesAreRejectedAndCounted) {
  params.max_fixture_force = 50.0;
  start();
  const Eigen::Vector3d f(2.0, 0.0, 0.0);
  ticks(20, &f);
  const Eigen::Vector3d bad[] = {{std::nan(""), 0.0, 0.0},
                                 {0.0, std::numeric_limits<double>::infinity(), 0.0},
                                 {0.0, 0.0, 1e6},
                                 {40.0, 40.0, 0.0}};  // |f| = 56.6 N > 50
  for (const auto& b : bad) {
    const FixtureCommandInput c = command(b);
    tick(&c);
    EXPECT_TRUE(applied().allFinite());
    EXPECT_NEAR((applied() - f).norm(), 0.0, 1e-12) << "a rejected command must not change the force";
  }
  EXPECT_EQ(driver.counters().rejected_commands, 4u);
  EXPECT_EQ(driver.counters().missed_commands, 4u);
  // A large but acceptable command is saturated at safety.f_ve_limit, never beyond.
  const Eigen::Vector3d big(0.0, 45.0, 0.0);
  ticks(200, &big);
  EXPECT_NEAR(applied().norm(), params.safety.f_ve_limit, 1e-9);
  EXPECT_EQ(driver.counters().rejected_commands, 4u);
  EXPECT_EQ(backend.non_finite_writes, 0);
}

TEST_F(DriverTest, ReleasingTheEnableRampsTheForceToZeroAndKeepsTheTrocar) {
  start();
  const Eigen::Vector3d f(0.0, 0.0, -3.0);
  ticks(50, &f);
  ASSERT_NEAR((applied() - f).norm(), 0.0, 1e-12);
  ticks(1, &f, false);
  EXPECT_EQ(driver.mode(), DriverMode::kIdle);
  ticks(49, &f, false);
  EXPECT_EQ(applied().norm(), 0.0);
  ticks(500, &f, false);
  EXPECT_LT(driver.snapshot().trocar_error.norm(), 0.002);
  EXPECT_EQ(driver.counters().missed_commands, 0u);
  // No command has ever been valid: nothing is rendered even with the enable held.
  Driver fresh;
  fresh.configure(params, backend);
  ASSERT_EQ(fresh.start(), "");
  fresh.sense(0);
  fresh.act(FixtureCommandInput{}, true);
  EXPECT_EQ(fresh.snapshot().applied_f_ve.norm(), 0.0);
}

TEST_F(DriverTest, TooFastAJointIsAFaultWithGravityAndDampingOnly) {
  params.fault_clear_s = 0.1;
  start();
  const Eigen::Vector3d f(1.0, 0.0, 0.0);
  ticks(10, &f);
  // Inject a wrist-roll speed of 3 rad/s (limit 2.3 rad/s): the tool turns about its own
  // axis and stays in the trocar.
  spin_joint(6, 3.0);
  ticks(1, &f);
  EXPECT_EQ(driver.mode(), DriverMode::kFault);
  EXPECT_EQ(driver.counters().fault_entries, 1u);
  EXPECT_EQ(applied().norm(), 0.0);
  // tau = g(q) - rate M(q) qd at the state of that tick (within the torque limits).
  const Kinematics& k = driver.kinematics();
  const VectorJ expected = k.g - params.fault_damping_rate * (k.M * k.qd);
  EXPECT_NEAR((backend.last_tau - expected).cwiseAbs().maxCoeff(), 0.0, 1e-9);
  // The braking stops the arm: speeds decay at about fault_damping_rate (10/s).
  ticks(500, &f, true);
  EXPECT_LT(driver.kinematics().qd.cwiseAbs().maxCoeff(), 3.0 * std::exp(-10.0 * 0.5) * 2.0);
  // The fault stays while the enable is held, and clears once it is released.
  EXPECT_EQ(driver.mode(), DriverMode::kFault);
  ticks(1, &f, false);
  EXPECT_EQ(driver.mode(), DriverMode::kIdle);
  // Back in control: the trocar holds and the fixture force returns with the enable.
  expect_back_in_control(f);
}

TEST_F(DriverTest, AFaultThatMovedTheToolOutOfTheTrocarDoesNotClear) {
  params.fault_clear_s = 0.1;
  start();
  // Joint 1 at 3 rad/s (limit 1.7): the arm swings the tool sideways before it stops.
  spin_joint(0, 3.0);
  ticks(1000, nullptr, false);
  EXPECT_EQ(driver.mode(), DriverMode::kFault);
  EXPECT_GT(driver.trocar_miss(driver.trocar_point()), params.trocar_max_start_error);
  EXPECT_LT(driver.kinematics().qd.cwiseAbs().maxCoeff(), 0.01);
  EXPECT_EQ(driver.counters().fault_entries, 1u);
  EXPECT_EQ(backend.non_finite_writes, 0);
}

// The soak's stuck FAULT: the tool out of the trocar, so the fault never clears by itself.
// The cause is recorded (which joint, how fast, its limit), a restart is refused while the
// enable is held, and after a reposition of the simulated robot it clears to IDLE and the
// robot is usable again.
TEST_F(DriverTest, AStuckFaultNamesItsCauseAndASimulatedRestartClearsIt) {
  params.fault_clear_s = 0.1;
  start();
  EXPECT_EQ(driver.fault_cause().kind, FaultCause::Kind::kNone);
  spin_joint(0, 3.0);
  ticks(1000, nullptr, true);
  ASSERT_EQ(driver.mode(), DriverMode::kFault);
  const FaultCause& c = driver.fault_cause();
  EXPECT_EQ(c.kind, FaultCause::Kind::kJointVelocity);
  EXPECT_EQ(c.joint, 0);
  EXPECT_EQ(c.tick, 0u);  // the first tick saw it
  EXPECT_NEAR(c.value, 3.0, 0.05);
  EXPECT_GT(c.limit, 0.0);
  EXPECT_LT(c.limit, std::abs(c.value));
  EXPECT_EQ(driver.restart(), "the driver is in FAULT and the enable is pressed: release it first");
  ticks(200, nullptr, false);
  ASSERT_EQ(driver.mode(), DriverMode::kFault);  // released, at rest, but out of the trocar
  EXPECT_EQ(driver.counters().fault_clears, 0u);
  plant.reposition();
  ASSERT_EQ(driver.restart(), "");
  EXPECT_EQ(driver.mode(), DriverMode::kIdle);
  EXPECT_EQ(driver.counters().fault_clears, 1u);
  EXPECT_LT(driver.trocar_miss(driver.trocar_point()), 0.1 * params.trocar_max_start_error);
  const Eigen::Vector3d f(1.0, 0.0, 0.0);
  expect_back_in_control(f);
}

TEST_F(DriverTest, NoTorqueJumpsNotEvenIntoAFault) {
  // A joint too fast is a FAULT, whose braking torque g - rate M qd differs from the
  // controller's by tens of N*m on the big joints; it is reached at the torque rate limit
  // (by default a tenth of the joint's effort limit per tick), as every other torque.
  params.fault_clear_s = 0.1;
  start();
  const Eigen::Vector3d f(1.0, 0.0, 0.0);
  ticks(50, &f);
  spin_joint(0, 3.0);  // joint 1, limit 1.7 rad/s
  ticks(1000, &f, false);
  EXPECT_EQ(driver.counters().fault_entries, 1u);
  EXPECT_GT(driver.counters().torque_rate_limited, 0u);
  const VectorJ effort(110, 110, 60, 60, 40, 20, 20, 60);  // configs/robot/miro_like.urdf
  for (int i = 0; i < kDof; ++i)
    EXPECT_LE(backend.max_step(i), 0.1 * effort(i) + 1e-9) << "joint " << i + 1;
  EXPECT_LT(driver.kinematics().qd.cwiseAbs().maxCoeff(), 0.01);  // and it still brakes
  EXPECT_EQ(backend.non_finite_writes, 0);
}

TEST_F(DriverTest, TheDefaultLimitsDoNotBindInNormalUse) {
  // A hand leading the tool about (a few newtons, changing over tenths of a second) and a
  // fixture spring pulling it back, pedal pressed and released: the torque rate limit and
  // the joint position rule stay out of the way (the lab's figures depend on it).
  SimParams sim;
  sim.period_s = params.period_s;
  sim.plane.enabled = true;
  plant.configure(miro(), sim);
  plant.reset();
  start();
  driver.sense(seq);  // the start tip, from the first state
  const Eigen::Vector3d p0 = driver.snapshot().tip;
  double max_rate = 0;
  VectorJ last = VectorJ::Zero();
  for (int i = 0; i < 6000; ++i) {
    const double t = 1e-3 * i;
    if (i > 0) driver.sense(seq);
    plant.set_hand_wrench(Eigen::Vector3d(3.0 * std::sin(2.0 * t), 3.0 * std::cos(1.3 * t), -1.0 - std::sin(t)));
    Eigen::Vector3d fv = -300.0 * (driver.snapshot().tip - p0) - 5.0 * driver.snapshot().tip_velocity;
    if (fv.norm() > 15.0) fv *= 15.0 / fv.norm();  // as the fixture saturates its force
    driver.act({.received = true, .seq = seq, .f_ve = fv, .engaged = true}, (i / 1500) % 2 == 0);
    if (i > 0) max_rate = std::max(max_rate, (backend.last_tau - last).cwiseAbs().maxCoeff() / params.period_s);
    last = backend.last_tau;
    ++seq;
  }
  std::printf("[figures] hand-led tool, 6 s: largest |dtau/dt| %.1f N*m/s (smallest limit %.0f)\n", max_rate,
              params.safety.tau_rate_scale * 20.0);
  EXPECT_GT((driver.snapshot().tip - p0).norm(), 2e-3);  // the hand moved it
  EXPECT_EQ(driver.counters().torque_rate_limited, 0u);
  EXPECT_EQ(driver.counters().position_limit_ticks, 0u);
  EXPECT_EQ(driver.counters().position_push_removed, 0u);
  EXPECT_EQ(driver.mode(), DriverMode::kIdle);
}

TEST_F(DriverTest, ABackendThatStopsAnsweringIsAFault) {
  params.backend_failures_to_fault = 5;
  start();
  const Eigen::Vector3d f(1.0, 0.0, 0.0);
  ticks(10, &f);
  backend.fail_reads = true;
  ticks(4, &f);
  EXPECT_NE(driver.mode(), DriverMode::kFault);
  ticks(1, &f);
  EXPECT_EQ(driver.mode(), DriverMode::kFault);
  EXPECT_EQ(driver.counters().backend_read_failures, 5u);
  EXPECT_EQ(applied().norm(), 0.0);
  backend.fail_reads = false;
  ticks(10, &f, false);
  EXPECT_EQ(backend.non_finite_writes, 0);
}

TEST_F(DriverTest, SameInputsGiveTheSameTrajectory) {
  // The property lockstep and real-time runs rely on: no wall clock inside.
  auto run = [this](std::vector<double>& out) {
    plant.reset();
    plant.set_hand_wrench(Eigen::Vector3d(0.0, 0.0, 0.0));
    Driver d;
    d.configure(params, backend);
    ASSERT_EQ(d.start(), "");
    for (std::uint64_t s = 0; s < 500; ++s) {
      d.sense(s);
      plant.set_hand_wrench(Eigen::Vector3d(2.0 * std::sin(0.01 * static_cast<double>(s)), 1.0, 0.0));
      const Eigen::Vector3d f = -200.0 * (d.snapshot().tip - Eigen::Vector3d(0.50, 0.0, 0.06));
      d.act({.received = (s % 7) != 3, .seq = s, .f_ve = f, .engaged = true}, true);
      for (int i = 0; i < 3; ++i) out.push_back(d.snapshot().tip(i));
    }
  };
  std::vector<double> a, b;
  run(a);
  run(b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;
  // And the hand actually moved the tool (the check is not vacuous).
  EXPECT_GT(std::abs(a[a.size() - 2] - a[1]), 1e-3);
}

TEST_F(DriverTest, RestartAfterARepositionRepeatsAFreshStartExactly) {
  // The simulated lab starts every trial from the start pose: SimPlant::reposition() and
  // Driver::restart() in the middle of a run must give what a fresh plant and driver give
  // (torque noise included), with the clock going on.
  SimParams sim;
  sim.period_s = params.period_s;
  sim.plane.enabled = false;
  ASSERT_GT(sim.torque_noise, 0.0);  // the default: the noise must restart from its seed too
  plant.configure(miro(), sim);
  plant.reset();
  start();
  auto segment = [this](std::vector<double>& tips, std::vector<std::int64_t>& stamps) {
    for (int i = 0; i < 400; ++i, ++seq) {
      driver.sense(seq);
      plant.set_hand_wrench(Eigen::Vector3d(2.0 * std::sin(0.01 * i), 1.0, -0.5));
      const Eigen::Vector3d f = -150.0 * (driver.snapshot().tip - Eigen::Vector3d(0.50, 0.0, 0.06));
      driver.act({.received = true, .seq = seq, .f_ve = f, .engaged = true}, i >= 50);
      for (int k = 0; k < 3; ++k) tips.push_back(driver.snapshot().tip(k));
      for (int k = 0; k < 3; ++k) tips.push_back(driver.snapshot().f_h(k));
      stamps.push_back(driver.snapshot().stamp_ns);
    }
  };
  std::vector<double> a, b;
  std::vector<std::int64_t> ta, tb;
  segment(a, ta);
  // Elsewhere, then refused while the enable is held.
  plant.set_hand_wrench(Eigen::Vector3d(-3.0, 2.0, 0.0));
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  ticks(300, &none, true);
  EXPECT_EQ(driver.restart(), "the driver is active, not idle");
  const Eigen::Vector3d moved = driver.snapshot().tip;
  ticks(5, &none, false);
  plant.set_hand_wrench(Eigen::Vector3d::Zero());
  EXPECT_GT((moved - Eigen::Vector3d(a[0], a[1], a[2])).norm(), 5e-3);  // the tool really went elsewhere
  const auto missed = driver.counters().missed_commands;
  plant.reposition();
  ASSERT_EQ(driver.restart(), "");
  EXPECT_EQ(driver.mode(), DriverMode::kIdle);
  EXPECT_EQ(driver.counters().missed_commands, missed);  // counters are kept
  segment(b, tb);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "sample " << i / 6 << ", value " << i % 6;
  EXPECT_GT(tb.front(), ta.back());  // the clock went on
  const std::size_t last = a.size() - 6;
  EXPECT_GT(std::hypot(a[last] - a[0], a[last + 1] - a[1], a[last + 2] - a[2]), 5e-4);  // the segment moved the tool
}

}  // namespace
}  // namespace avf::robot
