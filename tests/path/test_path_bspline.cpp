// The cubic B-spline behind a path (common/path/src/path_bspline.cpp): its arc length
// against an independent integration, and a table rebuilt from the spline.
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

// Found by fuzz_path_library (tests/fuzz): a path file whose spline has a control point
// at 5e306 (finite) has a speed that overflows to infinity; the adaptive arc-length
// integral could then never meet its tolerance and split 40 levels deep (2^40
// evaluations): path-server hung opening its library. Refused at once instead.
TEST(PathArcLength, ASpeedThatOverflowsIsRefusedPromptly) {
  Path::Spline sp;
  sp.knots = {0, 0, 0, 0, 1, 1, 1, 1};
  sp.control_positions = {V(0, 0, 0), V(0.01, 0, 0), V(0.02, 0, 5e306), V(0.03, 0, 0)};
  sp.control_axes.assign(4, V(0, 0, 1));
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW(Path::from_spline(sp, 0.03, false, 1e-3), PathError);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 5.0);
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

}  // namespace
}  // namespace avf::path
