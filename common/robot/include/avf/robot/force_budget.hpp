// The robot's force budget: the limits robot-driver enforces on every fixture command,
// and the fixture stiffness and damping that stay stable at its control period with the
// robot's inertia at the tool tip. robot-driver publishes it (latched, avf/force_budget);
// fixture-controller checks every parameter set against it (docs/fixture.md, "One force
// budget", derives the bounds).
#pragma once

#include "avf/robot/driver.hpp"
#include "avf/robot/robot_model.hpp"

namespace avf::robot {

struct ForceBudget {
  double f_ve_limit = 0;       // |f_ve| the driver applies at most (saturates above) [N]
  double f_ve_rate_limit = 0;  // |d f_ve / dt| the driver applies at most [N/s]
  double f_ve_reject = 0;      // a command with a larger |f_ve| is rejected [N]
  double period_s = 0;         // control period T [s]
  double tip_mass_min = 0;     // smallest effective mass at the tool tip [kg]
  double k_max = 0;            // stable fixture stiffness [N/m]
  double d_max = 0;            // stable fixture damping [N*s/m]
};

// Fractions of the sampled mass-spring-damper's stability region the budget allows
// (a = k T^2 / m, b = d T / m, one tick of delay between state and force): the loop is
// stable for a <= kStiffnessFraction, b <= kDampingFraction and a <= 0.5 b (the last
// rule is the fixture's: docs/fixture.md).
inline constexpr double kStiffnessFraction = 0.1;
inline constexpr double kDampingFraction = 0.5;

// The smallest effective mass of the tool tip in any direction of translation: the
// inverse of the largest eigenvalue of J_v M^-1 J_v^T (J_v: the linear rows of J_tcp).
// Infinity if M is not invertible (the caller refuses a model like that).
double tip_mass_min(const Kinematics& k);

// The budget of a driver configured with `p`, whose tip has the smallest effective mass
// `tip_mass` [kg].
ForceBudget force_budget(const DriverParams& p, double tip_mass);

}  // namespace avf::robot
