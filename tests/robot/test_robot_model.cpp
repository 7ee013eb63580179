// The 8-DoF MIRO-like model: structure, and its Jacobians against finite differences of
// its forward kinematics.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "avf/robot/robot_model.hpp"

namespace {

using namespace avf::robot;

RobotModel miro() {
  ModelParams p;
  p.urdf = AVF_ROBOT_URDF;
  RobotModel m;
  m.configure(p);
  return m;
}

VectorJ test_q() {
  VectorJ q;
  q << 0.2, 0.5, -0.3, 1.2, 0.4, 1.1, -0.6, 0.08;
  return q;
}

TEST(RobotModel, LoadsTheMiroLikeArm) {
  RobotModel m = miro();
  EXPECT_EQ(m.joints()[0].name, "joint1");
  EXPECT_TRUE(m.joints()[7].prismatic);
  EXPECT_DOUBLE_EQ(m.joints()[7].upper, 0.2);
  Kinematics k;
  ASSERT_TRUE(m.compute(VectorJ::Zero(), VectorJ::Zero(), k));
  // Stretched up: flange at 0.1+0.2+0.2+0.2+0.2+0.17+0.06 = 1.13 m, tip 0.49 m beyond.
  EXPECT_NEAR(k.p_flange.z(), 1.13, 1e-12);
  EXPECT_NEAR(k.p_tcp.z(), 1.62, 1e-12);
  EXPECT_TRUE(k.tool_axis.isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  // Total moving mass from gravity at the stretched pose (prismatic row: carriage+shaft).
  EXPECT_NEAR(k.g(7), (0.3 + 0.15) * 9.81, 1e-9);
}

TEST(RobotModel, JacobiansMatchFiniteDifferencesOfFk) {
  RobotModel m = miro();
  const VectorJ q = test_q();
  Kinematics k0, kp, km;
  ASSERT_TRUE(m.compute(q, VectorJ::Zero(), k0));
  const double h = 1e-6;
  for (int i = 0; i < kDof; ++i) {
    VectorJ dq = VectorJ::Zero();
    dq(i) = h;
    m.compute(q + dq, VectorJ::Zero(), kp);
    m.compute(q - dq, VectorJ::Zero(), km);
    const Eigen::Vector3d v_tcp = (kp.p_tcp - km.p_tcp) / (2 * h);
    const Eigen::Vector3d v_flange = (kp.p_flange - km.p_flange) / (2 * h);
    // Angular velocity from the rotation difference: [w]x = dR/dq R^T.
    const Eigen::Matrix3d W = (kp.R_flange - km.R_flange) / (2 * h) * k0.R_flange.transpose();
    const Eigen::Vector3d w(W(2, 1), W(0, 2), W(1, 0));
    EXPECT_LT((k0.J_tcp.col(i).head<3>() - v_tcp).norm(), 1e-7) << "joint " << i;
    EXPECT_LT((k0.J_flange.col(i).head<3>() - v_flange).norm(), 1e-7) << "joint " << i;
    EXPECT_LT((k0.J_flange.col(i).tail<3>() - w).norm(), 1e-7) << "joint " << i;
    EXPECT_LT((k0.J_tcp.col(i).tail<3>() - w).norm(), 1e-7) << "joint " << i;
  }
  // The linear axis moves the tip along the tool axis and not the flange.
  EXPECT_LT((k0.J_tcp.col(7).head<3>() - k0.tool_axis).norm(), 1e-12);
  EXPECT_LT(k0.J_flange.col(7).norm(), 1e-15);
}

TEST(RobotModel, MassMatrixSymmetricPositiveDefiniteAndCoriolisConsistent) {
  RobotModel m = miro();
  const VectorJ q = test_q();
  VectorJ qd;
  qd << 0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2, 0.05;
  Kinematics k;
  ASSERT_TRUE(m.compute(q, qd, k));
  EXPECT_LT((k.M - k.M.transpose()).norm(), 1e-12);
  Eigen::SelfAdjointEigenSolver<MatrixJ> eig(k.M);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // Energy balance: qd^T (C qd) = 1/2 qd^T Mdot qd (Mdot - 2C skew-symmetric).
  const double h = 1e-6;
  Kinematics kp, km;
  m.compute(q + h * qd, qd, kp);
  m.compute(q - h * qd, qd, km);
  const MatrixJ Mdot = (kp.M - km.M) / (2 * h);
  EXPECT_NEAR(qd.dot(k.c), 0.5 * qd.dot(Mdot * qd), 1e-7);
}

TEST(RobotModel, RejectsAChainOfTheWrongShape) {
  ModelParams p;
  p.urdf = std::string(AVF_ROBOT_TEST_DATA) + "/rrp_test.urdf";
  p.base_link = "world";
  RobotModel m;
  EXPECT_THROW(m.configure(p), std::runtime_error);
  p.urdf.clear();
  EXPECT_THROW(m.configure(p), avf::config::ConfigError);
}

// Issue 15: the model's refusals are configuration errors naming the key (the URDF file,
// base_link or tip_link) so that the service reports them as such (exit 2).
std::vector<avf::config::Issue> model_issues(const ModelParams& p) {
  RobotModel m;
  try {
    m.configure(p);
  } catch (const avf::config::ConfigError& e) {
    return e.issues();
  } catch (const std::exception& e) {
    return {{"(not a ConfigError)", e.what()}};
  }
  return {};
}

TEST(RobotModel, AnUnphysicalUrdfIsAConfigurationErrorOnTheUrdfKey) {
  ModelParams p;
  p.urdf = std::string(AVF_ROBOT_TEST_DATA) + "/bad_mass_negative.urdf";
  const auto issues = model_issues(p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "urdf");
  // The reason starts with the file, then the link, the value and the rule.
  EXPECT_EQ(issues[0].reason.rfind(p.urdf.string() + ": link 'link2': mass -1", 0), 0u) << issues[0].reason;
}

TEST(RobotModel, MissingFramesAreNamedByTheirKey) {
  ModelParams p;
  p.urdf = AVF_ROBOT_URDF;
  p.tip_link = "tool_tip";
  auto issues = model_issues(p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "tip_link");
  EXPECT_NE(issues[0].reason.find("'tool_tip'"), std::string::npos) << issues[0].reason;
  p.tip_link = "tcp";
  p.base_link = "base";
  issues = model_issues(p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "base_link");
}

TEST(RobotModel, AWrongShapeIsAConfigurationErrorToo) {
  ModelParams p;
  p.urdf = std::string(AVF_ROBOT_TEST_DATA) + "/good_rp.urdf";
  const auto issues = model_issues(p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].key, "urdf");
  EXPECT_NE(issues[0].reason.find("expected 8 moving joints"), std::string::npos) << issues[0].reason;
}

}  // namespace
