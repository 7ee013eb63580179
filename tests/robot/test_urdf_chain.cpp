// URDF -> KDL conversion against a hand computation on the RRP test arm
// (tests/robot/data/rrp_test.urdf): FK, Jacobian, gravity torque, mass matrix; and the
// physical checks on load, one fixture per rule (tests/robot/data/bad_*.urdf).
#include <gtest/gtest.h>

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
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

// Physical checks (issue 15): each tests/robot/data/bad_*.urdf breaks good_rp.urdf in one
// place; the refusal names the link or joint, the value and the rule.
std::string data(const std::string& file) { return std::string(AVF_ROBOT_TEST_DATA) + "/" + file; }

// The message urdf_chain_from_file refuses `file` with, or "(accepted)".
std::string refusal(const std::string& file, const std::string& base = "base_link",
                    const std::string& tip = "tcp") {
  try {
    urdf_chain_from_file(data(file), base, tip);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(accepted)";
}

// The UrdfError urdf_chain_from_string refuses `text` with, or "(accepted)".
std::string refusal_of_text(const std::string& text, const std::string& base, const std::string& tip) {
  try {
    urdf_chain_from_string(text, base, tip);
  } catch (const avf::robot::UrdfError& e) {
    return e.what();
  }
  return "(accepted)";
}

::testing::AssertionResult names(const std::string& message, const std::vector<std::string>& parts) {
  for (const std::string& part : parts) {
    if (message.find(part) == std::string::npos)
      return ::testing::AssertionFailure() << "'" << part << "' not in: " << message;
  }
  return ::testing::AssertionSuccess();
}

TEST(UrdfPhysicalChecks, TheGoodFixtureLoads) {
  const UrdfChain c = urdf_chain_from_file(data("good_rp.urdf"), "base_link", "tcp");
  EXPECT_EQ(c.chain.getNrOfJoints(), 2u);
}

TEST(UrdfPhysicalChecks, MassMustBePositive) {
  EXPECT_TRUE(names(refusal("bad_mass_negative.urdf"), {"link 'link2'", "mass -1", "must be > 0"}));
  EXPECT_TRUE(names(refusal("bad_mass_zero.urdf"), {"link 'link1'", "mass 0", "must be > 0"}));
  // Off the chain, on a fixed branch the chain carries.
  EXPECT_TRUE(names(refusal("bad_branch_mass.urdf"), {"link 'sensor'", "mass -0.1", "must be > 0"}));
}

TEST(UrdfPhysicalChecks, InertiaMustBePositiveDefiniteAndATriangle) {
  EXPECT_TRUE(names(refusal("bad_inertia_not_positive_definite.urdf"),
                    {"link 'link1'", "inertia", "positive definite", "-0.01"}));
  EXPECT_TRUE(names(refusal("bad_inertia_triangle.urdf"), {"link 'link1'", "triangle inequality", "0.05"}));
}

TEST(UrdfPhysicalChecks, ParserMessagesAreErrors) {
  // urdfdom reports these through console_bridge and keeps the link with a zeroed inertial.
  EXPECT_TRUE(names(refusal("bad_inertia_unparsed.urdf"), {"link2", "ixx", "not a valid double"}));
  EXPECT_TRUE(names(refusal("bad_mass_unparsed.urdf"), {"link1", "1,5", "not a float"}));
  // ... and these it refuses outright: the refusal says why, not only that it failed.
  EXPECT_TRUE(names(refusal("bad_velocity_missing.urdf"), {"j1", "no velocity"}));
  EXPECT_TRUE(names(refusal("bad_origin_nan.urdf"), {"j2", "nan"}));
  EXPECT_TRUE(names(refusal("bad_axis_inf.urdf"), {"j1", "inf"}));
}

TEST(UrdfPhysicalChecks, ParserMessagesDoNotLeakToTheConsole) {
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  const std::string message = refusal("bad_inertia_unparsed.urdf");
  const std::string err = ::testing::internal::GetCapturedStderr();
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(err + out, "") << "the refusal carries them: " << message;
}

TEST(UrdfPhysicalChecks, MovingJointsNeedEffortVelocityAndARange) {
  EXPECT_TRUE(names(refusal("bad_effort_zero.urdf"), {"joint 'j1'", "effort 0", "must be > 0"}));
  EXPECT_TRUE(names(refusal("bad_effort_negative.urdf"), {"joint 'j2'", "effort -5", "must be > 0"}));
  EXPECT_TRUE(names(refusal("bad_velocity_zero.urdf"), {"joint 'j2'", "velocity 0", "must be > 0"}));
  EXPECT_TRUE(names(refusal("bad_continuous_no_limit.urdf"), {"joint 'j1'", "<limit>", "effort"}));
  EXPECT_TRUE(names(refusal("bad_limits_inverted.urdf"), {"joint 'j1'", "lower 1", "upper -1"}));
  EXPECT_TRUE(names(refusal("bad_limits_empty.urdf"), {"joint 'j2'", "lower 0", "upper 0"}));
  EXPECT_TRUE(names(refusal("bad_damping_negative.urdf"), {"joint 'j1'", "damping -0.1", "must be >= 0"}));
}

TEST(UrdfPhysicalChecks, EveryMovingJointMustMoveSomeInertia) {
  EXPECT_TRUE(names(refusal("bad_massless_tip.urdf"), {"joint-space inertia", "joint 'j2'"}));
}

// urdfdom itself refuses "nan" and "inf" in the text; a model built otherwise (a fuzzer,
// another front end) is checked for finite values all the same.
std::string refusal_after(const std::function<void(urdf::ModelInterface&)>& spoil) {
  std::ifstream in(data("good_rp.urdf"));
  std::stringstream text;
  text << in.rdbuf();
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text.str());
  if (!model) return "(good_rp.urdf does not parse)";
  spoil(*model);
  try {
    avf::robot::urdf_chain_from_model(*model, "base_link", "tcp");
  } catch (const avf::robot::UrdfError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(UrdfPhysicalChecks, NonFiniteValuesInAParsedModel) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(refusal_after([](urdf::ModelInterface&) {}), "(accepted)");
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.links_["link2"]->inertial->mass = nan; }),
                    {"link 'link2'", "mass nan", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.links_["sensor"]->inertial->iyz = inf; }),
                    {"link 'sensor'", "inertia iyz inf", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.links_["link1"]->inertial->origin.position.y = nan; }),
                    {"link 'link1'", "inertial origin", "nan", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) {
                      m.joints_["tool_joint"]->parent_to_joint_origin_transform.rotation.w = nan;
                    }),
                    {"joint 'tool_joint'", "origin", "nan", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.joints_["j1"]->limits->effort = inf; }),
                    {"joint 'j1'", "effort inf", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.joints_["j2"]->limits->upper = inf; }),
                    {"joint 'j2'", "upper inf", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.joints_["j1"]->dynamics->friction = nan; }),
                    {"joint 'j1'", "friction nan", "must be finite"}));
  EXPECT_TRUE(names(refusal_after([&](urdf::ModelInterface& m) { m.joints_["j2"]->axis.x = nan; }),
                    {"joint 'j2'", "axis", "nan"}));
}

