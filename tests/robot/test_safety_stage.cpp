// The safety stage on its own: force magnitude and rate limits, rejection of non-finite
// input, torque saturation and fallback, joint limit watch.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "avf/robot/safety_stage.hpp"

namespace {

using namespace avf::robot;

std::array<JointInfo, kDof> joints() {
  std::array<JointInfo, kDof> j;
  for (int i = 0; i < kDof; ++i) {
    j[static_cast<std::size_t>(i)] = JointInfo{"j", i == 7, -2.0, 2.0, 1.5, 10.0 * (i + 1), 0, 0};
  }
  return j;
}

SafetyStage stage() {
  SafetyStage s;
  s.configure(SafetyParams{}, joints());  // f_max 20 N, 500 N/s
  return s;
}

TEST(SafetyStage, ForceRateLimitedThenSaturated) {
  SafetyStage s = stage();
  std::uint32_t flags = 0;
  // 0 -> 100 N along x: 0.5 N per 1 ms tick, never beyond 20 N.
  Eigen::Vector3d f = s.limit_force(Eigen::Vector3d(100, 0, 0), true, 0.001, flags);
  EXPECT_NEAR(f.x(), 0.5, 1e-12);
  EXPECT_TRUE(flags & kForceSaturated);
  EXPECT_TRUE(flags & kForceRateLimited);
  for (int i = 0; i < 100; ++i) f = s.limit_force(Eigen::Vector3d(100, 0, 0), true, 0.001, flags);
  EXPECT_NEAR(f.norm(), 20.0, 1e-12);
  // Within limits: passed through unchanged.
  flags = 0;
  f = s.limit_force(Eigen::Vector3d(19.8, 0.1, 0), true, 0.001, flags);
  EXPECT_EQ(f, Eigen::Vector3d(19.8, 0.1, 0));
  EXPECT_EQ(flags, 0u);
}

TEST(SafetyStage, NonFiniteForceRejectedAndReleaseRampsToZero) {
  SafetyStage s = stage();
  s.reset(Eigen::Vector3d(2, 0, 0));
  std::uint32_t flags = 0;
  Eigen::Vector3d f = s.limit_force(Eigen::Vector3d(std::nan(""), 0, 0), true, 0.001, flags);
  EXPECT_TRUE(flags & kForceRejected);
  EXPECT_EQ(f, Eigen::Vector3d(2, 0, 0));  // last accepted force held
  EXPECT_EQ(s.counters().force_rejected, 1u);
  f = s.limit_force(Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0, 0), true, 0.001, flags);
  EXPECT_TRUE(f.allFinite());
  // Enable released (pedal): ramps to zero at the rate limit, no jump.
  flags = 0;
  f = s.limit_force(Eigen::Vector3d(2, 0, 0), false, 0.001, flags);
  EXPECT_NEAR(f.x(), 1.5, 1e-12);
  for (int i = 0; i < 10; ++i) f = s.limit_force(Eigen::Vector3d(2, 0, 0), false, 0.001, flags);
  EXPECT_EQ(f, Eigen::Vector3d::Zero());
}

TEST(SafetyStage, TorqueSaturatedPerJointAndNonFiniteFallsBack) {
  SafetyStage s = stage();
  std::uint32_t flags = 0;
  VectorJ tau = VectorJ::Constant(15.0), out;
  const VectorJ q = VectorJ::Zero(), qd = VectorJ::Zero();
  EXPECT_TRUE(s.limit_torque(tau, VectorJ::Zero(), q, qd, out, flags));
  EXPECT_TRUE(flags & kTorqueSaturated);
  EXPECT_DOUBLE_EQ(out(0), 10.0);   // limit of joint 1
  EXPECT_DOUBLE_EQ(out(1), 15.0);   // within joint 2's 20
  tau = -tau;
  s.limit_torque(tau, VectorJ::Zero(), q, qd, out, flags);
  EXPECT_DOUBLE_EQ(out(0), -10.0);

  flags = 0;
  tau(4) = std::nan("");
  const VectorJ gravity = VectorJ::Constant(1.0);
  EXPECT_FALSE(s.limit_torque(tau, gravity, q, qd, out, flags));
  EXPECT_TRUE(flags & kTorqueRejected);
  EXPECT_EQ(out, gravity);
  VectorJ bad_fallback = gravity;
  bad_fallback(0) = std::nan("");
  s.limit_torque(tau, bad_fallback, q, qd, out, flags);
  EXPECT_EQ(out, VectorJ::Zero());
  EXPECT_EQ(s.counters().torque_rejected, 2u);
}

TEST(SafetyStage, WatchesJointPositionAndVelocityLimits) {
  SafetyStage s = stage();
  std::uint32_t flags = 0;
  VectorJ out, q = VectorJ::Zero(), qd = VectorJ::Zero();
  s.limit_torque(VectorJ::Zero(), VectorJ::Zero(), q, qd, out, flags);
  EXPECT_EQ(flags, 0u);
  q(3) = 1.97;  // within the 0.05 margin of 2.0
  s.limit_torque(VectorJ::Zero(), VectorJ::Zero(), q, qd, out, flags);
  EXPECT_TRUE(flags & kPositionLimit);
  flags = 0;
  q(3) = 0;
  qd(6) = -1.6;
  s.limit_torque(VectorJ::Zero(), VectorJ::Zero(), q, qd, out, flags);
  EXPECT_TRUE(flags & kVelocityLimit);
  EXPECT_FALSE(flags & kPositionLimit);
}

TEST(SafetyStage, InvalidParametersRejected) {
  SafetyParams p;
  p.f_max = 0;
  p.tau_scale = 2;
  EXPECT_EQ(p.validate().size(), 2u);
  SafetyStage s;
  EXPECT_THROW(s.configure(p, joints()), avf::config::ConfigError);
}

}  // namespace
