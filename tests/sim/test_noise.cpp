// Unit tests of the surgeon's stochastic parts (common/sim/src/noise.cpp): the streams,
// tremor, the drift table and the aiming errors. (The tremor's spectrum and the drift's
// spread through SimulatedSurgeon: test_surgeon.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "avf/sim/noise.hpp"

namespace avf::sim {
namespace {

TEST(RandomStream, ASeedRepeatsItsDrawsAndReseedingStartsAfresh) {
  RandomStream a(7), b(7), c(8);
  std::vector<double> first;
  for (int i = 0; i < 5; ++i) first.push_back(a.normal());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(b.normal(), first[static_cast<std::size_t>(i)]);
  EXPECT_NE(c.normal(), first[0]);
  // A reseed mid-pair forgets the normal distribution's cached second value.
  a.seed(7);
  EXPECT_EQ(a.normal(), first[0]);
  const double u = a.uniform(-0.1, 0.1);
  EXPECT_GE(u, -0.1);
  EXPECT_LT(u, 0.1);
  EXPECT_EQ(stream_seed(5, 0), 5u);
  EXPECT_NE(stream_seed(5, 1), stream_seed(5, 2));
}

TEST(Tremor, HasTheConfiguredRmsScaledBySkillAndDrawsThreeNumbersPerStep) {
  TremorParams p;
  Tremor t;
  t.configure(p, 1.0);
  RandomStream s(3);
  double ss = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) ss += t.step(1e-3, s).squaredNorm();
  EXPECT_NEAR(std::sqrt(ss / (3.0 * n)), p.amplitude_rms, 0.2 * p.amplitude_rms);
  // Three draws per step, even at dt = 0 (the stream's position depends only on ticks).
  RandomStream x(11), y(11);
  t.reset();
  t.step(0.0, x);
  for (int i = 0; i < 3; ++i) y.normal();
  EXPECT_EQ(x.normal(), y.normal());
  EXPECT_EQ(t.offset(), Eigen::Vector3d::Zero());  // no time, no motion
  // Twice the noise scale, twice the amplitude (same draws).
  Tremor a, b;
  a.configure(p, 1.0);
  b.configure(p, 2.0);
  RandomStream sa(5), sb(5);
  for (int k = 0; k < 1000; ++k) {
    a.step(1e-3, sa);
    b.step(1e-3, sb);
  }
  EXPECT_NEAR((b.offset() - 2 * a.offset()).norm(), 0.0, 1e-15);
}

TEST(Drift, TheTableBelongsToSeedAndTaskAndIsClampedAndInterpolated) {
  DriftParams p;
  Drift a, b, c, d;
  for (Drift* x : {&a, &b, &c, &d}) x->configure(p, 1.0);
  EXPECT_EQ(a.at(0.1), Eigen::Vector2d::Zero());  // before a draw
  a.draw(5, 1, 0.2);
  b.draw(5, 1, 0.2);
  c.draw(6, 1, 0.2);
  d.draw(5, 2, 0.2);
  double worst_same = 0, other_seed = 0, other_task = 0, largest = 0;
  for (double s = -0.05; s <= 0.25; s += 0.001) {
    worst_same = std::max(worst_same, (a.at(s) - b.at(s)).norm());
    other_seed = std::max(other_seed, (a.at(s) - c.at(s)).norm());
    other_task = std::max(other_task, (a.at(s) - d.at(s)).norm());
    largest = std::max(largest, a.at(s).norm());
  }
  EXPECT_EQ(worst_same, 0.0);
  EXPECT_GT(other_seed, 0.5e-3);
  EXPECT_GT(other_task, 0.5e-3);
  EXPECT_LE(largest, p.max_offset + 1e-15);
  // Linear between the table's points (kStep apart), held beyond its ends.
  const double s0 = 0.01;
  const double mid = s0 + 0.5 * Drift::kStep;
  EXPECT_NEAR((a.at(mid) - 0.5 * (a.at(s0) + a.at(s0 + Drift::kStep))).norm(), 0.0, 1e-9);
  EXPECT_EQ(a.at(-1.0), a.at(-Drift::kMargin));
  EXPECT_EQ(a.at(5.0), a.at(10.0));
  // follow(): the current drift is the table's value there; reset() zeroes it only.
  a.follow(0.07);
  EXPECT_EQ(a.current(), a.at(0.07));
  a.reset();
  EXPECT_EQ(a.current(), Eigen::Vector2d::Zero());
  EXPECT_EQ(a.at(0.07), b.at(0.07));
}

TEST(AimError, APerTargetDrawBlendedInTheSameForEveryVisitAndNoneOffATarget) {
  AimError a, b;
  a.configure(0.6e-3);
  b.configure(0.6e-3);
  a.choose(3, 2, 4);
  b.choose(3, 2, 4);
  EXPECT_EQ(a.target_error(), b.target_error());  // seeded by (seed, task, target)
  const Eigen::Vector2d e4 = a.target_error();
  EXPECT_GT(e4.norm(), 0.0);
  EXPECT_EQ(a.value(), Eigen::Vector2d::Zero());  // blended in, never a jump
  for (int k = 0; k < 2000; ++k) a.blend(1e-3);   // 10 time constants
  EXPECT_NEAR((a.value() - e4).norm(), 0.0, 1e-4 * e4.norm());
  a.choose(3, 2, 4);  // the same target again: the same error, no new draw
  EXPECT_EQ(a.target_error(), e4);
  a.choose(3, 2, 5);
  EXPECT_NE(a.target_error(), e4);
  a.choose(3, 2, -1);  // tracing: aims at no target
  EXPECT_EQ(a.target_error(), Eigen::Vector2d::Zero());
  a.choose(3, 2, 4);  // back on target 4 (after none): drawn again, alike
  EXPECT_EQ(a.target_error(), e4);
  a.reset();
  EXPECT_EQ(a.value(), Eigen::Vector2d::Zero());
}

}  // namespace
}  // namespace avf::sim
