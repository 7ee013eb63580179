#include "avf/robot/force_estimator.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <string>

namespace avf::robot {

void ForceEstimatorParams::declare(config::Section& s) {
  s.number("gain", gain, {.min = 0.0, .max = 1000.0, .min_exclusive = true}, "1/s",
           "momentum-observer gain K_O (1/time constant)");
  s.number("lambda", lambda, {.min = 0.0, .max = 1.0}, "m",
           "regularisation of the tip-force least squares");
}

std::vector<config::Issue> ForceEstimatorParams::validate() const {
  std::vector<config::Issue> issues;
  if (!(std::isfinite(gain) && gain > 0))
    issues.push_back({"gain", "must be finite and > 0, got " + std::to_string(gain)});
  if (!(std::isfinite(lambda) && lambda >= 0))
    issues.push_back({"lambda", "must be finite and >= 0, got " + std::to_string(lambda)});
  return issues;
}

void ForceEstimator::configure(const ForceEstimatorParams& params) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("force estimator", std::move(issues));
  p_ = params;
}

void ForceEstimator::reset(const Kinematics& k) {
  p0_.noalias() = k.M * k.qd;
  integral_.setZero();
  r_.setZero();
  M_prev_ = k.M;
  started_ = true;
}

bool ForceEstimator::update(const Kinematics& k, const VectorJ& tau_measured, double dt,
                            ForceEstimate& out) {
  if (!(dt > 0) || !std::isfinite(dt) || !tau_measured.allFinite() || !k.M.allFinite() ||
      !k.qd.allFinite() || !k.g.allFinite() || !k.c.allFinite() || !k.J_tcp.allFinite()) {
    return false;
  }
  if (!started_) reset(k);
  // C^T qd = Mdot qd - C qd (skew symmetry of Mdot - 2C).
  const VectorJ ct_qd = ((k.M - M_prev_) / dt) * k.qd - k.c;
  M_prev_ = k.M;
  integral_ += (tau_measured + ct_qd - k.g + r_) * dt;
  r_ = p_.gain * (k.M * k.qd - p0_ - integral_);
  out.tau_ext = r_;
  const JacobianTcp J = k.J_tcp.topRows<3>();
  const Eigen::Matrix3d A = J * J.transpose() + p_.lambda * p_.lambda * Eigen::Matrix3d::Identity();
  out.f_h_base = A.ldlt().solve(J * r_);
  return true;
}

}  // namespace avf::robot
