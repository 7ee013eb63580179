#include "avf/sim/surgeon.hpp"

#include <algorithm>
#include <cmath>

namespace avf::sim {

void SimulatedSurgeon::configure(const SurgeonParams& params) {
  const auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("surgeon", issues);
  p_ = params;
  const double noise_scale = p_.noise_scale();
  tremor_.configure(p_.tremor, noise_scale);
  drift_.configure(p_.drift, noise_scale);
  aim_.configure(p_.motion.aim_error_sd * noise_scale);
  muscle_.configure(p_.muscle);
  motion_.configure(p_.motion, p_.speed_scale());
  perception_.configure(p_.motion);
  hand_.configure(p_.hand);
  reseed(0);
  running_ = done_ = false;
  task_ = nullptr;
  have_hold_ = have_stamp_ = false;
}

void SimulatedSurgeon::reseed(std::uint64_t task_salt) {
  stream_.seed(stream_seed(p_.seed, task_salt));
  tremor_.reset();
  drift_.reset();
  aim_.reset();
  muscle_.reseed(stream_);  // the channel gains: the stream's first draws
}

Eigen::Vector3d SimulatedSurgeon::step_tremor(double dt) { return tremor_.step(dt, stream_); }

Eigen::Vector2d SimulatedSurgeon::step_drift(double ds) { return drift_.step(ds, stream_); }

void SimulatedSurgeon::start(const path::TaskDefinition& task, const SurgeonInput& measured) {
  if (task.path.empty()) throw config::ConfigError("surgeon", {{"task", "the task has no path"}});
  if (task.task != 1 && task.targets.empty()) throw config::ConfigError("surgeon", {{"task", "the task has no targets"}});
  task_ = &task;
  reseed(static_cast<std::uint64_t>(task.task));
  drift_.draw(p_.seed, task.task, task.path.length());
  plan_task(task, p_, measured.tip_position, plan_);
  const double s_tip = task.path.project_global(task.plane.project(measured.tip_position));
  motion_.start(measured.tip_position, s_tip);
  perception_.start(s_tip);
  perception_.reset();
  marks_.clear();
  marks_.reserve(task.targets.size() + 1);
  total_targets_ = static_cast<int>(task.targets.size());
  running_ = true;
  done_ = false;
  have_stamp_ = true;
  start_ns_ = last_ns_ = measured.stamp_ns;
  t_ = duration_ = 0;
  step_ = 0;
  hand_.start_trial();
  hold_ = measured.tip_position;
  have_hold_ = true;
  offset_.setZero();
  aim_.forget_target();
  begin_step();
}

void SimulatedSurgeon::stop(const SurgeonInput& measured) {
  running_ = false;
  hold_ = measured.tip_position;
  have_hold_ = true;
  hand_.release();
  muscle_.relax();
}

void SimulatedSurgeon::rest_at(const SurgeonInput& measured) {
  stop(measured);
  done_ = false;
  reseed(0);
  hand_.reset();
  perception_.reset();
  motion_.rest();
  offset_.setZero();
  pedal_down_ = false;
  have_stamp_ = true;
  last_ns_ = measured.stamp_ns;
}

void SimulatedSurgeon::begin_step() {
  muscle_.begin_step();
  if (step_ >= plan_.size()) return;
  Step& st = plan_[step_];
  motion_.begin_step(st);
  // A new target: a fresh aiming error (blended in, never a jump).
  aim_.choose(p_.seed, task_->task, aimed_target(st));
}

void SimulatedSurgeon::record_mark(const SurgeonInput& in, bool given_up) {
  const Step& st = plan_[step_];
  const path::Target& target = task_->targets[static_cast<std::size_t>(st.target)];
  Mark m;
  m.target = st.target;
  m.position = in.tip_position;
  const Eigen::Vector3d d = in.tip_position - target.centre;
  const Eigen::Vector3d n = task_->plane.normal;
  m.in_plane_error = (d - d.dot(n) * n).norm();
  path::Frame f;
  task_->path.evaluate(target.s, f);
  m.binormal_error = d.dot(f.e_b);
  m.t = t_;
  m.given_up = given_up;
  if (marks_.size() < marks_.capacity()) marks_.push_back(m);  // reserved at start: no allocation
}

void SimulatedSurgeon::finish(SurgeonOutput& out) {
  done_ = true;
  duration_ = t_;
  out.done = true;
}

void SimulatedSurgeon::update(const SurgeonInput& in, SurgeonOutput& out) {
  double dt = 0;
  if (have_stamp_) dt = std::clamp(1e-9 * static_cast<double>(in.stamp_ns - last_ns_), 0.0, p_.max_dt_s);
  have_stamp_ = true;
  last_ns_ = in.stamp_ns;

  const Eigen::Vector3d x = in.tip_position, v = in.tip_velocity;
  if (!x.allFinite() || !v.allFinite()) {  // nothing sensible to push against: let go
    out.force.setZero();
    return;
  }
  hand_.sense(v, dt);

  out.mark_done_now = false;
  out.tracing = false;
  out.in_transit = false;
  out.segment = -1;
  out.target = -1;
  if (!have_hold_) {  // never started: hold the tool where it is
    hold_ = x;
    have_hold_ = true;
  }
  Eigen::Vector3d reference = hold_;
  double press = 0;
  const bool active = running_ && !done_ && task_ != nullptr;
  if (running_ && task_ != nullptr) t_ = 1e-9 * static_cast<double>(in.stamp_ns - start_ns_);

  // The plan step: its reference and muscle level; then on to the next step.
  if (active) {
    const Step& st = plan_[step_];
    out.segment = st.segment;
    out.target = st.target;
    MotionOutput m;
    motion_.update(st, *task_, x, in.in_contact, in.contact_force, misjudgement(), dt, m);
    muscle_.aim_at(muscle_.level_for(st, x, task_->plane.normal));
    press = m.press;
    out.tracing = m.tracing;
    out.in_transit = m.in_transit;
    if (m.mark_done) {
      record_mark(in, m.mark_given_up);
      out.mark_done_now = true;
    }
    out.phase = st.phase;
    reference = m.reference;
    if (m.next) {
      ++step_;
      if (step_ >= plan_.size()) {
        finish(out);
        hold_ = motion_.reference() + offset_;  // keep the last offset: no step in the intended point
      } else {
        begin_step();
      }
    }
  } else {
    muscle_.relax();
    out.phase = running_ ? Phase::kDone : Phase::kIdle;
  }

  // Noise, what is seen and felt: only while a trial runs (the tool is held still otherwise).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (active) {
    tremor_.step(dt, stream_);
    drift_.follow(motion_.s_here());
    aim_.blend(dt);
    PerceptionInput seen;
    seen.task = task_;
    seen.tip = x;
    seen.fixture_force = in.fixture_force;
    seen.reference = reference;
    seen.phase = step_ < plan_.size() ? plan_[step_].phase : Phase::kDone;  // the step now running
    seen.placed = motion_.placed();
    seen.s_ref = motion_.s_ref();
    seen.drift = drift_.current();
    seen.aim = aim_.value();
    seen.dt = dt;
    perception_.update(seen);
    const Eigen::Vector2d bias = misjudgement();
    offset = tremor_.offset() + perception_.correction() + bias.x() * task_->plane.u + bias.y() * task_->plane.v;
    offset_ = offset;
  }

