// The reference path (common/path/src/path.cpp): evaluation of the arc-length table,
// local and global projection on sharply curved paths, tables that are not a path.
// The allocation test is in test_path_alloc.cpp (it replaces operator new).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "avf/path/path.hpp"
#include "path_test_util.hpp"

namespace avf::path {
namespace {

using namespace avf::path::test;

// ---- evaluation ------------------------------------------------------------------------


TEST(PathEvaluate, OpenClampsClosedWrapsNeverNaN) {
  Turtle turtle(V(0.4, 0, 0.2));
  turtle.line(0.02).arc(0.01, kPi / 2).line(0.02);
  const Path open = turtle.table(2e-4, false);
  Frame a, b;
  open.evaluate(-1.0, a);
  open.evaluate(0.0, b);
  EXPECT_EQ(a.position, b.position);
  open.evaluate(open.length() + 5, a);
  open.evaluate(open.length(), b);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(open.normalise(-3), 0.0);
  EXPECT_EQ(open.normalise(1e9), open.length());

  Turtle loop(V(0.4, 0, 0.2));
  for (int i = 0; i < 4; ++i) loop.line(0.03).arc(0.005, kPi / 2);
  const Path closed = loop.table(2e-4, true);
  const double L = closed.length();
  EXPECT_NEAR(closed.normalise(-0.25 * L), 0.75 * L, 1e-15);
  EXPECT_NEAR(closed.normalise(2.5 * L), 0.5 * L, 1e-12);
  EXPECT_LT(closed.normalise(L), L);

  const double odd[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity(), 1e300, -1e300, -0.0, 1e-320};
  for (const Path* p : {&open, &closed}) {
    for (double s : odd) {
      p->evaluate(s, a);
      EXPECT_TRUE(a.position.allFinite() && a.e_t.allFinite() && a.e_n.allFinite() && a.e_b.allFinite()) << s;
      EXPECT_TRUE(std::isfinite(p->project_local(V(0.4, 0.01, 0.2), s, 0.01)));
    }
    EXPECT_TRUE(std::isfinite(p->project_local(V(std::nan(""), 0, 0), 0.01, 0.01)));
    EXPECT_TRUE(std::isfinite(p->project_global(V(std::nan(""), 0, 0))));
    for (int k = 0; k <= 3000; ++k) {
      p->evaluate(p->length() * k / 3000.0, a);
      expect_orthonormal_right_handed(a, 1e-12);
    }
  }
  // An empty path answers with defaults.
  const Path empty;
  empty.evaluate(0.3, a);
  EXPECT_EQ(a.position, V::Zero());
  EXPECT_EQ(empty.project_local(V(1, 2, 3), 0.5, 0.1), 0.0);
  EXPECT_EQ(empty.project_global(V(1, 2, 3)), 0.0);
}

TEST(PathEvaluate, HermiteTableMatchesTheAnalyticCurveBetweenSamples) {
  Turtle turtle(V(0.4, 0, 0.2));
  turtle.line(0.01).arc(0.002, 5 * kPi / 6).line(0.01);  // a 2 mm radius
  const Path path = turtle.table(2e-4, false);
  Frame f;
  double worst = 0, worst_tangent = 0, worst_tangent_at_jump = 0;
  for (int k = 0; k <= 20000; ++k) {
    const double s = path.length() * k / 20000.0;
    V p, t;
    turtle.at(s, p, t);
    path.evaluate(s, f);
    worst = std::max(worst, (f.position - p).norm());
    const double e = (f.e_t - t).norm();
    if (turtle.near_break(s, path.table_step())) worst_tangent_at_jump = std::max(worst_tangent_at_jump, e);
    else worst_tangent = std::max(worst_tangent, e);
  }
  // Hermite error ~ step^4 / (384 r^3) on the arc, more where the curvature jumps (line
  // to arc, 500 1/m here): a fitted path has no such jumps.
  EXPECT_LT(worst, 5e-7);
  // Normalised linear interpolation of a 0.1 rad step: ~1e-5; across a curvature jump
  // the table cannot know where in the step the arc starts: up to kappa step / 4.
  EXPECT_LT(worst_tangent, 5e-5);
  EXPECT_LT(worst_tangent_at_jump, 0.25 * path.table_step() / 0.002 + 1e-3);
}

// ---- projection ------------------------------------------------------------------------


TEST(PathProjection, LocalTrackingStaysOnItsLegAtASharpCorner) {
  const Turtle turtle = v_shape();
  const Path path = turtle.table(2e-4, false);
  const double arc_start = 0.04, arc_end = 0.04 + 0.002 * 5 * kPi / 6;
  // (Tolerances: the analytic table's curvature jumps at the ends of the arc; there the
  // Hermite interpolation of the table is off by up to ~1e-6 m, the foot by ~1e-5 m.)
  // The tool moves along the path 1 mm inside the turn (less than its 2 mm radius),
  // 0.1 mm per tick: the projection follows it exactly and never jumps.
  double s_est = 0.001, worst = 0;
  for (double s_true = 0.001; s_true < path.length() - 0.001; s_true += 1e-4) {
    V p, t;
    turtle.at(s_true, p, t);
    const double next = path.project_local(p + 1e-3 * Turtle::left(t), s_est, 0.01);
    ASSERT_LT(std::abs(next - s_est), 1.5e-4) << "jumped at s = " << s_true;
    s_est = next;
    worst = std::max(worst, std::abs(s_est - s_true));
  }
  EXPECT_LT(worst, 2e-5);

  // 3 mm inside, beyond the centre of the turn: approaching the corner, the other leg is
  // nearer than this one (the global projection jumps there); the local one stays on its
  // leg as long as the leg has a foot point. (Past the corner, 3 mm inside leg 2 is also
  // within reach of leg 1, where the tracker still is: with a deviation larger than the
  // radius the nearest point is ambiguous, and keeping to the branch is the choice.)
  s_est = 0.001;
  int other_leg_nearer = 0;
  for (double s_true = 0.001; s_true < path.length() - 0.001; s_true += 1e-4) {
    V p, t;
    turtle.at(s_true, p, t);
    const V x = p + 3e-3 * Turtle::left(t);
    s_est = path.project_local(x, s_est, 0.01);
    if (s_true < arc_start - 5e-4) {
      EXPECT_NEAR(s_est, s_true, 2e-5) << "left its leg at s = " << s_true;
      if (path.project_global(x) > arc_end) ++other_leg_nearer;
    }
  }
  EXPECT_GT(other_leg_nearer, 10);  // the test exercises the Euclidean-distance singularity
}

TEST(PathProjection, TrackingAroundAClosedTriangleWraps) {
  Turtle turtle(V(0.4, 0.0, 0.2));
  for (int i = 0; i < 3; ++i) turtle.line(0.05).arc(0.002, 2 * kPi / 3);
  const Path path = turtle.table(2e-4, true);
  const double L = path.length();
  double s_est = 0.0;
  double worst = 0;
  // One and a half laps, 0.5 mm inside, 0.2 mm per tick.
  for (double s = 0; s < 1.5 * L; s += 2e-4) {
    V p, t;
    turtle.at(path.normalise(s), p, t);
    s_est = path.project_local(p + 0.5e-3 * Turtle::left(t), s_est, 0.01);
    double err = std::abs(s_est - path.normalise(s));
    err = std::min(err, L - err);  // across the seam
    worst = std::max(worst, err);
  }
  EXPECT_LT(worst, 2e-5);  // the analytic table's curvature jumps, as above
}

TEST(PathProjection, PointsBeyondTheEndsClampToZeroAndLength) {
  const Turtle turtle = v_shape();
  const Path path = turtle.table(2e-4, false);
  Frame start, end;
  path.evaluate(0, start);
  path.evaluate(path.length(), end);
  for (double beyond : {1e-4, 2e-3, 8e-3}) {
    const V before = start.position - beyond * start.e_t + 0.5e-3 * start.e_b;
    const V after = end.position + beyond * end.e_t - 0.5e-3 * end.e_n;
    EXPECT_EQ(path.project_local(before, 0.002, 0.01), 0.0);
    EXPECT_EQ(path.project_global(before), 0.0);
    EXPECT_EQ(path.project_local(after, path.length() - 0.002, 0.01), path.length());
    EXPECT_EQ(path.project_global(after), path.length());
  }
}

// Brute force: the path densely sampled (16 points per table step), the best sample then
// refined by golden-section search over path.position on the samples beside it.
double brute_distance(const Path& path, const V& x) {
  double best = std::numeric_limits<double>::infinity(), best_s = 0;
  const std::size_t n = 16 * (path.samples().size() - 1);
  const double ds = path.length() / static_cast<double>(n);
  for (std::size_t k = 0; k <= n; ++k) {
    const double d = (path.position(ds * static_cast<double>(k)) - x).norm();
    if (d < best) {
      best = d;
      best_s = ds * static_cast<double>(k);
    }
  }
  double lo = best_s - ds, hi = best_s + ds;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 80; ++it) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    if ((path.position(a) - x).norm() < (path.position(b) - x).norm()) hi = b; else lo = a;
  }
  return std::min(best, (path.position(0.5 * (lo + hi)) - x).norm());
}

