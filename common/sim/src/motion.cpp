#include "avf/sim/motion.hpp"

#include <algorithm>
#include <cmath>

#include "avf/sim/smoothing.hpp"

namespace avf::sim {

namespace {
constexpr double kTouchClearance = 1e-3;  // touch-down: height held while positioning [m]
constexpr double kPressRise_s = 0.3;      // touch-down: the press builds up over this (min-jerk) [s]
}  // namespace

double tracing_speed(const path::Path& path, double s, const MotionParams& motion, double speed_scale) {
  // The curvature from the tangent's turn over +-1 mm.
  constexpr double h = 1e-3;
  path::Frame a, b;
  path.evaluate(s - h, a);
  path.evaluate(s + h, b);
  const double kappa = (b.e_t - a.e_t).norm() / (2 * h);
  const double v0 = motion.trace_speed * speed_scale;
  const double kappa_ref = 1.0 / motion.corner_radius_ref;
  if (kappa <= kappa_ref) return v0;
  return v0 * std::cbrt(kappa_ref / kappa);
}

void ReferenceMotion::configure(const MotionParams& params, double speed_scale) {
  p_ = params;
  speed_scale_ = speed_scale;
}

void ReferenceMotion::start(const Eigen::Vector3d& tip, double s_tip) {
  base_ = tip;
  base_prev_ = base_;
  s_here_ = s_tip;
}

void ReferenceMotion::begin_step(Step& step) {
  step_t_ = 0;
  dwell_ = 0;
  placed_ = false;
  press_t_ = 0;
  if (step.phase == Phase::kMove || step.phase == Phase::kTouchDown) {
    step.from = base_;  // continue from where the intended point is
  }
  if (step.phase == Phase::kTrace || step.phase == Phase::kHoverTrace) {
    s_ref_ = s_tip_ = step.s_from;
    s_dot_ = 0;
  } else {
    effort_ = 0;
  }
}

void ReferenceMotion::update(const Step& st, const path::TaskDefinition& task, const Eigen::Vector3d& x,
                             bool in_contact, double contact_force, const Eigen::Vector2d& seen, double dt,
                             MotionOutput& out) {
  out = MotionOutput{};
  step_t_ += dt;
  hover_waiting_ = false;
  const path::Path& path = task.path;
  const Eigen::Vector3d& n = task.plane.normal;
  switch (st.phase) {
    case Phase::kMove:
    case Phase::kTouchDown: {
      const double lambda = min_jerk(step_t_ / st.duration);
      if (st.phase == Phase::kTouchDown) {
        // Down to just above the paper, position the tip over the point aimed at (the
        // visual correction works while it moves freely), then press.
        const Eigen::Vector3d just_above = st.to + kTouchClearance * n;
        const Eigen::Vector3d e = just_above + seen.x() * task.plane.u + seen.y() * task.plane.v - x;
        const bool placed = (e - e.dot(n) * n).norm() < p_.placement_tolerance;
        if (!placed_ && lambda >= 1.0 && placed) {
          placed_ = true;
          press_t_ = 0;
        }
        if (!placed_) {
          base_ = st.from + (just_above - st.from) * lambda;
        } else {
          press_t_ += dt;
          const double mu = min_jerk(press_t_ / kPressRise_s);
          base_ = just_above + (st.to - just_above) * mu;
          out.press = (st.target >= 0 ? p_.mark_force : p_.press_force) * mu;
          const bool pressing = in_contact && contact_force >= 0.5 * p_.mark_force_threshold;
          out.next = mu >= 1.0 && pressing;
        }
        out.next = out.next || step_t_ > st.duration + p_.phase_timeout_s;
      } else {
        base_ = st.from + (st.to - st.from) * lambda;
        out.next = lambda >= 1.0;
      }
      s_here_ = st.s_from + (st.s_to - st.s_from) * (placed_ ? 1.0 : lambda);
      out.in_transit = st.transit;
      break;
    }
    case Phase::kTrace:
    case Phase::kHoverTrace: {
      const double dir = st.s_to >= st.s_from ? 1.0 : -1.0;
      // Where the tip is along the curve (its projection on the paper).
      s_tip_ = path.project_local(task.plane.project(x), s_tip_, 0.01);
      double want = tracing_speed(path, s_ref_, p_, speed_scale_);
      const double lag = dir * (s_ref_ - s_tip_);
      if (lag > p_.max_lead) want = 0;  // wait for the tool
      // Hovering, nothing holds the tool back but the hand's own lag: the person pushes
      // toward the waiting point (on the paper the fixture or friction may hold it, and a
      // push there would drag the tool through the corridor).
      hover_waiting_ = st.phase == Phase::kHoverTrace && lag > p_.max_lead;
      effort_ += (lag > 0.5 * p_.max_lead ? 1.0 : -1.0) * p_.extra_push_rate * dt;
      effort_ = std::clamp(effort_, 0.0, p_.extra_push_max);
      s_dot_ = approach(s_dot_, want, dt, 0.15);
      s_ref_ += dir * s_dot_ * dt;
      if (dir * (s_ref_ - st.s_to) >= 0) s_ref_ = st.s_to;
      base_ = path.position(s_ref_);
      s_here_ = s_ref_;
      if (st.phase == Phase::kHoverTrace) {
        base_ += p_.hover_height * n;
      } else {
        out.press = p_.press_force;
        out.tracing = true;
      }
      const bool arrived = s_ref_ == st.s_to;
      if (!arrived) step_t_ = 0;  // from here: time since the intended point arrived
      out.next = arrived && (std::abs(st.s_to - s_tip_) < 1.5e-3 || step_t_ > 1.0);
      break;
    }
    case Phase::kMark: {
      base_ = st.to;
      s_here_ = st.s_to;
      out.press = p_.mark_force;
      if (in_contact && contact_force >= p_.mark_force_threshold) {
        dwell_ += dt;
      } else {
        dwell_ = 0;
      }
      const bool given_up = step_t_ > p_.phase_timeout_s;
      if (dwell_ >= p_.mark_dwell_s || given_up) {
        out.mark_done = true;
        out.mark_given_up = given_up && dwell_ < p_.mark_dwell_s;
        out.next = true;
      }
      break;
    }
    case Phase::kCoContract:
      base_ = st.to;
      s_here_ = st.s_to;
      out.press = p_.press_force;
      out.in_transit = true;
      out.next = step_t_ >= st.duration;
      break;
    case Phase::kIdle:
    case Phase::kDone:
      out.next = true;
      break;
  }
  out.reference = base_;
}

Eigen::Vector3d ReferenceMotion::feed_forward(const Eigen::Vector3d& x, const Eigen::Vector3d& n, double dt,
                                              bool active) {
  Eigen::Vector3d push = Eigen::Vector3d::Zero();
  if (active && dt > 0) {
    if (hover_waiting_) {
      Eigen::Vector3d to = base_ - x;
      to -= to.dot(n) * n;
      const double dn = to.norm();
      if (dn > 1e-9) push = (p_.push_force + effort_) * to / dn;
    } else {
      Eigen::Vector3d vb = (base_ - base_prev_) / dt;
      vb -= vb.dot(n) * n;
      const double speed = vb.norm();
      const double v_ref = 0.3 * p_.trace_speed * speed_scale_;
      if (speed > 1e-6) push = (p_.push_force + effort_) * std::min(1.0, speed / v_ref) * vb / speed;
    }
  }
  base_prev_ = base_;
  return push;
}

void HandImpedance::configure(const HandParams& params) {
  p_ = params;
  have_x_d_ = have_v_ = false;
}

void HandImpedance::reset() {
  have_x_d_ = have_v_ = false;
  v_prev_.setZero();
  accel_.setZero();
  press_ = 0;
  push_.setZero();
}

void HandImpedance::start_trial() {
  have_x_d_ = false;
  press_ = 0;
  push_.setZero();
}

void HandImpedance::sense(const Eigen::Vector3d& v, double dt) {
  if (have_v_ && dt > 0) {
    const Eigen::Vector3d a_raw = (v - v_prev_) / dt;
    const double tau = p_.accel_filter_s;
    accel_ += (a_raw - accel_) * (tau > 0 ? dt / (tau + dt) : 1.0);
  }
  v_prev_ = v;
  have_v_ = true;
}

Eigen::Vector3d HandImpedance::force(const HandInput& in) {
  const double dt = in.dt;
  const double scale = 1.0 + p_.cocontraction_stiffening * in.co_contraction;
  const double k = p_.stiffness * scale, d = p_.damping * scale;
  // The hand means to press: it aims below the surface by F / K.
  press_ = approach(press_, in.press, dt, 0.15);
  Eigen::Vector3d x_d = in.aim;
  if (in.paper_normal != nullptr) x_d -= (press_ / k) * *in.paper_normal;

  Eigen::Vector3d v_d = Eigen::Vector3d::Zero();
  if (have_x_d_ && dt > 0) v_d = (x_d - x_d_prev_) / dt;
  x_d_prev_ = x_d;
  have_x_d_ = true;

  for (int i = 0; i < 3; ++i) push_[i] = approach(push_[i], in.push[i], dt, 0.1);
  Eigen::Vector3d f = k * (x_d - in.tip) + d * (v_d - in.tip_velocity) - p_.mass * accel_ + push_;
  const double fn = f.norm();
  if (fn > p_.max_force) f *= p_.max_force / fn;
  if (!f.allFinite()) f.setZero();
  return f;
}

}  // namespace avf::sim
