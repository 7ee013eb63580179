// The last stage before a torque leaves robot-driver (STYLE: fixed and tested on its
// own), in two calls per tick:
//
//   limit_force():  the virtual-fixture force f_ve [N, base frame] from the fixture
//                   command: non-finite -> rejected (the last accepted force is held and
//                   ramps with the rate limit), |f| saturated at f_max, |df/dt| at
//                   f_rate_max; enable == false (pedal released, safe mode) ramps to 0
//                   within release_time_s (the rate limit is raised to f_max /
//                   release_time_s if that is faster).
//   limit_torque(): the controller's joint torques: non-finite -> the fallback (gravity
//                   compensation if finite, else zero), then per-joint saturation at
//                   tau_max; joint positions within margin of a limit and joint speeds
//                   above their limit are flagged (the driver decides what to do).
// Real-time: no allocation, no exceptions; status flags and counters say what happened.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "avf/config.hpp"
#include "avf/robot/types.hpp"
#include "avf/robot/urdf_chain.hpp"

namespace avf::robot {

struct SafetyParams {
  double f_max = 20.0;          // |f_ve| [N]
  double f_rate_max = 500.0;    // |d f_ve / dt| [N/s]
  double release_time_s = 0.05; // enable == false: f_ve reaches zero within this time [s]
  double tau_scale = 1.0;       // tau_max = tau_scale * URDF effort limit
  double position_margin = 0.05;  // flag this close to a position limit [rad or m]
  double velocity_scale = 1.0;  // flag above velocity_scale * URDF velocity limit

  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

enum SafetyFlag : std::uint32_t {
  kForceRejected = 1u << 0,     // f_ve input not finite
  kForceSaturated = 1u << 1,
  kForceRateLimited = 1u << 2,
  kTorqueRejected = 1u << 3,    // controller torque not finite, fallback used
  kTorqueSaturated = 1u << 4,
  kPositionLimit = 1u << 5,
  kVelocityLimit = 1u << 6,
  kStateRejected = 1u << 7,     // q or qd not finite
};

struct SafetyCounters {
  std::uint64_t force_rejected = 0, force_saturated = 0, torque_rejected = 0,
                torque_saturated = 0, position_limit = 0, velocity_limit = 0;
};

class SafetyStage {
 public:
  // Limits of each joint from the URDF (effort, velocity, position). A joint with no
  // effort limit (0) gets none. Throws config::ConfigError on invalid parameters.
  void configure(const SafetyParams& params, const std::array<JointInfo, kDof>& joints);
  void reset(const Eigen::Vector3d& f_ve_now = Eigen::Vector3d::Zero());

  // Returns the force to render; `flags` gets the force bits OR-ed in. dt [s] > 0.
  Eigen::Vector3d limit_force(const Eigen::Vector3d& f_wanted_base, bool enable, double dt,
                              std::uint32_t& flags);
  // Writes the torque to send; returns false if tau_in was rejected.
  bool limit_torque(const VectorJ& tau_in, const VectorJ& tau_fallback, const VectorJ& q,
                    const VectorJ& qd, VectorJ& tau_out, std::uint32_t& flags);

  const SafetyCounters& counters() const { return counters_; }
  const VectorJ& tau_max() const { return tau_max_; }
  const VectorJ& qd_max() const { return qd_max_; }  // velocity_scale * URDF limit

 private:
  SafetyParams p_;
  VectorJ tau_max_ = VectorJ::Constant(1e9);
  VectorJ q_low_ = VectorJ::Constant(-1e9), q_high_ = VectorJ::Constant(1e9);
  VectorJ qd_max_ = VectorJ::Constant(1e9);
  Eigen::Vector3d f_last_ = Eigen::Vector3d::Zero();
  SafetyCounters counters_;
};

}  // namespace avf::robot
