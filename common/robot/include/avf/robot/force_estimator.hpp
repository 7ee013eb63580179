// Interaction-force estimate f_h at the tool tip from joint torques: a generalized-
// momentum observer (De Luca & Mattone 2003; Haddadin, De Luca, Albu-Schaeffer 2017),
//
//   p = M(q) qd,   r = K_O (p - p_0 - int (tau_m + C^T qd - g + r) dt),  C^T qd = Mdot qd - C qd
//   r -> tau_ext with first-order dynamics r' = K_O (tau_ext - r)  (time constant 1/K_O)
//   f_h = argmin |J_tcp^T f - r|^2 + lambda^2 |f|^2 = (J_tcp J_tcp^T + lambda^2 I)^-1 J_tcp r
//
// in the base frame, the force exerted ON the tool tip by the hand and the environment
// (contact with the drawing plane is included, as on the real robot).
//
// Why not KDL::ChainExternalWrenchEstimator (same observer): it returns a 6-D wrench in
// the end-effector frame through a dynamically sized SVD of the 6x8 Jacobian, keeps a
// reference to the chain it was given, and recomputes M, C and g that the controller
// already has this tick. Ours takes the tick's Kinematics, estimates the 3-D force the
// paper uses (a 3x3 solve, better conditioned than a 6-D wrench from 8 torques) and is
// fixed size. Mdot is a backward difference of M over the tick, as in KDL.
//
// tau_m is the measured link-side joint torque (DLR joints measure after the gear, so
// motor friction is not in it). Real-time: update() allocates nothing, never throws;
// a non-finite input leaves the estimate unchanged and returns false.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "avf/core/config.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/types.hpp"

namespace avf::robot {

struct ForceEstimatorParams {
  double gain = 50.0;     // K_O [1/s] (all joints): time constant 20 ms
  double lambda = 0.01;   // regularisation of the tip-force solve [m]

  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

struct ForceEstimate {
  VectorJ tau_ext = VectorJ::Zero();              // observer residual r [N*m, N]
  Eigen::Vector3d f_h_base = Eigen::Vector3d::Zero();  // force on the tip [N]
};

class ForceEstimator {
 public:
  void configure(const ForceEstimatorParams& params);  // throws config::ConfigError
  // Starts the observer at the measured state (p_0 = M qd, residual zero).
  void reset(const Kinematics& k);
  // One tick of length dt [s] (> 0). `k` must hold M, g and c at the measured state.
  bool update(const Kinematics& k, const VectorJ& tau_measured, double dt, ForceEstimate& out);

 private:
  ForceEstimatorParams p_;
  bool started_ = false;
  VectorJ p0_ = VectorJ::Zero(), integral_ = VectorJ::Zero(), r_ = VectorJ::Zero();
  MatrixJ M_prev_ = MatrixJ::Identity();
};

}  // namespace avf::robot
