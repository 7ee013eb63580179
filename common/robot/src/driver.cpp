#include "avf/robot/driver.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace avf::robot {

void DriverParams::declare(config::Section& s) {
  s.number("period_s", period_s, {.min = 1e-4, .max = 0.01}, "s",
           "control period; also the time step of the dynamics (the simulation steps it once per tick)");
  s.integer("missed_ticks_to_safe", missed_ticks_to_safe, {.min = 1, .max = 10000}, "ticks",
            "consecutive ticks without a fresh fixture command before safe mode");
  s.number("max_fixture_force", max_fixture_force, {.min = 0.0, .max = 1000.0, .min_exclusive = true},
           "N", "a fixture command with a larger |f_ve| is rejected (safety.f_ve_limit saturates below it)");
  s.section("trocar", "the trocar point the tool pivots about", [this](config::Section& t) {
    t.boolean("from_start_pose", trocar_from_start_pose,
              "true: the trocar is controller.trocar_depth above the tool tip at start; false: trocar.point");
    t.numbers("point", trocar_point, 3, {.min = -3.0, .max = 3.0}, "m", "trocar point, base frame");
    t.number("max_start_error", trocar_max_start_error, {.min = 0.0, .max = 0.2, .min_exclusive = true},
             "m", "refuse to start if the tool axis passes farther than this from trocar.point");
  });
  s.integer("backend_failures_to_fault", backend_failures_to_fault, {.min = 1, .max = 10000}, "ticks",
            "consecutive backend read failures before FAULT");
  s.number("fault_damping_rate", fault_damping_rate, {.min = 0.0, .max = 200.0}, "1/s",
           "FAULT torque g(q) - rate * M(q) qd: joint speeds decay at this rate (stable while "
           "rate * period_s < 2)");
  s.number("fault_clear_s", fault_clear_s, {.min = 0.0, .max = 60.0}, "s",
           "FAULT clears after its cause has been gone this long and the enable is released");
  s.section("model", "robot model", [this](config::Section& m) { model.declare(m); });
  s.section("controller", "hierarchical impedance controller",
            [this](config::Section& c) { controller.declare(c); });
  s.section("estimator", "interaction-force observer", [this](config::Section& e) { estimator.declare(e); });
  s.section("safety", "force and torque limits", [this](config::Section& l) { safety.declare(l); });
}

std::vector<config::Issue> DriverParams::validate() const {
  std::vector<config::Issue> issues;
  auto prefixed = [&issues](const char* prefix, std::vector<config::Issue> sub) {
    for (auto& i : sub) issues.push_back({std::string(prefix) + i.key, i.reason});
  };
  if (!(period_s > 0 && period_s <= 0.01)) issues.push_back({"period_s", "must be in (0, 0.01] s"});
  if (missed_ticks_to_safe < 1) issues.push_back({"missed_ticks_to_safe", "must be >= 1"});
  if (!(std::isfinite(max_fixture_force) && max_fixture_force > 0))
    issues.push_back({"max_fixture_force", "must be finite and > 0"});
  // One force budget: a command the fixture may send (|f_ve| up to safety.f_ve_limit, which
  // fixture-controller checks against the published budget) must not be rejected.
  if (max_fixture_force < safety.f_ve_limit)
    issues.push_back({"max_fixture_force", "value " + std::to_string(max_fixture_force) +
                                               " N is below safety.f_ve_limit " +
                                               std::to_string(safety.f_ve_limit) +
                                               " N: a command inside the budget would be rejected"});
  if (!(fault_damping_rate >= 0 && fault_damping_rate * period_s < 1.0))
    issues.push_back({"fault_damping_rate", "must be >= 0 and below 1 / period_s (a held damping torque "
                                            "faster than that is unstable)"});
  for (double v : trocar_point)
    if (!std::isfinite(v)) issues.push_back({"trocar.point", "must be finite"});
  prefixed("model.", model.validate());
  prefixed("controller.", controller.validate());
  prefixed("estimator.", estimator.validate());
  prefixed("safety.", safety.validate());
  return issues;
}

