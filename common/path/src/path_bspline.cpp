#include "path_bspline.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace avf::path::detail {

namespace {

std::string fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// 5-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr double kGaussNode[5] = {-0.9061798459386639927976269, -0.5384693101056830910363144,
                                  0.0, 0.5384693101056830910363144, 0.9061798459386639927976269};
constexpr double kGaussWeight[5] = {0.2369268850561890875142640, 0.4786286704993664680412915,
                                    0.5688888888888888888888889, 0.4786286704993664680412915,
                                    0.2369268850561890875142640};

}  // namespace

std::size_t find_span(const std::vector<double>& knots, double u) {
  const std::size_t n = knots.size() - 4;  // control points
  // First knot in [T[4], T[n]) above u; the span ends there.
  const auto first = knots.begin() + 4;
  const auto last = knots.begin() + static_cast<std::ptrdiff_t>(n);
  std::size_t span = static_cast<std::size_t>(std::upper_bound(first, last, u) - knots.begin()) - 1;
  span = std::clamp<std::size_t>(span, 3, n - 1);
  // u at or past the end: the last non-empty span (repeated end knots are empty).
  while (span > 3 && knots[span] >= knots[span + 1]) --span;
  return span;
}

void basis_at(const std::vector<double>& knots, double u, Basis& out) {
  const std::size_t i = find_span(knots, u);
  out.span = i;
  const double* T = knots.data();
  // Triangular Cox-de Boor scheme: after step j, N[0..j] are N_{i-j..i, j}(u). Every
  // denominator spans [T[i], T[i+1]], which find_span guarantees is not empty.
  double N[4] = {1, 0, 0, 0};
  double N2[3] = {0, 0, 0};
  double left[4] = {0, 0, 0, 0};
  double right[4] = {0, 0, 0, 0};
  for (int j = 1; j <= kDegree; ++j) {
    left[j] = u - T[i + 1 - static_cast<std::size_t>(j)];
    right[j] = T[i + static_cast<std::size_t>(j)] - u;
    double saved = 0;
    for (int r = 0; r < j; ++r) {
      const double temp = N[r] / (right[r + 1] + left[j - r]);
      N[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    N[j] = saved;
    if (j == kDegree - 1) std::copy(N, N + 3, N2);
  }
  // N'_{k,3} = 3 (N_{k,2} / (T[k+3] - T[k]) - N_{k+1,2} / (T[k+4] - T[k+1])), k = i-3+r;
  // the degree-2 functions non-zero here are N_{i-2..i,2} = N2[0..2].
  for (int r = 0; r <= kDegree; ++r) {
    const std::size_t k = i - 3 + static_cast<std::size_t>(r);
    double d = 0;
    if (r >= 1) d += N2[r - 1] / (T[k + 3] - T[k]);
    if (r <= 2) d -= N2[r] / (T[k + 4] - T[k + 1]);
    out.value[r] = N[r];
    out.derivative[r] = kDegree * d;
  }
}

void Curve::evaluate(double u, Eigen::Vector3d* position, Eigen::Vector3d* derivative,
                     Eigen::Vector3d* axis) const {
  u = std::clamp(u, u_begin(), u_end());
  Basis b;
  basis_at(spline_.knots, u, b);
  const std::size_t first = b.span - 3;
  if (position != nullptr) {
    position->setZero();
    for (int r = 0; r < 4; ++r) *position += b.value[r] * spline_.control_positions[first + static_cast<std::size_t>(r)];
  }
  if (derivative != nullptr) {
    derivative->setZero();
    for (int r = 0; r < 4; ++r) *derivative += b.derivative[r] * spline_.control_positions[first + static_cast<std::size_t>(r)];
  }
  if (axis != nullptr) {
    axis->setZero();
    for (int r = 0; r < 4; ++r) *axis += b.value[r] * spline_.control_axes[first + static_cast<std::size_t>(r)];
  }
}

double Curve::speed(double u) const {
  Eigen::Vector3d d;
  evaluate(u, nullptr, &d, nullptr);
  return d.norm();
}

void check_spline(const Path::Spline& sp, bool closed) {
  if (sp.degree != kDegree) {
    throw PathError("spline: only cubic B-splines (degree 3) are supported, got degree " +
                    std::to_string(sp.degree));
  }
  if (sp.knots.size() < 8) {
    throw PathError("spline: " + std::to_string(sp.knots.size()) +
                    " knots, a cubic B-spline needs at least 8");
  }
  const std::size_t n = sp.knots.size() - 4;
  if (sp.control_positions.size() != n || sp.control_axes.size() != n) {
    throw PathError("spline: " + std::to_string(sp.knots.size()) + " knots need " +
                    std::to_string(n) + " control points, got " +
                    std::to_string(sp.control_positions.size()) + " positions and " +
                    std::to_string(sp.control_axes.size()) + " axes");
  }
  for (std::size_t i = 0; i < sp.knots.size(); ++i) {
    if (!std::isfinite(sp.knots[i])) throw PathError("spline: knot " + std::to_string(i) + " is not finite");
    if (i > 0 && sp.knots[i] < sp.knots[i - 1]) {
      throw PathError("spline: knots decrease at index " + std::to_string(i));
    }
  }
  if (!(sp.knots[3] < sp.knots[n])) throw PathError("spline: the parameter domain [T[3], T[n]] is empty");
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite(sp.control_positions[i])) {
      throw PathError("spline: control position " + std::to_string(i) + " is not finite");
    }
    if (!finite(sp.control_axes[i])) {
      throw PathError("spline: control axis " + std::to_string(i) + " is not finite");
    }
  }
  const double u0 = sp.knots[3];
  const double u1 = sp.knots[n];
  if (closed) {
    // The curve and its tangent must meet at the seam.
    Curve c(sp);
    Eigen::Vector3d p0, p1, d0, d1;
    c.evaluate(u0, &p0, &d0, nullptr);
    c.evaluate(u1, &p1, &d1, nullptr);
    const double scale = std::max(d0.norm(), d1.norm());
    if ((p1 - p0).norm() > 1e-9 * std::max(1.0, scale * (u1 - u0)) || (d1 - d0).norm() > 1e-6 * scale) {
      throw PathError(fmt("spline: marked closed but its ends do not meet (gap %.3g m)", (p1 - p0).norm()));
    }
  }
  if (!sp.u_of_s.empty()) {
    if (sp.u_of_s.size() < 2) throw PathError("spline: u_of_s needs at least 2 entries");
    const double tol = 1e-9 * (u1 - u0);
    for (std::size_t k = 0; k < sp.u_of_s.size(); ++k) {
      const double u = sp.u_of_s[k];
      if (!std::isfinite(u)) throw PathError("spline: u_of_s[" + std::to_string(k) + "] is not finite");
      if (k > 0 && u < sp.u_of_s[k - 1]) throw PathError("spline: u_of_s decreases at index " + std::to_string(k));
    }
    if (std::abs(sp.u_of_s.front() - u0) > tol || std::abs(sp.u_of_s.back() - u1) > tol) {
      throw PathError(fmt("spline: u_of_s must run from the domain start %.17g to its end %.17g", u0, u1));
    }
  }
}

