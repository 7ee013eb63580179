// The runtime half of avf::path::Path: the arc-length table, evaluation and projection
// (allocation-free, used at 1 kHz), and the builders from a spline or a table.
// The fit is in path_fit.cpp, the path file in path_json.cpp, the spline in path_bspline.
#include "avf/path/path.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "path_bspline.hpp"

namespace avf::path {

namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

// More table samples than this is a wrong table_step, not a path (10^7 samples ~ 800 MB).
constexpr double kMaxTableIntervals = 1e7;
// from_spline accepts a spline whose axis is within about 0.8 degrees of the tangent:
// such a spline was accepted by a fit (at its own table samples) and must load; only an
// axis parallel to the tangent, where e_n is undefined, is refused.
constexpr double kLenientAxisCos = 0.9999;
// Tolerances of a table read from a file or a message.
constexpr double kUnitTolerance = 1e-6;

// Cubic Hermite basis on [0, 1] and its first two derivatives.
struct Hermite {
  double h00, h10, h01, h11;
  explicit Hermite(double t) {
    const double t2 = t * t, t3 = t2 * t;
    h00 = 2 * t3 - 3 * t2 + 1;
    h10 = t3 - 2 * t2 + t;
    h01 = -2 * t3 + 3 * t2;
    h11 = t3 - t2;
  }
  static Hermite derivative(double t) {
    Hermite h(0);
    h.h00 = 6 * t * t - 6 * t;
    h.h10 = 3 * t * t - 4 * t + 1;
    h.h01 = -6 * t * t + 6 * t;
    h.h11 = 3 * t * t - 2 * t;
    return h;
  }
  static Hermite second(double t) {
    Hermite h(0);
    h.h00 = 12 * t - 6;
    h.h10 = 6 * t - 4;
    h.h01 = -12 * t + 6;
    h.h11 = 6 * t - 2;
    return h;
  }
  Eigen::Vector3d apply(const Eigen::Vector3d& p0, const Eigen::Vector3d& m0,
                        const Eigen::Vector3d& p1, const Eigen::Vector3d& m1) const {
    return h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
  }
};

}  // namespace

// ---- domain and evaluation -----------------------------------------------------------

double Path::normalise(double s) const {
  if (samples_.empty() || std::isnan(s)) return 0.0;
  if (!closed_) return std::clamp(s, 0.0, length_);
  if (!std::isfinite(s)) return 0.0;
  double r = std::fmod(s, length_);
  if (r < 0) r += length_;
  if (r >= length_) r = 0.0;  // r + length_ rounded up to length_
  return r;
}

const Path::Sample& Path::sample_wrapped(long j) const {
  const long n = static_cast<long>(samples_.size()) - 1;
  if (closed_) {
    j %= n;
    if (j < 0) j += n;
  } else {
    j = std::clamp(j, 0L, n);
  }
  return samples_[static_cast<std::size_t>(j)];
}

void Path::evaluate(double s, Frame& out) const {
  if (samples_.empty()) {
    out = Frame{};
    return;
  }
  s = normalise(s);
  const std::size_t n = samples_.size() - 1;
  const double x = s * inv_step_;
  std::size_t i = static_cast<std::size_t>(x);
  if (i >= n) i = n - 1;
  const double tau = std::clamp(x - static_cast<double>(i), 0.0, 1.0);
  const Sample& a = samples_[i];
  const Sample& b = samples_[i + 1];

  // Position: cubic Hermite with the unit tangents scaled by the step (d phi/ds = e_t).
  out.position = Hermite(tau).apply(a.position, table_step_ * a.e_t, b.position, table_step_ * b.e_t);

  // Frame: linear interpolation, then Gram-Schmidt.
  out.e_t = (1.0 - tau) * a.e_t + tau * b.e_t;
  const double t_norm = out.e_t.norm();
  // Adjacent tangents are never opposite on a valid table; keep a's if they were.
  if (t_norm > 1e-12) out.e_t /= t_norm; else out.e_t = a.e_t;
  out.e_n = (1.0 - tau) * a.e_n + tau * b.e_n;
  out.e_n -= out.e_n.dot(out.e_t) * out.e_t;
  double n_norm = out.e_n.norm();
  if (!(n_norm > 1e-9)) {
    // Degenerate interpolated normal (cannot happen on a table built by fit, which keeps
    // the axis away from the tangent): fall back to the previous sample's normal,
    // projected; and if even that is parallel, to any unit vector orthogonal to e_t.
    out.e_n = a.e_n - a.e_n.dot(out.e_t) * out.e_t;
    n_norm = out.e_n.norm();
    if (!(n_norm > 1e-9)) {
      out.e_n = out.e_t.unitOrthogonal();
      n_norm = 1.0;
    }
  }
  out.e_n /= n_norm;
  out.e_b = out.e_t.cross(out.e_n);
}

