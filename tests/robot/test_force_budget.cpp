// The force budget: the tip's effective mass, the budget's bounds, and that the bounds
// keep the sampled fixture loop stable (a mass, a spring and a damper, one tick of delay).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "avf/robot/force_budget.hpp"

namespace avf::robot {
namespace {

TEST(TipMassMin, DiagonalInertiaSeenThroughASelectionJacobianIsTheLightestJoint) {
  Kinematics k;
  k.M = MatrixJ::Identity();
  k.M.diagonal() << 4, 4, 4, 4, 4, 2.0, 3.0, 0.5;
  k.J_tcp.setZero();
  k.J_tcp(0, 5) = 1.0;  // x moved by joint 6 (2 kg), y by joint 7 (3 kg), z by the axis (0.5 kg)
  k.J_tcp(1, 6) = 1.0;
  k.J_tcp(2, 7) = 1.0;
  EXPECT_NEAR(tip_mass_min(k), 0.5, 1e-12);
}

TEST(TipMassMin, CoupledDirectionsUseTheLargestEigenvalueOfTheInverseMass) {
  Kinematics k;
  k.M = MatrixJ::Identity();  // 1 kg per joint
  k.J_tcp.setZero();
  k.J_tcp(0, 0) = 1.0;  // x = q1 + q2: J M^-1 J^T = [[2]] along x, so 0.5 kg
  k.J_tcp(0, 1) = 1.0;
  k.J_tcp(1, 2) = 1.0;
  k.J_tcp(2, 3) = 1.0;
  EXPECT_NEAR(tip_mass_min(k), 0.5, 1e-12);
}

TEST(TipMassMin, ASingularInertiaHasNoFiniteMass) {
  Kinematics k;
  k.M = MatrixJ::Zero();
  EXPECT_TRUE(std::isinf(tip_mass_min(k)));
}

TEST(ForceBudgetTest, CarriesTheDriverLimitsAndScalesTheGainsWithMassAndPeriod) {
  DriverParams p;
  p.period_s = 0.001;
  p.safety.f_ve_limit = 20.0;
  p.safety.f_ve_rate_limit = 500.0;
  p.max_fixture_force = 50.0;
  const auto b = force_budget(p, 2.0);
  EXPECT_EQ(b.f_ve_limit, 20.0);
  EXPECT_EQ(b.f_ve_rate_limit, 500.0);
  EXPECT_EQ(b.f_ve_reject, 50.0);
  EXPECT_EQ(b.period_s, 0.001);
  EXPECT_NEAR(b.k_max, 0.1 * 2.0 / 1e-6, 1e-6);  // 200 000 N/m
  EXPECT_NEAR(b.d_max, 0.5 * 2.0 / 1e-3, 1e-9);  // 1 000 N*s/m
}

TEST(DriverParamsTest, ARejectionThresholdBelowTheForceLimitIsRefused) {
  DriverParams p;
  p.safety.f_ve_limit = 20.0;
  p.max_fixture_force = 15.0;
  bool found = false;
  for (const auto& i : p.validate()) found |= i.key == "max_fixture_force";
  EXPECT_TRUE(found);
}

// The largest |x| over the last second of 5 s of a 1-DoF loop: m x'' = f, where the force
// of tick k, f = -k x - d v, is computed from the state of tick k-1 (one tick of delay),
// held over the tick (zero-order hold, exact integration), starting 1 mm out.
double tail_amplitude(double m, double k, double d, double T) {
  double x = 1e-3, v = 0, f_prev = 0;
  double tail = 0;
  const int n = static_cast<int>(5.0 / T);
  for (int i = 0; i < n; ++i) {
    const double f = f_prev;
    f_prev = -k * x - d * v;
    x += T * v + 0.5 * T * T * f / m;
    v += T * f / m;
    if (!std::isfinite(x)) return std::numeric_limits<double>::infinity();  // diverged
    if (i > n - static_cast<int>(1.0 / T)) tail = std::max(tail, std::abs(x));
  }
  return tail;
}

TEST(ForceBudgetStability, TheCornersOfTheAllowedRegionDecay) {
  const double m = 0.4, T = 0.001;
  DriverParams p;
  p.period_s = T;
  const auto b = force_budget(p, m);
  const double d_for_kmax = b.k_max * T / 0.5;  // the fixture's rule k T <= 0.5 d
  for (const auto& [k, d] : {std::pair{b.k_max, d_for_kmax}, std::pair{b.k_max, b.d_max},
                             std::pair{0.5 * d_for_kmax / T * 0.2, 0.2 * d_for_kmax}, std::pair{1500.0, 15.0},
                             std::pair{300.0, 5.0}}) {
    EXPECT_LT(tail_amplitude(m, k, d, T), 1e-3) << "k " << k << " d " << d;
  }
}

TEST(ForceBudgetStability, OutsideTheRegionTheLoopGrows) {
  const double m = 0.4, T = 0.001;
  // The item of issue 15: k 1e9 at any damping the budget allows.
  EXPECT_GT(tail_amplitude(m, 1e9, 0.5 * m / T, T), 1.0);
  // A spring without the damping the rule asks for: k T = 1.0 d, beyond the 2/3 limit.
  EXPECT_GT(tail_amplitude(m, 20000.0, 20.0, T), 1e-3);
}

}  // namespace
}  // namespace avf::robot