// ---- arc length ----------------------------------------------------------------------

ArcLength::ArcLength(const Curve& curve) : curve_(curve) {
  const auto& T = curve.knots();
  const double u0 = curve.u_begin();
  const double u1 = curve.u_end();
  piece_u_.push_back(u0);
  for (double t : T) {
    if (t > piece_u_.back() && t < u1) piece_u_.push_back(t);
  }
  piece_u_.push_back(u1);
  piece_s_.assign(piece_u_.size(), 0.0);
  for (std::size_t k = 0; k + 1 < piece_u_.size(); ++k) {
    piece_s_[k + 1] = piece_s_[k] + integrate(piece_u_[k], piece_u_[k + 1]);
  }
}

double ArcLength::integrate(double a, double b) const {
  if (b <= a) return 0.0;
  auto gauss = [this](double lo, double hi) {
    const double c = 0.5 * (lo + hi);
    const double h = 0.5 * (hi - lo);
    double sum = 0;
    for (int i = 0; i < 5; ++i) sum += kGaussWeight[i] * curve_.speed(c + h * kGaussNode[i]);
    return sum * h;
  };
  // Adaptive bisection: accept an interval when splitting it changes the estimate by
  // less than its share of the tolerance. |dC/du| is smooth inside a knot span, so this
  // stops at the first level except near a (rejected later) cusp.
  struct Adaptive {
    const decltype(gauss)& g;
    double run(double lo, double hi, double whole, double tol, int depth) const {
      const double mid = 0.5 * (lo + hi);
      const double l = g(lo, mid);
      const double r = g(mid, hi);
      // A speed that overflows (control points near the largest double) never meets the
      // tolerance: infinity is returned at once, the caller refuses the curve.
      if (depth == 0 || !std::isfinite(l + r) || std::abs(l + r - whole) <= tol) return l + r;
      return run(lo, mid, l, 0.5 * tol, depth - 1) + run(mid, hi, r, 0.5 * tol, depth - 1);
    }
  };
  const double whole = gauss(a, b);
  if (!std::isfinite(whole)) return whole;
  return Adaptive{gauss}.run(a, b, whole, 1e-13 * std::abs(whole) + 1e-300, 40);
}