Eigen::Vector3d Path::position(double s) const {
  if (samples_.empty()) return Eigen::Vector3d::Zero();
  s = normalise(s);
  const std::size_t n = samples_.size() - 1;
  const double x = s * inv_step_;
  std::size_t i = static_cast<std::size_t>(x);
  if (i >= n) i = n - 1;
  const double tau = std::clamp(x - static_cast<double>(i), 0.0, 1.0);
  const Sample& a = samples_[i];
  const Sample& b = samples_[i + 1];
  return Hermite(tau).apply(a.position, table_step_ * a.e_t, b.position, table_step_ * b.e_t);
}

// ---- projection ----------------------------------------------------------------------

void Path::closest_on_segment(long j, const Eigen::Vector3d& x, double& tau, double& d2) const {
  const Sample& a = sample_wrapped(j);
  const Sample& b = sample_wrapped(j + 1);
  const Eigen::Vector3d m0 = table_step_ * a.e_t;
  const Eigen::Vector3d m1 = table_step_ * b.e_t;
  const double d0 = (a.position - x).squaredNorm();
  const double d1 = (b.position - x).squaredNorm();
  tau = d0 <= d1 ? 0.0 : 1.0;
  d2 = std::min(d0, d1);
  // g(t) = (H(t) - x) . H'(t) is half the derivative of the squared distance; an interior
  // minimum needs g(0) < 0 < g(1). The Hermite end tangents are m0 and m1.
  const double g0 = (a.position - x).dot(m0);
  const double g1 = (b.position - x).dot(m1);
  if (!(g0 < 0 && g1 > 0)) return;
  double lo = 0, hi = 1;
  double t = g0 / (g0 - g1);  // secant start
  for (int it = 0; it < 60; ++it) {
    const Eigen::Vector3d r = Hermite(t).apply(a.position, m0, b.position, m1) - x;
    const Eigen::Vector3d dh = Hermite::derivative(t).apply(a.position, m0, b.position, m1);
    const Eigen::Vector3d ddh = Hermite::second(t).apply(a.position, m0, b.position, m1);
    const double g = r.dot(dh);
    (g < 0 ? lo : hi) = t;
    const double gp = dh.squaredNorm() + r.dot(ddh);
    double next = gp > 0 ? t - g / gp : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket
    const bool done = std::abs(next - t) < 1e-14 || hi - lo < 1e-14;
    t = next;
    if (done) break;
  }
  const double dt = (Hermite(t).apply(a.position, m0, b.position, m1) - x).squaredNorm();
  if (dt < d2) {
    d2 = dt;
    tau = t;
  }
}

double Path::refine_near(long j, long lo, long hi, const Eigen::Vector3d& x) const {
  double best_s = static_cast<double>(j) * table_step_;
  double best_d2 = (sample_wrapped(j).position - x).squaredNorm();
  for (long seg = j - 1; seg <= j; ++seg) {
    if (seg < lo || seg + 1 > hi) continue;
    double tau, d2;
    closest_on_segment(seg, x, tau, d2);
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = (static_cast<double>(seg) + tau) * table_step_;
    }
  }
  return best_s;
}

