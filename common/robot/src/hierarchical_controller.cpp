#include "avf/robot/hierarchical_controller.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <string>

#include "avf/robot/null_space.hpp"

namespace avf::robot {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

bool finite_kinematics(const Kinematics& k) {
  return k.q.allFinite() && k.qd.allFinite() && k.M.allFinite() && k.g.allFinite() &&
         k.p_tcp.allFinite() && k.p_flange.allFinite() && k.R_flange.allFinite() &&
         k.tool_axis.allFinite() && k.J_tcp.allFinite() && k.J_flange.allFinite();
}

// Shaft point: the point of the tool axis (through the tip, direction a) closest to p.
Eigen::Vector3d closest_on_axis(const Kinematics& k, const Eigen::Vector3d& p) {
  return k.p_tcp + (p - k.p_tcp).dot(k.tool_axis) * k.tool_axis;
}

}  // namespace

void ControllerParams::declare(config::Section& s) {
  const config::Bounds positive{.min = 0.0, .min_exclusive = true};
  const config::Bounds non_negative{.min = 0.0};
  s.number("k_trocar", k_trocar, positive, "N/m",
           "trocar translational stiffness (the paper's k_t in K_p: 2000; not the fixture's coupling k_t)");
  s.number("k_trocar_rotation", k_trocar_rotation, positive, "N*m/rad",
           "trocar stiffness about the tool axis (the paper's k_r in K_p: 50)");
  s.number("damping_ratio", damping_ratio, {.min = 0.0, .max = 2.0}, "",
           "xi of the double-diagonalisation damping design of the trocar task (paper: 0.7)");
  s.number("k_j3", k_j3, non_negative, "N*m/rad", "joint-3 null-space stiffness");
  s.number("d_j3", d_j3, non_negative, "N*m*s/rad", "joint-3 null-space damping");
  s.integer("null_space_joint", null_space_joint, {.min = 0, .max = kDof - 1}, "",
            "0-based index of the joint held by the third level (paper: joint 3 -> 2)");
  s.number("singular_eps", singular_eps, non_negative, "",
           "eigenvalue of J M^-1 J^T below which the damped inverse starts");
  s.number("singular_rho2", singular_rho2, positive, "", "damping reached at a singular task");
  s.number("trocar_depth", trocar_depth, {.min = 0.0, .max = 1.0}, "m",
           "without a configured trocar point: trocar this far above the tip at reset");
}

std::vector<config::Issue> ControllerParams::validate() const {
  std::vector<config::Issue> issues;
  auto check = [&](bool ok, const char* key, const char* rule, double v) {
    if (!ok) issues.push_back({key, std::string(rule) + ", got " + std::to_string(v)});
  };
  check(std::isfinite(k_trocar) && k_trocar > 0, "k_trocar", "must be finite and > 0", k_trocar);
  check(std::isfinite(k_trocar_rotation) && k_trocar_rotation > 0, "k_trocar_rotation", "must be finite and > 0",
        k_trocar_rotation);
  check(damping_ratio >= 0 && damping_ratio <= 2, "damping_ratio", "must be in [0, 2]", damping_ratio);
  check(std::isfinite(k_j3) && k_j3 >= 0, "k_j3", "must be finite and >= 0", k_j3);
  check(std::isfinite(d_j3) && d_j3 >= 0, "d_j3", "must be finite and >= 0", d_j3);
  check(null_space_joint >= 0 && null_space_joint < kDof, "null_space_joint",
        "must be a joint index in [0, 7]", null_space_joint);
  check(std::isfinite(singular_eps) && singular_eps >= 0, "singular_eps", "must be finite and >= 0",
        singular_eps);
  check(std::isfinite(singular_rho2) && singular_rho2 > 0, "singular_rho2",
        "must be finite and > 0", singular_rho2);
  check(trocar_depth >= 0 && trocar_depth <= 1, "trocar_depth", "must be in [0, 1] m", trocar_depth);
  return issues;
}

void HierarchicalController::configure(const ControllerParams& params) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("hierarchical controller", std::move(issues));
  p_ = params;
  // K_p = diag{k_t, k_t, k_t, k_r} (paper, after eq. T_tp).
  const Vector4 k(p_.k_trocar, p_.k_trocar, p_.k_trocar, p_.k_trocar_rotation);
  K_p_ = k.asDiagonal();
  K_p_sqrt_ = k.cwiseSqrt().asDiagonal();
}

bool HierarchicalController::reset(const Kinematics& k, const Eigen::Vector3d& trocar_point_base) {
  if (!finite_kinematics(k) || !trocar_point_base.allFinite()) return false;
  trocar_base_ = trocar_point_base;
  trocar_depth_flange_ = (trocar_point_base - k.p_flange).dot(k.tool_axis);
  R_ref_ = k.R_flange;
  q3_d_ = k.q(p_.null_space_joint);
  return true;
}

bool HierarchicalController::reset(const Kinematics& k) {
  return reset(k, k.p_tcp - p_.trocar_depth * k.tool_axis);
}