const char* to_string(DriverMode m) {
  switch (m) {
    case DriverMode::kIdle: return "idle";
    case DriverMode::kActive: return "active";
    case DriverMode::kSafe: return "safe";
    case DriverMode::kFault: return "fault";
  }
  return "?";
}

std::string fault_text(const FaultCause& c, bool simulation) {
  char cause[160];
  switch (c.kind) {
    case FaultCause::Kind::kJointVelocity: {
      const bool prismatic = c.joint == kDof - 1;  // the telescopic axis (robot_model.hpp)
      std::snprintf(cause, sizeof cause, "joint %d%s at %.3f %s, over its limit %.3f %s", c.joint + 1,
                    prismatic ? " (insertion axis)" : "", c.value, prismatic ? "m/s" : "rad/s", c.limit,
                    prismatic ? "m/s" : "rad/s");
      break;
    }
    case FaultCause::Kind::kStateInvalid:
      std::snprintf(cause, sizeof cause, "the joint state was not finite or the model could not be evaluated");
      break;
    case FaultCause::Kind::kBackendReads:
      std::snprintf(cause, sizeof cause, "the backend gave no joint state for backend_failures_to_fault reads");
      break;
    case FaultCause::Kind::kNone: std::snprintf(cause, sizeof cause, "no cause recorded"); break;
  }
  std::string text = "FAULT at tick " + std::to_string(c.tick) + ": " + cause +
                     ". Only gravity compensation and damping act, the trocar hold is off. It clears once the "
                     "cause has been gone for fault_clear_s with the pedal released and the tool through the "
                     "trocar again";
  if (simulation) text += "; in simulation also with `vfctl robot reset` (the robot back at its start pose)";
  return text;
}

void Driver::configure(const DriverParams& params, Backend& backend) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("robot driver", std::move(issues));
  p_ = params;
  backend_ = &backend;
  model_.configure(p_.model);
  controller_.configure(p_.controller);
  estimator_.configure(p_.estimator);
  safety_.configure(p_.safety, model_.joints());
}

double Driver::trocar_miss(const Eigen::Vector3d& trocar) const {
  const Eigen::Vector3d d = trocar - k_.p_tcp;
  return (d - d.dot(k_.tool_axis) * k_.tool_axis).norm();
}

bool Driver::command_valid(const Eigen::Vector3d& f_ve) const {
  return f_ve.allFinite() && f_ve.norm() <= p_.max_fixture_force;
}

std::string Driver::start() {
  if (!backend_->read(bs_)) return std::string("backend '") + backend_->name() + "' gave no joint state";
  if (!bs_.q.allFinite() || !bs_.qd.allFinite()) return "the backend's joint state is not finite";
  if (!model_.compute(bs_.q, bs_.qd, k_)) return "the model could not be evaluated at the start pose";
  if (p_.trocar_from_start_pose) {
    if (!controller_.reset(k_)) return "the controller could not take the start pose as reference";
  } else {
    const Eigen::Vector3d trocar(p_.trocar_point[0], p_.trocar_point[1], p_.trocar_point[2]);
    const double miss = trocar_miss(trocar);
    if (miss > p_.trocar_max_start_error) {
      char buf[384];
      std::snprintf(buf, sizeof buf,
                    "the tool axis passes %.1f mm from the trocar point (%.3f, %.3f, %.3f) m, more than "
                    "trocar.max_start_error = %.1f mm (tip at (%.4f, %.4f, %.4f) m, axis (%.3f, %.3f, "
                    "%.3f)): put the tool through the trocar, or set trocar.point / trocar.from_start_pose",
                    1e3 * miss, trocar.x(), trocar.y(), trocar.z(), 1e3 * p_.trocar_max_start_error,
                    k_.p_tcp.x(), k_.p_tcp.y(), k_.p_tcp.z(), k_.tool_axis.x(), k_.tool_axis.y(),
                    k_.tool_axis.z());
      return buf;
    }
    if (!controller_.reset(k_, trocar)) return "the controller could not take the start pose as reference";
  }
  reset_stages();
  return "";
}

