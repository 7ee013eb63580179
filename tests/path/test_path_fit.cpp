// The fit of a demonstration (common/path/src/path_fit.cpp): analytic curves, noisy
// demonstrations with tremor and rests, its speed, and rejected demonstrations.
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

// ---- analytic curves -------------------------------------------------------------------

TEST(PathFitAnalytic, LineIsExact) {
  const V p0(0.1, 0.2, 0.3);
  const V dir = V(1, 2, 0.5).normalized();
  const double length = 0.15;
  const V axis(0, 0, 1);
  // 3 s at 50 mm/s, 1 kHz.
  const auto demo = demo_along([&](double u) { return V(p0 + u * dir); }, [&](double) { return axis; },
                               0.0, length, 3000);
  const Path path = Path::fit(demo, FitOptions{});
  EXPECT_NEAR(path.length(), length, 1e-12);
  EXPECT_FALSE(path.closed());
  const V e_n = (axis - axis.dot(dir) * dir).normalized();
  Frame f;
  for (int k = 0; k <= 1000; ++k) {
    const double s = length * k / 1000.0;
    path.evaluate(s, f);
    EXPECT_LT((f.position - (p0 + s * dir)).norm(), 1e-12) << "s = " << s;
    EXPECT_LT((f.e_t - dir).norm(), 1e-12);
    EXPECT_LT((f.e_n - e_n).norm(), 1e-12);
    EXPECT_LT((f.e_b - dir.cross(e_n)).norm(), 1e-12);
  }
}

TEST(PathFitAnalytic, CircleLengthRadiusAndTangent) {
  const double r = 0.05;
  const V c(0.4, -0.02, 0.2);
  const V normal = V(0.1, -0.2, 1).normalized();
  const V u = normal.unitOrthogonal(), v = normal.cross(u);
  auto circle = [&](double th) { return V(c + r * (std::cos(th) * u + std::sin(th) * v)); };
  // One lap at 50 mm/s, back to the start; the tool axis is the plane normal.
  FitOptions o;
  o.closed = true;
  const Path path = Path::fit(demo_along(circle, [&](double) { return normal; }, 0, 2 * kPi, 6283), o);
  const double L = 2 * kPi * r;
  EXPECT_TRUE(path.closed());
  EXPECT_NEAR(path.length(), L, 1e-6 * L);
  Frame f;
  double worst_radius = 0, worst_dot = 0;
  for (int k = 0; k < 5000; ++k) {
    path.evaluate(L * k / 5000.0, f);
    const V radius = f.position - c;
    worst_radius = std::max(worst_radius, std::abs(radius.norm() - r));
    worst_dot = std::max(worst_dot, std::abs(f.e_t.dot(radius)) / r);
    EXPECT_NEAR(std::abs(f.e_n.dot(normal)), 1.0, 1e-9);
    expect_orthonormal_right_handed(f, 1e-12);
  }
  // A cubic with knots every 4 mm is within ~3e-9 m of a 50 mm circle; its slope error
  // is 2 pi * 3e-9 / 4 mm = 5e-6 rad.
  EXPECT_LT(worst_radius, 1e-7);
  EXPECT_LT(worst_dot, 1e-5);
  // Closed: s wraps, the seam is seamless.
  const double Lp = path.length();
  Frame a, b;
  path.evaluate(0.01, a);
  path.evaluate(0.01 + 3 * Lp, b);
  EXPECT_LT((a.position - b.position).norm(), 1e-12);
  path.evaluate(Lp - 1e-9, a);
  path.evaluate(1e-9, b);
  EXPECT_LT((a.position - b.position).norm(), 3e-9);
  EXPECT_LT((a.e_t - b.e_t).norm(), 1e-6);

  // Without the smoothing penalty the fit is plain least squares: the length to 1e-10.
  o.smoothing_penalty = 0;
  const Path plain = Path::fit(demo_along(circle, [&](double) { return normal; }, 0, 2 * kPi, 6283), o);
  EXPECT_NEAR(plain.length(), L, 1e-10 * L);
}

