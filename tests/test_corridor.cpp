// The corridor law against hand-computed values of the paper's equations, continuity at
// every boundary, and the smoother shapes' agreement with it on the axes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "avf/fixture/corridor.hpp"

namespace avf::fixture {
namespace {

CorridorGains gains(CorridorShape shape) {
  return {shape, /*k_n=*/300.0, /*k_b=*/1500.0, /*d_n=*/5.0, /*d_b=*/15.0, /*alpha=*/0.3};
}
const Eigen::Vector2d kDelta(0.004, 0.0015);

TEST(DeadZone, PaperDefinition) {
  EXPECT_DOUBLE_EQ(dead_zone(0.003, 0.004), 0.0);
  EXPECT_DOUBLE_EQ(dead_zone(0.004, 0.004), 0.0);
  EXPECT_DOUBLE_EQ(dead_zone(0.0055, 0.004), 0.0015);
}

TEST(DampingActivation, LinearAcrossTheBand) {
  // alpha = 0.3, delta = 4 mm: band from 2.8 mm to 4 mm.
  EXPECT_DOUBLE_EQ(damping_activation(0.0027, 0.004, 0.3), 0.0);
  EXPECT_NEAR(damping_activation(0.0028, 0.004, 0.3), 0.0, 1e-12);
  EXPECT_NEAR(damping_activation(0.0034, 0.004, 0.3), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(damping_activation(0.004, 0.004, 0.3), 1.0);
  EXPECT_DOUBLE_EQ(damping_activation(0.006, 0.004, 0.3), 1.0);
  // alpha = 0: a step at the boundary; alpha = 1: the whole corridor is the band.
  EXPECT_DOUBLE_EQ(damping_activation(0.0039, 0.004, 0.0), 0.0);
  EXPECT_NEAR(damping_activation(0.001, 0.004, 1.0), 0.25, 1e-12);
}

TEST(RectangularCorridor, HandComputedInsideBandOutside) {
  const auto g = gains(CorridorShape::kRectangular);
  // Inside, before the band: no force whatever the rate.
  auto f = corridor_force(g, {0.001, 0.0005}, {0.1, -0.1}, kDelta);
  EXPECT_DOUBLE_EQ(f[0], 0.0);
  EXPECT_DOUBLE_EQ(f[1], 0.0);
  // In the band along n: half of D_n, no spring: -5 * 0.5 * 0.2 = -0.5 N.
  f = corridor_force(g, {0.0034, 0.0}, {0.2, 0.0}, kDelta);
  EXPECT_NEAR(f[0], -0.5, 1e-12);
  EXPECT_DOUBLE_EQ(f[1], 0.0);
  // Outside along -b by 1 mm, moving further out at 5 cm/s:
  // spring +1500 * 0.001 = 1.5 N back toward the corridor, damping -15 * (-0.05) = 0.75 N.
  f = corridor_force(g, {0.0, -0.0025}, {0.0, -0.05}, kDelta);
  EXPECT_NEAR(f[1], 2.25, 1e-12);
  // Outside along +n by 2 mm, at rest: -300 * 0.002 = -0.6 N.
  f = corridor_force(g, {0.006, 0.0}, {0.0, 0.0}, kDelta);
  EXPECT_NEAR(f[0], -0.6, 1e-12);
  // Corner: both axes act independently.
  f = corridor_force(g, {0.005, 0.002}, {0.0, 0.0}, kDelta);
  EXPECT_NEAR(f[0], -0.3, 1e-12);
  EXPECT_NEAR(f[1], -0.75, 1e-12);
}

class ShapeTest : public ::testing::TestWithParam<CorridorShape> {};

TEST_P(ShapeTest, IdenticalToRectangularOnTheAxes) {
  const auto g = gains(GetParam());
  const auto rect = gains(CorridorShape::kRectangular);
  for (double x = -0.008; x <= 0.008; x += 0.00037) {
    for (double v : {-0.1, 0.0, 0.07}) {
      for (double w : {-0.05, 0.0, 0.03}) {
        const Eigen::Vector2d rate(v, w);
        auto a = corridor_force(g, {x, 0.0}, rate, kDelta);
        auto b = corridor_force(rect, {x, 0.0}, rate, kDelta);
        EXPECT_NEAR((a - b).norm(), 0.0, 1e-12) << "n axis at " << x;
        const double y = x * 0.4;
        a = corridor_force(g, {0.0, y}, rate, kDelta);
        b = corridor_force(rect, {0.0, y}, rate, kDelta);
        EXPECT_NEAR((a - b).norm(), 0.0, 1e-12) << "b axis at " << y;
      }
    }
  }
}

TEST_P(ShapeTest, ForceIsContinuousEverywhere) {
  // Walk rays from the centre outward through the boundary in fine steps: the force
  // never jumps by more than a Lipschitz bound times the step.
  const auto g = gains(GetParam());
  const Eigen::Vector2d rate(0.03, -0.02);
  const double step = 1e-7;
  double worst = 0;
  for (int k = 0; k < 48; ++k) {
    const double th = 2 * M_PI * k / 48.0 + 0.013;
    const Eigen::Vector2d dir(std::cos(th), std::sin(th));
    for (double r = step; r < 0.01; r += step * 50) {
      const Eigen::Vector2d f = corridor_force(g, dir * r, rate, kDelta);
      const Eigen::Vector2d f2 = corridor_force(g, dir * (r + step), rate, kDelta);
      worst = std::max(worst, (f2 - f).norm());
    }
  }
  // Stiffness 1500 N/m and damping 15 N*s/m ramping over 0.3 * 1.5 mm at 0.036 m/s:
  // |df/dx| < 1500 + 15 * 0.036 / 0.00045 = 2700 N/m, so a 1e-7 m step moves < 3e-4 N.
  EXPECT_LT(worst, 3e-4);
}

TEST_P(ShapeTest, ContainingScalePutsTheDeviationOnTheBoundary) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.012, 0.012);
  const auto g = gains(GetParam());
  const Eigen::Vector2d at_rest(0, 0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d dev(u(rng), u(rng) * 0.5);
    const Eigen::Vector2d scale = containing_scale(GetParam(), dev, kDelta);
    ASSERT_TRUE(scale.allFinite());
    const Eigen::Vector2d delta = kDelta.cwiseProduct(scale);
    // Just inside a corridor a hair wider: no spring force.
    EXPECT_LT(corridor_force(g, dev, at_rest, delta * (1 + 1e-9)).norm(), 1e-9) << dev.transpose();
    // A hair narrower: the spring acts (for the component(s) the scale constrains).
    EXPECT_GT(corridor_force(g, dev, at_rest, delta * (1 - 1e-6)).norm(), 0.0) << dev.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, ShapeTest,
                         ::testing::Values(CorridorShape::kRectangular, CorridorShape::kElliptical,
                                           CorridorShape::kStadium));

TEST(StadiumCorridor, RoundedEndAndSideByHand) {
  const auto g = gains(CorridorShape::kStadium);
  // Long axis n (4 mm), radius 1.5 mm, segment half-length 2.5 mm.
  // Side: dev = (1 mm, 2 mm): 0.5 mm outside along b -> -1500 * 0.0005 = -0.75 N on b.
  auto f = corridor_force(g, {0.001, 0.002}, {0, 0}, kDelta);
  EXPECT_NEAR(f[0], 0.0, 1e-12);
  EXPECT_NEAR(f[1], -0.75, 1e-12);
  // Cap: dev = (2.5 mm + 3 mm * cos 45, 3 mm * sin 45): 1.5 mm outside along the diagonal.
  const double c = std::sqrt(0.5);
  f = corridor_force(g, {0.0025 + 0.003 * c, 0.003 * c}, {0, 0}, kDelta);
  EXPECT_NEAR(f[0], -300.0 * 0.0015 * c, 1e-12);
  EXPECT_NEAR(f[1], -1500.0 * 0.0015 * c, 1e-12);
}

TEST(EllipticalCorridor, DiagonalByHand) {
  const auto g = gains(CorridorShape::kElliptical);
  // dev = 2 * (delta_n, delta_b) / sqrt(2): r = 2, penetration = dev / 2.
  const Eigen::Vector2d dev = kDelta * std::sqrt(2.0);
  const auto f = corridor_force(g, dev, {0, 0}, kDelta);
  EXPECT_NEAR(f[0], -300.0 * dev[0] / 2, 1e-12);
  EXPECT_NEAR(f[1], -1500.0 * dev[1] / 2, 1e-12);
}

}  // namespace
}  // namespace avf::fixture
