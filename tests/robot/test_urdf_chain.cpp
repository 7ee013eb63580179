// URDF -> KDL conversion against a hand computation on the RRP test arm
// (tests/robot/data/rrp_test.urdf): FK, Jacobian, gravity torque, mass matrix.
#include <gtest/gtest.h>

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "avf/robot/urdf_chain.hpp"

namespace {

using avf::robot::UrdfChain;
using avf::robot::urdf_chain_from_file;
using avf::robot::urdf_chain_from_string;
using Eigen::Vector3d;

const std::string kTestUrdf = std::string(AVF_ROBOT_TEST_DATA) + "/rrp_test.urdf";
constexpr double kG = 9.81;

// Hand model of rrp_test.urdf. Joint axes along +y; R_y(phi) x = d(phi), R_y(phi) z = e(phi).
Vector3d d(double phi) { return {std::cos(phi), 0, -std::sin(phi)}; }
Vector3d dd(double phi) { return {-std::sin(phi), 0, -std::cos(phi)}; }  // d'(phi)
Vector3d e(double phi) { return {std::sin(phi), 0, std::cos(phi)}; }      // e'(phi) = d(phi)

struct Body {
  double m;
  double i_yy;              // inertia about the y axis through the COM
  bool on_link2;            // else on link 1
  double r, h;              // point = P2 + r d(t12) + h e(t12)  (link 2); P1 + r d(t1) (link 1)
  bool moves_with_q3;       // r += q3
};

const double kIyyLink2 = 0.01 * std::pow(std::sin(0.5), 2) + 0.03 * std::pow(std::cos(0.5), 2);
const std::vector<Body> kBodies = {
    {2.0, 0.05, false, 0.2, 0, false},     // link1
    {1.5, kIyyLink2, true, 0.15, 0, false},  // link2 (inertial frame rotated 0.5 rad about z)
    {0.5, 0.001, true, 0.3, 0, false},     // weight (fixed joint on the chain)
    {0.2, 0.0001, true, 0.1, 0.05, false}, // side sensor (fixed side branch)
    {0.4, 0.002, true, 0.45, 0, true},     // slider COM
};
const Vector3d kP1(0, 0, 0.5);  // joint 1: mount 0.3 + 0.2

// Position of a point and its 3x3 Jacobian.
void point(const Body& b, const Eigen::Vector3d& q, Vector3d& p, Eigen::Matrix3d& J) {
  const double t1 = q(0), t12 = q(0) + q(1);
  if (!b.on_link2) {
    p = kP1 + b.r * d(t1);
    J.col(0) = b.r * dd(t1);
    J.col(1).setZero();
    J.col(2).setZero();
    return;
  }
  const double r = b.r + (b.moves_with_q3 ? q(2) : 0.0);
  p = kP1 + 0.5 * d(t1) + r * d(t12) + b.h * e(t12);
  J.col(1) = r * dd(t12) + b.h * d(t12);
  J.col(0) = 0.5 * dd(t1) + J.col(1);
  J.col(2) = b.moves_with_q3 ? d(t12) : Vector3d::Zero();
}

Eigen::Matrix3d hand_mass(const Eigen::Vector3d& q) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (const Body& b : kBodies) {
    Vector3d p;
    Eigen::Matrix3d J;
    point(b, q, p, J);
    Eigen::RowVector3d Jw(1, b.on_link2 ? 1 : 0, 0);  // omega_y per joint rate
    M += b.m * J.transpose() * J + b.i_yy * Jw.transpose() * Jw;
  }
  return M;
}

Eigen::Vector3d hand_gravity(const Eigen::Vector3d& q) {
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (const Body& b : kBodies) {
    Vector3d p;
    Eigen::Matrix3d J;
    point(b, q, p, J);
    g += b.m * J.transpose() * Vector3d(0, 0, kG);  // dV/dq, V = m g z
  }
  return g;
}

KDL::JntArray to_kdl(const Eigen::Vector3d& q) {
  KDL::JntArray a(3);
  a.data = q;
  return a;
}

class RrpChain : public ::testing::Test {
 protected:
  UrdfChain c = urdf_chain_from_file(kTestUrdf, "world", "tcp");
};

