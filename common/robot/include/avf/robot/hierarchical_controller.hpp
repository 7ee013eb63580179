// The three-level hierarchical impedance controller of the paper (Sec. IV, Apparatus,
// eq. HierarchicalControl), after Dietrich & Ott's hierarchical impedance control:
//
//   tau* = g(q) + tau_tp + N_tp tau_tcp + N_tp N_stack tau_j3
//   tau_tp  = -J_tp^T (K_p r~_tp + K_d r~'_tp)     level 1: trocar (RCM)
//   tau_tcp =  J_tcp^T f_ve                          level 2: virtual-fixture force at the tip
//   tau_j3  =  e_3 (-k_j3 (q_3 - q_3,d) - d_j3 q_3') level 3: joint-3 impedance (elbow)
//   N_x = I - J_x^T Lambda_x J_x M^-1,  Lambda_x = (J_x M^-1 J_x^T)^-1 (damped)
//         (dynamically_consistent_null_space(), null_space.hpp, for both projectors)
//   K_p = diag{k_t, k_t, k_t, k_r}  (k_trocar, k_trocar_rotation here: the paper's k_t is also the fixture's coupling)
//
// Sign: the paper writes tau_tp = J^T(K_p r~ + K_d r~') with r~ = r - r_d; the restoring
// torque is the negative of that, which is what is implemented.
// The third level's projector uses the stacked Jacobian [J_tp; J_tcp] (N_stack) instead
// of J_tcp alone: with J_tcp alone the joint-3 torque still reaches the tip through the
// trocar coupling; with the stack the hierarchy is strict (J_tcp M^-1 N_tp N_stack = 0).
// (N_tp N_stack = N_stack for exact inverses; the product is kept as the paper writes it.)
//
// Trocar task r_tp = [x_tp; phi_tp] (4 rows):
//   x_tp   the shaft point: the point of the tool axis closest to the trocar point, taken
//          as a point of the flange body (the body carrying the telescopic axis). Its
//          Jacobian is the flange Jacobian moved to that point, so the telescopic axis
//          column is zero: insertion is in the trocar null space. The error has the
//          lateral part shaft point - trocar (orthogonal to the axis by construction) and
//          an axial part: the flange's distance to the trocar along the axis against its
//          value at reset. So all 3 linear rows are springs, the flange keeps its place
//          along the axis and insertion is done by the telescopic axis (as on the MIRO).
//          With a zero axial error the axial row would only damp, and the trocar share of
//          the projected level-2 torque would make the flange drift along the axis.
//   phi_tp rotation about the tool axis relative to the orientation at reset (the paper's
//          floating bearing); row a^T J_omega.
// K_d by double diagonalisation (Albu-Schaeffer et al. 2003): Lambda = Q Q^T,
// K_p = Q K0 Q^T, K_d = 2 xi Q K0^1/2 Q^T, computed as
//   K_d = 2 xi Lambda^1/2 (A^1/2 K_p A^1/2)^1/2 Lambda^1/2,  A = Lambda^-1.
//
// Real-time: update() allocates nothing, never throws, never outputs NaN: a non-finite
// input gives output.ok = false and gravity compensation only (zero if g is not finite).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

#include "avf/core/config.hpp"
#include "avf/robot/damped_inverse.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/types.hpp"

