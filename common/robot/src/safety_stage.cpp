#include "avf/robot/safety_stage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace avf::robot {

void SafetyParams::declare(config::Section& s) {
  const config::Bounds positive{.min = 0.0, .min_exclusive = true};
  s.number("f_ve_limit", f_ve_limit, {.min = 0.0, .max = 100.0, .min_exclusive = true}, "N",
           "saturation of |f_ve| at the tip: the driver's limit, above the fixture's own (fixture.f_ve_max)");
  s.number("f_ve_rate_limit", f_ve_rate_limit, positive, "N/s", "saturation of |d f_ve / dt|");
  s.number("release_time_s", release_time_s, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "s",
           "without enable (pedal released, safe mode) f_ve reaches zero within this time");
  s.number("tau_scale", tau_scale, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "",
           "joint torque limit as a fraction of the URDF effort limit");
  s.number("tau_rate_scale", tau_rate_scale, {.min = 1.0, .max = 1000.0}, "1/s",
           "joint torque rate limit: each joint's torque changes by at most this times its URDF effort "
           "limit per second");
  s.number("position_margin", position_margin, {.min = 0.0, .max = 0.5}, "rad",
           "revolute joints: within this of a position limit, the torque beyond gravity compensation "
           "that drives the joint towards the limit fades out, to none at the limit");
  s.number("position_margin_linear", position_margin_linear, {.min = 0.0, .max = 0.1}, "m",
           "the same for the linear axis");
  s.number("velocity_scale", velocity_scale, {.min = 0.0, .max = 2.0, .min_exclusive = true}, "",
           "a joint faster than this fraction of its URDF velocity limit is a fault");
}

std::vector<config::Issue> SafetyParams::validate() const {
  std::vector<config::Issue> issues;
  auto check = [&](bool ok, const char* key, const char* rule, double v) {
    if (!ok) issues.push_back({key, std::string(rule) + ", got " + std::to_string(v)});
  };
  check(std::isfinite(f_ve_limit) && f_ve_limit > 0, "f_ve_limit", "must be finite and > 0", f_ve_limit);
  check(std::isfinite(f_ve_rate_limit) && f_ve_rate_limit > 0, "f_ve_rate_limit", "must be finite and > 0",
        f_ve_rate_limit);
  check(release_time_s > 0 && release_time_s <= 1, "release_time_s", "must be in (0, 1] s", release_time_s);
  check(tau_scale > 0 && tau_scale <= 1, "tau_scale", "must be in (0, 1]", tau_scale);
  check(tau_rate_scale >= 1 && tau_rate_scale <= 1000, "tau_rate_scale", "must be in [1, 1000] 1/s",
        tau_rate_scale);
  check(position_margin >= 0 && position_margin <= 0.5, "position_margin", "must be in [0, 0.5] rad",
        position_margin);
  check(position_margin_linear >= 0 && position_margin_linear <= 0.1, "position_margin_linear",
        "must be in [0, 0.1] m", position_margin_linear);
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
    tau_rate_max_(i) = j.effort > 0 ? p_.tau_rate_scale * j.effort : inf;
    margin_(i) = j.prismatic ? p_.position_margin_linear : p_.position_margin;
    q_lower_(i) = j.lower;
    q_upper_(i) = j.upper;
    q_low_(i) = j.lower + margin_(i);
    q_high_(i) = j.upper - margin_(i);
  }
  have_tau_last_ = false;
  reset();
}

void SafetyStage::reset(const Eigen::Vector3d& f_ve_now) {
  f_last_ = f_ve_now.allFinite() ? f_ve_now : Eigen::Vector3d::Zero();
}