TEST(PathFitAnalytic, HelixArcLengthAndFrameFromVaryingAxis) {
  const double r = 0.03, c = 0.005, turns = 2;
  const V centre(0.45, 0.0, 0.1);
  auto helix = [&](double th) { return V(centre + V(r * std::cos(th), r * std::sin(th), c * th)); };
  // The recorded tool axis tilts as the helix turns (roughly along z, never along the
  // tangent, which is 9.5 degrees from the xy plane).
  auto axis = [](double th) { return V(0.3 * std::sin(th / 3), 0.2 * std::cos(th / 2), 1.0); };
  const double theta_end = 2 * kPi * turns;
  const double speed = std::sqrt(r * r + c * c);  // ds/dtheta
  const int n = static_cast<int>(speed * theta_end / 4e-5);  // 40 mm/s at 1 kHz
  const Path path = Path::fit(demo_along(helix, axis, 0, theta_end, n), FitOptions{});
  const double L = speed * theta_end;
  EXPECT_NEAR(path.length(), L, 1e-6 * L);
  Frame f;
  double worst_position = 0, worst_normal = 0, worst_tangent = 0, worst_tangent_ends = 0;
  for (int k = 0; k <= 4000; ++k) {
    const double s = L * k / 4000.0;
    path.evaluate(s, f);
    expect_orthonormal_right_handed(f, 1e-9);
    const double th = s / speed;  // the analytic arc length, inverted
    worst_position = std::max(worst_position, (f.position - helix(th)).norm());
    const V t = V(-r * std::sin(th), r * std::cos(th), c) / speed;
    const bool end_span = s < 0.012 || s > L - 0.012;  // three knot spans
    (end_span ? worst_tangent_ends : worst_tangent) =
        std::max(end_span ? worst_tangent_ends : worst_tangent, (f.e_t - t).norm());
    const V a = axis(th);
    const V projected = (a - a.dot(t) * t).normalized();
    worst_normal = std::max(worst_normal, (f.e_n - projected).norm());
  }
  EXPECT_LT(worst_position, 1e-6);  // includes the arc-length parameterisation
  // A cubic with knots every 4 mm on this helix: 1.8e-5 rad without the smoothing penalty.
  EXPECT_LT(worst_tangent, 4e-5);
  // Near the ends of a clamped spline the penalty has the least data to balance; its
  // effect decays over three knot spans, from 0.05 degrees at the end (0.6 um in position).
  EXPECT_LT(worst_tangent_ends, 1.5e-3);
  EXPECT_LT(worst_normal, 1.5e-3);
}

// ---- noisy demonstrations --------------------------------------------------------------

// A hand-guided demonstration of an arc of a circle: rest 1 s, move with a minimum-jerk
// profile, rest 1 s halfway, move, rest 1 s; Gaussian noise of 0.2 mm per axis and a
// 10 Hz tremor of 0.5 mm amplitude along a fixed direction; 1 kHz.
struct NoisyArc {
  double r = 0.04;
  V c{0.45, -0.05, 0.25};
  V normal = V(0.2, -0.3, 1).normalized();
  V u = normal.unitOrthogonal(), v = normal.cross(u);
  double span = 2 * kPi;  // angle covered
  V at(double th) const { return c + r * (std::cos(th) * u + std::sin(th) * v); }
  // Distance from p to the circle (the whole circle; the tests look at arcs of it).
  double deviation(const V& p) const {
    const V w = p - c;
    const double z = w.dot(normal);
    return std::hypot((w - z * normal).norm() - r, z);
  }
  std::vector<DemoSample> demo(unsigned seed) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0, 2e-4);
    const V tremor_direction = V(1, -0.5, 0.7).normalized();
    std::vector<DemoSample> d;
    double t = 0;
    auto add = [&](double th) {
      const V p = at(th) + V(noise(rng), noise(rng), noise(rng)) +
                  5e-4 * std::sin(2 * kPi * 10 * t) * tremor_direction;
      const V axis = normal + 50 * V(noise(rng), noise(rng), noise(rng));  // 0.01 rad jitter
      d.push_back({t, p, axis});
      t += 1e-3;
    };
    for (int i = 0; i < 1000; ++i) add(0);
    for (int half = 0; half < 2; ++half) {
      const int steps = 4000;
      for (int i = 1; i <= steps; ++i) {
        const double x = static_cast<double>(i) / steps;
        add(span / 2 * (half + x * x * x * (10 - 15 * x + 6 * x * x)));
      }
      for (int i = 0; i < 1000; ++i) add(span / 2 * (half + 1));
    }
    return d;
  }
};

struct FitQuality {
  double max_deviation = 0;     // of the path from the true circle
  double max_gap = 0;           // of the true arc from the path
  double min_kr = 1e9, max_kr = 0;  // curvature times r between table samples
  int turns_back = 0;           // tangent angle steps against the true direction
};