TEST_F(RrpChain, StructureAndJointInfo) {
  ASSERT_EQ(c.chain.getNrOfJoints(), 3u);
  ASSERT_EQ(c.chain.getNrOfSegments(), 3u);  // fixed joints folded
  ASSERT_EQ(c.joints.size(), 3u);
  EXPECT_EQ(c.joints[0].name, "j1");
  EXPECT_FALSE(c.joints[0].prismatic);
  EXPECT_TRUE(c.joints[2].prismatic);
  EXPECT_DOUBLE_EQ(c.joints[0].damping, 0.1);
  EXPECT_DOUBLE_EQ(c.joints[0].friction, 0.2);
  EXPECT_DOUBLE_EQ(c.joints[1].effort, 30);
  EXPECT_DOUBLE_EQ(c.joints[2].upper, 0.3);
  EXPECT_EQ(c.segment_links.back(), "tcp");
}

TEST_F(RrpChain, ForwardKinematicsAndJacobianMatchHand) {
  KDL::ChainFkSolverPos_recursive fk(c.chain);
  KDL::ChainJntToJacSolver jac(c.chain);
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, -0.7, 0.12),
                                  Eigen::Vector3d(-1.2, 2.0, 0.25)}) {
    KDL::Frame f;
    ASSERT_GE(fk.JntToCart(to_kdl(q), f), 0);
    const double t12 = q(0) + q(1);
    const Vector3d p_hand = kP1 + 0.5 * d(q(0)) + (0.5 + q(2)) * d(t12);
    EXPECT_NEAR(f.p.x(), p_hand.x(), 1e-12);
    EXPECT_NEAR(f.p.y(), p_hand.y(), 1e-12);
    EXPECT_NEAR(f.p.z(), p_hand.z(), 1e-12);
    const Eigen::Matrix3d R_hand = Eigen::AngleAxisd(t12, Vector3d::UnitY()).toRotationMatrix();
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.M(r, k), R_hand(r, k), 1e-12);

    KDL::Jacobian J(3);
    ASSERT_GE(jac.JntToJac(to_kdl(q), J), 0);
    const Body tcp{0, 0, true, 0.5, 0, true};
    Vector3d p;
    Eigen::Matrix3d Jv;
    point(tcp, q, p, Jv);
    EXPECT_TRUE(J.data.topRows(3).isApprox(Jv, 1e-12)) << J.data;
    Eigen::Matrix3d Jw = Eigen::Matrix3d::Zero();
    Jw(1, 0) = Jw(1, 1) = 1;
    EXPECT_LT((J.data.bottomRows(3) - Jw).norm(), 1e-12);
  }
}

TEST_F(RrpChain, GravityTorqueAndMassMatrixMatchHand) {
  KDL::ChainDynParam dyn(c.chain, KDL::Vector(0, 0, -kG));
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, -0.7, 0.12),
                                  Eigen::Vector3d(-1.2, 2.0, 0.25)}) {
    KDL::JntArray g(3);
    ASSERT_GE(dyn.JntToGravity(to_kdl(q), g), 0);
    EXPECT_LT((g.data - hand_gravity(q)).norm(), 1e-9) << g.data.transpose() << " vs "
                                                       << hand_gravity(q).transpose();
    KDL::JntSpaceInertiaMatrix M(3);
    ASSERT_GE(dyn.JntToMass(to_kdl(q), M), 0);
    EXPECT_LT((M.data - hand_mass(q)).norm(), 1e-9) << M.data << "\nvs\n" << hand_mass(q);
    EXPECT_LT((M.data - M.data.transpose()).norm(), 1e-12);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M.data);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST(UrdfChain, RejectsWhatItCannotConvert) {
  EXPECT_THROW(urdf_chain_from_string("<robot", "a", "b"), std::runtime_error);
  EXPECT_THROW(urdf_chain_from_file(kTestUrdf, "world", "no_such_link"), std::runtime_error);
  EXPECT_THROW(urdf_chain_from_file(kTestUrdf, "tcp", "world"), std::runtime_error);
  EXPECT_THROW(urdf_chain_from_file("/nonexistent.urdf", "a", "b"), std::runtime_error);
  const std::string floating = R"(<robot name="f"><link name="a"/><link name="b"/>
    <joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>)";
  EXPECT_THROW(urdf_chain_from_string(floating, "a", "b"), std::runtime_error);
}

}  // namespace
