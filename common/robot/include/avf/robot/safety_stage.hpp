// The last stage before a torque leaves robot-driver (STYLE: fixed and tested on its
// own; after libfranka's limitRate / checkFinite), in two calls per tick:
//
//   limit_force():  the virtual-fixture force f_ve [N, base frame] from the fixture
//                   command: non-finite -> rejected (the last accepted force is held and
//                   ramps with the rate limit), |f| saturated at f_ve_limit, |df/dt| at
//                   f_ve_rate_limit; enable == false (pedal released, safe mode) ramps to
//                   0 within release_time_s (the rate limit is raised to f_ve_limit /
//                   release_time_s if that is faster).
//   limit_torque(): the joint torques, in this order:
//                   1. non-finite -> the gravity torque (zero if that is not finite too);
//                   2. joint position limits: within the position margin of a limit, the
//                      part of the torque beyond gravity compensation that drives the
//                      joint towards that limit fades out linearly, from all of it at the
//                      margin's edge to none at the limit and beyond (below: why);
//                   3. per-joint rate limit |d tau_i / dt| <= tau_rate_scale * URDF
//                      effort_i against the torque sent last (so no limit, fault or
//                      fallback ever makes the torque jump);
//                   4. per-joint saturation at tau_scale * URDF effort (last: the rate-
//                      limited torque stays within the rate limit, as the last one sent
//                      was within the saturation).
//                   A joint faster than velocity_scale * its URDF limit is flagged (the
//                   driver goes to FAULT).
//
// Why the position rule takes away the push instead of stopping the robot: near a limit
// the arm must still hold itself (gravity stays) and keep the tool in the trocar as far
// as the other joints allow, and the operator must be able to move it back out, which a
// stop would prevent; what must not happen is that our own torque (the trocar spring,
// the fixture force, the joint-3 spring) drives the joint into its end stop. A torque
// that pulls the joint away from the limit passes unchanged; motion that carries the
// joint on is left to the end stop and the velocity fault. Fading rather than cutting
// keeps the torque continuous in q: a cut at the margin's edge would switch a torque on
// and off each time the joint crosses it (chatter), the fade acts as a spring pushing
// back over the margin.
//
// Real-time: no allocation, no exceptions; status flags and counters say what happened.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/robot/types.hpp"
#include "avf/robot/urdf_chain.hpp"

namespace avf::robot {

struct SafetyParams {
  double f_ve_limit = 20.0;       // |f_ve| [N]: the driver's ceiling (fixture.f_ve_max saturates below it)
  double f_ve_rate_limit = 500.0; // |d f_ve / dt| [N/s]
  double release_time_s = 0.05;   // enable == false: f_ve reaches zero within this time [s]
  double tau_scale = 1.0;         // tau_max = tau_scale * URDF effort limit
  // |d tau_i / dt| <= tau_rate_scale * URDF effort_i, per joint [1/s]: the default lets a
  // joint's torque change by a tenth of its effort limit per 1 ms tick (joint 1: 11000
  // N*m/s). It stops jumps (a fault's braking torque, a fallback, a mode switch) and
  // stays out of the control law's way: the simulated lab asks for at most 0.5 kN*m/s,
  // a step of the joint-3 set point at an anchored tip for 6.1 kN*m/s on joint 1, and
  // a limit that binds there (1000 N*m/s, libfranka's) sets off a growing oscillation
  // of the stiff contact (docs/robot.md, section 4).
  double tau_rate_scale = 100.0;
  double position_margin = 0.05;        // revolute joints: the zone before a limit where the push fades [rad]
  double position_margin_linear = 0.005;  // the linear axis: the same [m] (it starts 50 mm from its stop)
  double velocity_scale = 1.0;    // flag above velocity_scale * URDF velocity limit

  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
};

enum SafetyFlag : std::uint32_t {
  kForceRejected = 1u << 0,     // f_ve input not finite
  kForceSaturated = 1u << 1,
  kForceRateLimited = 1u << 2,
  kTorqueRejected = 1u << 3,    // controller torque not finite, fallback used
  kTorqueSaturated = 1u << 4,
  kPositionLimit = 1u << 5,     // a joint within position_margin of a limit
  kVelocityLimit = 1u << 6,
  kStateRejected = 1u << 7,     // q or qd not finite
  kTorqueRateLimited = 1u << 8,
  kPositionPushRemoved = 1u << 9,  // a torque into a near limit was reduced
};

struct SafetyCounters {
  std::uint64_t force_rejected = 0, force_saturated = 0, torque_rejected = 0,
                torque_saturated = 0, position_limit = 0, velocity_limit = 0,
                torque_rate_limited = 0, position_push_removed = 0;
};

class SafetyStage {
 public:
  // Limits of each joint from the URDF (effort, velocity, position). A joint with no
  // effort limit (0) gets neither a torque nor a torque-rate limit. Throws config::ConfigError on invalid parameters.
  void configure(const SafetyParams& params, const std::array<JointInfo, kDof>& joints);
  // The force ramp starts again from `f_ve_now`. The torque history is kept.
  void reset(const Eigen::Vector3d& f_ve_now = Eigen::Vector3d::Zero());
  // The torque rate limit counts from `tau_sent` (finite: else from nothing, so the
  // next torque is only saturated). After configure() there is no history.
  void reset_torque(const VectorJ& tau_sent);

  // Returns the force to render; `flags` gets the force bits OR-ed in. dt [s] > 0.
  Eigen::Vector3d limit_force(const Eigen::Vector3d& f_wanted_base, bool enable, double dt,
                              std::uint32_t& flags);
  // Writes the torque to send into `tau_out`; returns false if tau_in was rejected.
  // tau_gravity: gravity compensation at q (the fallback, and what the position rule
  // keeps). dt [s] > 0: time since the last torque sent (non-finite or <= 0: the torque
  // sent last is repeated, as limit_force holds its force). `flags` gets the torque and
  // state bits OR-ed in.
  bool limit_torque(const VectorJ& tau_in, const VectorJ& tau_gravity, const VectorJ& q,
                    const VectorJ& qd, double dt, VectorJ& tau_out, std::uint32_t& flags);

  const SafetyCounters& counters() const { return counters_; }
  const VectorJ& tau_max() const { return tau_max_; }
  const VectorJ& tau_rate_max() const { return tau_rate_max_; }  // [N*m/s or N/s]
  const VectorJ& qd_max() const { return qd_max_; }  // velocity_scale * URDF limit

 private:
  SafetyParams p_;
  VectorJ tau_max_ = VectorJ::Constant(1e9);
  VectorJ tau_rate_max_ = VectorJ::Constant(1e9);
  VectorJ q_lower_ = VectorJ::Constant(-1e9), q_upper_ = VectorJ::Constant(1e9);  // the limits
  VectorJ q_low_ = VectorJ::Constant(-1e9), q_high_ = VectorJ::Constant(1e9);      // the margins' edges
  VectorJ margin_ = VectorJ::Zero();
  VectorJ qd_max_ = VectorJ::Constant(1e9);
  Eigen::Vector3d f_last_ = Eigen::Vector3d::Zero();
  VectorJ tau_last_ = VectorJ::Zero();
  bool have_tau_last_ = false;
  SafetyCounters counters_;
};

}  // namespace avf::robot