FitQuality assess(const Path& path, const NoisyArc& arc) {
  FitQuality q;
  const auto& S = path.samples();
  for (std::size_t k = 0; k < S.size(); ++k) {
    q.max_deviation = std::max(q.max_deviation, arc.deviation(S[k].position));
    if (k + 1 == S.size()) break;
    const double kappa = (S[k + 1].e_t - S[k].e_t).norm() / path.table_step();
    q.min_kr = std::min(q.min_kr, kappa * arc.r);
    q.max_kr = std::max(q.max_kr, kappa * arc.r);
    if (S[k].e_t.cross(S[k + 1].e_t).dot(arc.normal) <= 0) ++q.turns_back;
  }
  for (int i = 0; i <= 2000; ++i) {
    const V p = arc.at(arc.span * i / 2000.0);
    q.max_gap = std::max(q.max_gap, (path.position(path.project_global(p)) - p).norm());
  }
  return q;
}

TEST(PathFitNoisy, ClosedCircleWithTremorAndRests) {
  NoisyArc arc;
  FitOptions o;
  o.closed = true;
  double worst = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Path path = Path::fit(arc.demo(seed), o);
    const FitQuality q = assess(path, arc);
    std::printf("[ noisy circle seed %u ] max deviation %.3f mm, max gap %.3f mm, kappa*r in [%.2f, %.2f], "
                "length %.2f mm (true %.2f)\n", seed, q.max_deviation * 1e3, q.max_gap * 1e3, q.min_kr,
                q.max_kr, path.length() * 1e3, 2 * kPi * arc.r * 1e3);
    worst = std::max(worst, q.max_deviation);
    EXPECT_LT(q.max_deviation, 0.3e-3) << seed;
    EXPECT_LT(q.max_gap, 0.3e-3) << seed;
    EXPECT_EQ(q.turns_back, 0) << seed;  // the tangent angle only increases
    EXPECT_GT(q.min_kr, 0.2) << seed;    // no straight pieces ...
    EXPECT_LT(q.max_kr, 2.0) << seed;    // ... and no kinks
    EXPECT_NEAR(path.length(), 2 * kPi * arc.r, 0.005 * 2 * kPi * arc.r) << seed;
    // The frame follows the recorded (noisy) axis: the plane normal.
    for (const auto& s : path.samples()) EXPECT_GT(std::abs(s.e_n.dot(arc.normal)), 0.999);
  }
  RecordProperty("max_deviation_mm", std::to_string(worst * 1e3));
}

TEST(PathFitNoisy, OpenArcWithTremorAndRests) {
  NoisyArc arc;
  arc.span = kPi;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Path path = Path::fit(arc.demo(seed), FitOptions{});
    const FitQuality q = assess(path, arc);
    const double start = (path.position(0) - arc.at(0)).norm();
    const double end = (path.position(path.length()) - arc.at(arc.span)).norm();
    std::printf("[ noisy arc seed %u ] max deviation %.3f mm, max gap %.3f mm, kappa*r in [%.2f, %.2f], "
                "ends %.3f / %.3f mm from the rest points\n", seed, q.max_deviation * 1e3, q.max_gap * 1e3,
                q.min_kr, q.max_kr, start * 1e3, end * 1e3);
    EXPECT_LT(q.max_deviation, 0.3e-3) << seed;
    EXPECT_LT(q.max_gap, 0.3e-3) << seed;
    EXPECT_EQ(q.turns_back, 0) << seed;  // no hook at the ends, no S in the middle rest
    EXPECT_GT(q.min_kr, 0.2) << seed;
    EXPECT_LT(q.max_kr, 2.0) << seed;
    // The rests at the ends are where the path starts and ends.
    EXPECT_LT(start, 0.3e-3) << seed;
    EXPECT_LT(end, 0.3e-3) << seed;
  }
}

