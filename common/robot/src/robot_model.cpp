#include "avf/robot/robot_model.hpp"

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <cmath>
#include <stdexcept>

namespace avf::robot {

void ModelParams::declare(config::Section& s) {
  s.path("urdf", urdf, "robot description (URDF); relative to the configuration file");
  s.string("base_link", base_link, "URDF link of the robot base (frame of every output)");
  s.string("tip_link", tip_link, "URDF link of the tool tip (tcp)");
  s.numbers("gravity", gravity, 3, {.min = -20.0, .max = 20.0}, "m/s^2",
            "gravity acceleration in the base frame");
}

std::vector<config::Issue> ModelParams::validate() const {
  std::vector<config::Issue> issues;
  if (urdf.empty()) issues.push_back({"urdf", "must name a URDF file"});
  if (base_link.empty()) issues.push_back({"base_link", "must not be empty"});
  if (tip_link.empty()) issues.push_back({"tip_link", "must not be empty"});
  for (double gi : gravity) {
    if (!std::isfinite(gi)) issues.push_back({"gravity", "must be finite"});
  }
  return issues;
}

struct RobotModel::Impl {
  UrdfChain urdf;
  std::array<JointInfo, kDof> joints;
  Eigen::Vector3d gravity;
  KDL::Vector tool_axis_flange;  // prismatic axis in the flange frame
  unsigned flange_segments = 0;  // segments up to and including the flange body
  // Solvers keep a reference to urdf.chain: Impl never moves (held by unique_ptr).
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainDynParam dyn;
  KDL::JntArray q_kdl, qd_kdl, tmp_kdl;
  KDL::JntSpaceInertiaMatrix M_kdl;
  KDL::Jacobian J_kdl;
  KDL::Frame frame;

  Impl(UrdfChain c, const Eigen::Vector3d& grav)
      : urdf(std::move(c)),
        gravity(grav),
        fk(urdf.chain),
        jac(urdf.chain),
        dyn(urdf.chain, KDL::Vector(grav.x(), grav.y(), grav.z())),
        q_kdl(kDof),
        qd_kdl(kDof),
        tmp_kdl(kDof),
        M_kdl(kDof),
        J_kdl(kDof) {}
};

RobotModel::RobotModel() = default;
RobotModel::~RobotModel() = default;
RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;

namespace {

// "" or why `chain` is not the 8-DoF arm the controller is written for.
std::string structure_problem(const UrdfChain& chain) {
  const auto name = [](const std::string& n) { return "'" + printable_ascii(n, 80) + "'"; };
  if (chain.chain.getNrOfJoints() != static_cast<unsigned>(kDof) ||
      chain.chain.getNrOfSegments() != static_cast<unsigned>(kDof)) {
    return "expected " + std::to_string(kDof) + " moving joints from " + name(chain.base_link) + " to " +
           name(chain.tip_link) + ", found " + std::to_string(chain.chain.getNrOfJoints());
  }
  if (!chain.joints.back().prismatic)
    return "the last joint " + name(chain.joints.back().name) + " must be prismatic (the telescopic axis)";
  for (int i = 0; i + 1 < kDof; ++i) {
    if (chain.joints[static_cast<std::size_t>(i)].prismatic) {
      return "joint " + name(chain.joints[static_cast<std::size_t>(i)].name) +
             " must be revolute (only the last joint is the linear axis)";
    }
  }
  return "";
}

}  // namespace

void RobotModel::configure(const ModelParams& params) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("robot model", std::move(issues));
  // Every refusal is a configuration error on the key that names what is wrong: the file
  // (its contents), or the link base_link / tip_link names.
  const std::string file = printable_ascii(params.urdf.string(), 400);
  UrdfChain chain;
  try {
    chain = urdf_chain_from_file(params.urdf.string(), params.base_link, params.tip_link);
  } catch (const UrdfError& e) {
    for (const UrdfProblem& p : e.problems()) {
      const char* key = p.subject == UrdfProblem::Subject::kBaseLink ? "base_link"
                        : p.subject == UrdfProblem::Subject::kTipLink ? "tip_link"
                                                                       : "urdf";
      issues.push_back({key, file + ": " + p.text});
    }
    throw config::ConfigError("robot model", std::move(issues));
  }
  if (const std::string why = structure_problem(chain); !why.empty())
    throw config::ConfigError("robot model", {{"urdf", file + ": " + why}});
  configure(std::move(chain), Eigen::Vector3d(params.gravity[0], params.gravity[1], params.gravity[2]));
}

void RobotModel::configure(UrdfChain chain, const Eigen::Vector3d& gravity) {
  if (const std::string why = structure_problem(chain); !why.empty()) throw std::runtime_error("robot model: " + why);
  auto impl = std::make_unique<Impl>(std::move(chain), gravity);
  for (int i = 0; i < kDof; ++i) impl->joints[static_cast<std::size_t>(i)] = impl->urdf.joints[static_cast<std::size_t>(i)];
  impl->flange_segments = kDof - 1;
  impl->tool_axis_flange = impl->urdf.chain.getSegment(kDof - 1).getJoint().JointAxis();
  impl_ = std::move(impl);
}

bool RobotModel::compute(const VectorJ& q, const VectorJ& qd, What what, Kinematics& out) {
  Impl& m = *impl_;
  m.q_kdl.data = q;  // same size: a copy, no allocation
  m.qd_kdl.data = qd;
  out.q = q;
  out.qd = qd;
  bool ok = true;
  ok &= m.fk.JntToCart(m.q_kdl, m.frame) >= 0;
  out.p_tcp = Eigen::Vector3d(m.frame.p.x(), m.frame.p.y(), m.frame.p.z());
  ok &= m.jac.JntToJac(m.q_kdl, m.J_kdl) >= 0;
  out.J_tcp = m.J_kdl.data;
  if (what.flange) {
    ok &= m.fk.JntToCart(m.q_kdl, m.frame, static_cast<int>(m.flange_segments)) >= 0;
    out.p_flange = Eigen::Vector3d(m.frame.p.x(), m.frame.p.y(), m.frame.p.z());
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.R_flange(r, c) = m.frame.M(r, c);
    const KDL::Vector a = m.frame.M * m.tool_axis_flange;
    out.tool_axis = Eigen::Vector3d(a.x(), a.y(), a.z());
    ok &= m.jac.JntToJac(m.q_kdl, m.J_kdl, static_cast<int>(m.flange_segments)) >= 0;
    out.J_flange = m.J_kdl.data;
  }
  if (what.dynamics) {
    ok &= m.dyn.JntToMass(m.q_kdl, m.M_kdl) >= 0;
    out.M = m.M_kdl.data;
    ok &= m.dyn.JntToGravity(m.q_kdl, m.tmp_kdl) >= 0;
    out.g = m.tmp_kdl.data;
  }
  if (what.coriolis) {
    ok &= m.dyn.JntToCoriolis(m.q_kdl, m.qd_kdl, m.tmp_kdl) >= 0;
    out.c = m.tmp_kdl.data;
  }
  return ok;
}

const std::array<JointInfo, kDof>& RobotModel::joints() const { return impl_->joints; }
const UrdfChain& RobotModel::urdf_chain() const { return impl_->urdf; }
Eigen::Vector3d RobotModel::gravity() const { return impl_->gravity; }

}  // namespace avf::robot
