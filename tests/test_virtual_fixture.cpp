// The virtual fixture end to end on a straight path, where every quantity has a value
// computed by hand: engagement at the projection, the corridor law, one-way shrinking,
// widening, re-engagement without a force step, the virtual-mass equilibrium, limits,
// invalid inputs, and no heap allocation in update().
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "avf/fixture/virtual_fixture.hpp"

namespace avf::fixture {
namespace {

using avf::test::AllocationCounter;

constexpr std::int64_t kTickNs = 1'000'000;

// A straight path along +x, 0.2 m long; tool axis +z, so e_t = x, e_n = z, e_b = x * z = -y.
path::Path straight_path() {
  std::vector<path::Path::Sample> samples;
  const double step = 2e-4;
  for (int i = 0; i <= 1000; ++i) {
    samples.push_back({i * step, Eigen::Vector3d(i * step, 0, 0), Eigen::Vector3d::UnitX(),
                       Eigen::Vector3d::UnitZ()});
  }
  return path::Path::from_samples(std::move(samples), false);
}

class FixtureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    params_.k_n = 300;
    params_.k_b = 1500;
    params_.d_n = 5;
    params_.d_b = 15;
    params_.delta_bar_n = 0.004;
    params_.delta_bar_b = 0.0015;
    params_.alpha = 0.3;
    params_.f_rate_max = 1e6;  // tests of the law see it unfiltered; limits have their own test
    vf_.configure(params_);
    vf_.set_path(&path_);
  }
  // One tick with the tool at `x`, velocity `v`.
  const FixtureOutput& tick(const Eigen::Vector3d& x, const Eigen::Vector3d& v = Eigen::Vector3d::Zero(),
                            bool clutch_open = false, const Eigen::Vector3d& f_h = Eigen::Vector3d::Zero()) {
    in_.stamp_ns += kTickNs;
    in_.x = x;
    in_.x_dot = v;
    in_.f_h = f_h;
    in_.clutch_open = clutch_open;
    in_.gamma = clutch_open ? 0.9 : 0.1;
    vf_.update(in_, out_);
    return out_;
  }
  // The tool on the path at x = 0.05 m plus a binormal offset (e_b = -y).
  static Eigen::Vector3d at_b(double dev_b, double dev_n = 0) { return {0.05, -dev_b, dev_n}; }

  path::Path path_ = straight_path();
  FixtureParams params_;
  VirtualFixture vf_;
  FixtureInput in_;
  FixtureOutput out_;
};

TEST_F(FixtureTest, EngagesAtTheProjectionWithNoForce) {
  const auto& o = tick({0.05, 0.0, 0.003}, {0.02, 0, 0});
  EXPECT_NEAR(o.s, 0.05, 1e-9);  // started at the projection (first tick: no dt yet)
  EXPECT_NEAR(o.s_dot, 0.02, 1e-9);
  EXPECT_NEAR(o.deviation[1], 0.003, 1e-9);
  EXPECT_NEAR(o.f_ve.norm(), 0.0, 1e-9);
  EXPECT_EQ(o.state, ClutchState::kEngaged);
  EXPECT_TRUE(o.engaged);
}

TEST_F(FixtureTest, EngagingOutsideTheCorridorWidensItInsteadOfPulling) {
  tick(at_b(0.0025));  // 1 mm outside the nominal binormal half-width
  EXPECT_NEAR(out_.delta_b, 0.0025, 1e-12);
  EXPECT_NEAR(out_.f_ve.norm(), 0.0, 1e-9);
  EXPECT_EQ(out_.state, ClutchState::kShrinking);
  // Moving further out: the widened boundary holds; 1 mm beyond it the spring pulls back
  // with k_b * 1 mm = 1.5 N along -e_b (+y); damping acts while moving.
  tick(at_b(0.0030), {0, -0.5, 0});
  tick(at_b(0.0035));
  tick(at_b(0.0035));
  EXPECT_NEAR(out_.f_ve_tnb[2], -1.5, 1e-9);
  EXPECT_NEAR(out_.f_ve.y(), 1.5, 1e-9);
  EXPECT_NEAR(out_.delta_b, 0.0025, 1e-12);  // moving away never shrinks
}

TEST_F(FixtureTest, ShrinksOneWayAndNeverBelowNominal) {
  tick(at_b(0.0030));
  EXPECT_NEAR(out_.delta_b, 0.0030, 1e-12);
  double previous = out_.delta_b;
  for (double d = 0.0029; d >= 0.0005; d -= 0.0001) {
    tick(at_b(d), {0, 0.1, 0});  // approaching the path
    EXPECT_LE(out_.delta_b, previous + 1e-15);
    EXPECT_GE(out_.delta_b, params_.delta_bar_b - 1e-15);
    // Approaching inside the corridor, which shrinks onto the tool: no elastic pull.
    EXPECT_LT(std::abs(out_.f_ve_tnb[2]), params_.d_b * 0.1 + 1e-9);
    previous = out_.delta_b;
  }
  EXPECT_NEAR(out_.delta_b, params_.delta_bar_b, 1e-15);
  EXPECT_EQ(out_.state, ClutchState::kEngaged);
  // Out again to 2 mm, at rest: the nominal corridor now pulls: 1500 * 0.5 mm = 0.75 N.
  tick(at_b(0.002));
  tick(at_b(0.002));
  EXPECT_NEAR(out_.f_ve_tnb[2], -0.75, 1e-9);
}