namespace avf::robot {

struct ControllerParams {
  double k_trocar = 2000.0;          // paper k_t: trocar translational stiffness [N/m]
  double k_trocar_rotation = 50.0;  // paper k_r: trocar stiffness about the tool axis [N*m/rad]
  double damping_ratio = 0.7;   // xi of the double-diagonalisation design
  double k_j3 = 20.0;           // joint-3 null-space stiffness [N*m/rad]
  double d_j3 = 10.0;           // joint-3 null-space damping [N*m*s/rad] (elbow self-motion ~0.5 damping ratio)
  int null_space_joint = 2;     // 0-based index of "joint 3"
  double singular_eps = 1e-4;   // eigenvalue of J M^-1 J^T below which damping starts
  double singular_rho2 = 1e-3;  // damping rho^2 reached at a singular task matrix
  double trocar_depth = 0.2;    // reset() without a trocar point: trocar this far above the tip [m]

  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

struct ControllerInput {
  Eigen::Vector3d f_ve_base = Eigen::Vector3d::Zero();  // robot force on the tip [N], after the safety stage
};

struct ControllerOutput {
  VectorJ tau = VectorJ::Zero();       // tau* [N*m, N for the linear axis]
  VectorJ tau_g = VectorJ::Zero();
  VectorJ tau_tp = VectorJ::Zero();
  VectorJ tau_tcp = VectorJ::Zero();   // N_tp J_tcp^T f_ve (projected)
  VectorJ tau_j3 = VectorJ::Zero();    // N_tp N_stack tau_j3 (projected)
  Vector4 r_tp_error = Vector4::Zero();    // r_tp - r_tp,d [m; rad]: lateral shaft point - trocar + axial flange offset; phi
  Vector4 r_tp_rate = Vector4::Zero();
  Eigen::Vector3d p_shaft_base = Eigen::Vector3d::Zero();   // shaft point at the trocar
  double insertion = 0;                // tip distance below the trocar along the axis [m]
  double min_eig_tp = 0, min_eig_stack = 0;  // of J M^-1 J^T: conditioning of the levels
  bool damped = false;                 // a damped inverse was needed this tick
  bool ok = false;                     // false: input not finite, gravity only
};

class HierarchicalController {
 public:
  // Throws config::ConfigError on invalid parameters.
  void configure(const ControllerParams& params);
  const ControllerParams& params() const { return p_; }

  // Seeds the references from the measured state: the trocar point (base frame), the
  // orientation about the tool axis and the joint-3 set point. Returns false (and keeps
  // the previous references) if the input is not finite.
  bool reset(const Kinematics& k, const Eigen::Vector3d& trocar_point_base);
  // Trocar point params().trocar_depth above the tip on the tool axis.
  bool reset(const Kinematics& k);

  void set_joint3_reference(double q3) { q3_d_ = q3; }
  const Eigen::Vector3d& trocar_point() const { return trocar_base_; }

  // One tick. `k` must hold M, g, the flange and tip quantities at the measured state.
  void update(const Kinematics& k, const ControllerInput& in, ControllerOutput& out);

  // Quantities of the last update (tests, telemetry).
  const JacobianTrocar& J_tp() const { return J_tp_; }
  const JacobianTcp& J_tcp() const { return J_tcp_; }
  const MatrixJ& N_tp() const { return N_tp_; }
  const MatrixJ& N_stack() const { return N_stack_; }
  const Matrix4& K_d() const { return K_d_; }
  const Matrix4& Lambda_tp() const { return Lambda_tp_; }
  const MatrixJ& M_inv() const { return M_inv_; }

 private:
  ControllerParams p_;
  Matrix4 K_p_ = Matrix4::Identity();
  Matrix4 K_p_sqrt_ = Matrix4::Identity();
  Eigen::Vector3d trocar_base_ = Eigen::Vector3d::Zero();
  double trocar_depth_flange_ = 0;  // trocar distance from the flange along the axis at reset
  Eigen::Matrix3d R_ref_ = Eigen::Matrix3d::Identity();
  double q3_d_ = 0;

  // Temporaries (members: update() allocates nothing).
  Eigen::LLT<MatrixJ> llt_;
  MatrixJ M_inv_ = MatrixJ::Identity();
  JacobianTrocar J_tp_ = JacobianTrocar::Zero();
  JacobianTcp J_tcp_ = JacobianTcp::Zero();
  JacobianStack J_stack_ = JacobianStack::Zero();
  Eigen::Matrix<double, kDof, kTrocarDim> MinvJt_tp_;
  Eigen::Matrix<double, kDof, kStackDim> MinvJt_stack_;
  Matrix4 A_tp_, Lambda_tp_, sqrtA_tp_, sqrtLambda_tp_, inner_, inner_sqrt_, K_d_;
  Eigen::Matrix<double, kStackDim, kStackDim> A_stack_, Lambda_stack_;
  DampedInverse<kTrocarDim> inv_tp_;
  DampedInverse<kStackDim> inv_stack_;
  Eigen::SelfAdjointEigenSolver<Matrix4> eig_inner_;
  MatrixJ N_tp_ = MatrixJ::Identity(), N_stack_ = MatrixJ::Identity();
};

}  // namespace avf::robot
