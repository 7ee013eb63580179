// The safety stage on its own: force magnitude and rate limits, rejection of non-finite
// input, torque saturation and fallback, the torque rate limit, the joint position rule
// and the velocity watch, each on analytic cases.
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
  // f_ve_limit 20 N, 500 N/s; torque rate 100/s * effort: 1000 N*m/s for joint 1, 2000 for joint 2, ...
  s.configure(SafetyParams{}, joints());
  return s;
}

// A second since the last torque: the default rate limit (100 times the effort limit per
// second) allows any change within the saturation, for the cases that are not about the rate.
constexpr double kLongAgo = 1.0;
constexpr double kTick = 0.001;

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
  EXPECT_TRUE(s.limit_torque(tau, VectorJ::Zero(), q, qd, kLongAgo, out, flags));
  EXPECT_TRUE(flags & kTorqueSaturated);
  EXPECT_DOUBLE_EQ(out(0), 10.0);   // limit of joint 1
  EXPECT_DOUBLE_EQ(out(1), 15.0);   // within joint 2's 20
  tau = -tau;
  s.limit_torque(tau, VectorJ::Zero(), q, qd, kLongAgo, out, flags);
  EXPECT_DOUBLE_EQ(out(0), -10.0);

  flags = 0;
  tau(4) = std::nan("");
  const VectorJ gravity = VectorJ::Constant(1.0);
  EXPECT_FALSE(s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags));
  EXPECT_TRUE(flags & kTorqueRejected);
  EXPECT_EQ(out, gravity);
  VectorJ bad_fallback = gravity;
  bad_fallback(0) = std::nan("");
  s.limit_torque(tau, bad_fallback, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out, VectorJ::Zero());
  EXPECT_EQ(s.counters().torque_rejected, 2u);
}

TEST(SafetyStage, WatchesJointPositionAndVelocityLimits) {
  SafetyStage s = stage();
  std::uint32_t flags = 0;
  VectorJ out, q = VectorJ::Zero(), qd = VectorJ::Zero();
  s.limit_torque(VectorJ::Zero(), VectorJ::Zero(), q, qd, kLongAgo, out, flags);
  EXPECT_EQ(flags, 0u);
  q(3) = 1.97;  // within the 0.05 margin of 2.0
  s.limit_torque(VectorJ::Zero(), VectorJ::Zero(), q, qd, kLongAgo, out, flags);
  EXPECT_TRUE(flags & kPositionLimit);
  flags = 0;
  q(3) = 0;
  qd(6) = -1.6;
  s.limit_torque(VectorJ::Zero(), VectorJ::Zero(), q, qd, kLongAgo, out, flags);
  EXPECT_TRUE(flags & kVelocityLimit);
  EXPECT_FALSE(flags & kPositionLimit);
}

TEST(SafetyStage, TorqueRateLimitedPerJointFromTheLastTorqueSent) {
  SafetyStage s = stage();
  s.reset_torque(VectorJ::Zero());
  std::uint32_t flags = 0;
  VectorJ tau = VectorJ::Zero(), out;
  tau(0) = 5.0;
  tau(1) = -5.0;
  tau(2) = 0.5;  // within joint 3's 3 N*m per tick
  const VectorJ q = VectorJ::Zero(), qd = VectorJ::Zero();
  EXPECT_TRUE(s.limit_torque(tau, VectorJ::Zero(), q, qd, kTick, out, flags));
  EXPECT_TRUE(flags & kTorqueRateLimited);
  EXPECT_NEAR(out(0), 1.0, 1e-12);   // 100/s * 10 N*m * 1 ms
  EXPECT_NEAR(out(1), -2.0, 1e-12);  // 100/s * 20 N*m * 1 ms
  EXPECT_EQ(out(2), 0.5);            // unchanged, bit for bit
  EXPECT_EQ(s.counters().torque_rate_limited, 1u);
  // The ramp goes on from what was sent: 2, 3, 4, then 5 N*m and no flag any more.
  for (int i = 2; i <= 4; ++i) {
    s.limit_torque(tau, VectorJ::Zero(), q, qd, kTick, out, flags);
    EXPECT_NEAR(out(0), i, 1e-12);
  }
  flags = 0;
  s.limit_torque(tau, VectorJ::Zero(), q, qd, kTick, out, flags);
  EXPECT_NEAR(out(0), 5.0, 1e-12);
  flags = 0;
  s.limit_torque(tau, VectorJ::Zero(), q, qd, kTick, out, flags);
  EXPECT_EQ(out, tau);
  EXPECT_FALSE(flags & kTorqueRateLimited);
  EXPECT_EQ(s.counters().torque_rate_limited, 4u);
}

