// Helpers shared by the tests of avf_path: the error text of a PathError, analytic
// demonstrations, frame checks and a fitted helix.
#pragma once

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

namespace avf::path::test {

using V = Eigen::Vector3d;
inline constexpr double kPi = 3.14159265358979323846;

template <class F>
inline std::string error_of(F&& f) {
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

inline void expect_orthonormal_right_handed(const Frame& f, double tol) {
  EXPECT_NEAR(f.e_t.norm(), 1.0, tol);
  EXPECT_NEAR(f.e_n.norm(), 1.0, tol);
  EXPECT_NEAR(f.e_b.norm(), 1.0, tol);
  EXPECT_NEAR(f.e_t.dot(f.e_n), 0.0, tol);
  EXPECT_LT((f.e_b - f.e_t.cross(f.e_n)).norm(), tol);
  Eigen::Matrix3d R;
  R << f.e_t, f.e_n, f.e_b;
  EXPECT_NEAR(R.determinant(), 1.0, tol);
}

inline Path helix_path() {
  auto helix = [](double th) { return V(0.45 + 0.03 * std::cos(th), 0.03 * std::sin(th), 0.1 + 0.005 * th); };
  auto axis = [](double th) { return V(0.3 * std::sin(th / 3), 0.2 * std::cos(th / 2), 1.0); };
  return Path::fit(demo_along(helix, axis, 0, 4 * kPi, 9000), FitOptions{});
}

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

// A V: two 40 mm legs 30 degrees apart joined by an arc of 2 mm radius.
inline Turtle v_shape() {
  Turtle t(V(0.4, 0.0, 0.2));
  t.line(0.04).arc(0.002, 5 * kPi / 6).line(0.04);
  return t;
}

}  // namespace avf::path::test
