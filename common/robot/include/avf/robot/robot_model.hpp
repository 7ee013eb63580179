// The 8-DoF model (7 revolute arm joints + the prismatic telescopic axis), URDF -> KDL,
// with the kinematic and dynamic quantities the controller, the force estimator and the
// simulation need, evaluated once per call into a fixed-size struct.
//
// Structure the model expects (checked by configure): kDof moving joints from base_link
// to tip_link, the last one prismatic (the telescopic axis; its axis is the tool axis).
// The "flange" is the body that carries the axis (link 7 with the axis housing folded
// in): the trocar task lives on it, the tip task on tip_link.
//
// Real-time: compute() allocates nothing (KDL solvers are sized in configure()).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/robot/types.hpp"
#include "avf/robot/urdf_chain.hpp"

namespace avf::robot {

struct ModelParams {
  std::filesystem::path urdf = "robot/miro_like.urdf";
  std::string base_link = "base_link";
  std::string tip_link = "tcp";
  double gravity[3] = {0.0, 0.0, -9.81};  // in the base frame [m/s^2]

  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

// One evaluation at (q, qdot). All vectors and Jacobians in the base frame.
struct Kinematics {
  VectorJ q = VectorJ::Zero(), qd = VectorJ::Zero();
  MatrixJ M = MatrixJ::Identity();   // joint-space inertia
  VectorJ g = VectorJ::Zero();       // gravity torque g(q) (M qdd + C qd + g = tau + tau_ext)
  VectorJ c = VectorJ::Zero();       // Coriolis/centrifugal torque C(q, qd) qd
  Eigen::Vector3d p_tcp = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_flange = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_flange = Eigen::Matrix3d::Identity();  // = tool orientation
  Eigen::Vector3d tool_axis = Eigen::Vector3d::UnitZ();     // unit, telescopic axis direction
  Jacobian6 J_tcp = Jacobian6::Zero();     // reference point p_tcp
  Jacobian6 J_flange = Jacobian6::Zero();  // reference point p_flange, last column 0
};

class RobotModel {
 public:
  RobotModel();
  ~RobotModel();
  RobotModel(RobotModel&&) noexcept;
  RobotModel& operator=(RobotModel&&) noexcept;

  // Loads and checks the URDF (urdf_chain.hpp: the physical checks; here: the structure).
  // Throws config::ConfigError for anything wrong, each issue on the key that names it
  // ("urdf": the file's contents, the reason starting with the file; "base_link",
  // "tip_link": a link that is missing or not a chain), every problem found at once.
  void configure(const ModelParams& params);
  // Same from a parsed chain (tests); throws std::runtime_error for a wrong structure.
  void configure(UrdfChain chain, const Eigen::Vector3d& gravity);
  bool configured() const { return impl_ != nullptr; }

  // What to evaluate; the skipped members of Kinematics keep their previous values.
  struct What {
    bool dynamics = true;   // M, g
    bool coriolis = true;   // c
    bool flange = true;     // p_flange, R_flange, tool_axis, J_flange
  };
  // Precondition: configured(). Returns false if a KDL solver reported an error.
  bool compute(const VectorJ& q, const VectorJ& qd, Kinematics& out) { return compute(q, qd, What{}, out); }
  bool compute(const VectorJ& q, const VectorJ& qd, What what, Kinematics& out);

  const std::array<JointInfo, kDof>& joints() const;
  const UrdfChain& urdf_chain() const;
  Eigen::Vector3d gravity() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace avf::robot
