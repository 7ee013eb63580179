// Unit tests of the simulated forearm's muscle drive (common/sim/src/muscle.cpp).
#include <gtest/gtest.h>

#include <cmath>

#include "avf/sim/muscle.hpp"

namespace avf::sim {
namespace {

const Eigen::Vector3d kUp = Eigen::Vector3d::UnitZ();
const Eigen::Vector3d kFar(0.4, 0.0, 0.01);  // far from every step's target

Step step(Phase phase, bool transit = false, bool relax_near_end = false) {
  Step s;
  s.phase = phase;
  s.transit = transit;
  s.relax_near_end = relax_near_end;
  s.to = Eigen::Vector3d(0.5, 0.0, 0.0);
  return s;
}

TEST(MuscleDrive, EachStepHasItsLevel) {
  MuscleParams p;
  MuscleDrive m;
  m.configure(p);
  const Eigen::Vector3d far(0.4, 0.0, 0.01);
  EXPECT_EQ(m.level_for(step(Phase::kMove), far, kUp), p.rest);
  EXPECT_EQ(m.level_for(step(Phase::kTouchDown), far, kUp), p.trace);
  EXPECT_EQ(m.level_for(step(Phase::kTrace), far, kUp), p.trace);
  EXPECT_EQ(m.level_for(step(Phase::kMark), far, kUp), p.trace);
  EXPECT_EQ(m.level_for(step(Phase::kHoverTrace), far, kUp), p.rest);  // no clutch in Task 2
  EXPECT_EQ(m.level_for(step(Phase::kCoContract, true), far, kUp), p.clutch);
  EXPECT_EQ(m.level_for(step(Phase::kIdle), far, kUp), p.rest);
  EXPECT_EQ(m.level_for(step(Phase::kDone), far, kUp), p.rest);
}

TEST(MuscleDrive, ATransitStaysContractedUntilTheToolIsNearItsTargetInThePlane) {
  MuscleParams p;
  MuscleDrive m;
  m.configure(p);
  const Step lift = step(Phase::kMove, true, false), across = step(Phase::kMove, true, true);
  const Eigen::Vector3d near_but_high = across.to + Eigen::Vector3d(0.5 * p.relax_distance, 0.0, 0.05);
  EXPECT_EQ(m.level_for(lift, near_but_high, kUp), p.clutch);  // the lift never relaxes
  EXPECT_EQ(m.level_for(across, across.to + Eigen::Vector3d(2 * p.relax_distance, 0, 0), kUp), p.clutch);
  EXPECT_EQ(m.level_for(across, near_but_high, kUp), p.rest);  // near in the plane: relaxed (height is not looked at)
  // Latched for the step, even if the tool drifts away again ...
  EXPECT_EQ(m.level_for(across, across.to + Eigen::Vector3d(2 * p.relax_distance, 0, 0), kUp), p.rest);
  // ... and the touch-down of the transit holds the tool on the paper.
  EXPECT_EQ(m.level_for(step(Phase::kTouchDown, true, true), kFar, kUp), p.trace);
  // A new step starts contracted again.
  m.begin_step();
  EXPECT_EQ(m.level_for(step(Phase::kTouchDown, true, true), kFar, kUp), p.clutch);
}

TEST(MuscleDrive, RisesAndRelaxesWithTheirTimeConstantsOnEveryChannel) {
  MuscleParams p;
  p.noise = 0;
  MuscleDrive m;
  m.configure(p);
  RandomStream s(4);
  m.reseed(s);
  EXPECT_EQ(m.level(), p.rest);
  for (int c = 0; c < kChannels; ++c) {
    EXPECT_GE(m.channel_gain()[c], 1 - p.channel_spread);
    EXPECT_LT(m.channel_gain()[c], 1 + p.channel_spread);
  }
  DriveVector drive;
  m.aim_at(p.clutch);
  const int rise_ticks = static_cast<int>(std::lround(p.rise_time_s / 1e-3));
  for (int k = 0; k < rise_ticks; ++k) m.update(1e-3, s, drive);
  EXPECT_NEAR(m.level(), p.clutch + (p.rest - p.clutch) * std::exp(-1.0), 1e-9);
  for (int c = 0; c < kChannels; ++c) EXPECT_NEAR(drive[c], m.level() * m.channel_gain()[c], 1e-12);
  m.relax();
  const double from = m.level();
  const int relax_ticks = static_cast<int>(std::lround(p.relax_time_s / 1e-3));
  for (int k = 0; k < relax_ticks; ++k) m.update(1e-3, s, drive);
  EXPECT_NEAR(m.level(), p.rest + (from - p.rest) * std::exp(-1.0), 1e-9);
}

TEST(MuscleDrive, TheDriveIsClampedAndTheNoiseDrawsOnlyWhenTimePasses) {
  MuscleParams p;
  p.noise = 0.2;
  MuscleDrive m;
  m.configure(p);
  RandomStream s(9), same(9);
  m.reseed(s);
  for (int c = 0; c < kChannels; ++c) same.uniform(-p.channel_spread, p.channel_spread);  // the gains' draws
  DriveVector drive;
  m.update(0.0, s, drive);  // no time: no draws
  EXPECT_EQ(s.normal(), same.normal());
  m.aim_at(1.0);
  for (int k = 0; k < 5000; ++k) {
    m.update(1e-3, s, drive);
    EXPECT_GE(drive.minCoeff(), 0.0);
    EXPECT_LE(drive.maxCoeff(), 1.0);
  }
}

}  // namespace
}  // namespace avf::sim