TEST(PathProjection, GlobalAgreesWithBruteForce) {
  const Turtle turtle = v_shape();
  const Path v_path = turtle.table(2e-4, false);
  const Path helix = Path::fit(
      demo_along([](double th) { return V(0.4 + 0.02 * std::cos(th), 0.02 * std::sin(th), 0.1 + 0.003 * th); },
                 [](double) { return V(0, 0.2, 1); }, 0, 4 * kPi, 6400),
      FitOptions{});
  std::mt19937 rng(11);
  for (const Path* path : {&v_path, &helix}) {
    // Points in the path's bounding box grown by 5 mm.
    V lo = path->samples()[0].position, hi = lo;
    for (const auto& s : path->samples()) {
      lo = lo.cwiseMin(s.position);
      hi = hi.cwiseMax(s.position);
    }
    std::uniform_real_distribution<double> u01(0, 1);
    for (int i = 0; i < 150; ++i) {
      const V x = (lo - V::Constant(5e-3)) + (hi - lo + V::Constant(1e-2)).cwiseProduct(V(u01(rng), u01(rng), u01(rng)));
      const double s = path->project_global(x);
      const double d = (path->position(s) - x).norm();
      const double brute = brute_distance(*path, x);
      EXPECT_NEAR(d, brute, 1e-10) << i;
    }
  }
}