  // The hand.
  HandInput hand;
  hand.tip = x;
  hand.tip_velocity = v;
  hand.aim = reference + offset;
  hand.paper_normal = task_ != nullptr ? &task_->plane.normal : nullptr;
  hand.press = active ? press : 0.0;
  hand.co_contraction = muscle_.level();
  Eigen::Vector3d paper_normal = Eigen::Vector3d::UnitZ();  // no task: no push either (not active)
  if (task_ != nullptr) paper_normal = task_->plane.normal;
  hand.push = motion_.feed_forward(x, paper_normal, dt, active);
  hand.dt = dt;
  out.force = hand_.force(hand);

  // The muscles (after the hand: co-contraction stiffens it from the next tick on).
  muscle_.update(dt, stream_, out.drive);

  out.intended = hand_.intended();
  out.reference = reference;
  out.tremor = tremor_.offset();
  out.drift = drift_.current();
  out.misjudgement = misjudgement();
  out.co_contraction = std::clamp(muscle_.level(), 0.0, 1.0);
  out.marks_done = static_cast<int>(marks_.size());
  // The pedal goes down once the tool is on the path (the first trace, hover or mark),
  // as a surgeon places the tool at the start before enabling the fixture: engaged in
  // the air, the fixture would take the nearest path point, which near an open path's
  // start can be its end.
  if (running_ && !done_ && step_ < plan_.size()) {
    const Phase ph = plan_[step_].phase;
    if (ph == Phase::kTrace || ph == Phase::kHoverTrace || ph == Phase::kMark || ph == Phase::kCoContract)
      pedal_down_ = true;
  }
  if (!running_ || done_) pedal_down_ = false;
  out.pedal = p_.pedal_on_path ? pedal_down_ : (running_ && !done_);
  out.done = done_;
  out.t = t_;
  out.duration_s = duration_;
  write_progress(out);
}

void SimulatedSurgeon::write_progress(SurgeonOutput& out) {
  if (task_ == nullptr || !running_) {
    out.progress = 0;
  } else if (done_) {
    out.progress = 1;
  } else if (task_->task == 1) {
    const double len = task_->path.length();
    const double s = plan_[std::min(step_, plan_.size() - 1)].phase == Phase::kTrace ? motion_.s_ref() : 0.0;
    out.progress = len > 0 ? (p_.motion.reverse ? (len - s) / len : s / len) : 0;
  } else {
    out.progress = total_targets_ > 0 ? static_cast<double>(marks_.size()) / total_targets_ : 0;
  }
}

std::string SimulatedSurgeon::status() const {
  if (task_ == nullptr || !running_) return "idle";
  const std::string head = "task " + std::to_string(task_->task) + ": ";
  if (done_) return head + "done in " + std::to_string(static_cast<int>(std::lround(duration_))) + " s";
  const Step& st = plan_[std::min(step_, plan_.size() - 1)];
  if (task_->task == 1) {
    const double len = task_->path.length();
    const double s = st.phase == Phase::kTrace ? (p_.motion.reverse ? len - motion_.s_ref() : motion_.s_ref()) : 0.0;
    return head + to_string(st.phase) + " " + std::to_string(static_cast<int>(std::lround(100 * s / len))) + "%";
  }
  const int shown = st.target >= 0 ? st.target + 1 : static_cast<int>(marks_.size()) + 1;
  return head + "target " + std::to_string(std::min(shown, total_targets_)) + "/" + std::to_string(total_targets_) +
         " (" + to_string(st.phase) + ")";
}

}  // namespace avf::sim