double ArcLength::u_at(double s, Cursor& cursor) const {
  const double L = length();
  s = std::clamp(s, 0.0, L);
  const std::size_t pieces = piece_u_.size() - 1;
  std::size_t k;
  double ua, sa;  // start of the integral: a solved point at or before s in piece k
  if (cursor.valid && cursor.piece < pieces && s >= cursor.s && s <= piece_s_[cursor.piece + 1]) {
    k = cursor.piece;
    ua = cursor.u;
    sa = cursor.s;
  } else {
    k = static_cast<std::size_t>(std::upper_bound(piece_s_.begin(), piece_s_.end(), s) - piece_s_.begin());
    k = std::clamp<std::size_t>(k, 1, pieces) - 1;
    ua = piece_u_[k];
    sa = piece_s_[k];
  }
  const double ub = piece_u_[k + 1];
  double u;
  if (s >= piece_s_[k + 1]) {
    u = ub;
  } else if (s <= sa) {
    u = ua;
  } else {
    // Newton on f(u) = sa + int_ua^u |C'| - s (f' = |C'(u)| > 0), kept in the bracket.
    double lo = ua, hi = ub;
    const double v = curve_.speed(ua);
    u = v > 0 ? ua + (s - sa) / v : 0.5 * (lo + hi);
    if (!(u > lo && u < hi)) u = 0.5 * (lo + hi);
    const double tol = 1e-15 * std::max(L, 1e-3);
    for (int it = 0; it < 100; ++it) {
      const double f = sa + integrate(ua, u) - s;
      if (std::abs(f) <= tol) break;
      (f > 0 ? hi : lo) = u;
      const double d = curve_.speed(u);
      double next = d > 0 ? u - f / d : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (hi - lo <= 4 * std::numeric_limits<double>::epsilon() * std::max(std::abs(lo), std::abs(hi))) break;
      u = next;
    }
  }
  cursor.piece = k;
  cursor.u = u;
  cursor.s = s;
  cursor.valid = true;
  return u;
}

void check_arc_length(const Path::Spline& spline, double length) {
  const Curve curve(spline);
  const ArcLength arc(curve);
  const double L = arc.length();
  if (!(std::abs(L - length) <= 1e-6 * length)) {
    throw PathError(fmt("spline: its arc length %.9f m differs from the stated length %.9f m", L, length));
  }
  const std::size_t m = spline.u_of_s.size();
  const double u_tol = 1e-6 * (curve.u_end() - curve.u_begin());
  ArcLength::Cursor cursor;
  for (std::size_t k = 0; k < m; ++k) {
    const double s = L * static_cast<double>(k) / static_cast<double>(m - 1);
    const double u = arc.u_at(s, cursor);
    if (std::abs(u - spline.u_of_s[k]) > u_tol) {
      throw PathError("spline: u_of_s[" + std::to_string(k) + "] = " +
                      fmt("%.9g does not match the arc length (u(s = %.6f m) = %.9g)",
                          spline.u_of_s[k], s, u));
    }
  }
}

