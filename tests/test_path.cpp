// The reference path (common/include/avf/path/path.hpp): fits against analytic curves,
// the arc length against an independent integration, fits of noisy demonstrations with
// tremor and rests, projection on sharply curved paths, rejected demonstrations, and the
// path file. The allocation test is in test_path_alloc.cpp (it replaces operator new).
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

namespace avf::path {
namespace {

using V = Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const PathError& e) {
    return e.what();
  }
  return "<no PathError>";
}
#define EXPECT_PATH_ERROR(statement, text)                              \
  do {                                                                  \
    const std::string message_ = error_of([&] { statement; });          \
    EXPECT_NE(message_.find(text), std::string::npos) << message_;      \
  } while (0)

// A demonstration sampled at 1 kHz along curve(theta) for theta(i), i = 0..n.
template <class Curve, class Axis>
std::vector<DemoSample> demo_along(Curve curve, Axis axis, double theta0, double theta1, int n) {
  std::vector<DemoSample> d;
  for (int i = 0; i <= n; ++i) {
    const double th = theta0 + (theta1 - theta0) * i / n;
    d.push_back({i * 1e-3, curve(th), axis(th)});
  }
  return d;
}

void expect_orthonormal_right_handed(const Frame& f, double tol) {
  EXPECT_NEAR(f.e_t.norm(), 1.0, tol);
  EXPECT_NEAR(f.e_n.norm(), 1.0, tol);
  EXPECT_NEAR(f.e_b.norm(), 1.0, tol);
  EXPECT_NEAR(f.e_t.dot(f.e_n), 0.0, tol);
  EXPECT_LT((f.e_b - f.e_t.cross(f.e_n)).norm(), tol);
  Eigen::Matrix3d R;
  R << f.e_t, f.e_n, f.e_b;
  EXPECT_NEAR(R.determinant(), 1.0, tol);
}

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

// An independent B-spline evaluation (the recursive definition) and arc length (a
// polyline with Richardson extrapolation) against the path's quadrature and u(s).
double basis_recursive(const std::vector<double>& T, std::size_t i, int p, double u) {
  if (p == 0) return (T[i] <= u && u < T[i + 1]) ? 1.0 : 0.0;
  double v = 0;
  if (T[i + p] > T[i]) v += (u - T[i]) / (T[i + p] - T[i]) * basis_recursive(T, i, p - 1, u);
  if (T[i + p + 1] > T[i + 1]) v += (T[i + p + 1] - u) / (T[i + p + 1] - T[i + 1]) * basis_recursive(T, i + 1, p - 1, u);
  return v;
}

V spline_point(const Path::Spline& sp, double u) {
  const std::size_t n = sp.control_positions.size();
  u = std::min(u, std::nextafter(sp.knots[n], -1.0));
  V p = V::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (u < sp.knots[i] || u >= sp.knots[i + 4]) continue;
    p += basis_recursive(sp.knots, i, 3, u) * sp.control_positions[i];
  }
  return p;
}

double polyline_length(const Path::Spline& sp, double u0, double u1, int segments) {
  double len = 0;
  V prev = spline_point(sp, u0);
  for (int k = 1; k <= segments; ++k) {
    const V p = spline_point(sp, u0 + (u1 - u0) * k / segments);
    len += (p - prev).norm();
    prev = p;
  }
  return len;
}

double richardson_length(const Path::Spline& sp, double u0, double u1, int segments) {
  const double coarse = polyline_length(sp, u0, u1, segments);
  const double fine = polyline_length(sp, u0, u1, 2 * segments);
  return (4 * fine - coarse) / 3;  // the polyline's error is O(h^2)
}