void SafetyStage::reset_torque(const VectorJ& tau_sent) {
  have_tau_last_ = tau_sent.allFinite();
  tau_last_ = have_tau_last_ ? tau_sent : VectorJ::Zero();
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
  if (n > p_.f_ve_limit) {
    target *= p_.f_ve_limit / n;
    flags |= kForceSaturated;
    ++counters_.force_saturated;
  }
  // Releasing (no enable) is never slower than f_ve_limit / release_time_s: from any
  // force within the saturation, zero is reached within release_time_s.
  const double rate =
      enable ? p_.f_ve_rate_limit : std::max(p_.f_ve_rate_limit, p_.f_ve_limit / p_.release_time_s);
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

bool SafetyStage::limit_torque(const VectorJ& tau_in, const VectorJ& tau_gravity, const VectorJ& q,
                               const VectorJ& qd, double dt, VectorJ& tau_out, std::uint32_t& flags) {
  // 1. Finite, else gravity compensation (else zero).
  const bool gravity_ok = tau_gravity.allFinite();
  bool accepted = true;
  if (tau_in.allFinite()) {
    tau_out = tau_in;
  } else {
    accepted = false;
    flags |= kTorqueRejected;
    ++counters_.torque_rejected;
    if (gravity_ok) tau_out = tau_gravity; else tau_out.setZero();
  }

  // 2. The state's limits: position (acted on), velocity (flagged for the driver).
  if (!q.allFinite() || !qd.allFinite()) {
    flags |= kStateRejected;
  } else {
    bool near_limit = false, removed = false;
    for (int i = 0; i < kDof; ++i) {
      const bool near_upper = q(i) > q_high_(i), near_lower = q(i) < q_low_(i);
      if (!near_upper && !near_lower) continue;
      near_limit = true;
      // The nearer limit (a margin wider than half the range puts q in both zones).
      const bool upper = near_upper && (!near_lower || q_upper_(i) - q(i) <= q(i) - q_lower_(i));
      const double towards = upper ? 1.0 : -1.0;
      const double push = tau_out(i) - (gravity_ok ? tau_gravity(i) : 0.0);
      if (push * towards <= 0.0) continue;  // pulls the joint away from the limit: kept
      // The push fades from all of it at the margin's edge to none at the limit and
      // beyond: continuous in q, so the joint is not kicked as it enters the margin.
      const double room = upper ? q_upper_(i) - q(i) : q(i) - q_lower_(i);
      const double keep = margin_(i) > 0.0 ? std::clamp(room / margin_(i), 0.0, 1.0) : 0.0;
      tau_out(i) -= (1.0 - keep) * push;
      removed = true;
    }
    if (near_limit) {
      flags |= kPositionLimit;
      ++counters_.position_limit;
    }
    if (removed) {
      flags |= kPositionPushRemoved;
      ++counters_.position_push_removed;
    }
    if ((qd.array().abs() > qd_max_.array()).any()) {
      flags |= kVelocityLimit;
      ++counters_.velocity_limit;
    }
  }

  // 3. Rate, against the torque sent last (libfranka's limitRate for torques).
  if (have_tau_last_) {
    const double step_dt = (dt > 0 && std::isfinite(dt)) ? dt : 0.0;  // no time: no change
    bool limited = false;
    for (int i = 0; i < kDof; ++i) {
      const double step_max = step_dt > 0.0 ? tau_rate_max_(i) * step_dt : 0.0;  // inf * 0 is no step
      const double step = tau_out(i) - tau_last_(i);
      if (step > step_max) { tau_out(i) = tau_last_(i) + step_max; limited = true; }
      if (step < -step_max) { tau_out(i) = tau_last_(i) - step_max; limited = true; }
    }
    if (limited) { flags |= kTorqueRateLimited; ++counters_.torque_rate_limited; }
  }

  // 4. Magnitude.
  bool saturated = false;
  for (int i = 0; i < kDof; ++i) {
    if (tau_out(i) > tau_max_(i)) { tau_out(i) = tau_max_(i); saturated = true; }
    if (tau_out(i) < -tau_max_(i)) { tau_out(i) = -tau_max_(i); saturated = true; }
  }
  if (saturated) { flags |= kTorqueSaturated; ++counters_.torque_saturated; }

  tau_last_ = tau_out;
  have_tau_last_ = true;
  return accepted;
}

}  // namespace avf::robot