void Driver::reset_stages(const Eigen::Vector3d& f_ramping) {
  estimator_.reset(k_);
  safety_.reset(f_ramping);
  out_ = ControllerOutput{};
  estimate_ = ForceEstimate{};
  snap_.applied_f_ve = f_ramping;
  snap_.enabled = false;
  mode_ = DriverMode::kIdle;
  safe_ = false;
  have_valid_ = false;
  f_last_valid_.setZero();
  consecutive_missed_ = 0;
  tau_ = k_.g;
  // The torque rate limit counts from gravity compensation at this pose: what the robot
  // holds at start, and after a simulated reposition the torque there.
  safety_.reset_torque(tau_);
  state_ok_ = true;
}

std::string_view Driver::restart() {
  switch (mode_) {
    case DriverMode::kIdle: break;
    case DriverMode::kActive: return "the driver is active, not idle";
    case DriverMode::kSafe: return "the driver is safe, not idle";
    case DriverMode::kFault:
      if (snap_.enabled) return "the driver is in FAULT and the enable is pressed: release it first";
      break;
  }
  const bool was_fault = mode_ == DriverMode::kFault;
  const BackendState before_bs = bs_;
  const Kinematics before_k = k_;
  auto refuse = [&](std::string_view why) {
    bs_ = before_bs;
    k_ = before_k;
    return why;
  };
  if (!backend_->read(bs_)) return refuse("the backend gave no joint state");
  if (!bs_.q.allFinite() || !bs_.qd.allFinite() || !model_.compute(bs_.q, bs_.qd, k_))
    return refuse("the model could not be evaluated at the new pose");
  const Eigen::Vector3d trocar = controller_.trocar_point();
  if (trocar_miss(trocar) > p_.trocar_max_start_error)
    return refuse("the tool does not pass through the trocar at the new pose");
  if (!controller_.reset(k_, trocar)) return refuse("the controller could not take the new pose as reference");
  // An IDLE fixture force still ramping out (a pedal released a few ticks ago) ramps on
  // from where it is: zeroing it here would be a step beyond the rate limit.
  const Eigen::Vector3d f_ramping = snap_.applied_f_ve;  // a copy: reset_stages() sets it
  reset_stages(f_ramping);
  consecutive_read_failures_ = 0;
  if (was_fault) ++counters_.fault_clears;
  return {};
}

bool Driver::sense(std::uint64_t seq) {
  seq_ = seq;
  ++counters_.ticks;
  const bool read = backend_->read(bs_);
  bool ok = false;
  if (!read) {
    // The last state stays in use (and state_ok_ as it was) until the failures add up
    // to backend_failures_to_fault.
    ++counters_.backend_read_failures;
    ++consecutive_read_failures_;
  } else {
    consecutive_read_failures_ = 0;
    ok = bs_.q.allFinite() && bs_.qd.allFinite() && bs_.tau_measured.allFinite() &&
         model_.compute(bs_.q, bs_.qd, k_);
    state_ok_ = ok;
    if (ok) estimator_.update(k_, bs_.tau_measured, p_.period_s, estimate_);
  }

  snap_.stamp_ns = bs_.stamp_ns;
  snap_.seq = seq;
  snap_.mode = mode_;
  if (ok) {
    snap_.q = bs_.q;
    snap_.qd = bs_.qd;
    snap_.tau_measured = bs_.tau_measured;
    snap_.tip = k_.p_tcp;
    snap_.tip_velocity = k_.J_tcp.topRows<3>() * bs_.qd;
    snap_.tool_axis = k_.tool_axis;
    snap_.f_h = estimate_.f_h_base;
    const Eigen::Vector3d& tp = controller_.trocar_point();
    const Eigen::Vector3d shaft = k_.p_tcp + (tp - k_.p_tcp).dot(k_.tool_axis) * k_.tool_axis;
    snap_.trocar_error = shaft - tp;
    snap_.in_contact = bs_.in_contact;
    snap_.contact_force = bs_.contact_force;
  }
  snap_.tau_commanded = tau_;
  snap_.trocar_rotation_error = out_.r_tp_error(3);
  return read;
}

