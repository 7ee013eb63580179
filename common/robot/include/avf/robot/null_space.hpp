// The dynamically consistent null-space projector of a task (paper, after eq.
// HierarchicalControl: "computed using the dynamically consistent formulation"). For a
// task * with Jacobian J (Rows x 8) and the joint-space inertia M:
//
//   J#  = M^-1 J^T Lambda,   Lambda = (J M^-1 J^T)^-1    dynamically consistent pseudoinverse
//   N   = I - J^T J#^T       = I - J^T Lambda (M^-1 J^T)^T
//
// The hierarchical controller uses it for both of its projectors: N_tp (the trocar task)
// and the third level's N_stack (trocar and tip stacked, in place of the paper's N_tcp).
// For the exact Lambda it satisfies, tested in tests/robot/test_null_space.cpp:
//   N J^T = 0              a task-space force leaves nothing in the null space
//   J M^-1 N = 0           a projected torque gives no task acceleration (dynamic consistency)
//   N N = N                a projector
//   N M = (N M)^T          (N M = M - J^T Lambda J)
// With a damped Lambda (damped_inverse.hpp, near a singular task) they hold up to the
// damping.
//
// Header only, fixed size: no allocation.
#pragma once

#include <Eigen/Core>

#include "avf/robot/types.hpp"

namespace avf::robot {

// N = I - J^T Lambda (M^-1 J^T)^T. `MinvJt` = M^-1 J^T and `Lambda` = (J M^-1 J^T)^-1
// (possibly damped) are the caller's: it builds Lambda from J M^-1 J^T = J * MinvJt.
template <int Rows>
void dynamically_consistent_null_space(const Eigen::Matrix<double, Rows, kDof>& J,
                                       const Eigen::Matrix<double, kDof, Rows>& MinvJt,
                                       const Eigen::Matrix<double, Rows, Rows>& Lambda, MatrixJ& N) {
  N.setIdentity();
  N.noalias() -= J.transpose() * (Lambda * MinvJt.transpose());
}

}  // namespace avf::robot