TEST(PathFitNoisy, RestsOnAStraightLineLeaveNoKink) {
  // Rest 1 s, 30 mm in 1 s (minimum jerk, peak 56 mm/s), rest 1 s, 30 mm, rest 1 s;
  // noise and tremor as above.
  const V p0(0.3, 0.1, 0.2), dir = V(0.6, 0.8, 0).normalized();
  for (unsigned seed = 1; seed <= 3; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0, 2e-4);
    std::vector<DemoSample> d;
    double t = 0;
    auto add = [&](double x) {
      d.push_back({t, V(p0 + x * dir + V(noise(rng), noise(rng), noise(rng)) +
                        5e-4 * std::sin(2 * kPi * 10 * t) * V(0.3, -0.5, 0.8).normalized()), V(0, 0, 1)});
      t += 1e-3;
    };
    for (int i = 0; i < 1000; ++i) add(0);
    for (int segment = 0; segment < 2; ++segment) {
      for (int i = 1; i <= 1000; ++i) {
        const double x = i / 1000.0;
        add(0.03 * (segment + x * x * x * (10 - 15 * x + 6 * x * x)));
      }
      for (int i = 0; i < 1000; ++i) add(0.03 * (segment + 1));
    }
    const Path path = Path::fit(d, FitOptions{});
    double worst = 0, worst_kappa = 0;
    const auto& S = path.samples();
    for (std::size_t k = 0; k < S.size(); ++k) {
      const V w = S[k].position - p0;
      worst = std::max(worst, (w - w.dot(dir) * dir).norm());
      if (k + 1 < S.size()) worst_kappa = std::max(worst_kappa, (S[k + 1].e_t - S[k].e_t).norm() / path.table_step());
    }
    std::printf("[ line with rests seed %u ] max deviation %.3f mm, max curvature %.1f 1/m, ends %.3f / %.3f mm "
                "from the rests, length %.2f mm (true 60)\n", seed, worst * 1e3, worst_kappa,
                (path.position(0) - p0).norm() * 1e3, (path.position(path.length()) - (p0 + 0.06 * dir)).norm() * 1e3,
                path.length() * 1e3);
    EXPECT_LT(worst, 0.2e-3) << seed;
    EXPECT_LT(worst_kappa, 50.0) << seed;  // radius of curvature above 2 cm: no kink
    EXPECT_NEAR(path.length(), 0.06, 0.3e-3) << seed;
  }
}

TEST(PathFitNoisy, FigureEightThatCrossesItsStart) {
  // Starts (and, closed, ends) at its own crossing point: neither the closure nor the
  // projection of the samples may take the crossing half-way for the start.
  const V c(0.4, 0, 0.2);
  auto eight = [&](double th) { return V(c + V(0.04 * std::sin(th), 0.02 * std::sin(2 * th), 0)); };
  auto distance = [&](const V& p) {
    double best = 1e9;
    for (int i = 0; i <= 20000; ++i) best = std::min(best, (eight(2 * kPi * i / 20000.0) - p).norm());
    return best;
  };
  for (bool closed : {false, true}) {
    std::mt19937 rng(4);
    std::normal_distribution<double> noise(0, 2e-4);
    std::vector<DemoSample> d;
    double t = 0;
    auto add = [&](double th) {
      d.push_back({t, V(eight(th) + V(noise(rng), noise(rng), noise(rng)) +
                        5e-4 * std::sin(2 * kPi * 10 * t) * V(0.5, 0.7, -0.5).normalized()), V(0.1, -0.2, 1)});
      t += 1e-3;
    };
    for (int i = 0; i < 1000; ++i) add(0);
    for (int i = 1; i <= 10000; ++i) {
      const double x = i / 10000.0;
      add(2 * kPi * x * x * x * (10 - 15 * x + 6 * x * x));
    }
    for (int i = 0; i < 1000; ++i) add(2 * kPi);
    FitOptions o;
    o.closed = closed;
    const Path path = Path::fit(d, o);
    double worst = 0;
    for (std::size_t k = 0; k < path.samples().size(); k += 4) worst = std::max(worst, distance(path.samples()[k].position));
    EXPECT_LT(worst, 0.3e-3) << (closed ? "closed" : "open");
    EXPECT_NEAR(path.length(), 0.2438, 2e-3) << (closed ? "closed" : "open");
    // Tracking through the crossing keeps to its branch.
    Frame f;
    double s_est = 0.002;
    for (double s_true = 0.002; s_true < path.length() - 0.002; s_true += 1e-4) {
      path.evaluate(s_true, f);
      s_est = path.project_local(f.position + 0.5e-3 * f.e_b, s_est, 0.01);
      ASSERT_NEAR(s_est, s_true, 1e-6) << (closed ? "closed" : "open");
    }
  }
}