// The nearest table sample by a scan of every distinct sample, ties to the lower index:
// what Path::nearest_sample promises.
long scan_nearest(const Path& path, const V& x) {
  const auto& t = path.samples();
  const long last = static_cast<long>(t.size()) - (path.closed() ? 2 : 1);
  long best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (long j = 0; j <= last; ++j) {
    const double d2 = (t[static_cast<std::size_t>(j)].position - x).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = j;
    }
  }
  return best;
}

TEST(PathProjection, NearestSampleIsTheScansAnswerOnOpenClosedAndSelfApproachingPaths) {
  Turtle loop(V(0.4, 0, 0.2));
  for (int i = 0; i < 4; ++i) loop.line(0.03).arc(0.005, kPi / 2);
  // 1e5 samples: a long wavy table, as bench_fixture's.
  std::vector<Path::Sample> wavy(100001);
  V p(0.3, -0.1, 0.1);
  for (std::size_t i = 0; i < wavy.size(); ++i) {
    const double s = 2e-4 * static_cast<double>(i);
    const double th = 0.6 * std::sin(2 * kPi * s / 0.05);
    const V t(std::cos(th), std::sin(th), 0);
    wavy[i] = {s, p, t, V::UnitZ()};
    p += 2e-4 * t;
  }
  const Path paths[] = {v_shape().table(2e-4, false), loop.table(2e-4, true),
                        Path::from_samples(std::move(wavy), false),
                        // Two samples, and one leaf's worth: the smallest trees.
                        Path::from_samples({{0, V(0, 0, 0), V::UnitX(), V::UnitZ()},
                                            {1e-3, V(1e-3, 0, 0), V::UnitX(), V::UnitZ()}}, false)};
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> u01(0, 1);
  int points = 0;
  for (const Path& path : paths) {
    V lo = path.samples()[0].position, hi = lo;
    for (const auto& q : path.samples()) {
      lo = lo.cwiseMin(q.position);
      hi = hi.cwiseMax(q.position);
    }
    // Near the path (where the fixture asks), anywhere in its box grown by 2 cm, and far.
    for (int i = 0; i < 400; ++i) {
      V x;
      if (i % 3 == 0) {
        const auto& q = path.samples()[static_cast<std::size_t>(u01(rng) * static_cast<double>(path.samples().size() - 1))];
        x = q.position + 2e-3 * V(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5);
      } else if (i % 3 == 1) {
        x = (lo - V::Constant(0.02)) + (hi - lo + V::Constant(0.04)).cwiseProduct(V(u01(rng), u01(rng), u01(rng)));
      } else {
        x = 0.5 * (lo + hi) + 10.0 * V(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5);
      }
      ASSERT_EQ(path.nearest_sample(x), scan_nearest(path, x)) << "path " << (&path - paths) << " point " << i;
      ++points;
    }
  }
  EXPECT_EQ(points, 1600);
  // Exact ties go to the lower index: a point equidistant from both samples of a segment.
  const Path& two = paths[3];
  EXPECT_EQ(two.nearest_sample(V(0.5e-3, 1e-3, 0)), 0);
  EXPECT_EQ(two.nearest_sample(V(0.9e-3, 0, 0)), 1);
  EXPECT_EQ(two.nearest_sample(V(std::nan(""), 0, 0)), 0);
  EXPECT_EQ(Path().nearest_sample(V(0, 0, 0)), 0);
}

