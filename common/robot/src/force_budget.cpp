#include "avf/robot/force_budget.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <limits>

namespace avf::robot {

double tip_mass_min(const Kinematics& k) {
  Eigen::FullPivLU<MatrixJ> lu(k.M);
  if (!lu.isInvertible()) return std::numeric_limits<double>::infinity();
  const Eigen::Matrix<double, 3, kDof> Jv = k.J_tcp.topRows<3>();
  const Eigen::Matrix3d inv_lambda = Jv * lu.solve(Jv.transpose());
  // Symmetric positive semi-definite: the largest eigenvalue is the lightest direction.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inv_lambda, Eigen::EigenvaluesOnly);
  const double largest = eig.eigenvalues().maxCoeff();
  return largest > 0 ? 1.0 / largest : std::numeric_limits<double>::infinity();
}

ForceBudget force_budget(const DriverParams& p, double tip_mass) {
  ForceBudget b;
  b.f_ve_limit = p.safety.f_ve_limit;
  b.f_ve_rate_limit = p.safety.f_ve_rate_limit;
  b.f_ve_reject = p.max_fixture_force;
  b.period_s = p.period_s;
  b.tip_mass_min = tip_mass;
  const double T = p.period_s;
  b.k_max = kStiffnessFraction * tip_mass / (T * T);
  b.d_max = kDampingFraction * tip_mass / T;
  return b;
}

}  // namespace avf::robot