double Path::project_local(const Eigen::Vector3d& x, double s_guess, double window) const {
  if (samples_.empty()) return 0.0;
  const double s0 = normalise(s_guess);
  if (!x.allFinite()) return s0;
  const long n = static_cast<long>(samples_.size()) - 1;
  const double w = (std::isfinite(window) && window > 0) ? window : 0.0;
  const double w_samples = std::min(std::ceil(w * inv_step_), static_cast<double>(n));
  const long wi = std::max(1L, static_cast<long>(w_samples));
  const long k0 = std::clamp(std::lround(s0 * inv_step_), 0L, n);
  // Unwrapped sample indices the search may visit: the window plus one sample, since k0
  // is only the sample nearest s0; the result is clamped to the window exactly below.
  long lo, hi;
  if (closed_) {
    lo = 2 * (wi + 1) >= n ? k0 - n / 2 : k0 - wi - 1;
    hi = 2 * (wi + 1) >= n ? lo + n : k0 + wi + 1;
  } else {
    lo = std::max(0L, k0 - wi - 1);
    hi = std::min(n, k0 + wi + 1);
  }
  auto dist2 = [&](long j) { return (sample_wrapped(j).position - x).squaredNorm(); };
  // Descend from the guess to the first local minimum of the distance over the table.
  long j = k0;
  double dj = dist2(j);
  int direction = 0;
  if (j < hi && dist2(j + 1) < dj) direction = 1;
  else if (j > lo && dist2(j - 1) < dj) direction = -1;
  if (direction != 0) {
    while (j + direction >= lo && j + direction <= hi) {
      const double dn = dist2(j + direction);
      if (!(dn < dj)) break;
      j += direction;
      dj = dn;
    }
  }
  const double s = refine_near(j, lo, hi, x);
  return normalise(std::clamp(s, s0 - w, s0 + w));
}

double Path::project_global(const Eigen::Vector3d& x) const {
  if (samples_.empty() || !x.allFinite()) return 0.0;
  const long n = static_cast<long>(samples_.size()) - 1;
  const long best = nearest_sample(x);
  const long lo = closed_ ? best - 1 : 0;
  const long hi = closed_ ? best + 1 : n;
  return normalise(refine_near(best, lo, hi, x));
}

long Path::nearest_sample(const Eigen::Vector3d& x) const {
  if (sphere_tree_.empty() || !x.allFinite()) return 0;
  // Depth first, the nearer child first, so that the best distance falls fast and most
  // spheres are pruned by their lower bound |x - centre| - radius.
  std::int32_t stack[kSphereStack];
  int top = 0;
  stack[top++] = 0;
  long best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  auto lower_bound = [&](const Sphere& q) { return (q.centre - x).norm() - q.radius; };
  while (top > 0) {
    const Sphere& q = sphere_tree_[static_cast<std::size_t>(stack[--top])];
    const double bound = lower_bound(q);
    // Not pruned when it could hold a sample as near as the best: ties go to the lower
    // index, whichever sphere is searched first.
    if (bound > 0 && bound * bound > best_d2) continue;
    if (q.left < 0) {
      for (long j = q.first; j <= q.last; ++j) {
        const double d2 = (samples_[static_cast<std::size_t>(j)].position - x).squaredNorm();
        if (d2 < best_d2 || (d2 == best_d2 && j < best)) {
          best_d2 = d2;
          best = j;
        }
      }
      continue;
    }
    const std::int32_t a = q.left, b = q.right;
    const bool a_nearer = lower_bound(sphere_tree_[static_cast<std::size_t>(a)]) <=
                          lower_bound(sphere_tree_[static_cast<std::size_t>(b)]);
    stack[top++] = a_nearer ? b : a;  // popped last
    stack[top++] = a_nearer ? a : b;
  }
  return best;
}

void Path::build_sphere_tree() {
  sphere_tree_.clear();
  if (samples_.empty()) return;
  const long n = static_cast<long>(samples_.size()) - 1;
  const long last = closed_ && n > 0 ? n - 1 : n;  // distinct samples 0..last
  sphere_tree_.reserve(2 * static_cast<std::size_t>(last / kSphereLeaf + 1));
  build_spheres(0, static_cast<std::int32_t>(last));
}

std::int32_t Path::build_spheres(std::int32_t first, std::int32_t last) {
  const auto at = [&](std::int32_t j) -> const Eigen::Vector3d& {
    return samples_[static_cast<std::size_t>(j)].position;
  };
  Eigen::Vector3d lo = at(first), hi = at(first);
  for (std::int32_t j = first + 1; j <= last; ++j) {
    lo = lo.cwiseMin(at(j));
    hi = hi.cwiseMax(at(j));
  }
  Sphere q;
  q.centre = 0.5 * (lo + hi);
  double r2 = 0;
  for (std::int32_t j = first; j <= last; ++j) r2 = std::max(r2, (at(j) - q.centre).squaredNorm());
  // A relative margin far above the rounding of |x - centre| (a few 1e-16) and 1 pm: the
  // bound never exceeds the true distance of a sample inside.
  q.radius = std::sqrt(r2) * (1.0 + 1e-9) + 1e-12;
  q.first = first;
  q.last = last;
  const auto index = static_cast<std::int32_t>(sphere_tree_.size());
  sphere_tree_.push_back(q);
  if (last - first + 1 > kSphereLeaf) {
    const std::int32_t mid = first + (last - first) / 2;
    const std::int32_t left = build_spheres(first, mid);
    const std::int32_t right = build_spheres(mid + 1, last);
    sphere_tree_[static_cast<std::size_t>(index)].left = left;
    sphere_tree_[static_cast<std::size_t>(index)].right = right;
  }
  return index;
}

