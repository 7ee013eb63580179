#include "avf/fixture/corridor.hpp"

#include <algorithm>
#include <cmath>

namespace avf::fixture {

double dead_zone(double abs_deviation, double delta) {
  return abs_deviation > delta ? abs_deviation - delta : 0.0;
}

double damping_activation(double abs_deviation, double delta, double alpha) {
  if (abs_deviation > delta) return 1.0;
  const double band = alpha * delta;
  const double start = delta - band;  // (1 - alpha) delta
  if (abs_deviation < start) return 0.0;
  if (band <= 0.0) return 1.0;  // alpha = 0 and |x| == delta: on the boundary
  return (abs_deviation - start) / band;
}

namespace {

double sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

Eigen::Vector2d rectangular(const CorridorGains& g, const Eigen::Vector2d& dev,
                            const Eigen::Vector2d& rate, const Eigen::Vector2d& delta) {
  const double k[2] = {g.k_n, g.k_b};
  const double d[2] = {g.d_n, g.d_b};
  Eigen::Vector2d f;
  for (int i = 0; i < 2; ++i) {
    const double a = std::abs(dev[i]);
    f[i] = -sign(dev[i]) * k[i] * dead_zone(a, delta[i]) -
           d[i] * damping_activation(a, delta[i], g.alpha) * rate[i];
  }
  return f;
}

// Spring along the penetration vector p (from the boundary point to the tool) with the
// anisotropic stiffness, and damping along the outward unit normal u with the
// direction's damping u' D u, activated over the band of the normalised distance.
Eigen::Vector2d shaped(const CorridorGains& g, const Eigen::Vector2d& p,
                       const Eigen::Vector2d& u, double activation, const Eigen::Vector2d& rate) {
  const Eigen::Vector2d spring(-g.k_n * p[0], -g.k_b * p[1]);
  const double d_u = g.d_n * u[0] * u[0] + g.d_b * u[1] * u[1];
  return spring - activation * d_u * u.dot(rate) * u;
}

Eigen::Vector2d elliptical(const CorridorGains& g, const Eigen::Vector2d& dev,
                           const Eigen::Vector2d& rate, const Eigen::Vector2d& delta) {
  const Eigen::Vector2d q(dev[0] / delta[0], dev[1] / delta[1]);
  const double r = q.norm();  // 1 on the boundary
  if (r == 0.0) return Eigen::Vector2d::Zero();
  // Penetration along the ray: dev - dev / r (zero inside).
  const Eigen::Vector2d p = r > 1.0 ? Eigen::Vector2d(dev * (1.0 - 1.0 / r)) : Eigen::Vector2d::Zero();
  // Outward normal of the level set through dev: gradient of r^2.
  Eigen::Vector2d u(dev[0] / (delta[0] * delta[0]), dev[1] / (delta[1] * delta[1]));
  u.normalize();
  // On an axis r = |dev_i| / delta_i, so this is the paper's activation there.
  return shaped(g, p, u, damping_activation(r, 1.0, g.alpha), rate);
}

Eigen::Vector2d stadium(const CorridorGains& g, const Eigen::Vector2d& dev,
                        const Eigen::Vector2d& rate, const Eigen::Vector2d& delta) {
  // The long axis carries the segment; the short half-width is the radius.
  const int lng = delta[0] >= delta[1] ? 0 : 1;
  const int sht = 1 - lng;
  const double radius = delta[sht];
  const double half = delta[lng] - radius;
  Eigen::Vector2d nearest = Eigen::Vector2d::Zero();
  nearest[lng] = std::clamp(dev[lng], -half, half);
  const Eigen::Vector2d v = dev - nearest;
  const double dist = v.norm();
  if (dist == 0.0) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d u = v / dist;
  const Eigen::Vector2d p = dist > radius ? Eigen::Vector2d(u * (dist - radius)) : Eigen::Vector2d::Zero();
  // Band width: alpha times the half-width in the direction of the boundary point, so
  // it is alpha*delta_long at the rounded ends and alpha*delta_short along the sides;
  // measured from the boundary inward.
  const double reach = std::abs(nearest[lng]) / (half > 0 ? half : 1.0);  // 0 mid-side .. 1 at the cap
  const double width = radius + (delta[lng] - radius) * reach;
  const double depth = dist - radius;  // > 0 outside
  return shaped(g, p, u, damping_activation(width + depth, width, g.alpha), rate);
}

}  // namespace

Eigen::Vector2d corridor_force(const CorridorGains& g, const Eigen::Vector2d& dev,
                               const Eigen::Vector2d& rate, const Eigen::Vector2d& delta) {
  switch (g.shape) {
    case CorridorShape::kElliptical: return elliptical(g, dev, rate, delta);
    case CorridorShape::kStadium: return stadium(g, dev, rate, delta);
    case CorridorShape::kRectangular: break;
  }
  return rectangular(g, dev, rate, delta);
}

Eigen::Vector2d containing_scale(CorridorShape shape, const Eigen::Vector2d& dev,
                                 const Eigen::Vector2d& nominal) {
  const Eigen::Vector2d a(std::abs(dev[0]) / nominal[0], std::abs(dev[1]) / nominal[1]);
  switch (shape) {
    case CorridorShape::kRectangular: return a;
    case CorridorShape::kElliptical: {
      const double r = a.norm();
      return {r, r};
    }
    case CorridorShape::kStadium: {
      // Smallest uniform scale s with dist(dev, segment(s)) <= s * radius. The
      // distance is piecewise: along the sides it is |dev_short|, at the caps the
      // Euclidean distance to the segment end; solve each and take the valid one.
      const int lng = nominal[0] >= nominal[1] ? 0 : 1;
      const int sht = 1 - lng;
      const double rad = nominal[sht], half = nominal[lng] - nominal[sht];
      const double x = std::abs(dev[lng]), y = std::abs(dev[sht]);
      const double s_side = y / rad;  // valid if x <= s * half
      if (x <= s_side * half || half == 0.0) {
        if (half == 0.0) {
          const double r = std::hypot(x, y) / rad;
          return {r, r};
        }
        return {s_side, s_side};
      }
      // (x - s h)^2 + y^2 = (s r)^2  ->  (r^2 - h^2) s^2 + 2 x h s - (x^2 + y^2) = 0
      const double A = rad * rad - half * half, B = 2 * x * half, C = -(x * x + y * y);
      double s;
      if (std::abs(A) < 1e-30) {
        s = -C / B;
      } else {
        const double disc = std::sqrt(std::max(0.0, B * B - 4 * A * C));
        s = (-B + disc) / (2 * A);
        if (s < 0) s = (-B - disc) / (2 * A);
      }
      return {s, s};
    }
  }
  return a;
}

}  // namespace avf::fixture