TEST(SafetyStage, TorqueRateLimitIsPerJointFromItsEffortAndConfigured) {
  SafetyParams p;
  p.tau_rate_scale = 50.0;  // joint i: 50/s * 10 (i + 1) N*m = 500 (i + 1) N*m/s
  auto j = joints();
  j[4].effort = 0;  // no effort limit: no rate limit either
  SafetyStage s;
  s.configure(p, j);
  EXPECT_EQ(s.tau_rate_max()(7), 4000.0);
  s.reset_torque(VectorJ::Zero());
  std::uint32_t flags = 0;
  VectorJ out;
  s.limit_torque(VectorJ::Constant(3.0), VectorJ::Zero(), VectorJ::Zero(), VectorJ::Zero(), 0.002, out, flags);
  EXPECT_NEAR(out(0), 1.0, 1e-12);  // 500 N*m/s * 2 ms
  EXPECT_NEAR(out(1), 2.0, 1e-12);
  for (int i = 2; i < kDof; ++i) EXPECT_EQ(out(i), 3.0) << i;  // within their steps
  s.limit_torque(VectorJ::Constant(300.0), VectorJ::Zero(), VectorJ::Zero(), VectorJ::Zero(), 0.002, out, flags);
  EXPECT_EQ(out(4), 300.0);                                      // unlimited joint
  EXPECT_NEAR(out(7), 3.0 + 8.0, 1e-12);                         // 4000 N/s * 2 ms
}

TEST(SafetyStage, NothingJumpsNotEvenTheFallbackOrWithoutTime) {
  SafetyStage s = stage();
  s.reset_torque(VectorJ::Zero());
  std::uint32_t flags = 0;
  VectorJ bad = VectorJ::Zero(), out;
  bad(0) = std::nan("");
  const VectorJ gravity = VectorJ::Constant(3.0), q = VectorJ::Zero(), qd = VectorJ::Zero();
  // A rejected torque falls back to gravity compensation, reached at the rate limit.
  EXPECT_FALSE(s.limit_torque(bad, gravity, q, qd, kTick, out, flags));
  EXPECT_TRUE(flags & kTorqueRejected);
  EXPECT_TRUE(flags & kTorqueRateLimited);
  EXPECT_NEAR(out(0), 1.0, 1e-12);
  EXPECT_NEAR(out(1), 2.0, 1e-12);
  for (int i = 2; i < kDof; ++i) EXPECT_EQ(out(i), 3.0) << i;
  // No time (dt 0, negative, NaN): the torque sent last is repeated.
  for (double dt : {0.0, -1.0, std::nan("")}) {
    VectorJ again;
    s.limit_torque(VectorJ::Constant(8.0), gravity, q, qd, dt, again, flags);
    EXPECT_EQ(again, out) << dt;
  }
  // No history (after configure, or reset_torque with a non-finite torque): saturation only.
  SafetyStage fresh = stage();
  fresh.limit_torque(VectorJ::Constant(8.0), gravity, q, qd, kTick, out, flags);
  EXPECT_EQ(out, VectorJ::Constant(8.0));
  fresh.reset_torque(bad);
  fresh.limit_torque(VectorJ::Constant(-8.0), gravity, q, qd, kTick, out, flags);
  EXPECT_EQ(out, VectorJ::Constant(-8.0));
}

TEST(SafetyStage, RateLimitedTorqueStaysWithinTheSaturation) {
  SafetyStage s = stage();
  VectorJ last = VectorJ::Zero();
  last(0) = 9.5;  // joint 1's limit is 10 N*m
  s.reset_torque(last);
  std::uint32_t flags = 0;
  VectorJ tau = last, out;
  tau(0) = 20.0;
  s.limit_torque(tau, VectorJ::Zero(), VectorJ::Zero(), VectorJ::Zero(), kTick, out, flags);
  EXPECT_EQ(out(0), 10.0);  // 9.5 + 1 rate-limited, then saturated
  EXPECT_TRUE(flags & kTorqueRateLimited);
  EXPECT_TRUE(flags & kTorqueSaturated);
}

