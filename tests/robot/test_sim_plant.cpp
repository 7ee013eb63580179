// The simulation plant: statics, the two integrators against each other, contact with the
// drawing plane, measured-torque noise, parameters, and the Backend seam.
#include <gtest/gtest.h>

#include <cmath>

#include "closed_loop.hpp"

namespace {

using namespace avf::robot;
using avf::robot::testing::miro_params;

SimPlant plant(SimParams p = {}) {
  SimPlant s;
  s.configure(miro_params(), p);
  return s;
}

TEST(SimPlant, GravityCompensationHoldsTheArmStill) {
  SimParams p;
  p.torque_noise = 0;
  SimPlant s = plant(p);
  const VectorJ q0 = s.state().q;
  RobotModel m;
  m.configure(miro_params());
  Kinematics k;
  for (int i = 0; i < 1000; ++i) {
    m.compute(s.state().q, s.state().qd, k);
    ASSERT_TRUE(s.step(k.g));
  }
  EXPECT_LT((s.state().q - q0).norm(), 1e-9);
  EXPECT_FALSE(s.state().in_contact);  // starts 1 cm above the plane
  EXPECT_NEAR(s.state().t, 1.0, 1e-9);
}

TEST(SimPlant, Rk4AndSemiImplicitEulerAgreeOnAFallingArm) {
  SimParams a;
  a.torque_noise = 0;
  a.plane.enabled = false;
  SimParams b = a;
  b.integrator = "semi_implicit";
  b.substeps = 20;  // 50 us steps
  SimParams c = a;
  c.substeps = 10;  // RK4 reference at 100 us
  SimPlant pa = plant(a), pb = plant(b), pc = plant(c);
  for (int i = 0; i < 300; ++i) {  // 0.3 s falling with no torque
    pa.step(VectorJ::Zero());
    pb.step(VectorJ::Zero());
    pc.step(VectorJ::Zero());
  }
  const double moved = (pc.state().q - VectorJ(a.initial_q)).norm();
  EXPECT_GT(moved, 0.1);
  EXPECT_LT((pa.state().q - pc.state().q).norm(), 1e-5 * moved);   // RK4 at 0.5 ms, 4th order
  EXPECT_LT((pb.state().q - pc.state().q).norm(), 2e-2 * moved);         // Euler, first order
}

TEST(SimPlant, PenaltyContactWithTheDrawingPlane) {
  SimParams p;
  p.torque_noise = 0;
  SimPlant s = plant(p);
  RobotModel m;
  m.configure(miro_params());
  Kinematics k;
  // Gravity compensation plus 5 N down at the tip, with strong joint damping to settle.
  for (int i = 0; i < 3000; ++i) {
    m.compute(s.state().q, s.state().qd, k);
    const VectorJ tau = k.g + k.J_tcp.topRows<3>().transpose() * Eigen::Vector3d(0, 0, -5.0) -
                        5.0 * s.state().qd;
    s.step(tau);
  }
  const SimState& st = s.state();
  EXPECT_TRUE(st.in_contact);
  EXPECT_NEAR(st.f_plane_base.z(), 5.0, 0.05);
  EXPECT_NEAR(st.penetration, 5.0 / p.plane.stiffness, 1e-4);
  EXPECT_EQ(st.f_contact_base, st.f_plane_base);
}

TEST(SimPlant, MeasuredTorqueHasTheConfiguredNoise) {
  SimParams p;
  p.torque_noise = 0.05;
  SimPlant s = plant(p);
  RobotModel m;
  m.configure(miro_params());
  Kinematics k;
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (int i = 0; i < 2000; ++i) {
    m.compute(s.state().q, s.state().qd, k);
    s.step(k.g);
    const double e = s.state().tau_measured(1) - s.state().tau_motor(1);  // at rest: friction 0
    sum += e;
    sum_sq += e * e;
    ++n;
  }
  const double mean = sum / n, std = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(std, 0.05, 0.005);
  EXPECT_NEAR(mean, 0.0, 0.005);
}

TEST(SimPlant, RejectsBadInputAndParameters) {
  SimPlant s = plant();
  const SimState before = s.state();
  VectorJ tau = VectorJ::Zero();
  tau(0) = std::nan("");
  EXPECT_FALSE(s.step(tau));
  EXPECT_EQ(s.state().q, before.q);
  SimParams p;
  p.substeps = 0;
  p.integrator = "euler";
  p.plane.normal[0] = p.plane.normal[1] = p.plane.normal[2] = 0;
  EXPECT_EQ(p.validate().size(), 3u);
  p = SimParams{};
  p.period_s = 0.004;
  p.substeps = 2;  // 2 ms integration steps: below 1 kHz
  EXPECT_FALSE(p.validate().empty());
}

TEST(SimBackend, ReadsTheStateAndStepsOnWrite) {
  SimParams p;
  p.torque_noise = 0;
  SimPlant s = plant(p);
  SimBackend backend(s);
  Backend& b = backend;
  EXPECT_STREQ(b.name(), "sim");
  BackendState st;
  ASSERT_TRUE(b.read(st));
  EXPECT_EQ(st.stamp_ns, 0);
  RobotModel m;
  m.configure(miro_params());
  Kinematics k;
  m.compute(st.q, st.qd, k);
  ASSERT_TRUE(b.write(k.g));
  ASSERT_TRUE(b.read(st));
  EXPECT_EQ(st.stamp_ns, 1'000'000);
  EXPECT_LT((st.tau_measured - k.g).norm(), 1e-9);
}

}  // namespace