TEST(PathProjection, LocalFindsTheFootFromAnywhereInItsWindow) {
  auto helix = [](double th) { return V(0.4 + 0.03 * std::cos(th), 0.03 * std::sin(th), 0.1 + 0.004 * th); };
  const Path path = Path::fit(demo_along(helix, [](double) { return V(0.1, 0.2, 1); }, 0, 3 * kPi, 7000), FitOptions{});
  Frame f;
  for (double s_true = 0.02; s_true < path.length() - 0.02; s_true += 0.0137) {
    path.evaluate(s_true, f);
    const V x = f.position + 0.5e-3 * f.e_n - 0.3e-3 * f.e_b;  // off the path, foot at s_true
    for (double guess_offset : {-9e-3, -3e-3, -1e-4, 0.0, 2e-4, 4e-3, 9.5e-3}) {
      EXPECT_NEAR(path.project_local(x, s_true + guess_offset, 0.01), s_true, 1e-7) << s_true << " " << guess_offset;
    }
    // A window too small to reach the foot stops at its edge.
    EXPECT_NEAR(path.project_local(x, s_true - 5e-3, 1e-3), s_true - 4e-3, 1e-12);
  }
}


TEST(PathFromSamples, RejectsTablesThatAreNotAPath) {
  const Path path = v_shape().table(2e-4, false);
  std::vector<Path::Sample> s = path.samples();
  EXPECT_PATH_ERROR(Path::from_samples({s[0]}, false), "table has 1 samples, at least 2 are needed");
  auto jump = s;
  jump[20].position.x() += 1e-3;
  EXPECT_PATH_ERROR(Path::from_samples(jump, false), "table sample 20: 0.00");
  auto reversed = s;
  for (auto& q : reversed) q.e_t = -q.e_t;
  EXPECT_PATH_ERROR(Path::from_samples(reversed, false), "e_t points against the direction of the path");
  EXPECT_PATH_ERROR(Path::from_samples(s, true), "a closed path's last sample must equal its first");
  auto shifted = s;
  for (auto& q : shifted) q.s += 1e-3;
  EXPECT_PATH_ERROR(Path::from_samples(shifted, false), "the first sample must be at s = 0");
}

}  // namespace
}  // namespace avf::path