TEST(PathFit, SixtySecondDemonstrationIsFast) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 2e-4);
  std::vector<DemoSample> d;
  for (int i = 0; i < 60000; ++i) {
    const double t = i * 1e-3, th = 0.5 * t;
    V p(0.4 + 0.05 * std::cos(th) + 0.01 * std::cos(3.1 * th), 0.05 * std::sin(th) + 0.01 * std::sin(2.3 * th),
        0.2 + 0.01 * std::sin(0.7 * th));
    p += V(noise(rng), noise(rng), noise(rng)) + 5e-4 * std::sin(2 * kPi * 10 * t) * V(1, -0.5, 0.7).normalized();
    d.push_back({t, p, V(0.1, 0.2, 1)});
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Path path = Path::fit(d, FitOptions{});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ 60 s demonstration ] 60000 samples, %.3f m, %zu table samples: fitted in %.1f ms\n",
              path.length(), path.samples().size(), ms);
  RecordProperty("fit_ms", std::to_string(ms));
  EXPECT_LT(ms, 5000.0);  // generous: sanitizer builds are slow
}

// ---- bounds (issue 15: a 50 MB demonstration ran past 90 s and 4.7 GB) ------------------

// Positions drawn at random in a 10 cm cube at 1 kHz: the tip "travels" kilometres, and
// everything sized by the length (resampled points, knots, tables) was allocated for it.
TEST(PathFitBounds, ARandomDemonstrationIsRefusedAtOnce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 0.1);
  std::vector<DemoSample> d;
  for (int i = 0; i < 50000; ++i) d.push_back({i * 1e-3, V(u(rng), u(rng), u(rng)), V(0, 0, 1)});
  const auto t0 = std::chrono::steady_clock::now();
  const std::string m = error_of([&] { Path::fit(d, FitOptions{}); });
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(m.find("m along the demonstration, more than the 10.0 m a path may be (max_length)"), std::string::npos) << m;
  EXPECT_LT(ms, 5000.0) << "refused only after " << ms << " ms";  // ~100 ms; generous for sanitizers
}

TEST(PathFitBounds, MillimetresForMetresAreNamed) {
  // The 60 s circle of 5 cm radius, written in millimetres: 300 m of travel.
  const auto d = demo_along([](double th) { return V(50 * std::cos(th), 50 * std::sin(th), 0); },
                            [](double) { return V(0, 0, 1); }, 0, 0.97 * 2 * kPi, 60000);
  EXPECT_PATH_ERROR(Path::fit(d, FitOptions{}), "are the positions in metres");
}

TEST(PathFitBounds, SamplesAndTableSizeAreBounded) {
  const auto d = demo_along([](double x) { return V(0.4 + x, 0.1, 0.2); }, [](double) { return V(0, 0, 1); }, 0,
                            0.3, 3000);
  FitOptions o;
  o.max_samples = 3000;
  EXPECT_PATH_ERROR(Path::fit(d, o), "too many samples: the demonstration has 3001 samples, at most 3000 (max_samples)");
  o = FitOptions{};
  o.table_step = 1e-7;  // 3 million table samples on 0.3 m
  EXPECT_PATH_ERROR(Path::fit(d, o), "more than 2000000 (max_table_samples)");
  o.max_table_samples = 4'000'000;
  o.table_step = 2e-4;
  EXPECT_NO_THROW(Path::fit(d, o));
  FitOptions bad;
  bad.max_samples = 10;
  EXPECT_PATH_ERROR(bad.validate(), "FitOptions: max_samples (10) must be at least min_samples (20)");
  bad = FitOptions{};
  bad.max_length = 0;
  EXPECT_PATH_ERROR(bad.validate(), "FitOptions: max_length");
}

// A real demonstration at the bounds' scale: 1 kHz for 16 minutes, 1 000 000 samples of a
// hand tracing a 30 cm figure with tremor, fits in about a second.
TEST(PathFitBounds, TheLargestAcceptedDemonstrationFitsInSeconds) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 2e-4);
  std::vector<DemoSample> d;
  const int n = 1'000'000;
  d.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double t = i * 1e-3, th = 2 * kPi * 0.97 * i / n;
    V p(0.4 + 0.05 * std::cos(th), 0.05 * std::sin(th), 0.2);
    p += V(noise(rng), noise(rng), noise(rng));
    d.push_back({t, p, V(0.1, 0.2, 1)});
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Path path = Path::fit(d, FitOptions{});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ 1 000 000 samples ] %.3f m, %zu table samples: fitted in %.1f ms\n", path.length(),
              path.samples().size(), ms);
  EXPECT_NEAR(path.length(), 0.97 * 2 * kPi * 0.05, 2e-3);
  EXPECT_LT(ms, 20000.0);  // generous: sanitizer builds are slow
}