TEST(PathArcLength, AgreesWithIndependentPolylineIntegration) {
  const double r = 0.02, c = 0.004;
  auto helix = [&](double th) { return V(r * std::cos(th), r * std::sin(th), c * th); };
  const int n = static_cast<int>(std::sqrt(r * r + c * c) * 3 * kPi / 5e-5);
  const Path path = Path::fit(demo_along(helix, [](double) { return V(0, 0.3, 1); }, 0, 3 * kPi, n), FitOptions{});
  const Path::Spline& sp = path.spline();
  const double u0 = sp.knots[3];
  const double u1 = sp.knots[sp.knots.size() - 4];
  const double L = richardson_length(sp, u0, u1, 20000);
  EXPECT_NEAR(path.length(), L, 1e-9 * L);
  // u(s): the arc length up to u_of_s[k] is k L / (m - 1).
  const std::size_t m = sp.u_of_s.size();
  ASSERT_GE(m, 10u);
  for (std::size_t k = 1; k + 1 < m; k += m / 7) {
    const double s = richardson_length(sp, u0, sp.u_of_s[k], 4000);
    EXPECT_NEAR(s, path.length() * static_cast<double>(k) / static_cast<double>(m - 1), 1e-9 * L) << k;
  }
  // The table's positions are the spline's at those u.
  for (std::size_t k = 0; k < m; k += m / 7) {
    const double s = path.length() * static_cast<double>(k) / static_cast<double>(m - 1);
    EXPECT_LT((path.position(s) - spline_point(sp, sp.u_of_s[k])).norm(), 1e-9);
  }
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

// ---- evaluation ------------------------------------------------------------------------

// A planar path from straight pieces and circular arcs, with its exact arc-length table
// (e_n the plane normal): the projection tests use it without any fit in between.
class Turtle {
 public:
  explicit Turtle(V origin) : origin_(origin) {}
  Turtle& line(double length) { return add(length, 0); }
  Turtle& arc(double radius, double angle) { return add(radius * std::abs(angle), (angle > 0 ? 1 : -1) / radius); }
  double length() const { return total_; }
  // Arc lengths where the curvature jumps (between pieces).
  std::vector<double> breaks() const {
    std::vector<double> b;
    for (std::size_t i = 1; i < pieces_.size(); ++i) b.push_back(pieces_[i].s0);
    return b;
  }
  // Within `d` of a curvature jump?
  bool near_break(double s, double d) const {
    for (double b : breaks()) {
      if (std::abs(s - b) < d) return true;
    }
    return false;
  }
  void at(double s, V& p, V& t) const {
    std::size_t i = 0;
    while (i + 1 < pieces_.size() && s > pieces_[i + 1].s0) ++i;
    const Piece& q = pieces_[i];
    const double ds = s - q.s0;
    const double h = q.heading + q.curvature * ds;
    if (q.curvature == 0) {
      p = q.start + ds * V(std::cos(q.heading), std::sin(q.heading), 0);
    } else {
      p = q.start + V(std::sin(h) - std::sin(q.heading), std::cos(q.heading) - std::cos(h), 0) / q.curvature;
    }
    t = V(std::cos(h), std::sin(h), 0);
  }
  // The inward normal (toward the centre of a left turn).
  static V left(const V& t) { return V(-t.y(), t.x(), 0); }
  Path table(double step, bool closed) const {
    const std::size_t n = static_cast<std::size_t>(std::round(total_ / step));
    std::vector<Path::Sample> samples(n + 1);
    for (std::size_t k = 0; k <= n; ++k) {
      const double s = k == n ? total_ : total_ * static_cast<double>(k) / static_cast<double>(n);
      V p, t;
      at(s, p, t);
      samples[k] = {s, p, t, V(0, 0, 1)};
    }
    if (closed) {
      samples[n] = samples[0];
      samples[n].s = total_;
    }
    return Path::from_samples(std::move(samples), closed);
  }

 private:
  struct Piece {
    double s0, curvature, heading;
    V start;
  };
  Turtle& add(double length, double curvature) {
    pieces_.push_back({total_, curvature, heading_, position_});
    V p, t;
    total_ += length;
    at(total_, p, t);
    position_ = p;
    heading_ += curvature * length;
    return *this;
  }
  V origin_, position_ = origin_;
  double heading_ = 0, total_ = 0;
  std::vector<Piece> pieces_;
};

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

// A V: two 40 mm legs 30 degrees apart joined by an arc of 2 mm radius.
Turtle v_shape() {
  Turtle t(V(0.4, 0.0, 0.2));
  t.line(0.04).arc(0.002, 5 * kPi / 6).line(0.04);
  return t;
}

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

// ---- path file -------------------------------------------------------------------------

Path helix_path() {
  auto helix = [](double th) { return V(0.45 + 0.03 * std::cos(th), 0.03 * std::sin(th), 0.1 + 0.005 * th); };
  auto axis = [](double th) { return V(0.3 * std::sin(th / 3), 0.2 * std::cos(th / 2), 1.0); };
  return Path::fit(demo_along(helix, axis, 0, 4 * kPi, 9000), FitOptions{});
}

TEST(PathJson, RoundTripEvaluatesBitwiseEqual) {
  const Path path = helix_path();
  const std::string text = path.to_json().dump();
  const Path back = Path::from_json(nlohmann::json::parse(text));
  ASSERT_EQ(back.samples().size(), path.samples().size());
  EXPECT_EQ(back.length(), path.length());
  EXPECT_EQ(back.table_step(), path.table_step());
  EXPECT_EQ(back.closed(), path.closed());
  EXPECT_EQ(back.spline().knots, path.spline().knots);
  EXPECT_EQ(back.spline().u_of_s, path.spline().u_of_s);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> s_of(-0.01, path.length() + 0.01);
  Frame a, b;
  for (int i = 0; i < 5000; ++i) {
    const double s = s_of(rng);
    path.evaluate(s, a);
    back.evaluate(s, b);
    ASSERT_EQ(a.position, b.position) << s;  // bitwise
    ASSERT_EQ(a.e_t, b.e_t);
    ASSERT_EQ(a.e_n, b.e_n);
    ASSERT_EQ(a.e_b, b.e_b);
    const V x = a.position + V(1e-3, -2e-3, 0.5e-3);
    ASSERT_EQ(path.project_local(x, s, 0.01), back.project_local(x, s, 0.01));
  }
  EXPECT_EQ(back.to_json().dump(), text);
}

TEST(PathJson, TableWithoutSplineRoundTrips) {
  const Path path = v_shape().table(2e-4, false);
  const nlohmann::json j = path.to_json();
  EXPECT_TRUE(j["spline"].is_null());
  const Path back = Path::from_json(nlohmann::json::parse(j.dump()));
  Frame a, b;
  for (int k = 0; k <= 100; ++k) {
    path.evaluate(path.length() * k / 100.0, a);
    back.evaluate(path.length() * k / 100.0, b);
    EXPECT_EQ(a.position, b.position);
  }
}

TEST(PathJson, MalformedFilesAreRejectedWithTheReason) {
  const nlohmann::json good = helix_path().to_json();
  auto expect_rejected = [&](auto edit, const std::string& text) {
    nlohmann::json j = good;
    edit(j);
    const std::string m = error_of([&] { Path::from_json(j); });
    EXPECT_EQ(m.rfind("path file: ", 0), 0u) << m;
    EXPECT_NE(m.find(text), std::string::npos) << m;
  };
  using J = nlohmann::json;
  expect_rejected([](J& j) { j.erase("table"); }, "missing key 'table'");
  expect_rejected([](J& j) { j["table"].erase("e_n"); }, "missing key 'table.e_n'");
  expect_rejected([](J& j) { j.erase("length"); }, "missing key 'length'");
  expect_rejected([](J& j) { j["spline"].erase("knots"); }, "missing key 'spline.knots'");
  expect_rejected([](J& j) { j["version"] = 2; }, "unsupported format version 2");
  expect_rejected([](J& j) { j["format"] = "csv"; }, "'format' must be \"avf-path\"");
  expect_rejected([](J& j) { j["table"]["position"].erase(j["table"]["position"].size() - 1); }, "table arrays differ in size");
  expect_rejected([](J& j) { j["table"]["e_t"][4] = J::array({1.0, 0.0}); }, "table.e_t[4] must be an array of 3 numbers");
  expect_rejected([](J& j) { j["table"]["s"][3] = std::nan(""); }, "table.s[3] is not finite");
  expect_rejected([](J& j) { j["table"]["position"][7][1] = nullptr; }, "table.position[7][1] must be a number");
  expect_rejected([](J& j) { j["spline"]["knots"][9] = std::numeric_limits<double>::infinity(); }, "spline.knots[9] is not finite");
  expect_rejected([](J& j) {
    for (auto& x : j["table"]["e_n"][5]) x = x.get<double>() * 1.01;
  }, "table sample 5: e_n is not a unit vector");
  expect_rejected([](J& j) {
    V t(j["table"]["e_t"][6][0].get<double>(), j["table"]["e_t"][6][1].get<double>(), j["table"]["e_t"][6][2].get<double>());
    V n(j["table"]["e_n"][6][0].get<double>(), j["table"]["e_n"][6][1].get<double>(), j["table"]["e_n"][6][2].get<double>());
    n = (n + 0.01 * t).normalized();
    j["table"]["e_n"][6] = J::array({n.x(), n.y(), n.z()});
  }, "table sample 6: e_t and e_n are not orthogonal");
  expect_rejected([](J& j) { j["table"]["s"][4] = j["table"]["s"][3]; }, "table sample 4: s = ");
  expect_rejected([](J& j) { j["table"]["s"][3] = j["table"]["s"][3].get<double>() + 3e-5; }, "samples are not equally spaced");
  expect_rejected([](J& j) { j["length"] = j["length"].get<double>() * 1.001; }, "does not match the table");
  expect_rejected([](J& j) { j["table_step"] = 1e-4; }, "table_step");
  expect_rejected([](J& j) { j["spline"]["knots"].erase(j["spline"]["knots"].size() - 1); }, "knots need");
  expect_rejected([](J& j) { j["spline"]["degree"] = 2; }, "only cubic B-splines");
  expect_rejected([](J& j) { j["spline"]["control_positions"][10][2] = j["spline"]["control_positions"][10][2].get<double>() + 2e-3; },
                  "spline: its arc length");
  expect_rejected([](J& j) { j["closed"] = "yes"; }, "closed must be true or false");
  EXPECT_EQ(error_of([] { Path::from_json(nlohmann::json::array()); }), "path file: the file does not hold a JSON object");
}

// ---- other builders --------------------------------------------------------------------

TEST(PathFromSpline, RebuildsTheTableAtAnotherStep) {
  const Path path = helix_path();
  const Path coarse = Path::from_spline(path.spline(), path.length(), false, 1e-3);
  EXPECT_NEAR(coarse.table_step(), 1e-3, 1e-5);
  EXPECT_NEAR(coarse.length(), path.length(), 1e-12);
  Frame a, b;
  for (int k = 0; k <= 500; ++k) {
    const double s = path.length() * k / 500.0;
    path.evaluate(s, a);
    coarse.evaluate(s, b);
    EXPECT_LT((a.position - b.position).norm(), 1e-9);  // Hermite at 1 mm on a 30 mm helix
    EXPECT_LT((a.e_n - b.e_n).norm(), 5e-4);  // interpolated over 1 mm instead of 0.2 mm
  }
  EXPECT_PATH_ERROR(Path::from_spline(path.spline(), path.length() * 1.01, false, 1e-3), "differs from the stated length");
  Path::Spline wrong = path.spline();
  wrong.u_of_s[3] += 1e-3;
  EXPECT_PATH_ERROR(Path::from_spline(wrong, path.length(), false, 1e-3), "u_of_s[3]");
  EXPECT_PATH_ERROR(Path::from_spline(path.spline(), path.length(), true, 1e-3), "marked closed but its ends do not meet");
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
