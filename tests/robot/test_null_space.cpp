// dynamically_consistent_null_space(): the paper's projector N = I - J^T J#^T on its own
// (random inertias and Jacobians of both task sizes the controller uses), checked
// against the paper's formula computed independently, its algebraic properties, and,
// bit for bit, the hierarchical controller's two projectors.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <random>

#include "avf/robot/hierarchical_controller.hpp"
#include "avf/robot/null_space.hpp"
#include "avf/robot/robot_model.hpp"
#include "avf/robot/sim_plant.hpp"

namespace avf::robot {
namespace {

template <int Rows>
struct Case {
  MatrixJ M, M_inv;
  Eigen::Matrix<double, Rows, kDof> J;
  Eigen::Matrix<double, kDof, Rows> MinvJt;
  Eigen::Matrix<double, Rows, Rows> Lambda;
  MatrixJ N;

  explicit Case(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    MatrixJ A;
    for (int i = 0; i < kDof * kDof; ++i) A.data()[i] = n(rng);
    M = A * A.transpose() + 0.5 * MatrixJ::Identity();  // symmetric positive definite
    for (int i = 0; i < Rows * kDof; ++i) J.data()[i] = n(rng);
    M_inv = M.inverse();
    MinvJt = M_inv * J.transpose();
    Lambda = (J * MinvJt).inverse();
    dynamically_consistent_null_space(J, MinvJt, Lambda, N);
  }
};

template <int Rows>
void check_properties(std::mt19937& rng) {
  for (int trial = 0; trial < 20; ++trial) {
    const Case<Rows> c(rng);
    // The paper's formula, from its pseudoinverse J# = M^-1 J^T (J M^-1 J^T)^-1.
    const Eigen::Matrix<double, kDof, Rows> J_sharp =
        c.M.inverse() * c.J.transpose() * (c.J * c.M.inverse() * c.J.transpose()).inverse();
    const MatrixJ N_paper = MatrixJ::Identity() - c.J.transpose() * J_sharp.transpose();
    EXPECT_LT((c.N - N_paper).cwiseAbs().maxCoeff(), 1e-9) << trial;
    const double scale = 1.0 + c.N.cwiseAbs().maxCoeff();
    // A task-space force leaves nothing in the null space: N J^T = 0.
    EXPECT_LT((c.N * c.J.transpose()).cwiseAbs().maxCoeff(), 1e-9 * scale) << trial;
    // Dynamic consistency: a projected torque gives no task acceleration, J M^-1 N = 0.
    EXPECT_LT((c.J * c.M_inv * c.N).cwiseAbs().maxCoeff(), 1e-9 * scale) << trial;
    // A projector: N N = N.
    EXPECT_LT((c.N * c.N - c.N).cwiseAbs().maxCoeff(), 1e-9 * scale) << trial;
    // N M = M - J^T Lambda J is symmetric.
    const MatrixJ NM = c.N * c.M;
    EXPECT_LT((NM - NM.transpose()).cwiseAbs().maxCoeff(), 1e-9 * scale * (1.0 + c.M.cwiseAbs().maxCoeff()))
        << trial;
    // It leaves Rows directions out: rank kDof - Rows (trace of a projector = its rank).
    EXPECT_NEAR(c.N.trace(), kDof - Rows, 1e-9) << trial;
  }
}

TEST(DynamicallyConsistentNullSpace, TrocarSizedTaskHasTheProjectorsProperties) {
  std::mt19937 rng(1);
  check_properties<kTrocarDim>(rng);
}

TEST(DynamicallyConsistentNullSpace, StackedTaskHasTheProjectorsProperties) {
  std::mt19937 rng(2);
  check_properties<kStackDim>(rng);
}

TEST(DynamicallyConsistentNullSpace, IsWhatTheControllerUsesForBothProjectors) {
  RobotModel model;
  ModelParams mp;
  mp.urdf = AVF_ROBOT_URDF;
  model.configure(mp);
  HierarchicalController ctrl;
  ctrl.configure(ControllerParams{});
  VectorJ q(SimParams{}.initial_q);
  Kinematics k;
  ASSERT_TRUE(model.compute(q, VectorJ::Zero(), k));
  ASSERT_TRUE(ctrl.reset(k));
  q(1) += 0.2;  // away from the reference: every level active
  q(3) -= 0.1;
  VectorJ qd = VectorJ::Constant(0.05);
  ASSERT_TRUE(model.compute(q, qd, k));
  ControllerOutput out;
  ctrl.update(k, ControllerInput{Eigen::Vector3d(1.0, -2.0, 0.5)}, out);
  ASSERT_TRUE(out.ok);
  // N_tp from the controller's own M^-1, J_tp and Lambda_tp: the same numbers, bit for bit.
  const Eigen::Matrix<double, kDof, kTrocarDim> MinvJt = ctrl.M_inv() * ctrl.J_tp().transpose();
  MatrixJ N;
  dynamically_consistent_null_space(ctrl.J_tp(), MinvJt, ctrl.Lambda_tp(), N);
  EXPECT_EQ(N, ctrl.N_tp());
  // N_stack (the paper's N_tcp, of [J_tp; J_tcp]) against an undamped Lambda here.
  JacobianStack J;
  J.topRows<kTrocarDim>() = ctrl.J_tp();
  J.bottomRows<kTcpDim>() = ctrl.J_tcp();
  const Eigen::Matrix<double, kDof, kStackDim> MinvJt_s = ctrl.M_inv() * J.transpose();
  const Eigen::Matrix<double, kStackDim, kStackDim> Lambda_s = (J * MinvJt_s).inverse();
  dynamically_consistent_null_space(J, MinvJt_s, Lambda_s, N);
  EXPECT_FALSE(out.damped);
  EXPECT_LT((N - ctrl.N_stack()).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + N.cwiseAbs().maxCoeff()));
  // The hierarchy the two give: the tip does not see the joint-3 level.
  EXPECT_LT((ctrl.J_tcp() * ctrl.M_inv() * ctrl.N_tp() * ctrl.N_stack()).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace avf::robot
