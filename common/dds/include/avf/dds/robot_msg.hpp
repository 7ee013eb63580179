// robot-driver's conversions between the avf_robot core and the IDL types: the
// RobotState sender (DriverSnapshot -> msg::RobotState, the same message every tick, no
// allocation), the listeners' samples (msg -> the trivially copyable samples the control
// thread takes from its mailboxes) and the force budget.
#pragma once

#include <cstddef>

#include "avf/dds/types.hpp"
#include "avf/robot/driver.hpp"
#include "avf/robot/force_budget.hpp"
#include "avf/robot/hand_wrench_hold.hpp"
#include "avf/robot/pedal_gate.hpp"
#include "avf/robot/sim_reset_request.hpp"
#include "avf/robot/tick_inputs.hpp"

namespace avf {

static_assert(robot::kMissedCommand == msg::ROBOT_MISSED_COMMAND);
static_assert(robot::kMissedHandWrench == msg::ROBOT_MISSED_HAND_WRENCH);

inline msg::RobotMode to_msg(robot::DriverMode m) {
  switch (m) {
    case robot::DriverMode::kIdle: return msg::ROBOT_MODE_IDLE;
    case robot::DriverMode::kActive: return msg::ROBOT_MODE_ACTIVE;
    case robot::DriverMode::kSafe: return msg::ROBOT_MODE_SAFE;
    case robot::DriverMode::kFault: return msg::ROBOT_MODE_FAULT;
  }
  return msg::ROBOT_MODE_FAULT;
}

// The latched ForceBudget of the driver, stamped `stamp_ns` (wall clock).
inline msg::ForceBudget budget_to_msg(const robot::ForceBudget& b, std::int64_t stamp_ns) {
  msg::ForceBudget m;
  m.stamp_ns(stamp_ns);
  m.source("robot-driver");
  m.f_ve_limit(b.f_ve_limit);
  m.f_ve_rate_limit(b.f_ve_rate_limit);
  m.f_ve_reject(b.f_ve_reject);
  m.period_s(b.period_s);
  m.tip_mass_min(b.tip_mass_min);
  m.k_max(b.k_max);
  m.d_max(b.d_max);
  return m;
}

template <class Array, class Vec>
void copy_to(Array& a, const Vec& v) {
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = v(static_cast<Eigen::Index>(i));
}

// RobotState(seq) from the snapshot of sense(seq); missed_inputs and pose_resets are the
// caller's.
inline void fill_state(const robot::DriverSnapshot& s, msg::RobotState& m) {
  m.stamp_ns(s.stamp_ns);
  m.seq(s.seq);
  m.mode(to_msg(s.mode));
  m.enabled(s.enabled);
  copy_to(m.q(), s.q);
  copy_to(m.dq(), s.qd);
  copy_to(m.tau_measured(), s.tau_measured);
  copy_to(m.tau_commanded(), s.tau_commanded);
  copy_to(m.tip_position(), s.tip);
  copy_to(m.tip_velocity(), s.tip_velocity);
  copy_to(m.tool_axis(), s.tool_axis);
  copy_to(m.f_h(), s.f_h);
  copy_to(m.trocar_error(), s.trocar_error);
  m.trocar_rotation_error(s.trocar_rotation_error);
  m.in_contact(s.in_contact);
  m.contact_force(s.contact_force);
  copy_to(m.applied_f_ve(), s.applied_f_ve);
}

inline robot::FixtureCommandSample to_sample(const msg::FixtureCommand& c) {
  return {.seq = c.seq(), .f_ve = {c.f_ve()[0], c.f_ve()[1], c.f_ve()[2]}, .engaged = c.engaged()};
}

inline robot::HandWrenchSample to_sample(const msg::HandWrench& w) {
  return {.seq = w.seq(),
          .force = {w.force()[0], w.force()[1], w.force()[2]},
          .torque = {w.torque()[0], w.torque()[1], w.torque()[2]}};
}

inline robot::PedalSample to_sample(const msg::Pedal& m, std::int64_t received_ns) {
  return {.pressed = m.pressed(), .received_ns = received_ns, .stamp_ns = m.stamp_ns()};
}

}  // namespace avf
