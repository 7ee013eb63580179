// Damped inverse of a symmetric positive semi-definite task matrix A = J M^-1 J^T
// (the inverse task-space inertia), for the dynamically consistent pseudoinverse and the
// damping design. Fixed size, no allocation, never NaN for finite input.
//
//   Lambda = (A + rho^2 I)^-1,  rho^2 = 0 while the smallest eigenvalue a_min >= eps,
//   rho^2 = rho2_max (1 - (a_min/eps)^2) below (a smooth ramp, as Nakamura's and
//   Maciejewski's damped least squares do for singular values).
// Tikhonov on A (not on its singular values) keeps Lambda^-1 = A + rho^2 I bounded and
// positive definite, which the double-diagonalisation damping design needs.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>

namespace avf::robot {

template <int N>
struct DampedInverse {
  using Mat = Eigen::Matrix<double, N, N>;
  using Vec = Eigen::Matrix<double, N, 1>;

  Eigen::SelfAdjointEigenSolver<Mat> eig;
  Vec a_clamped = Vec::Zero();
  double a_min = 0;   // smallest eigenvalue of A (before damping)
  double rho2 = 0;    // damping applied

  // Lambda = (A + rho^2 I)^-1; also returns sqrt(A + rho^2 I) and sqrt(Lambda) if asked.
  void compute(const Mat& A, double eps, double rho2_max, Mat& lambda, Mat* sqrt_a = nullptr,
               Mat* sqrt_lambda = nullptr) {
    eig.compute(A);
    a_clamped = eig.eigenvalues().cwiseMax(0.0);
    a_min = a_clamped.minCoeff();
    rho2 = 0;
    if (!(a_min >= eps)) {
      const double r = std::clamp(a_min / eps, 0.0, 1.0);
      rho2 = rho2_max * (1.0 - r * r);
    }
    // Floor keeps 1/(a + rho2) finite even for eps = 0 or an exactly singular A.
    const Vec shifted = (a_clamped.array() + rho2).max(1e-12).matrix();
    const auto& V = eig.eigenvectors();
    lambda.noalias() = V * shifted.cwiseInverse().asDiagonal() * V.transpose();
    if (sqrt_a) sqrt_a->noalias() = V * shifted.cwiseSqrt().asDiagonal() * V.transpose();
    if (sqrt_lambda) {
      sqrt_lambda->noalias() = V * shifted.cwiseSqrt().cwiseInverse().asDiagonal() * V.transpose();
    }
  }
};

}  // namespace avf::robot
