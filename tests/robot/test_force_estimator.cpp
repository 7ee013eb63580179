// The momentum observer's tip-force estimate against the simulated true hand force, with
// measured-torque noise, while the trocar controller runs and the tool moves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "closed_loop.hpp"

namespace {

using namespace avf::robot;
using avf::robot::testing::ClosedLoop;

TEST(ForceEstimator, ZeroAtRestWithoutExternalForce) {
  SimParams s;
  s.plane.enabled = false;
  s.torque_noise = 0;
  ClosedLoop loop(s);
  loop.run(0.5);
  EXPECT_LT(loop.estimate.f_h_base.norm(), 0.01);
}

// Observer time constant 1/K_O = 20 ms: after 5 time constants (0.1 s) the step response
// is within 0.7 %; the remaining error comes from the noise (0.02 N*m per joint) and from
// the backward-difference Mdot. Stated bound: 0.05 N (2 % of the 2.5 N applied).
TEST(ForceEstimator, AgreesWithTheTrueHandForceAfterSettling) {
  ClosedLoop loop;  // default simulation: torque noise 0.02 N*m, plane enabled but not touched
  loop.plant.set_plane_enabled(false);
  loop.run(0.2);
  // Mostly lateral: a large axial force would run the linear axis into its end stop within
  // the window, and the stop force is (rightly) seen as an external force too.
  const Eigen::Vector3d f_true(2.0, -1.5, -0.3);
  loop.plant.set_hand_wrench(f_true);
  loop.run(0.1);  // settle: 5 time constants
  double max_error = 0, sum_sq = 0;
  int n = 0;
  for (int i = 0; i < 500; ++i) {
    loop.tick();
    const double e = (loop.estimate.f_h_base - f_true).norm();
    max_error = std::max(max_error, e);
    sum_sq += e * e;
    ++n;
  }
  std::printf("[figures] force estimate, |f| = %.2f N, moving tool, noise 0.02 N*m: max error %.3f N, "
              "rms %.3f N over 0.5 s after settling\n",
              f_true.norm(), max_error, std::sqrt(sum_sq / n));
  EXPECT_LT(max_error, 0.05);
}

TEST(ForceEstimator, StepResponseHasTheObserverTimeConstant) {
  SimParams s;
  s.plane.enabled = false;
  s.torque_noise = 0;
  ClosedLoop loop(s);
  loop.run(0.1);
  const Eigen::Vector3d f_true(0.0, 0.0, -2.0);
  loop.plant.set_hand_wrench(f_true);
  loop.run(0.02);  // one time constant: 1 - 1/e = 63 %
  const double fraction = loop.estimate.f_h_base.dot(f_true) / f_true.squaredNorm();
  EXPECT_NEAR(fraction, 1.0 - std::exp(-1.0), 0.05);
}

TEST(ForceEstimator, RejectsNonFiniteInput) {
  ClosedLoop loop;
  VectorJ tau = loop.plant.state().tau_measured;
  tau(2) = std::nan("");
  ForceEstimate out;
  out.f_h_base = Eigen::Vector3d(1, 2, 3);
  EXPECT_FALSE(loop.estimator.update(loop.k, tau, 0.001, out));
  EXPECT_EQ(out.f_h_base, Eigen::Vector3d(1, 2, 3));
  ForceEstimatorParams bad;
  bad.gain = -1;
  EXPECT_FALSE(bad.validate().empty());
}

}  // namespace
