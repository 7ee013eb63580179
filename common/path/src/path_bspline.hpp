// Internal to avf_core: the cubic B-spline behind avf::path::Path, its least-squares fit
// and its arc-length parameterisation.
//
// Why our own B-spline code and not Eigen's unsupported Splines module: SplineFitting
// only interpolates (Interpolate, InterpolateWithDerivatives), with no least-squares fit,
// no smoothing term and no periodic (closed) curves, so the fit would be ours anyway; the
// evaluation that remains is small (Cox-de Boor values and first derivatives on a clamped
// or periodic knot vector, about sixty lines). Eigen does the linear algebra: the banded
// (closed: banded plus corners) normal equations go to a sparse LDLT.
//
// Representation (the same for open and closed curves, so one evaluator serves both):
// degree 3, knots T[0..m], n = m - 3 control points, parameter domain [T[3], T[n]].
//   open:   clamped knots (T[0..3] = u_begin, T[n..n+3] = u_end), interior uniform.
//   closed: uniform knots continuing past both ends, and the last three control points
//           repeat the first three, so the curve and its first two derivatives close.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "avf/path/path.hpp"

namespace avf::path::detail {

inline constexpr int kDegree = 3;

// Non-zero basis functions at one parameter: N_{span-3..span}(u) and their derivatives.
struct Basis {
  std::size_t span = 3;  // T[span] <= u < T[span + 1]
  double value[4] = {0, 0, 0, 0};
  double derivative[4] = {0, 0, 0, 0};
};

// Index of the knot span holding u, clamped to the domain [T[3], T[n]].
std::size_t find_span(const std::vector<double>& knots, double u);
// Cox-de Boor recursion (triangular scheme); `span` from find_span.
void basis_at(const std::vector<double>& knots, double u, Basis& out);

// A read-only view of a Path::Spline with the evaluations the path needs.
class Curve {
 public:
  explicit Curve(const Path::Spline& spline) : spline_(spline) {}

  double u_begin() const { return spline_.knots[kDegree]; }
  double u_end() const { return spline_.knots[spline_.knots.size() - 1 - kDegree]; }
  const std::vector<double>& knots() const { return spline_.knots; }

  // Position, first derivative (d/du) and axis at u; any pointer may be null.
  void evaluate(double u, Eigen::Vector3d* position, Eigen::Vector3d* derivative,
                Eigen::Vector3d* axis) const;
  double speed(double u) const;  // |dC/du|

 private:
  const Path::Spline& spline_;
};

// Structural checks of a spline (sizes, degree, finite values, knot order, a closed
// curve's repeated control points); throws PathError naming the problem.
void check_spline(const Path::Spline& spline, bool closed);

// The arc length of the spline must be `length` within 1e-6 of it, and a non-empty
// u_of_s must match u(s) recomputed (within 1e-6 of the parameter range); throws PathError.
void check_arc_length(const Path::Spline& spline, double length);

// s(u) and its inverse. s(u) is integrated piece by piece between distinct knots, where
// |dC/du| is smooth, with adaptive 5-point Gauss-Legendre quadrature (relative tolerance
// 1e-13); u(s) is found by Newton's method on s(u) - s, safeguarded by bisection.
class ArcLength {
 public:
  explicit ArcLength(const Curve& curve);

  double length() const { return piece_s_.back(); }

  // u at arc length s in [0, length]. Successive calls with non-decreasing s reuse the
  // previous solution as the start of the integral (`Cursor`), which keeps them cheap.
  struct Cursor {
    std::size_t piece = 0;
    double u = 0, s = 0;  // a solved point inside `piece` (or its start)
    bool valid = false;
  };
  double u_at(double s, Cursor& cursor) const;
  double u_at(double s) const {
    Cursor c;
    return u_at(s, c);
  }

 private:
  double integrate(double a, double b) const;  // inside one piece

  const Curve& curve_;
  std::vector<double> piece_u_;  // distinct knots of the domain
  std::vector<double> piece_s_;  // s at those knots
};

// Data of a least-squares fit: parameters, positions, axes and weights (the arc length
// each point stands for, so the data term approximates an integral along the curve).
struct FitData {
  std::vector<double> u;
  std::vector<Eigen::Vector3d> position, axis;
  std::vector<double> weight;
};

// Least-squares cubic B-spline on [u_begin, u_end] (the period for a closed curve) with
// knot spacing close to `spacing`, positions and axes on the same knots, minimising
//   sum_j w_j (|C(u_j) - p_j|^2 + |A(u_j) - a_j|^2) + penalty_weight * spacing * sum_k |D_k|^2,
// D_k the jump of the third derivative at interior knot k times spacing^3 (on uniform
// knots the fourth difference of the control polygon; the .cpp says why this one).
// Throws PathError if the normal equations are singular. u_of_s is left empty.
Path::Spline fit_spline(const FitData& data, double u_begin, double u_end, bool closed,
                        double spacing, double penalty_weight);

}  // namespace avf::path::detail
