#include "avf/sim/noise.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace avf::sim {

void Tremor::configure(const TremorParams& params, double noise_scale) {
  p_ = params;
  noise_scale_ = noise_scale;
}

void Tremor::reset() {
  x_.setZero();
  v_.setZero();
}

const Eigen::Vector3d& Tremor::step(double dt, RandomStream& stream) {
  // Stationary var(x) = q w / (4 zeta), so q = 4 zeta sigma^2 / w for the rms sigma.
  // Semi-implicit Euler (w dt ~ 0.06 at 1 kHz).
  const double w = 2 * std::numbers::pi * p_.frequency_hz;
  const double zeta = p_.damping_ratio;
  const double sigma = p_.amplitude_rms * noise_scale_;
  const double kick = w * w * std::sqrt(4 * zeta * sigma * sigma / w * dt);
  for (int i = 0; i < 3; ++i) {
    v_[i] += (-2 * zeta * w * v_[i] - w * w * x_[i]) * dt + kick * stream.normal();
    x_[i] += v_[i] * dt;
  }
  return x_;
}

void ou_step(Eigen::Vector2d& d, double ds, const DriftParams& p, double noise_scale, RandomStream& stream) {
  const double a = std::exp(-std::abs(ds) / p.length_scale);
  const double b = p.sigma * noise_scale * std::sqrt(1 - a * a);
  for (int i = 0; i < 2; ++i) d[i] = a * d[i] + b * stream.normal();
  const double n = d.norm();
  if (n > p.max_offset && n > 0) d *= p.max_offset / n;
}

void Drift::configure(const DriftParams& params, double noise_scale) {
  p_ = params;
  noise_scale_ = noise_scale;
}

void Drift::draw(std::uint64_t seed, int task, double path_length) {
  // From its own stream per (seed, task): the main stream (tremor, muscle noise) is left
  // as it is.
  RandomStream stream(seed ^ (0xD21F7ULL + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(task)));
  s0_ = -kMargin;
  const auto n = static_cast<std::size_t>((path_length + 2 * kMargin) / kStep) + 2;
  table_.resize(n);
  const double sigma = p_.sigma * noise_scale_;
  const double v = sigma * stream.normal();  // stationary start; v is drawn before u
  Eigen::Vector2d d(sigma * stream.normal(), v);
  table_[0] = d;
  for (std::size_t i = 1; i < n; ++i) {
    ou_step(d, kStep, p_, noise_scale_, stream);
    table_[i] = d;
  }
  current_ = d;
}

Eigen::Vector2d Drift::at(double s) const {
  if (table_.empty()) return Eigen::Vector2d::Zero();
  const double x = std::clamp((s - s0_) / kStep, 0.0, static_cast<double>(table_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(x), table_.size() - 2);
  const double f = x - static_cast<double>(i);
  return (1 - f) * table_[i] + f * table_[i + 1];
}

const Eigen::Vector2d& Drift::step(double ds, RandomStream& stream) {
  ou_step(current_, ds, p_, noise_scale_, stream);
  return current_;
}

void AimError::choose(std::uint64_t seed, int task, int target) {
  if (target >= 0 && target != aim_for_) {
    // From its own stream per (seed, task, target): the same subject misjudges the same
    // target by the same amount in both conditions, however long the trial took to get
    // there (the main stream's position depends on the number of ticks).
    RandomStream stream(seed ^ (0xA5A5A5A5ULL + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(1000 * task + target)));
    const double v = sd_ * stream.normal();  // v is drawn before u
    aim_target_ = Eigen::Vector2d(sd_ * stream.normal(), v);
    aim_for_ = target;
  }
  if (target < 0) {
    aim_target_.setZero();
    aim_for_ = -1;
  }
}

void AimError::blend(double dt) {
  const double aim_tau = 0.2;
  aim_ += (aim_target_ - aim_) * (1.0 - std::exp(-dt / aim_tau));
}

}  // namespace avf::sim
