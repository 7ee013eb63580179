// Small shapes of human motion the surgeon's parts share. Header-only; tested in
// tests/sim/test_motion.cpp.
#pragma once

#include <algorithm>
#include <cmath>

namespace avf::sim {

// First-order approach of `value` toward `target` with time constant tau over dt (the
// exact step of x' = (target - x) / tau for a constant target); tau <= 0: at once.
inline double approach(double value, double target, double dt, double tau) {
  if (tau <= 0) return target;
  return value + (target - value) * (1.0 - std::exp(-dt / tau));
}

// Minimum-jerk profile (Flash & Hogan 1985): 0 -> 1 over tau in [0, 1], clamped outside.
inline double min_jerk(double tau) {
  const double x = std::clamp(tau, 0.0, 1.0);
  return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}

}  // namespace avf::sim