// ---- builders ------------------------------------------------------------------------

Path Path::sample_spline(Spline spline, bool closed, double table_step, double max_axis_tangent_cos) {
  if (!(table_step > 0) || !std::isfinite(table_step)) {
    throw PathError(fmt("table_step must be positive and finite (got %g m)", table_step));
  }
  Path path;
  {
    const detail::Curve curve(spline);
    const detail::ArcLength arc(curve);
    const double L = arc.length();
    if (!(L > 0) || !std::isfinite(L)) throw PathError(fmt("the curve has no length (%g m)", L));
    const double intervals = std::max(1.0, std::round(L / table_step));
    if (intervals > kMaxTableIntervals) {
      throw PathError(fmt("table_step %g m gives %.0f table samples for a %.3f m path, more than "
                          "10^7: use a larger table_step", table_step, intervals, L));
    }
    const std::size_t n = static_cast<std::size_t>(intervals);
    const double mean_speed = L / (curve.u_end() - curve.u_begin());
    path.samples_.resize(n + 1);
    detail::ArcLength::Cursor cursor;
    for (std::size_t k = 0; k <= n; ++k) {
      const double s = k == n ? L : L * static_cast<double>(k) / static_cast<double>(n);
      const double u = arc.u_at(s, cursor);
      Eigen::Vector3d p, d, a;
      curve.evaluate(u, &p, &d, &a);
      const double speed = d.norm();
      if (!(speed > 1e-9 * mean_speed)) {
        throw PathError(fmt("the curve stops (zero speed, no tangent) near s = %.4f m", s));
      }
      const Eigen::Vector3d e_t = d / speed;
      const double a_norm = a.norm();
      if (max_axis_tangent_cos <= 1.0) {
        if (!(a_norm > 1e-6)) {
          throw PathError(fmt("the fitted tool axis vanishes near s = %.4f m: the recorded axis "
                              "turns by about 180 degrees within one control span", s));
        }
        const double c = std::abs(a.dot(e_t)) / a_norm;
        if (c > max_axis_tangent_cos) {
          throw PathError(fmt("tool axis parallel to the motion at s = %.4f m (|axis . tangent| = "
                              "%.4f, at most %.4f allowed): the normal e_n is undefined there; tilt "
                              "the tool away from the direction of motion", s, c, max_axis_tangent_cos));
        }
      }
      Eigen::Vector3d e_n = a - a.dot(e_t) * e_t;
      double nn = e_n.norm();
      if (!(nn > 1e-9 * std::max(a_norm, 1e-300))) {
        // Only with the check off (first fitting pass): any continuous normal will do.
        e_n = k > 0 ? Eigen::Vector3d(path.samples_[k - 1].e_n - path.samples_[k - 1].e_n.dot(e_t) * e_t)
                    : e_t.unitOrthogonal();
        nn = e_n.norm();
        if (!(nn > 1e-9)) {
          e_n = e_t.unitOrthogonal();
          nn = 1.0;
        }
      }
      path.samples_[k] = Sample{s, p, e_t, e_n / nn};
    }
    if (closed) {  // exact wrap: s = L is s = 0
      path.samples_[n] = path.samples_[0];
      path.samples_[n].s = L;
    }
    // u at equally spaced s, one entry per knot span + 1 (fits the Path message).
    const std::size_t m = std::max<std::size_t>(2, spline.control_positions.size() - 2);
    spline.u_of_s.assign(m, 0.0);
    detail::ArcLength::Cursor c2;
    for (std::size_t k = 0; k < m; ++k) {
      spline.u_of_s[k] = arc.u_at(L * static_cast<double>(k) / static_cast<double>(m - 1), c2);
    }
    spline.u_of_s.front() = curve.u_begin();
    spline.u_of_s.back() = curve.u_end();
    path.length_ = L;
    path.table_step_ = L / static_cast<double>(n);
    path.inv_step_ = static_cast<double>(n) / L;
    path.closed_ = closed;
  }
  path.spline_ = std::move(spline);
  path.build_sphere_tree();
  return path;
}