TEST(UrdfPhysicalChecks, NamesFromTheFileArePrintedAsAscii) {
  const std::string message = refusal_after([](urdf::ModelInterface& m) {
    m.links_["link2"]->name = std::string("link\x01\xff", 6);
    m.links_["link2"]->inertial->mass = -1;
  });
  EXPECT_TRUE(names(message, {"link 'link\\x01\\xff'", "mass -1"}));
}

TEST(UrdfPhysicalChecks, TheChainIsTheOneNamed) {
  EXPECT_TRUE(names(refusal("good_rp.urdf", "base_link", "tool"), {"tip link 'tool'", "no link"}));
  EXPECT_TRUE(names(refusal("good_rp.urdf", "base", "tcp"), {"base link 'base'", "no link"}));
  EXPECT_TRUE(names(refusal("good_rp.urdf", "tcp", "link1"), {"'link1'", "not below", "'tcp'"}));
}

// Found by fuzz_urdf (docs/reliability.md, Fuzzing, finding 11): TinyXML read past the
// end of a text that ended in a UTF-8 lead byte. Such a text is refused before urdfdom
// sees it, naming the first bad byte; UTF-8 that is well formed (a comment in German, a
// byte-order mark) still loads.
TEST(UrdfChain, TextThatIsNotUtf8IsRefusedBeforeTheParser) {
  std::ifstream in(data("good_rp.urdf"));
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string good = buffer.str();
  ASSERT_FALSE(good.empty());
  const std::string robot_tag = "<robot";
  const std::size_t at = good.find(robot_tag);
  ASSERT_NE(at, std::string::npos);
  const std::string commented = "\xef\xbb\xbf" + good.substr(0, at) + "<!-- Gelenkachse f\xc3\xbcr den Test -->" +
                                good.substr(at);
  EXPECT_EQ(urdf_chain_from_string(commented, "base_link", "tcp").chain.getNrOfJoints(), 2u);

  EXPECT_TRUE(names(refusal_of_text(good + "\xc0\xf5\xcb", "base_link", "tcp"),
                    {"not UTF-8 text", "byte offset " + std::to_string(good.size()), "byte 0xc0 cannot start"}));
  EXPECT_TRUE(names(refusal_of_text(good + "<!-- \xf0\x9f", "base_link", "tcp"),
                    {"not UTF-8 text", "the text ends inside the 4-byte sequence"}));
  EXPECT_TRUE(names(refusal_of_text(good.substr(0, at) + std::string(1, '\0') + good.substr(at), "base_link", "tcp"),
                    {"not UTF-8 text", "byte offset " + std::to_string(at), "a NUL byte"}));
  // The saved input of the finding itself.
  std::ifstream finding(std::string(AVF_FUZZ_CRASHES) + "/urdf/tinyxml_heap_overread.urdf", std::ios::binary);
  ASSERT_TRUE(finding.good());
  std::stringstream finding_text;
  finding_text << finding.rdbuf();
  EXPECT_TRUE(names(refusal_of_text(finding_text.str(), "base_link", "tcp"), {"not UTF-8 text", "byte offset"}));
}

