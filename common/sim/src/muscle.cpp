#include "avf/sim/muscle.hpp"

#include <algorithm>
#include <cmath>

#include "avf/sim/smoothing.hpp"

namespace avf::sim {

void MuscleDrive::reseed(RandomStream& stream) {
  for (int c = 0; c < kChannels; ++c) gain_[c] = 1.0 + stream.uniform(-p_.channel_spread, p_.channel_spread);
  noise_.setZero();
  c_ = target_ = p_.rest;
}

double MuscleDrive::level_for(const Step& step, const Eigen::Vector3d& tip, const Eigen::Vector3d& normal) {
  switch (step.phase) {
    case Phase::kCoContract:
      return p_.clutch;
    case Phase::kTrace:
    case Phase::kMark:
      return p_.trace;  // holding the tool on the paper
    case Phase::kMove:
    case Phase::kTouchDown: {
      const double level = step.phase == Phase::kTouchDown ? p_.trace : p_.rest;
      if (!step.transit) return level;
      // Relaxed once the tool (what the person watches), not the plan, is near the
      // target: relaxed over a lagging tool, the clutch would close in mid-transit.
      const Eigen::Vector3d d = step.to - tip;
      if (step.relax_near_end && (d - d.dot(normal) * normal).norm() < p_.relax_distance) relaxed_ = true;
      return relaxed_ ? level : p_.clutch;
    }
    case Phase::kHoverTrace:  // in the air, inside the normal corridor: no clutch
    case Phase::kIdle:
    case Phase::kDone:
      break;
  }
  return p_.rest;
}

void MuscleDrive::update(double dt, RandomStream& stream, DriveVector& drive) {
  c_ = approach(c_, target_, dt, target_ > c_ ? p_.rise_time_s : p_.relax_time_s);
  if (dt > 0) {
    const double a = std::exp(-dt / 0.05), b = p_.noise * std::sqrt(1 - a * a);
    for (int ch = 0; ch < kChannels; ++ch) noise_[ch] = a * noise_[ch] + b * stream.normal();
  }
  for (int ch = 0; ch < kChannels; ++ch) drive[ch] = std::clamp(c_ * gain_[ch] + noise_[ch], 0.0, 1.0);
}

}  // namespace avf::sim
