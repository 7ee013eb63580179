#include "avf/robot/safety_stage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace avf::robot {

void SafetyParams::declare(config::Section& s) {
  const config::Bounds positive{.min = 0.0, .min_exclusive = true};
  s.number("f_max", f_max, {.min = 0.0, .max = 100.0, .min_exclusive = true}, "N",
           "saturation of |f_ve| at the tip");
  s.number("f_rate_max", f_rate_max, positive, "N/s", "saturation of |d f_ve / dt|");
  s.number("release_time_s", release_time_s, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "s",
           "without enable (pedal released, safe mode) f_ve reaches zero within this time");
  s.number("tau_scale", tau_scale, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "",
           "joint torque limit as a fraction of the URDF effort limit");
  s.number("position_margin", position_margin, {.min = 0.0, .max = 0.5}, "rad or m",
           "flag a joint this close to its position limit");
  s.number("velocity_scale", velocity_scale, {.min = 0.0, .max = 2.0, .min_exclusive = true}, "",
           "flag a joint faster than this fraction of its URDF velocity limit");
}

std::vector<config::Issue> SafetyParams::validate() const {
  std::vector<config::Issue> issues;
  auto check = [&](bool ok, const char* key, const char* rule, double v) {
    if (!ok) issues.push_back({key, std::string(rule) + ", got " + std::to_string(v)});
  };
  check(std::isfinite(f_max) && f_max > 0, "f_max", "must be finite and > 0", f_max);
  check(std::isfinite(f_rate_max) && f_rate_max > 0, "f_rate_max", "must be finite and > 0", f_rate_max);
  check(release_time_s > 0 && release_time_s <= 1, "release_time_s", "must be in (0, 1] s", release_time_s);
  check(tau_scale > 0 && tau_scale <= 1, "tau_scale", "must be in (0, 1]", tau_scale);
  check(position_margin >= 0 && position_margin <= 0.5, "position_margin", "must be in [0, 0.5]",
        position_margin);
  check(velocity_scale > 0 && velocity_scale <= 2, "velocity_scale", "must be in (0, 2]", velocity_scale);
  return issues;
}

void SafetyStage::configure(const SafetyParams& params, const std::array<JointInfo, kDof>& joints) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("safety stage", std::move(issues));
  p_ = params;
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kDof; ++i) {
    const JointInfo& j = joints[static_cast<std::size_t>(i)];
    tau_max_(i) = j.effort > 0 ? p_.tau_scale * j.effort : inf;
    qd_max_(i) = j.velocity > 0 ? p_.velocity_scale * j.velocity : inf;
    q_low_(i) = j.lower + p_.position_margin;
    q_high_(i) = j.upper - p_.position_margin;
  }
  reset();
}

void SafetyStage::reset(const Eigen::Vector3d& f_ve_now) {
  f_last_ = f_ve_now.allFinite() ? f_ve_now : Eigen::Vector3d::Zero();
}

Eigen::Vector3d SafetyStage::limit_force(const Eigen::Vector3d& f_wanted_base, bool enable,
                                         double dt, std::uint32_t& flags) {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  if (!f_wanted_base.allFinite()) {
    flags |= kForceRejected;
    ++counters_.force_rejected;
    target = enable ? f_last_ : Eigen::Vector3d::Zero();
  } else if (enable) {
    target = f_wanted_base;
  }
  const double n = target.norm();
  if (n > p_.f_max) {
    target *= p_.f_max / n;
    flags |= kForceSaturated;
    ++counters_.force_saturated;
  }
  // Releasing (no enable) is never slower than f_max / release_time_s: from any force
  // within the saturation, zero is reached within release_time_s.
  const double rate = enable ? p_.f_rate_max : std::max(p_.f_rate_max, p_.f_max / p_.release_time_s);
  const double step_max = rate * ((dt > 0 && std::isfinite(dt)) ? dt : 0.0);
  const Eigen::Vector3d step = target - f_last_;
  const double s = step.norm();
  if (s > step_max) {
    f_last_ += step * (step_max / s);
    flags |= kForceRateLimited;
  } else {
    f_last_ = target;
  }
  return f_last_;
}

bool SafetyStage::limit_torque(const VectorJ& tau_in, const VectorJ& tau_fallback,
                               const VectorJ& q, const VectorJ& qd, VectorJ& tau_out,
                               std::uint32_t& flags) {
  bool accepted = true;
  if (tau_in.allFinite()) {
    tau_out = tau_in;
  } else {
    accepted = false;
    flags |= kTorqueRejected;
    ++counters_.torque_rejected;
    if (tau_fallback.allFinite()) tau_out = tau_fallback; else tau_out.setZero();
  }
  bool saturated = false;
  for (int i = 0; i < kDof; ++i) {
    if (tau_out(i) > tau_max_(i)) { tau_out(i) = tau_max_(i); saturated = true; }
    if (tau_out(i) < -tau_max_(i)) { tau_out(i) = -tau_max_(i); saturated = true; }
  }
  if (saturated) { flags |= kTorqueSaturated; ++counters_.torque_saturated; }
  if (!q.allFinite() || !qd.allFinite()) {
    flags |= kStateRejected;
    return accepted;
  }
  if ((q.array() < q_low_.array()).any() || (q.array() > q_high_.array()).any()) {
    flags |= kPositionLimit;
    ++counters_.position_limit;
  }
  if ((qd.array().abs() > qd_max_.array()).any()) {
    flags |= kVelocityLimit;
    ++counters_.velocity_limit;
  }
  return accepted;
}

}  // namespace avf::robot
