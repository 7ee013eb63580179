// The simulated forearm's muscle drive for the synthetic EMG (8 channels, fraction of
// MVC): the level the person contracts to at each step of the task (rest, holding the
// tool on the paper, co-contraction to open the virtual clutch), reached with a
// first-order rise and relaxation, per-channel gains drawn per subject and a slow
// per-channel fluctuation (Ornstein-Uhlenbeck, 50 ms).
//
// The clutch lead: a Task 3 transit starts with a kCoContract step of
// muscle.clutch_lead_s (plan.hpp), contracting on the path before lifting, so that the
// EMG chain's smoothing has opened the clutch when the tool leaves the corridor; the
// person stays contracted through the transit until the tool is within relax_distance of
// the next target (in the plane).
//
// Real-time: everything here after configure() allocates nothing and never throws.
#pragma once

#include <Eigen/Core>

#include "avf/sim/noise.hpp"
#include "avf/sim/params.hpp"
#include "avf/sim/plan.hpp"

namespace avf::sim {

inline constexpr int kChannels = 8;  // muscle-drive channels (Myo armband electrodes)
using DriveVector = Eigen::Matrix<double, kChannels, 1>;

class MuscleDrive {
 public:
  void configure(const MuscleParams& params) { p_ = params; }
  // A subject's muscles at rest: channel gains 1 +- channel_spread drawn from `stream`
  // (kChannels uniform draws), no fluctuation.
  void reseed(RandomStream& stream);
  // A new step of the plan: not relaxed.
  void begin_step() { relaxed_ = false; }
  // The level the person means to contract to during `step`, with the tool's tip at
  // `tip` and the paper's normal `normal`; in a transit, latches the relaxation once the
  // tool is near the step's target [MVC].
  double level_for(const Step& step, const Eigen::Vector3d& tip, const Eigen::Vector3d& normal);
  // What update() approaches from now on [MVC].
  void aim_at(double level) { target_ = level; }
  void relax() { target_ = p_.rest; }
  // Advances the contraction and the fluctuation by dt [s] (kChannels draws from `stream`
  // when dt > 0) and writes the drive per channel, clamped to [0, 1].
  void update(double dt, RandomStream& stream, DriveVector& drive);
  // The co-contraction before the channel gains and the fluctuation [MVC], unclamped.
  double level() const { return c_; }
  double target() const { return target_; }
  const DriveVector& channel_gain() const { return gain_; }

 private:
  MuscleParams p_;
  double c_ = 0.05, target_ = 0.05;
  bool relaxed_ = false;  // transit: relaxed near the target
  DriveVector gain_ = DriveVector::Ones(), noise_ = DriveVector::Zero();
};

}  // namespace avf::sim