void HierarchicalController::update(const Kinematics& k, const ControllerInput& in,
                                    ControllerOutput& out) {
  if (!finite_kinematics(k) || !in.f_ve_base.allFinite()) {
    out.ok = false;
    out.tau_g = k.g.allFinite() ? k.g : VectorJ::Zero();
    out.tau = out.tau_g;
    out.tau_tp.setZero();
    out.tau_tcp.setZero();
    out.tau_j3.setZero();
    return;
  }
  const Eigen::Vector3d& a = k.tool_axis;

  // M^-1 (M is symmetric positive definite for a valid model).
  llt_.compute(k.M);
  if (llt_.info() != Eigen::Success) {
    out.ok = false;
    out.tau_g = k.g;
    out.tau = k.g;
    return;
  }
  M_inv_.setIdentity();
  llt_.solveInPlace(M_inv_);

  // Level 1: trocar. Shaft point as a point of the flange body.
  const Eigen::Vector3d p_shaft = closest_on_axis(k, trocar_base_);
  const auto Jv_f = k.J_flange.topRows<3>();
  const auto Jw_f = k.J_flange.bottomRows<3>();
  J_tp_.topRows<3>().noalias() = Jv_f - skew(p_shaft - k.p_flange) * Jw_f;
  J_tp_.row(3).noalias() = a.transpose() * Jw_f;
  const Eigen::AngleAxisd rot(k.R_flange * R_ref_.transpose());
  double phi = rot.angle() * rot.axis().dot(a);
  if (!std::isfinite(phi)) phi = 0;
  // Lateral: shaft point - trocar (orthogonal to a). Axial: the flange's distance to the
  // trocar against its value at reset, so the 3 linear rows are all springs (insertion
  // is the linear axis' job); without it the axial row would carry damping only and the
  // flange would drift along the axis under the trocar share of the level-2 torque.
  const double axial = trocar_depth_flange_ - (trocar_base_ - k.p_flange).dot(a);
  out.r_tp_error.head<3>() = (p_shaft - trocar_base_) + axial * a;
  out.r_tp_error(3) = phi;
  out.r_tp_rate.noalias() = J_tp_ * k.qd;

  MinvJt_tp_.noalias() = M_inv_ * J_tp_.transpose();
  A_tp_.noalias() = J_tp_ * MinvJt_tp_;
  inv_tp_.compute(A_tp_, p_.singular_eps, p_.singular_rho2, Lambda_tp_, &sqrtA_tp_, &sqrtLambda_tp_);
  // Double diagonalisation: K_d = 2 xi Lambda^1/2 (A^1/2 K_p A^1/2)^1/2 Lambda^1/2.
  inner_.noalias() = sqrtA_tp_ * K_p_ * sqrtA_tp_;
  eig_inner_.compute(inner_);
  inner_sqrt_.noalias() = eig_inner_.eigenvectors() *
                          eig_inner_.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                          eig_inner_.eigenvectors().transpose();
  K_d_.noalias() = (2.0 * p_.damping_ratio) * sqrtLambda_tp_ * inner_sqrt_ * sqrtLambda_tp_;
  const Vector4 w_tp = K_p_ * out.r_tp_error + K_d_ * out.r_tp_rate;
  out.tau_tp.noalias() = -J_tp_.transpose() * w_tp;

  // N_tp = I - J_tp^T Lambda_tp J_tp M^-1 (paper eq. HierarchicalControl, N_tp).
  dynamically_consistent_null_space(J_tp_, MinvJt_tp_, Lambda_tp_, N_tp_);

  // Level 2: the virtual-fixture force at the tip.
  J_tcp_ = k.J_tcp.topRows<3>();
  out.tau_tcp.noalias() = N_tp_ * (J_tcp_.transpose() * in.f_ve_base);

  // Level 3: joint-3 impedance in the null space of the stacked task.
  J_stack_.topRows<kTrocarDim>() = J_tp_;
  J_stack_.bottomRows<kTcpDim>() = J_tcp_;
  MinvJt_stack_.noalias() = M_inv_ * J_stack_.transpose();
  A_stack_.noalias() = J_stack_ * MinvJt_stack_;
  inv_stack_.compute(A_stack_, p_.singular_eps, p_.singular_rho2, Lambda_stack_);
  // The paper's N_tcp, of the stacked task (header: why the stack).
  dynamically_consistent_null_space(J_stack_, MinvJt_stack_, Lambda_stack_, N_stack_);
  const int j = p_.null_space_joint;
  const double tau_joint = -p_.k_j3 * (k.q(j) - q3_d_) - p_.d_j3 * k.qd(j);
  // N_tp N_stack e_j tau_joint: only column j of N_stack is needed.
  out.tau_j3.noalias() = N_tp_ * (N_stack_.col(j) * tau_joint);

  out.tau_g = k.g;
  out.tau = out.tau_g + out.tau_tp + out.tau_tcp + out.tau_j3;
  out.p_shaft_base = p_shaft;
  out.insertion = (k.p_tcp - trocar_base_).dot(a);
  out.min_eig_tp = inv_tp_.a_min;
  out.min_eig_stack = inv_stack_.a_min;
  out.damped = inv_tp_.rho2 > 0 || inv_stack_.rho2 > 0;
  out.ok = out.tau.allFinite();
  if (!out.ok) out.tau = k.g;
}

}  // namespace avf::robot
