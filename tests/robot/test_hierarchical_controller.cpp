// The hierarchical impedance controller (paper eq. HierarchicalControl) on the 8-DoF
// model: the projectors' algebra, the damping design, and closed-loop behaviour in the
// simulation (trocar under a push, free tool motion, f_ve felt at the tip, joint-3
// impedance invisible at the tip). Figures are printed for docs/robot.md.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>

#include "closed_loop.hpp"

namespace {

using namespace avf::robot;
using avf::robot::testing::ClosedLoop;
using avf::robot::testing::miro_params;

SimParams quiet_sim() {
  SimParams s;
  s.plane.enabled = false;
  s.torque_noise = 0;
  return s;
}

// Static force checks: joint Coulomb friction holds an arbitrary torque within +-F_c at
// rest, which the tip force would then include; the control law is checked without it
// (viscous damping stays), and the figure with friction is printed.
SimParams frictionless_sim() {
  SimParams s = quiet_sim();
  s.friction_scale = 0;
  return s;
}

struct Fixture {
  RobotModel model;
  HierarchicalController ctrl;
  Kinematics k;
  ControllerOutput out;
  explicit Fixture(const VectorJ& q, const VectorJ& qd = VectorJ::Zero()) {
    model.configure(miro_params());
    ctrl.configure(ControllerParams{});
    model.compute(q, qd, k);
    ctrl.reset(k);
  }
};

VectorJ start_q() { return VectorJ(SimParams{}.initial_q); }

TEST(HierarchicalController, AtRestOnTheTrocarItCompensatesGravityOnly) {
  Fixture f(start_q());
  f.ctrl.update(f.k, ControllerInput{}, f.out);
  ASSERT_TRUE(f.out.ok);
  EXPECT_LT(f.out.r_tp_error.norm(), 1e-12);
  EXPECT_LT((f.out.tau - f.k.g).norm(), 1e-9);
  EXPECT_NEAR(f.out.insertion, 0.2, 1e-12);
  EXPECT_FALSE(f.out.damped);
}

TEST(HierarchicalController, ProjectorsAreDynamicallyConsistentAndStrict) {
  VectorJ q = start_q();
  q(2) = 0.3;
  q(4) = -0.2;
  Fixture f(q);
  f.ctrl.update(f.k, ControllerInput{Eigen::Vector3d(1, 2, 3)}, f.out);
  const MatrixJ& Minv = f.ctrl.M_inv();
  const JacobianTrocar& Jtp = f.ctrl.J_tp();
  const JacobianTcp& Jtcp = f.ctrl.J_tcp();
  // Level 2 and 3 torques do not accelerate the trocar task: J_tp M^-1 N_tp = 0.
  EXPECT_LT((Jtp * Minv * f.ctrl.N_tp()).norm(), 1e-9);
  // The stacked projector also hides the third level from the tip.
  const MatrixJ N3 = f.ctrl.N_tp() * f.ctrl.N_stack();
  const double strict = (Jtcp * Minv * N3).norm();
  // For comparison, the projector of J_tcp alone (what the paper's N_tcp would be).
  const Eigen::Matrix3d Lambda_tcp = (Jtcp * Minv * Jtcp.transpose()).inverse();
  const MatrixJ N_tcp_alone = MatrixJ::Identity() - Jtcp.transpose() * Lambda_tcp * Jtcp * Minv;
  const double leaky = (Jtcp * Minv * f.ctrl.N_tp() * N_tcp_alone).norm();
  const double unprojected = (Jtcp * Minv).norm();
  std::printf("[figures] |J_tcp M^-1 N_tp N_stack| = %.2e, with N_tcp alone %.3f, unprojected %.3f\n",
              strict, leaky, unprojected);
  EXPECT_LT(strict, 1e-9);
  EXPECT_GT(leaky, 1e-2);
  // Third-level torque from the output: it does not accelerate the tip nor the trocar.
  EXPECT_LT((Jtcp * Minv * f.out.tau_j3).norm(), 1e-9);
  // Insertion (the linear axis) is in the trocar null space.
  EXPECT_LT(Jtp.col(7).norm(), 1e-12);
}

TEST(HierarchicalController, DampingByDoubleDiagonalisation) {
  Fixture f(start_q());
  f.ctrl.update(f.k, ControllerInput{}, f.out);
  const Matrix4& Lambda = f.ctrl.Lambda_tp();
  const Matrix4& D = f.ctrl.K_d();
  const Vector4 kp(2000, 2000, 2000, 50);
  const Matrix4 K = kp.asDiagonal();
  // Every generalized eigenvector K v = w^2 Lambda v is damped with 2 xi w Lambda v.
  Eigen::GeneralizedSelfAdjointEigenSolver<Matrix4> ges(K, Lambda);
  for (int i = 0; i < 4; ++i) {
    const Vector4 v = ges.eigenvectors().col(i);
    const double w = std::sqrt(ges.eigenvalues()(i));
    EXPECT_LT((D * v - 2 * 0.7 * w * Lambda * v).norm(), 1e-8 * (D * v).norm()) << i;
  }
  EXPECT_LT((D - D.transpose()).norm(), 1e-9 * D.norm());
  std::printf("[figures] trocar modes: natural frequencies %.1f %.1f %.1f %.1f rad/s\n",
              std::sqrt(ges.eigenvalues()(0)), std::sqrt(ges.eigenvalues()(1)),
              std::sqrt(ges.eigenvalues()(2)), std::sqrt(ges.eigenvalues()(3)));
}

TEST(HierarchicalController, NearSingularTasksAreDampedNeverNaN) {
  // Stretched arm: the tool axis lines up with joints 1, 3, 5, 7.
  Fixture f(VectorJ::Zero());
  f.ctrl.update(f.k, ControllerInput{Eigen::Vector3d(1, 0, 0)}, f.out);
  EXPECT_TRUE(f.out.ok);
  EXPECT_TRUE(f.out.tau.allFinite());
  EXPECT_TRUE(f.out.damped);
  // A task matrix that is exactly singular.
  DampedInverse<4> inv;
  Matrix4 A = Matrix4::Zero();
  A(0, 0) = 1;
  Matrix4 L;
  inv.compute(A, 1e-4, 1e-3, L);
  EXPECT_TRUE(L.allFinite());
  EXPECT_NEAR(L(1, 1), 1e3, 1e-6);
  // Non-finite input: gravity only, flagged.
  Kinematics bad = f.k;
  bad.qd(3) = std::nan("");
  f.ctrl.update(bad, ControllerInput{}, f.out);
  EXPECT_FALSE(f.out.ok);
  EXPECT_TRUE(f.out.tau.allFinite());
}

TEST(HierarchicalController, ParametersValidateAndDeclare) {
  ControllerParams p;
  EXPECT_TRUE(p.validate().empty());
  p.k_trocar = -1;
  p.damping_ratio = 5;
  EXPECT_EQ(p.validate().size(), 2u);
  HierarchicalController c;
  EXPECT_THROW(c.configure(p), avf::config::ConfigError);
  const auto docs = avf::config::document([](avf::config::Section& s) {
    ControllerParams q;
    q.declare(s);
  });
  EXPECT_GE(docs.size(), 9u);
}

// Paper: the trocar holds with K_p = diag(2000, 2000, 2000, 50) while the surgeon pushes.
// Bound: the trocar task is a decoupled mass-spring-damper
//   Lambda r~'' + K_d r~' + K_p r~ = F_tp,  F_tp = Lambda J_tp M^-1 J_tcp^T f_h
// (the share of the hand force that reaches the trocar), so after the step the error
// is r~ = K_p^-1 F_tp, overshoot at most exp(-pi xi / sqrt(1 - xi^2)) = 4.6 % at xi = 0.7.
TEST(HierarchicalControllerSim, TrocarErrorUnderA3NPushStaysWithinTheStaticDeflection) {
  ClosedLoop loop(quiet_sim());
  const Eigen::Vector3d f_hand(3.0, 0.0, 0.0);
  loop.plant.set_hand_wrench(f_hand);
  double max_error = 0, max_bound = 0;
  const Eigen::Vector3d p0 = loop.plant.state().p_tcp;
  for (int i = 0; i < 1000; ++i) {
    loop.tick();
    const MatrixJ& Minv = loop.controller.M_inv();
    const Vector4 F = loop.controller.Lambda_tp() * loop.controller.J_tp() * Minv *
                      loop.controller.J_tcp().transpose() * f_hand;
    const Eigen::Vector3d static_deflection = F.head<3>() / 2000.0;
    max_bound = std::max(max_bound, static_deflection.norm());
    max_error = std::max(max_error, loop.out.r_tp_error.head<3>().norm());
  }
  const double moved = (loop.plant.state().p_tcp - p0).norm();
  std::printf("[figures] 3 N push, 1 s: max trocar error %.3f mm, static deflection bound %.3f mm "
              "(|f|/k_t = %.3f mm), tip moved %.1f mm\n",
              1e3 * max_error, 1e3 * max_bound, 1e3 * 3.0 / 2000.0, 1e3 * moved);
  EXPECT_LE(max_error, 1.046 * max_bound + 1e-4);
  EXPECT_LT(max_error, 3e-3);
}

TEST(HierarchicalControllerSim, WithoutFixtureForceTheToolMovesFreelyAboutTheTrocar) {
  ClosedLoop loop(quiet_sim());
  const Eigen::Vector3d p0 = loop.plant.state().p_tcp;
  const double insertion0 = 0.2;
  loop.plant.set_hand_wrench(Eigen::Vector3d(0.0, 2.0, -1.0));  // sideways and inward
  loop.run(1.0);
  const Eigen::Vector3d moved = loop.plant.state().p_tcp - p0;
  std::printf("[figures] free motion 1 s, (0, 2, -1) N: tip moved (%.1f, %.1f, %.1f) mm, "
              "insertion %.1f -> %.1f mm, trocar error %.2f mm\n",
              1e3 * moved.x(), 1e3 * moved.y(), 1e3 * moved.z(), 1e3 * insertion0,
              1e3 * loop.out.insertion, 1e3 * loop.out.r_tp_error.head<3>().norm());
  EXPECT_GT(moved.y(), 0.01);      // pivots sideways by centimetres
  EXPECT_GT(loop.out.insertion, insertion0 + 0.005);  // and goes in along the axis
  EXPECT_LT(loop.plant.state().q(7), 0.2);            // through the linear axis, not at its stop
  EXPECT_LT(loop.out.r_tp_error.head<3>().norm(), 3e-3);  // while the trocar holds
  // Released: the tool stays where it was left (no spring back toward a set point).
  loop.plant.set_hand_wrench(Eigen::Vector3d::Zero());
  loop.run(0.5);
  const Eigen::Vector3d p_released = loop.plant.state().p_tcp;
  loop.run(0.5);
  EXPECT_LT((loop.plant.state().p_tcp - p_released).norm(), 2e-3);
}

TEST(HierarchicalControllerSim, CommandedFixtureForceIsFeltAtTheTip) {
  {
    ClosedLoop with_friction(quiet_sim());
    with_friction.plant.set_tip_anchor(true, with_friction.plant.state().p_tcp);
    with_friction.f_ve_command = Eigen::Vector3d(2.0, -1.0, -3.0);
    with_friction.run(4.0);
    std::printf("[figures] with joint Coulomb friction: tip force error %.3f N after 4 s\n",
                (-with_friction.plant.state().f_anchor_base - with_friction.f_ve_command).norm());
  }
  ClosedLoop loop(frictionless_sim());
  loop.plant.set_tip_anchor(true, loop.plant.state().p_tcp);
  loop.f_ve_command = Eigen::Vector3d(2.0, -1.0, -3.0);
  loop.run(8.0);  // a slow (~1 s) mode of the anchored arm has to die out
  // The anchor holds the tip: it feels f_ve, so it pushes back with -f_ve.
  const Eigen::Vector3d felt = -loop.plant.state().f_anchor_base;
  std::printf("[figures] f_ve (2, -1, -3) N at an anchored tip: felt (%.4f, %.4f, %.4f) N, "
              "trocar error %.3f mm\n",
              felt.x(), felt.y(), felt.z(), 1e3 * loop.out.r_tp_error.head<3>().norm());
  EXPECT_LT((felt - loop.f_ve_command).norm(), 0.01);
}

TEST(HierarchicalControllerSim, FixtureForceIntoTheDrawingPlane) {
  SimParams s = quiet_sim();
  s.plane.enabled = true;
  ClosedLoop loop(s);
  loop.f_ve_command = Eigen::Vector3d(0.0, 0.0, -4.0);  // press down
  loop.run(2.0);
  const SimState& st = loop.plant.state();
  std::printf("[figures] f_ve -4 N z onto the plane: contact force (%.3f, %.3f, %.3f) N, "
              "penetration %.2f mm\n",
              st.f_plane_base.x(), st.f_plane_base.y(), st.f_plane_base.z(), 1e3 * st.penetration);
  EXPECT_TRUE(st.in_contact);
  EXPECT_NEAR(st.f_plane_base.z(), 4.0, 0.03);
  EXPECT_LT(st.f_plane_base.head<2>().norm(), 0.05);
}

TEST(HierarchicalControllerSim, JointThreeImpedanceDoesNotChangeTheTipForce) {
  Eigen::Vector3d felt[2];
  double q3[2];
  for (int run = 0; run < 2; ++run) {
    ClosedLoop loop(frictionless_sim());
    loop.plant.set_tip_anchor(true, loop.plant.state().p_tcp);
    loop.f_ve_command = Eigen::Vector3d(1.5, 1.0, -2.0);
    // Second run: the elbow is pulled 0.3 rad away.
    if (run == 1) loop.controller.set_joint3_reference(loop.plant.state().q(2) + 0.3);
    loop.run(8.0);
    felt[run] = -loop.plant.state().f_anchor_base;
    q3[run] = loop.plant.state().q(2);
  }
  std::printf("[figures] joint-3 set point +0.3 rad: q3 moved %.3f rad, tip force change %.2e N\n",
              q3[1] - q3[0], (felt[1] - felt[0]).norm());
  EXPECT_GT(std::abs(q3[1] - q3[0]), 0.05);  // the elbow did move in the null space
  EXPECT_LT((felt[1] - felt[0]).norm(), 0.01);
}

}  // namespace