Path Path::from_spline(const Spline& spline, double length, bool closed, double table_step) {
  detail::check_spline(spline, closed);
  if (!(length > 0) || !std::isfinite(length)) {
    throw PathError(fmt("spline: the stated length must be positive and finite (got %g m)", length));
  }
  detail::check_arc_length(spline, length);
  return sample_spline(spline, closed, table_step, kLenientAxisCos);
}

Path Path::from_samples(std::vector<Sample> samples, bool closed) {
  if (samples.size() < 2) {
    throw PathError("table has " + std::to_string(samples.size()) + " samples, at least 2 are needed");
  }
  if (static_cast<double>(samples.size() - 1) > kMaxTableIntervals) {
    throw PathError("table has " + std::to_string(samples.size()) + " samples, more than 10^7 + 1");
  }
  const std::size_t n = samples.size() - 1;
  auto where = [](std::size_t k) { return "table sample " + std::to_string(k) + ": "; };
  for (std::size_t k = 0; k <= n; ++k) {
    const Sample& q = samples[k];
    if (!std::isfinite(q.s)) throw PathError(where(k) + "s is not finite");
    if (!q.position.allFinite()) throw PathError(where(k) + "position is not finite");
    if (!q.e_t.allFinite()) throw PathError(where(k) + "e_t is not finite");
    if (!q.e_n.allFinite()) throw PathError(where(k) + "e_n is not finite");
  }
  const double L = samples[n].s;
  if (!(L > 0)) throw PathError(fmt("table: the last sample's s (the length) must be positive, got %g m", L));
  if (std::abs(samples[0].s) > 1e-12 * L) throw PathError(fmt("table: the first sample must be at s = 0, got %g m", samples[0].s));
  const double step = L / static_cast<double>(n);
  for (std::size_t k = 0; k <= n; ++k) {
    const Sample& q = samples[k];
    if (k > 0 && !(q.s > samples[k - 1].s)) {
      throw PathError(where(k) + fmt("s = %.9g m does not increase (previous %.9g m)", q.s, samples[k - 1].s));
    }
    const double expected = L * static_cast<double>(k) / static_cast<double>(n);
    if (std::abs(q.s - expected) > 1e-6 * step) {
      throw PathError(where(k) + fmt("samples are not equally spaced: s = %.9g m, expected %.9g m", q.s, expected));
    }
    const double t_norm = q.e_t.norm();
    const double n_norm = q.e_n.norm();
    if (std::abs(t_norm - 1.0) > kUnitTolerance) throw PathError(where(k) + fmt("e_t is not a unit vector (|e_t| = %.9g)", t_norm));
    if (std::abs(n_norm - 1.0) > kUnitTolerance) throw PathError(where(k) + fmt("e_n is not a unit vector (|e_n| = %.9g)", n_norm));
    const double dot = q.e_t.dot(q.e_n);
    if (std::abs(dot) > kUnitTolerance) throw PathError(where(k) + fmt("e_t and e_n are not orthogonal (e_t . e_n = %.3g)", dot));
    if (k > 0) {
      const Eigen::Vector3d chord = q.position - samples[k - 1].position;
      const double c = chord.norm();
      if (c > step * (1.0 + 1e-6) + 1e-12) {
        throw PathError(where(k) + fmt("%.6g m from the previous sample, farther than the arc length "
                                       "%.6g m between them", c, step));
      }
      if (chord.dot(q.e_t + samples[k - 1].e_t) < 0) {
        throw PathError(where(k) + "e_t points against the direction of the path");
      }
    }
  }
  if (closed) {
    const double gap = (samples[n].position - samples[0].position).norm();
    const double frame = std::max((samples[n].e_t - samples[0].e_t).norm(), (samples[n].e_n - samples[0].e_n).norm());
    if (gap > 1e-6 || frame > kUnitTolerance) {
      throw PathError(fmt("table: a closed path's last sample must equal its first (position off "
                          "by %.3g m, frame by %.3g)", gap, frame));
    }
  }
  Path path;
  path.samples_ = std::move(samples);
  path.length_ = L;
  path.table_step_ = step;
  path.inv_step_ = static_cast<double>(n) / L;
  path.closed_ = closed;
  path.build_sphere_tree();
  return path;
}

}  // namespace avf::path