// Found by fuzz_urdf (docs/reliability.md, Fuzzing, finding 3): urdfdom accepts a joint
// whose child is its own parent, or any loop of links below the root; the walk from the
// tip up to the base never ended (robot-driver hung at start). Refused, naming the link.
TEST(UrdfChain, ALoopOfJointsIsRefusedNamingTheLink) {
  const std::string limit = R"(<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/>)";
  const std::string mass = R"(<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>)";
  // On the walk up from the tip: tcp -> a -> a -> ...
  const std::string self_loop = R"(<robot name="loop"><link name="base_link"/><link name="a"/><link name="b"/>
    <link name="tcp"/>
    <joint name="j0" type="revolute"><parent link="base_link"/><child link="b"/>)" + limit + R"(</joint>
    <joint name="self" type="revolute"><parent link="a"/><child link="a"/>)" + limit + R"(</joint>
    <joint name="to_tcp" type="fixed"><parent link="a"/><child link="tcp"/></joint></robot>)";
  EXPECT_TRUE(names(refusal_of_text(self_loop, "base_link", "tcp"), {"link 'a'", "twice", "loop"}));
  // On a fixed branch the chain carries: link1 -> c -> c -> ... (the tip walk is sound).
  const std::string branch_loop = R"(<robot name="branch"><link name="base_link"/><link name="link1">)" + mass +
                                  R"(</link><link name="c"/>
    <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>)" + limit + R"(</joint>
    <joint name="a_to_c" type="fixed"><parent link="link1"/><child link="c"/></joint>
    <joint name="c_to_c" type="fixed"><parent link="c"/><child link="c"/></joint></robot>)";
  EXPECT_TRUE(names(refusal_of_text(branch_loop, "base_link", "link1"), {"link 'c'", "twice", "loop"}));
}

}  // namespace