// ---- least-squares fit ---------------------------------------------------------------

Path::Spline fit_spline(const FitData& data, double u_begin, double u_end, bool closed,
                        double spacing, double penalty_weight) {
  const double U = u_end - u_begin;
  if (!(U > 0) || !(spacing > 0)) throw PathError("fit: empty parameter range");
  Path::Spline sp;
  sp.degree = kDegree;
  std::size_t unknowns;  // distinct control points
  double delta;          // knot spacing used
  if (closed) {
    const std::size_t n = std::max<std::size_t>(4, static_cast<std::size_t>(std::lround(U / spacing)));
    delta = U / static_cast<double>(n);
    sp.knots.resize(n + 7);
    for (std::size_t j = 0; j < sp.knots.size(); ++j) {
      sp.knots[j] = u_begin + (static_cast<double>(j) - 3.0) * delta;
    }
    sp.knots[3] = u_begin;
    sp.knots[n + 3] = u_end;
    unknowns = n;
  } else {
    const std::size_t spans = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(U / spacing)));
    delta = U / static_cast<double>(spans);
    sp.knots.assign(spans + 7, u_begin);
    for (std::size_t j = 1; j < spans; ++j) sp.knots[3 + j] = u_begin + static_cast<double>(j) * delta;
    for (std::size_t j = spans + 3; j < spans + 7; ++j) sp.knots[j] = u_end;
    unknowns = spans + 3;
  }
  const std::size_t n = unknowns;
  auto index = [&](std::size_t k) { return closed ? k % n : k; };

  // Normal equations, accumulated per (row, column offset): the column is row + offset
  // before wrapping, so a small closed curve (n < 9) still sums correctly. Offsets reach
  // +-3 from the data (four basis functions) and +-4 from the penalty.
  constexpr int kHalfBand = 4;
  constexpr std::size_t kBand = 2 * kHalfBand + 1;
  std::vector<double> band(n * kBand, 0.0);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 6);
  auto add = [&](std::size_t row, int offset, double v) {
    band[row * kBand + static_cast<std::size_t>(offset + kHalfBand)] += v;
  };

  Basis b;
  for (std::size_t j = 0; j < data.u.size(); ++j) {
    const double w = data.weight[j];
    if (!(w > 0)) continue;
    double u = data.u[j];
    if (closed) {
      u = u_begin + std::fmod(u - u_begin, U);
      if (u < u_begin) u += U;
      if (u >= u_end) u = u_begin;
    }
    basis_at(sp.knots, u, b);
    for (int r = 0; r < 4; ++r) {
      const std::size_t row = index(b.span - 3 + static_cast<std::size_t>(r));
      const double wn = w * b.value[r];
      rhs.block<1, 3>(static_cast<Eigen::Index>(row), 0) += wn * data.position[j].transpose();
      rhs.block<1, 3>(static_cast<Eigen::Index>(row), 3) += wn * data.axis[j].transpose();
      for (int c = 0; c < 4; ++c) add(row, c - r, wn * b.value[c]);
    }
  }

  // Smoothing penalty: the jumps of the third derivative at the interior knots,
  // J_k = C'''(T[k]+) - C'''(T[k]-), scaled by delta^3 so that on uniform knots it is
  // the fourth difference P[k-4] - 4 P[k-3] + 6 P[k-2] - 4 P[k-1] + P[k] of the control
  // polygon. It penalises changes of curvature, not curvature: cubics pass untouched
  // whatever the knots, so lines, circles and helices keep their shape, ends included
  // (the residual is ~ (delta kappa)^4), while wiggles at two to four knot spacings are
  // damped 16 to 256 times more than by a second difference. (A second-difference penalty
  // shrinks arcs and, at clamped ends, pulls the curve straight, the natural-spline end
  // condition: 37 um at the ends of a 30 mm helix at weight 0.01.)
  const double lambda = penalty_weight * delta;
  if (lambda > 0) {
    const auto& T = sp.knots;
    // C''' on span j + 3 is Q3_j, a combination of P[j .. j+3] (derivative control points).
    auto third = [&T](std::size_t j, double (&q3)[4]) {
      double q1[3][4] = {}, q2[2][4] = {};
      for (std::size_t a = 0; a < 3; ++a) {
        const double f = 3.0 / (T[j + a + 4] - T[j + a + 1]);
        q1[a][a] -= f;
        q1[a][a + 1] += f;
      }
      for (std::size_t e = 0; e < 2; ++e) {
        const double f = 2.0 / (T[j + e + 4] - T[j + e + 2]);
        for (int r = 0; r < 4; ++r) q2[e][r] = f * (q1[e + 1][r] - q1[e][r]);
      }
      const double f = 1.0 / (T[j + 4] - T[j + 3]);
      for (int r = 0; r < 4; ++r) q3[r] = f * (q2[1][r] - q2[0][r]);
    };
    const double scale = delta * delta * delta;
    // Open: the interior knots T[4 .. n-1]. Closed: T[4 .. n+2] and the seam T[n+3] = T[3],
    // where the span after is span 3 again (uniform knots: third(0) = third(n)).
    const std::size_t last_knot = closed ? n + 3 : n - 1;
    for (std::size_t k = 4; k <= last_knot; ++k) {
      double before[4], after[4], c[5] = {0, 0, 0, 0, 0};
      third(k - 4, before);
      third(closed && k == n + 3 ? 0 : k - 3, after);
      for (int r = 0; r < 4; ++r) {
        c[r] -= scale * before[r];
        c[r + 1] += scale * after[r];
      }
      for (int a = 0; a < 5; ++a) {
        const std::size_t row = index(k - 4 + static_cast<std::size_t>(a));
        for (int d = 0; d < 5; ++d) add(row, d - a, lambda * c[a] * c[d]);
      }
    }
  }

  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(n * kBand);
  for (std::size_t row = 0; row < n; ++row) {
    for (int off = -kHalfBand; off <= kHalfBand; ++off) {
      const double v = band[row * kBand + static_cast<std::size_t>(off + kHalfBand)];
      if (v == 0.0) continue;
      const long col = static_cast<long>(row) + off;
      if (closed) {
        const long nn = static_cast<long>(n);
        triplets.emplace_back(static_cast<int>(row), static_cast<int>(((col % nn) + nn) % nn), v);
      } else if (col >= 0 && col < static_cast<long>(n)) {
        triplets.emplace_back(static_cast<int>(row), static_cast<int>(col), v);
      }
    }
  }
  Eigen::SparseMatrix<double> A(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  A.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  bool ok = solver.info() == Eigen::Success;
  if (ok) {
    // A singular system shows as a pivot that is zero next to the largest. (A plain loop:
    // GCC's -Wnull-dereference flags Eigen's minCoeff on a possibly empty vector.)
    const Eigen::VectorXd& D = solver.vectorD();
    double d_min = std::numeric_limits<double>::infinity(), d_max = 0;
    for (Eigen::Index i = 0; i < D.size(); ++i) {
      d_min = std::min(d_min, D[i]);
      d_max = std::max(d_max, D[i]);
    }
    ok = D.size() > 0 && d_min > 1e-12 * d_max;
  }
  if (!ok) {
    throw PathError(fmt("fit: the least-squares problem is singular (%.0f control points, "
                        "knot spacing %.3g m): too few distinct points for the smoothing length",
                        static_cast<double>(n), delta));
  }
  const Eigen::MatrixXd x = solver.solve(rhs);
  if (!x.allFinite()) throw PathError("fit: the least-squares solution is not finite");
  const std::size_t stored = closed ? n + 3 : n;
  sp.control_positions.resize(stored);
  sp.control_axes.resize(stored);
  for (std::size_t k = 0; k < stored; ++k) {
    const auto row = static_cast<Eigen::Index>(index(k));
    sp.control_positions[k] = x.block<1, 3>(row, 0).transpose();
    sp.control_axes[k] = x.block<1, 3>(row, 3).transpose();
  }
  return sp;
}

}  // namespace avf::path::detail