TEST(SafetyStage, NearAPositionLimitThePushIntoItFadesOutGravityKept) {
  SafetyStage s = stage();  // limits +-2, margin 0.05 rad (and 0.005 m for joint 8)
  const VectorJ gravity = VectorJ::Constant(2.0), qd = VectorJ::Zero();
  VectorJ q = VectorJ::Zero(), tau = VectorJ::Constant(5.0), out;
  std::uint32_t flags = 0;
  // Away from every limit: unchanged.
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out, tau);
  EXPECT_EQ(flags, 0u);
  // Joint 4 2 of the 5 hundredths into the margin of its upper limit, driven up by 3 N*m
  // beyond gravity: 3/5 of the push is kept (2 + 0.6 * 3); the other joints keep theirs.
  q(3) = 1.97;
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_NEAR(out(3), 3.8, 1e-12);
  for (int i = 0; i < kDof; ++i) {
    if (i != 3) {
      EXPECT_EQ(out(i), 5.0) << i;
    }
  }
  EXPECT_TRUE(flags & kPositionLimit);
  EXPECT_TRUE(flags & kPositionPushRemoved);
  EXPECT_EQ(s.counters().position_push_removed, 1u);
  // At the limit and beyond: none of the push, gravity compensation only.
  for (double at : {2.0, 2.3}) {
    q(3) = at;
    s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
    EXPECT_EQ(out(3), 2.0) << at;
  }
  // At the margin's edge: all of it (continuous in q).
  q(3) = 1.95 + 1e-9;
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_NEAR(out(3), 5.0, 1e-6);
  // A torque that pulls it back out passes unchanged.
  flags = 0;
  q(3) = 2.0;
  tau(3) = -1.0;
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out(3), -1.0);
  EXPECT_TRUE(flags & kPositionLimit);
  EXPECT_FALSE(flags & kPositionPushRemoved);
  EXPECT_EQ(s.counters().position_push_removed, 4u);
  EXPECT_EQ(s.counters().position_limit, 5u);
}

TEST(SafetyStage, TheLowerLimitAndTheLinearAxisWithItsOwnMargin) {
  SafetyStage s = stage();
  const VectorJ gravity = VectorJ::Constant(2.0), qd = VectorJ::Zero();
  VectorJ q = VectorJ::Zero(), tau = VectorJ::Constant(2.0), out;
  std::uint32_t flags = 0;
  // Joint 1 at the lower limit: pushing down below gravity is the push into it.
  q(0) = -2.0;
  tau(0) = -4.0;
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out(0), 2.0);
  tau(0) = 3.0;  // above gravity: pulls away
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out(0), 3.0);
  // The linear axis (joint 8) 3 mm from its lower stop: outside its 5 mm margin's...
  q(0) = 0.0;
  q(7) = -2.0 + 0.006;
  tau(7) = 1.0;
  flags = 0;
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out(7), 1.0);
  EXPECT_EQ(flags, 0u);
  // ... 2 mm from it: 2/5 of the 1 N push down kept.
  q(7) = -2.0 + 0.002;
  s.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_NEAR(out(7), 2.0 - 0.4, 1e-9);
  // A zero margin: no zone, and at or beyond the limit no push at all.
  SafetyParams p;
  p.position_margin = 0;
  SafetyStage hard;
  hard.configure(p, joints());
  q(7) = 0.0;
  q(2) = 1.999;
  tau(2) = 5.0;
  hard.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out(2), 5.0);
  q(2) = 2.01;
  hard.limit_torque(tau, gravity, q, qd, kLongAgo, out, flags);
  EXPECT_EQ(out(2), 2.0);
}

TEST(SafetyStage, ThePositionRuleRampsAtTheRateLimitAndSkipsANonFiniteState) {
  SafetyStage s = stage();
  const VectorJ gravity = VectorJ::Zero(), qd = VectorJ::Zero();
  VectorJ q = VectorJ::Zero(), tau = VectorJ::Zero(), out;
  tau(0) = 5.0;
  s.reset_torque(tau);
  q(0) = 2.0;  // joint 1 at its upper limit while pushed up with 5 N*m
  std::uint32_t flags = 0;
  s.limit_torque(tau, gravity, q, qd, kTick, out, flags);
  EXPECT_NEAR(out(0), 4.0, 1e-12);  // towards 0, 1 N*m per tick: no jump
  EXPECT_TRUE(flags & kPositionPushRemoved);
  EXPECT_TRUE(flags & kTorqueRateLimited);
  // q not finite: no position rule (flagged), the torque still rate-limited and saturated.
  flags = 0;
  q(1) = std::nan("");
  s.limit_torque(tau, gravity, q, qd, kTick, out, flags);
  EXPECT_TRUE(flags & kStateRejected);
  EXPECT_FALSE(flags & kPositionLimit);
  EXPECT_NEAR(out(0), 5.0, 1e-12);
}

TEST(SafetyStage, InvalidParametersRejected) {
  SafetyParams p;
  p.f_ve_limit = 0;
  p.tau_scale = 2;
  EXPECT_EQ(p.validate().size(), 2u);
  p.tau_rate_scale = 0.0;
  p.position_margin_linear = 0.2;
  EXPECT_EQ(p.validate().size(), 4u);
  SafetyStage s;
  EXPECT_THROW(s.configure(p, joints()), avf::config::ConfigError);
}

}  // namespace