TEST_F(FixtureTest, WideningNullsTheForceAndFollowsTheTool) {
  tick(at_b(0.001));
  tick(at_b(0.004));
  tick(at_b(0.004));
  ASSERT_GT(out_.f_ve.norm(), 1.0);  // pulled back while the clutch is closed
  for (double d = 0.004; d < 0.02; d += 0.001) {
    tick({0.06, -d, 0.0}, {0.01, -1.0, 0}, /*clutch_open=*/true);
    EXPECT_EQ(out_.state, ClutchState::kWidening);
    EXPECT_DOUBLE_EQ(out_.f_ve.norm(), 0.0);
    EXPECT_NEAR(out_.delta_b, d, 1e-12);      // delta_b <- max(|x~_b|, delta_bar_b)
    EXPECT_NEAR(out_.s, 0.06, 1e-6);          // the mass follows the projection
    EXPECT_NEAR(out_.delta_n, 0.004, 1e-15);  // the other axis keeps its nominal size
  }
}

TEST_F(FixtureTest, ReengagesFromAnyPointWithoutAForceStep) {
  // Wander with the clutch open to points far from the path, then close it there, at
  // rest and moving away: the first engaged force stays within what damping alone gives.
  for (const Eigen::Vector3d& target : {Eigen::Vector3d(0.08, -0.012, 0.02), Eigen::Vector3d(0.03, 0.007, -0.006),
                                       Eigen::Vector3d(0.199, 0.0, 0.03)}) {
    for (int k = 0; k < 20; ++k) tick(target, Eigen::Vector3d::Zero(), true);
    const Eigen::Vector3d v(0.0, 0.0, 0.05);
    const auto& o = tick(target, v, false);
    // No elastic force (the corridor starts at the deviation); at most full damping
    // D_n * 0.05 m/s = 0.25 N along n, plus the tangential damping of nothing (v_t = 0).
    EXPECT_LE(o.f_ve.norm(), params_.d_n * 0.05 + 1e-9) << target.transpose();
    EXPECT_NE(o.state, ClutchState::kWidening);
  }
}

TEST_F(FixtureTest, VirtualMassSettlesWhereTheCouplingBalancesTheUserForce) {
  // Tool held still on the path, user pushes 2 N along e_t: paper eq. (MassDynamics)
  // with f_ve,t = k_t (s - s0): equilibrium s - s0 = f / k_t.
  const Eigen::Vector3d x(0.05, 0, 0), f_h(2.0, 0, 0);
  for (int k = 0; k < 3000; ++k) tick(x, Eigen::Vector3d::Zero(), false, f_h);
  EXPECT_NEAR(out_.s - 0.05, 2.0 / params_.k_t, 1e-7);
  EXPECT_NEAR(out_.f_ve_tnb[0], 2.0, 1e-4);  // the robot pushes the tool toward the mass
  EXPECT_NEAR(out_.s_dot, 0.0, 1e-6);
}

TEST_F(FixtureTest, MassStopsAtTheEndsOfAnOpenPath) {
  const Eigen::Vector3d x(0.1995, 0, 0);
  for (int k = 0; k < 2000; ++k) tick(x, Eigen::Vector3d::Zero(), false, {8.0, 0, 0});
  EXPECT_DOUBLE_EQ(out_.s, path_.length());
  EXPECT_LE(out_.s_dot, 0.0);
}

TEST_F(FixtureTest, SaturatesMagnitudeAndRate) {
  params_.f_max = 2.0;
  params_.f_rate_max = 100.0;  // 0.1 N per 1 ms tick
  vf_.configure(params_);
  tick(at_b(0.0));
  double previous = 0;
  for (int k = 0; k < 40; ++k) {
    tick(at_b(0.02));  // 18.5 mm outside: 27.75 N wanted
    EXPECT_LE(out_.f_ve.norm(), 2.0 + 1e-12);
    EXPECT_LE(out_.f_ve.norm() - previous, 0.1 + 1e-12);
    previous = out_.f_ve.norm();
  }
  EXPECT_NEAR(previous, 2.0, 1e-12);
}

TEST_F(FixtureTest, InvalidInputGivesZeroForceAndIsCounted) {
  tick(at_b(0.001));
  tick(at_b(0.004));
  tick(at_b(0.004));
  ASSERT_GT(out_.f_ve.norm(), 0.5);
  tick({std::nan(""), 0, 0});
  EXPECT_TRUE(out_.input_rejected);
  EXPECT_EQ(out_.f_ve.norm(), 0.0);
  EXPECT_EQ(out_.state, ClutchState::kNoPath);
  // Back to valid input: engages afresh at the projection, no step.
  tick(at_b(0.004));
  EXPECT_FALSE(out_.input_rejected);
  EXPECT_NEAR(out_.f_ve.norm(), 0.0, 1e-9);
}