// ---- rejected demonstrations -----------------------------------------------------------

std::vector<DemoSample> straight_demo(int n, double length, const V& axis = V(0, 0, 1)) {
  return demo_along([](double x) { return V(0.4 + x, 0.1, 0.2); }, [&](double) { return axis; }, 0, length, n - 1);
}

TEST(PathFitErrors, DegenerateDemonstrationsSayWhy) {
  const FitOptions o;
  EXPECT_PATH_ERROR(Path::fit(straight_demo(10, 0.05), o), "too few samples: the demonstration has 10 samples, at least 20");
  EXPECT_PATH_ERROR(Path::fit(straight_demo(500, 0.005), o), "too short: the tool tip travelled 5.0 mm");
  EXPECT_PATH_ERROR(Path::fit(straight_demo(500, 0.0), o), "the tool did not move: all 500 samples lie within 0.000 mm");
  EXPECT_PATH_ERROR(Path::fit(straight_demo(500, 0.0004), o), "the tool did not move");

  auto nan_demo = straight_demo(500, 0.05);
  nan_demo[37].position.y() = std::nan("");
  EXPECT_PATH_ERROR(Path::fit(nan_demo, o), "sample 37 of the demonstration: the tip position is not finite");
  auto inf_axis = straight_demo(500, 0.05);
  inf_axis[3].axis.z() = std::numeric_limits<double>::infinity();
  EXPECT_PATH_ERROR(Path::fit(inf_axis, o), "sample 3 of the demonstration: the tool axis is not finite");
  auto nan_time = straight_demo(500, 0.05);
  nan_time[450].t = std::nan("");
  EXPECT_PATH_ERROR(Path::fit(nan_time, o), "sample 450 of the demonstration: the time stamp is not finite");
  auto zero_axis = straight_demo(500, 0.05);
  zero_axis[12].axis = V::Zero();
  EXPECT_PATH_ERROR(Path::fit(zero_axis, o), "sample 12 of the demonstration: the tool axis has zero length");
  auto backwards = straight_demo(500, 0.05);
  backwards[100].t = backwards[98].t;
  EXPECT_PATH_ERROR(Path::fit(backwards, o), "sample 100 of the demonstration: time goes backwards");

  // The tool held along the direction of motion: e_n would be undefined.
  EXPECT_PATH_ERROR(Path::fit(straight_demo(500, 0.05, V(-2, 0, 0.1)), o),
                    "tool axis parallel to the motion at s = 0.0000 m");
  // A quarter circle with the axis fixed along x: parallel once the tangent turns to -x,
  // from theta = asin(0.97) on.
  const double r = 0.04;
  const auto quarter = demo_along([&](double th) { return V(0.4 + r * std::cos(th), r * std::sin(th), 0.2); },
                                  [](double) { return V(1, 0, 0); }, 0, kPi / 2, 3000);
  const std::string m = error_of([&] { Path::fit(quarter, o); });
  ASSERT_NE(m.find("tool axis parallel to the motion at s = "), std::string::npos) << m;
  const double s_reported = std::stod(m.substr(m.find("s = ") + 4));
  EXPECT_NEAR(s_reported, r * std::asin(0.97), 0.5e-3) << m;

  FitOptions closed = o;
  closed.closed = true;
  const auto three_quarters = demo_along([&](double th) { return V(0.4 + r * std::cos(th), r * std::sin(th), 0.2); },
                                         [](double) { return V(0, 0, 1); }, 0, 1.5 * kPi, 6000);
  const std::string gap = error_of([&] { Path::fit(three_quarters, closed); });
  ASSERT_NE(gap.find("closed path requested, but the demonstration ends "), std::string::npos) << gap;
  EXPECT_NEAR(std::stod(gap.substr(gap.find("ends ") + 5)), r * std::sqrt(2.0) * 1e3, 1.0) << gap;  // mm

  FitOptions bad = o;
  bad.smoothing_length = 1e-3;
  EXPECT_PATH_ERROR(Path::fit(straight_demo(500, 0.05), bad), "FitOptions: smoothing_length");
  bad = o;
  bad.table_step = 0;
  EXPECT_PATH_ERROR(Path::fit(straight_demo(500, 0.05), bad), "FitOptions: table_step");
  bad = o;
  bad.max_axis_tangent_cos = 1.5;
  EXPECT_PATH_ERROR(bad.validate(), "FitOptions: max_axis_tangent_cos");
}

}  // namespace
}  // namespace avf::path