void Driver::act(const FixtureCommandInput& command, bool enable) {
  const double dt = p_.period_s;
  flags_ = 0;

  // Watchdog.
  bool fresh = false;
  if (command.received && command.seq == seq_) {
    if (command_valid(command.f_ve)) {
      fresh = true;
      f_last_valid_ = command.engaged ? command.f_ve : Eigen::Vector3d::Zero();
      have_valid_ = true;
    } else {
      ++counters_.rejected_commands;
    }
  }
  if (fresh) {
    consecutive_missed_ = 0;
    safe_ = false;
  } else {
    ++counters_.missed_commands;
    if (++consecutive_missed_ == p_.missed_ticks_to_safe) {
      safe_ = true;
      ++counters_.safe_mode_entries;
    }
  }

  // Faults: the state, the backend, joint speeds (flagged by the previous torque check).
  const bool velocity_fault = state_ok_ && (bs_.qd.array().abs() > safety_.qd_max().array()).any();
  const bool reads_failed = consecutive_read_failures_ >= p_.backend_failures_to_fault;
  if (!state_ok_ || velocity_fault || reads_failed) {
    if (mode_ != DriverMode::kFault) {
      ++counters_.fault_entries;
      FaultCause c;
      c.tick = seq_;
      if (!state_ok_) {
        c.kind = FaultCause::Kind::kStateInvalid;
      } else if (reads_failed) {
        c.kind = FaultCause::Kind::kBackendReads;
      } else {
        c.kind = FaultCause::Kind::kJointVelocity;
        const VectorJ ratio = bs_.qd.array().abs() / safety_.qd_max().array();
        Eigen::Index j = 0;
        ratio.maxCoeff(&j);
        c.joint = static_cast<int>(j);
        c.value = bs_.qd(c.joint);
        c.limit = safety_.qd_max()(c.joint);
      }
      fault_cause_ = c;
    }
    mode_ = DriverMode::kFault;
    fault_quiet_ticks_ = 0;
  } else if (mode_ == DriverMode::kFault) {
    ++fault_quiet_ticks_;
    // Clearing re-seeds the free references (rotation about the tool axis, joint 3, the
    // flange depth) at the current pose; the trocar point is physical and stays, so the
    // tool must still pass through it.
    if (!enable && static_cast<double>(fault_quiet_ticks_) * dt >= p_.fault_clear_s &&
        trocar_miss(controller_.trocar_point()) <= p_.trocar_max_start_error &&
        controller_.reset(k_, controller_.trocar_point())) {
      estimator_.reset(k_);
      safety_.reset();
      mode_ = DriverMode::kIdle;
      ++counters_.fault_clears;
    }
  }

  if (mode_ == DriverMode::kFault) {
    safety_.reset();
    snap_.applied_f_ve.setZero();
    VectorJ tau_fault = VectorJ::Zero();
    if (state_ok_) tau_fault = k_.g - p_.fault_damping_rate * (k_.M * bs_.qd);
    safety_.limit_torque(tau_fault, state_ok_ ? k_.g : VectorJ::Zero(), bs_.q, bs_.qd, dt, tau_, flags_);
  } else {
    mode_ = safe_ ? DriverMode::kSafe : (enable ? DriverMode::kActive : DriverMode::kIdle);
    const bool render = enable && !safe_ && have_valid_;
    const Eigen::Vector3d f = safety_.limit_force(f_last_valid_, render, dt, flags_);
    controller_.update(k_, ControllerInput{f}, out_);
    safety_.limit_torque(out_.tau, out_.tau_g, bs_.q, bs_.qd, dt, tau_, flags_);
    snap_.applied_f_ve = f;
  }
  snap_.enabled = enable;
  if (flags_ & (kForceSaturated | kForceRateLimited)) ++counters_.force_saturated;
  if (flags_ & kTorqueSaturated) ++counters_.torque_saturated;
  if (flags_ & kTorqueRateLimited) ++counters_.torque_rate_limited;
  if (flags_ & kPositionLimit) ++counters_.position_limit_ticks;
  if (flags_ & kPositionPushRemoved) ++counters_.position_push_removed;
  if (!backend_->write(tau_)) ++counters_.backend_write_failures;
}

}  // namespace avf::robot