TEST_F(FixtureTest, DisabledAndNoPathRenderNothing) {
  in_.enabled = false;
  tick(at_b(0.01));
  EXPECT_EQ(out_.state, ClutchState::kDisabled);
  EXPECT_EQ(out_.f_ve.norm(), 0.0);
  in_.enabled = true;
  vf_.set_path(nullptr);
  tick(at_b(0.01));
  EXPECT_EQ(out_.state, ClutchState::kNoPath);
  EXPECT_EQ(out_.f_ve.norm(), 0.0);
}

TEST_F(FixtureTest, TimeStepComesFromStampsAndIsClamped) {
  const Eigen::Vector3d x(0.05, 0, 0), f_h(2.0, 0, 0);
  tick(x, Eigen::Vector3d::Zero(), false, f_h);
  const double s0 = out_.s;
  in_.stamp_ns += 10'000'000'000LL;  // a 10 s gap is integrated as dt_max (5 ms)
  tick(x, Eigen::Vector3d::Zero(), false, f_h);
  // One semi-implicit step from rest with a = 2 N / 1 kg: s += a dt^2.
  EXPECT_NEAR(out_.s - s0, 2.0 * params_.dt_max * params_.dt_max, 1e-9);
}

TEST_F(FixtureTest, SwitchingPathsReengagesAtTheProjection) {
  for (int k = 0; k < 50; ++k) tick(at_b(0.0), Eigen::Vector3d::Zero(), false, {3.0, 0, 0});
  ASSERT_GT(out_.s, 0.05);  // the mass was pushed ahead of the tool
  // A second path 1 cm away along y and shifted along x: the first tick on it starts at
  // the tool's projection with the corridor widened to the deviation.
  std::vector<path::Path::Sample> samples;
  for (int i = 0; i <= 500; ++i) {
    samples.push_back({i * 2e-4, Eigen::Vector3d(0.03 + i * 2e-4, -0.01, 0), Eigen::Vector3d::UnitX(),
                       Eigen::Vector3d::UnitZ()});
  }
  const auto other = path::Path::from_samples(std::move(samples), false);
  vf_.set_path(&other);
  const auto& o = tick(at_b(0.0));
  EXPECT_NEAR(o.s, 0.02, 1e-9);            // x = 0.05 projects to s = 0.02 on the new path
  EXPECT_NEAR(o.deviation[2], -0.01, 1e-9);  // 1 cm along -e_b
  EXPECT_NEAR(o.delta_b, 0.01, 1e-12);
  EXPECT_LT(o.f_ve.norm(), 1e-9);
}

TEST(FixtureParamsTest, ValidationNamesEveryBadKey) {
  FixtureParams p;
  p.k_n = -1;
  p.alpha = 1.5;
  p.delta_bar_b = 0;
  VirtualFixture vf;
  try {
    vf.configure(p);
    FAIL();
  } catch (const config::ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 3u);
    EXPECT_EQ(e.issues()[0].key, "k_n");
    EXPECT_EQ(e.issues()[1].key, "delta_bar_b");
    EXPECT_EQ(e.issues()[2].key, "alpha");
  }
  EXPECT_TRUE(FixtureParams{}.validate().empty());
}

TEST_F(FixtureTest, UpdateDoesNotAllocate) {
  for (auto shape : {CorridorShape::kRectangular, CorridorShape::kElliptical, CorridorShape::kStadium}) {
    params_.shape = shape;
    vf_.configure(params_);
    tick(at_b(0.001));  // warm-up
    long allocations = 0;
    {
      AllocationCounter counter;
      for (int k = 0; k < 2000; ++k) {
        const double d = 0.004 * std::sin(k * 0.01);
        tick({0.02 + k * 5e-5, -d, 0.5 * d}, {0.05, 0.01, 0.0}, (k / 300) % 2 == 1, {0.5, 0.1, 0});
      }
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << "shape " << static_cast<int>(shape);
  }
}

class ShapedClutchTest : public FixtureTest, public ::testing::WithParamInterface<CorridorShape> {};

TEST_P(ShapedClutchTest, WideningContainsTheToolSoReleaseIsForceFree) {
  params_.shape = GetParam();
  vf_.configure(params_);
  tick(at_b(0.0));
  for (int k = 0; k < 10; ++k) tick(at_b(0.006, 0.009), Eigen::Vector3d::Zero(), true);  // a corner direction
  const auto& o = tick(at_b(0.006, 0.009));
  EXPECT_LT(o.f_ve.norm(), 1e-9);
  // And the boundary holds: 1 mm further out along the same direction pulls back.
  tick(at_b(0.006 * 1.2, 0.009 * 1.2));
  tick(at_b(0.006 * 1.2, 0.009 * 1.2));
  EXPECT_GT(out_.f_ve.norm(), 0.1);
}

INSTANTIATE_TEST_SUITE_P(Shapes, ShapedClutchTest,
                         ::testing::Values(CorridorShape::kRectangular, CorridorShape::kElliptical,
                                           CorridorShape::kStadium));

}  // namespace
}  // namespace avf::fixture
