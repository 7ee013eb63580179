#include "avf/sim/surgeon.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace avf::sim {

namespace {

// Minimum-jerk profile (Flash & Hogan 1985): 0 -> 1 over tau in [0, 1].
double min_jerk(double tau) {
  const double x = std::clamp(tau, 0.0, 1.0);
  return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}

constexpr double kTraceCorrectionLeak = 1.0;  // tracing: leak of the visual correction [s]
constexpr double kTouchClearance = 1e-3;  // touch-down: height held while positioning [m]
constexpr double kDriftStep = 5e-4;      // arc-length step of the drift table [m]

// One exact Ornstein-Uhlenbeck step of the 2-D drift over a distance ds along the path,
// clamped to max_offset so it never wanders off.
template <class Rng>
void ou_step(Eigen::Vector2d& d, double ds, const DriftParams& p, double noise_scale, Rng& rng,
             std::normal_distribution<double>& normal) {
  const double a = std::exp(-std::abs(ds) / p.length_scale);
  const double b = p.sigma * noise_scale * std::sqrt(1 - a * a);
  for (int i = 0; i < 2; ++i) d[i] = a * d[i] + b * normal(rng);
  const double n = d.norm();
  if (n > p.max_offset && n > 0) d *= p.max_offset / n;
}

// First-order approach of `value` toward `target` with time constant tau over dt.
double approach(double value, double target, double dt, double tau) {
  if (tau <= 0) return target;
  return value + (target - value) * (1.0 - std::exp(-dt / tau));
}

}  // namespace

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kIdle: return "idle";
    case Phase::kMove: return "move";
    case Phase::kTouchDown: return "touch-down";
    case Phase::kTrace: return "trace";
    case Phase::kHoverTrace: return "hover";
    case Phase::kMark: return "mark";
    case Phase::kCoContract: return "co-contract";
    case Phase::kDone: return "done";
  }
  return "?";
}

void SurgeonParams::declare(config::Section& s) {
  s.number("max_dt_s", max_dt_s, {.min = 0.0, .max = 0.1, .min_exclusive = true}, "s",
           "a larger step between two robot-state stamps is clamped to this");
  s.boolean("pedal_on_path", pedal_on_path,
            "false: the pedal is held for the whole trial; true: pressed once the tool is on the path "
            "(engaged in the air, the fixture takes the nearest path point, near an open path's start "
            "possibly its end)");
  s.section("hand", "hand impedance (the force on the tool pulls it toward the intended point)",
            [this](config::Section& h) {
              h.number("stiffness", hand.stiffness, {.min = 10.0, .max = 2000.0}, "N/m",
                       "K; human hand/arm endpoint stiffness in light grasps is about 100-400 N/m");
              h.number("damping", hand.damping, {.min = 0.5, .max = 100.0}, "N*s/m",
                       "D; human endpoint damping is about 5-20 N*s/m");
              h.number("mass", hand.mass, {.min = 0.0, .max = 3.0}, "kg",
                       "hand mass riding on the tool (its inertia acts on the tip)");
              h.number("cocontraction_stiffening", hand.cocontraction_stiffening, {.min = 0.0, .max = 5.0}, "",
                       "K and D scale by 1 + this * co_contraction");
              h.number("max_force", hand.max_force, {.min = 0.0, .max = 100.0, .min_exclusive = true}, "N",
                       "saturation of the hand force");
              h.number("accel_filter_s", hand.accel_filter_s, {.min = 0.0, .max = 0.1}, "s",
                       "low-pass of the measured tip acceleration (hand mass term)");
            });
  s.section("tremor", "physiological tremor: a resonant 2nd-order process per axis", [this](config::Section& t) {
    t.number("frequency_hz", tremor.frequency_hz, {.min = 4.0, .max = 20.0}, "Hz",
             "centre frequency (physiological tremor: 8-12 Hz)");
    t.number("damping_ratio", tremor.damping_ratio, {.min = 0.01, .max = 1.0}, "",
             "of the resonance; the band is about 2 * ratio * frequency wide");
    t.number("amplitude_rms", tremor.amplitude_rms, {.min = 0.0, .max = 0.005}, "m",
             "rms per axis of the tremor offset at skill 0.5 (scaled by 1.5 - skill)");
  });
  s.section("drift", "slow drift of the intended point in the drawing plane (Ornstein-Uhlenbeck along the path)",
            [this](config::Section& d) {
              d.number("sigma", drift.sigma, {.min = 0.0, .max = 0.02}, "m",
                       "stationary std per in-plane axis at skill 0.5 (scaled by 1.5 - skill)");
              d.number("length_scale", drift.length_scale, {.min = 0.001, .max = 1.0}, "m",
                       "correlation length along the path (the same place is misjudged alike in both conditions)");
              d.number("max_offset", drift.max_offset, {.min = 0.0, .max = 0.05}, "m", "|drift| is clamped to this");
            });
  s.section("motion", "how the tasks are performed", [this](config::Section& m) {
    m.number("trace_speed", motion.trace_speed, {.min = 0.001, .max = 0.2}, "m/s",
             "tracing speed on straight parts at skill 0.5 (scaled by 0.8 + 0.4 skill)");
    m.number("move_speed", motion.move_speed, {.min = 0.001, .max = 0.5}, "m/s",
             "mean speed of point-to-point moves in the air (minimum-jerk profile)");
    m.number("max_lead", motion.max_lead, {.min = 0.0005, .max = 0.05}, "m",
             "the intended point waits when it is this far ahead of the tip along the curve");
    m.number("corner_radius_ref", motion.corner_radius_ref, {.min = 0.001, .max = 1.0}, "m",
             "tracing slows (2/3 power law, v ~ radius^(1/3)) where the radius of curvature is below this");
    m.number("hover_height", motion.hover_height, {.min = 0.0005, .max = 0.05}, "m",
             "height above the paper between targets (Task 2) and before touching down");
    m.number("transit_height", motion.transit_height, {.min = 0.001, .max = 0.1}, "m",
             "height of a Task 3 transit (beyond the fixture's normal corridor)");
    m.number("press_force", motion.press_force, {.min = 0.0, .max = 10.0}, "N", "normal force while tracing");
    m.number("mark_force", motion.mark_force, {.min = 0.0, .max = 10.0}, "N", "normal force aimed at when marking");
    m.number("mark_force_threshold", motion.mark_force_threshold, {.min = 0.0, .max = 10.0}, "N",
             "a mark counts while the contact force is above this");
    m.number("mark_dwell_s", motion.mark_dwell_s, {.min = 0.0, .max = 5.0}, "s", "... for this long");
    m.number("aim_error_sd", motion.aim_error_sd, {.min = 0.0, .max = 0.01}, "m",
             "aiming error per target and in-plane axis at skill 0.5 (scaled by 1.5 - skill)");
    m.number("push_force", motion.push_force, {.min = 0.0, .max = 10.0}, "N",
             "feed-forward push along the planned motion (the person's model of the tool's friction)");
    m.number("extra_push_max", motion.extra_push_max, {.min = 0.0, .max = 10.0}, "N",
             "tracing: the push grows by up to this much while the tool lags behind the intended point");
    m.number("extra_push_rate", motion.extra_push_rate, {.min = 0.0, .max = 100.0}, "N/s",
             "... at this rate while the lag exceeds max_lead / 2 (and decays at it otherwise)");
    m.number("visual_time_constant_s", motion.visual_time_constant_s, {.min = 0.01, .max = 10.0}, "s",
             "positioning on a target: time constant of correcting the tip error seen");
    m.number("visual_dead_band", motion.visual_dead_band, {.min = 0.0, .max = 0.01}, "m", "errors below this are not seen");
    m.number("visual_max_correction", motion.visual_max_correction, {.min = 0.0, .max = 0.05}, "m",
             "limit of the visual correction");
    m.number("placement_tolerance", motion.placement_tolerance, {.min = 0.0001, .max = 0.01}, "m",
             "a target is pressed once the tip is this close to the point aimed at (in the plane)");
    m.number("phase_timeout_s", motion.phase_timeout_s, {.min = 0.1, .max = 120.0}, "s",
             "a touch-down or mark not achieved in this time is given up");
    m.boolean("reverse", motion.reverse, "Task 1: trace from the end of the curve to its start");
    m.number("guidance_filter_s", motion.guidance_filter_s, {.min = 0.0, .max = 5.0}, "s",
             "low-pass of the felt fixture force");
    m.number("guidance_felt", motion.guidance_felt, {.min = 0.0, .max = 10.0}, "N",
             "felt across the line above this, the visual correction stops pushing against it and the misjudgement fades");
    m.number("guidance_recentre_s", motion.guidance_recentre_s, {.min = 0.01, .max = 60.0}, "s",
             "while the corridor pushes, the misjudgement across the line fades with this time constant");
    m.number("guidance_memory_s", motion.guidance_memory_s, {.min = 0.01, .max = 600.0}, "s",
             "what was learnt from the corridor fades with this time constant once it no longer pushes");
  });
  s.section("muscle", "forearm muscle drive (8 channels, fraction of MVC) for the synthetic EMG",
            [this](config::Section& u) {
              u.number("rest", muscle.rest, {.min = 0.0, .max = 1.0}, "MVC", "drive at rest");
              u.number("trace", muscle.trace, {.min = 0.0, .max = 1.0}, "MVC", "drive while holding the tool on the paper");
              u.number("clutch", muscle.clutch, {.min = 0.0, .max = 1.0}, "MVC",
                       "co-contraction that opens the virtual clutch (Task 3 transits)");
              u.number("channel_spread", muscle.channel_spread, {.min = 0.0, .max = 0.5}, "",
                       "per-channel gain 1 +- this (uniform, per subject)");
              u.number("noise", muscle.noise, {.min = 0.0, .max = 0.2}, "MVC", "std of a slow per-channel fluctuation");
              u.number("rise_time_s", muscle.rise_time_s, {.min = 0.0, .max = 2.0}, "s", "time constant of contraction");
              u.number("relax_time_s", muscle.relax_time_s, {.min = 0.0, .max = 2.0}, "s", "time constant of relaxation");
              u.number("clutch_lead_s", muscle.clutch_lead_s, {.min = 0.0, .max = 5.0}, "s",
                       "contraction held before lifting (covers the EMG chain's smoothing delay)");
              u.number("relax_distance", muscle.relax_distance, {.min = 0.0, .max = 0.1}, "m",
                       "relax once the tool is this close to the transit's target, in the plane");
            });
  for (const auto& i : validate()) s.require(false, i.key, i.reason);
}

std::vector<config::Issue> SurgeonParams::validate() const {
  std::vector<config::Issue> issues;
  auto need = [&issues](bool ok, const char* key, const std::string& why) {
    if (!ok) issues.push_back({key, why});
  };
  need(skill >= 0 && skill <= 1, "skill", "must lie in [0, 1], got " + std::to_string(skill));
  need(motion.mark_force_threshold < motion.mark_force, "motion.mark_force_threshold",
       "must be below motion.mark_force (" + std::to_string(motion.mark_force) + " N), got " +
           std::to_string(motion.mark_force_threshold));
  need(muscle.rest <= muscle.trace && muscle.trace < muscle.clutch, "muscle.clutch",
       "need rest <= trace < clutch, got " + std::to_string(muscle.rest) + ", " + std::to_string(muscle.trace) +
           ", " + std::to_string(muscle.clutch));
  need(motion.transit_height >= motion.hover_height, "motion.transit_height",
       "must be >= motion.hover_height (" + std::to_string(motion.hover_height) + " m)");
  need(hand.stiffness > 0 && hand.damping > 0, "hand.stiffness", "stiffness and damping must be > 0");
  need(std::isfinite(max_dt_s) && max_dt_s > 0, "max_dt_s", "must be > 0");
  return issues;
}

void SimulatedSurgeon::configure(const SurgeonParams& params) {
  const auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("surgeon", issues);
  p_ = params;
  noise_scale_ = 1.5 - p_.skill;
  speed_scale_ = 0.8 + 0.4 * p_.skill;
  reseed(0);
  running_ = done_ = false;
  task_ = nullptr;
  have_hold_ = have_x_d_ = have_v_ = have_stamp_ = false;
}

void SimulatedSurgeon::reseed(std::uint64_t task_salt) {
  rng_.seed(p_.seed ^ (task_salt * 0x9E3779B97F4A7C15ULL));
  normal_.reset();
  tremor_x_.setZero();
  tremor_v_.setZero();
  drift_.setZero();
  aim_.setZero();
  std::uniform_real_distribution<double> spread(-p_.muscle.channel_spread, p_.muscle.channel_spread);
  for (int c = 0; c < kChannels; ++c) channel_gain_[c] = 1.0 + spread(rng_);
  channel_noise_.setZero();
  c_ = c_target_ = p_.muscle.rest;
}

Eigen::Vector3d SimulatedSurgeon::step_tremor(double dt) {
  // x'' + 2 zeta w x' + w^2 x = w^2 sqrt(q) xi(t): stationary var(x) = q w / (4 zeta),
  // so q = 4 zeta sigma^2 / w for the rms sigma. Semi-implicit Euler (w dt ~ 0.06 at 1 kHz).
  const double w = 2 * std::numbers::pi * p_.tremor.frequency_hz;
  const double zeta = p_.tremor.damping_ratio;
  const double sigma = p_.tremor.amplitude_rms * noise_scale_;
  const double kick = w * w * std::sqrt(4 * zeta * sigma * sigma / w * dt);
  for (int i = 0; i < 3; ++i) {
    tremor_v_[i] += (-2 * zeta * w * tremor_v_[i] - w * w * tremor_x_[i]) * dt + kick * normal_(rng_);
    tremor_x_[i] += tremor_v_[i] * dt;
  }
  return tremor_x_;
}

Eigen::Vector2d SimulatedSurgeon::step_drift(double ds) {
  ou_step(drift_, ds, p_.drift, noise_scale_, rng_, normal_);
  return drift_;
}

void SimulatedSurgeon::draw_drift() {
  // Over the path and a margin either side, from its own stream per (seed, task): the
  // main stream (tremor, muscle noise) is left as it is.
  std::mt19937_64 rng(p_.seed ^ (0xD21F7ULL + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(task_->task)));
  std::normal_distribution<double> normal(0.0, 1.0);
  const double margin = 0.05;
  drift_s0_ = -margin;
  const auto n = static_cast<std::size_t>((task_->path.length() + 2 * margin) / kDriftStep) + 2;
  drift_table_.resize(n);
  const double sigma = p_.drift.sigma * noise_scale_;
  Eigen::Vector2d d(sigma * normal(rng), sigma * normal(rng));  // stationary start
  drift_table_[0] = d;
  for (std::size_t i = 1; i < n; ++i) {
    ou_step(d, kDriftStep, p_.drift, noise_scale_, rng, normal);
    drift_table_[i] = d;
  }
  drift_ = d;
}

Eigen::Vector2d SimulatedSurgeon::drift_at(double s) const {
  if (drift_table_.empty()) return Eigen::Vector2d::Zero();
  const double x = std::clamp((s - drift_s0_) / kDriftStep, 0.0, static_cast<double>(drift_table_.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(x), drift_table_.size() - 2);
  const double f = x - static_cast<double>(i);
  return (1 - f) * drift_table_[i] + f * drift_table_[i + 1];
}

double SimulatedSurgeon::path_s(const Eigen::Vector3d& p) const {
  return task_->path.project_global(task_->plane.project(p));
}

Eigen::Vector3d SimulatedSurgeon::above(const Eigen::Vector3d& p, double height) const {
  return p + height * task_->plane.normal;
}

double SimulatedSurgeon::speed_at(double s) const {
  // Two-thirds power law of drawing (Lacquaniti, Terzuolo, Viviani 1983): v ~ R^(1/3).
  constexpr double h = 1e-3;
  path::Frame a, b;
  task_->path.evaluate(s - h, a);
  task_->path.evaluate(s + h, b);
  const double kappa = (b.e_t - a.e_t).norm() / (2 * h);
  const double v0 = p_.motion.trace_speed * speed_scale_;
  const double kappa_ref = 1.0 / p_.motion.corner_radius_ref;
  if (kappa <= kappa_ref) return v0;
  return v0 * std::cbrt(kappa_ref / kappa);
}

void SimulatedSurgeon::add_move(int segment, int target, const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                Phase phase, bool transit, bool relax_near_end) {
  Step st;
  st.phase = phase;
  st.segment = segment;
  st.target = target;
  st.from = from;
  st.to = to;
  const double speed = p_.motion.move_speed * speed_scale_ * (phase == Phase::kTouchDown ? 0.5 : 1.0);
  st.duration = std::max(0.3, (to - from).norm() / speed);
  st.transit = transit;
  st.relax_near_end = relax_near_end;
  st.s_from = path_s(from);
  st.s_to = target >= 0 ? task_->targets[static_cast<std::size_t>(target)].s : path_s(to);
  plan_.push_back(st);
}

void SimulatedSurgeon::plan(const SurgeonInput& measured) {
  const path::TaskDefinition& task = *task_;
  const path::Path& path = task.path;
  const double hover = p_.motion.hover_height;
  const double lift = p_.motion.transit_height;
  plan_.clear();
  plan_.reserve(8 * task.segments.size() + 8);
  Eigen::Vector3d at = measured.tip_position;  // base point the next move starts from

  auto trace = [&](int seg, double s_from, double s_to, Phase phase, int target) {
    Step st;
    st.phase = phase;
    st.segment = seg;
    st.target = target;
    st.s_from = s_from;
    st.s_to = s_to;
    plan_.push_back(st);
  };
  auto touch_and_mark = [&](int seg, int k, bool transit) {
    const Eigen::Vector3d c = task.targets[static_cast<std::size_t>(k)].centre;
    add_move(seg, k, at, c, Phase::kTouchDown, transit, transit);
    Step m;
    m.phase = Phase::kMark;
    m.segment = seg;
    m.target = k;
    m.to = c;
    m.s_from = m.s_to = task.targets[static_cast<std::size_t>(k)].s;
    plan_.push_back(m);
    at = c;
  };

  if (task.task == 1) {
    const bool rev = p_.motion.reverse;
    const double s0 = rev ? path.length() : 0.0, s1 = rev ? 0.0 : path.length();
    const Eigen::Vector3d start = path.position(s0);
    add_move(-1, -1, at, above(start, hover), Phase::kMove, false, false);
    add_move(0, -1, above(start, hover), start, Phase::kTouchDown, false, false);
    trace(0, s0, s1, Phase::kTrace, -1);
    at = path.position(s1);
    add_move(0, -1, at, above(at, hover), Phase::kMove, false, false);
    return;
  }
  // Tasks 2 and 3 follow the task's segments.
  int previous_target = -1;
  for (std::size_t i = 0; i < task.segments.size(); ++i) {
    const path::Segment& seg = task.segments[i];
    const int si = static_cast<int>(i);
    switch (seg.kind) {
      case path::SegmentKind::kMark: {
        if (at != task.targets[static_cast<std::size_t>(seg.target)].centre) {
          // Not already there (Task 3 transits end on the target): go above it.
          const Eigen::Vector3d c = task.targets[static_cast<std::size_t>(seg.target)].centre;
          if (previous_target >= 0 && task.task == 2) {
            // Task 2: from the previous target along the curve, a little above the paper,
            // inside the fixture's normal corridor (no clutch in this task).
            trace(si, task.targets[static_cast<std::size_t>(previous_target)].s, seg.s_from, Phase::kHoverTrace,
                  seg.target);
            at = above(c, hover);
          } else {
            add_move(si, seg.target, at, above(c, hover), Phase::kMove, false, false);
            at = above(c, hover);
          }
          touch_and_mark(si, seg.target, false);
        } else {
          Step m;
          m.phase = Phase::kMark;
          m.segment = si;
          m.target = seg.target;
          m.to = at;
          m.s_from = m.s_to = task.targets[static_cast<std::size_t>(seg.target)].s;
          plan_.push_back(m);
        }
        if (task.task == 2) {
          add_move(si, seg.target, at, above(at, hover), Phase::kMove, false, false);
          at = above(at, hover);
        }
        previous_target = seg.target;
        break;
      }
      case path::SegmentKind::kTrace:
        trace(si, seg.s_from, seg.s_to, Phase::kTrace, -1);
        at = path.position(seg.s_to);
        break;
      case path::SegmentKind::kTransit: {
        // Co-contract on the path, lift beyond the normal corridor, move over the next
        // target (cutting across the curve where it turns), relax on the way down.
        Step c;
        c.phase = Phase::kCoContract;
        c.segment = si;
        c.target = seg.target;
        c.to = at;
        c.duration = p_.muscle.clutch_lead_s;
        c.transit = true;
        c.s_from = c.s_to = path_s(at);
        plan_.push_back(c);
        const Eigen::Vector3d t = task.targets[static_cast<std::size_t>(seg.target)].centre;
        add_move(si, seg.target, at, above(at, lift), Phase::kMove, true, false);
        add_move(si, seg.target, above(at, lift), above(t, lift), Phase::kMove, true, true);
        at = above(t, lift);
        touch_and_mark(si, seg.target, true);
        // The next kMark segment finds `at` on its target and only marks; drop the
        // duplicate mark planned here.
        plan_.pop_back();
        previous_target = seg.target;
        break;
      }
    }
  }
  add_move(-1, -1, at, above(at, hover), Phase::kMove, false, false);
}

void SimulatedSurgeon::start(const path::TaskDefinition& task, const SurgeonInput& measured) {
  if (task.path.empty()) throw config::ConfigError("surgeon", {{"task", "the task has no path"}});
  if (task.task != 1 && task.targets.empty()) throw config::ConfigError("surgeon", {{"task", "the task has no targets"}});
  task_ = &task;
  reseed(static_cast<std::uint64_t>(task.task));
  draw_drift();
  plan(measured);
  s_here_ = s_felt_ = path_s(measured.tip_position);
  marks_.clear();
  marks_.reserve(task.targets.size() + 1);
  total_targets_ = static_cast<int>(task.targets.size());
  running_ = true;
  done_ = false;
  have_stamp_ = true;
  start_ns_ = last_ns_ = measured.stamp_ns;
  t_ = duration_ = 0;
  step_ = 0;
  have_x_d_ = false;
  hold_ = measured.tip_position;
  have_hold_ = true;
  base_ = measured.tip_position;
  offset_.setZero();
  correction_.setZero();
  push_.setZero();
  guidance_.setZero();
  calib_.setZero();
  base_prev_ = base_;
  press_ = 0;
  aim_for_ = -1;
  begin_step();
}

void SimulatedSurgeon::stop(const SurgeonInput& measured) {
  running_ = false;
  hold_ = measured.tip_position;
  have_hold_ = true;
  have_x_d_ = false;
  c_target_ = p_.muscle.rest;
}

void SimulatedSurgeon::rest_at(const SurgeonInput& measured) {
  stop(measured);
  done_ = false;
  reseed(0);
  have_v_ = false;
  v_prev_.setZero();
  accel_.setZero();
  press_ = 0;
  push_.setZero();
  guidance_.setZero();
  calib_.setZero();
  effort_ = 0;
  correction_.setZero();
  offset_.setZero();
  pedal_down_ = false;
  have_stamp_ = true;
  last_ns_ = measured.stamp_ns;
}

void SimulatedSurgeon::begin_step() {
  step_t_ = 0;
  dwell_ = 0;
  relaxed_ = false;
  placed_ = false;
  press_t_ = 0;
  if (step_ >= plan_.size()) return;
  Step& st = plan_[step_];
  if (st.phase == Phase::kMove || st.phase == Phase::kTouchDown) {
    st.from = base_;  // continue from where the intended point is
  }
  if (st.phase == Phase::kTrace || st.phase == Phase::kHoverTrace) {
    s_ref_ = s_tip_ = st.s_from;
    s_dot_ = 0;
  } else {
    effort_ = 0;
  }
  // A new target: a fresh aiming error (blended in, never a jump).
  const bool aims = st.target >= 0 &&
                    (st.phase == Phase::kMove || st.phase == Phase::kTouchDown || st.phase == Phase::kMark);
  if (aims && st.target != aim_for_) {
    // From its own stream per (seed, task, target): the same subject misjudges the same
    // target by the same amount in both conditions, however long the trial took to get
    // there (the main stream's position depends on the number of ticks).
    const double sd = p_.motion.aim_error_sd * noise_scale_;
    std::mt19937_64 aim_rng(p_.seed ^ (0xA5A5A5A5ULL + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(
                                                              1000 * task_->task + st.target)));
    std::normal_distribution<double> aim_normal(0.0, 1.0);
    aim_target_ = Eigen::Vector2d(sd * aim_normal(aim_rng), sd * aim_normal(aim_rng));
    aim_for_ = st.target;
  }
  if (!aims) {
    aim_target_.setZero();
    aim_for_ = -1;
  }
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
  // Measured acceleration for the hand-mass term.
  if (have_v_ && dt > 0) {
    const Eigen::Vector3d a_raw = (v - v_prev_) / dt;
    const double tau = p_.hand.accel_filter_s;
    accel_ += (a_raw - accel_) * (tau > 0 ? dt / (tau + dt) : 1.0);
  }
  v_prev_ = v;
  have_v_ = true;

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
  double press_target = 0;
  const bool active = running_ && !done_ && task_ != nullptr;
  hover_waiting_ = false;
  if (running_ && task_ != nullptr) t_ = 1e-9 * static_cast<double>(in.stamp_ns - start_ns_);

  if (active) {
    step_t_ += dt;
    const path::Path& path = task_->path;
    const Eigen::Vector3d n = task_->plane.normal;
    Step& st = plan_[step_];
    bool next = false;
    double muscle = p_.muscle.rest;
    out.segment = st.segment;
    out.target = st.target;
    switch (st.phase) {
      case Phase::kMove:
      case Phase::kTouchDown: {
        const double lambda = min_jerk(step_t_ / st.duration);
        if (st.phase == Phase::kTouchDown) {
          // Down to just above the paper, position the tip over the point aimed at (the
          // visual correction works while it moves freely), then press: pressed too early,
          // friction would pin the tip where it touched.
          const Eigen::Vector3d just_above = st.to + kTouchClearance * n;
          muscle = p_.muscle.trace;
          const Eigen::Vector2d seen = misjudgement();
          const Eigen::Vector3d e = just_above + seen.x() * task_->plane.u + seen.y() * task_->plane.v - x;
          const bool placed = (e - e.dot(n) * n).norm() < p_.motion.placement_tolerance;
          if (!placed_ && lambda >= 1.0 && placed) {
            placed_ = true;
            press_t_ = 0;
          }
          if (!placed_) {
            base_ = st.from + (just_above - st.from) * lambda;
          } else {
            press_t_ += dt;
            const double mu = min_jerk(press_t_ / 0.3);
            base_ = just_above + (st.to - just_above) * mu;
            press_target = (st.target >= 0 ? p_.motion.mark_force : p_.motion.press_force) * mu;
            const bool pressing = in.in_contact && in.contact_force >= 0.5 * p_.motion.mark_force_threshold;
            next = mu >= 1.0 && pressing;
          }
          next = next || step_t_ > st.duration + p_.motion.phase_timeout_s;
        } else {
          base_ = st.from + (st.to - st.from) * lambda;
          next = lambda >= 1.0;
        }
        s_here_ = st.s_from + (st.s_to - st.s_from) * (placed_ ? 1.0 : lambda);
        if (st.transit) {
          out.in_transit = true;
          // Relaxed once the tool (what the person watches), not the plan, is near the
          // target: relaxed over a lagging tool, the clutch would close in mid-transit.
          const Eigen::Vector3d d = st.to - x;
          if (st.relax_near_end && (d - d.dot(n) * n).norm() < p_.muscle.relax_distance) relaxed_ = true;
          muscle = relaxed_ ? muscle : p_.muscle.clutch;
        }
        break;
      }
      case Phase::kTrace:
      case Phase::kHoverTrace: {
        const double dir = st.s_to >= st.s_from ? 1.0 : -1.0;
        // Where the tip is along the curve (its projection on the paper).
        s_tip_ = path.project_local(task_->plane.project(x), s_tip_, 0.01);
        double want = speed_at(s_ref_);
        const double lag = dir * (s_ref_ - s_tip_);
        if (lag > p_.motion.max_lead) want = 0;  // wait for the tool
        // Hovering, nothing holds the tool back but the hand's own lag: the person pushes
        // toward the waiting point (on the paper the fixture or friction may hold it, and a
        // push there would drag the tool through the corridor).
        hover_waiting_ = st.phase == Phase::kHoverTrace && lag > p_.motion.max_lead;
        effort_ += (lag > 0.5 * p_.motion.max_lead ? 1.0 : -1.0) * p_.motion.extra_push_rate * dt;
        effort_ = std::clamp(effort_, 0.0, p_.motion.extra_push_max);
        s_dot_ = approach(s_dot_, want, dt, 0.15);
        s_ref_ += dir * s_dot_ * dt;
        if (dir * (s_ref_ - st.s_to) >= 0) s_ref_ = st.s_to;
        base_ = path.position(s_ref_);
        s_here_ = s_ref_;
        if (st.phase == Phase::kHoverTrace) {
          base_ += p_.motion.hover_height * n;
        } else {
          press_target = p_.motion.press_force;
          muscle = p_.muscle.trace;
          out.tracing = true;
        }
        const bool arrived = s_ref_ == st.s_to;
        if (!arrived) step_t_ = 0;  // from here: time since the intended point arrived
        next = arrived && (std::abs(st.s_to - s_tip_) < 1.5e-3 || step_t_ > 1.0);
        break;
      }
      case Phase::kMark: {
        base_ = st.to;
        s_here_ = st.s_to;
        press_target = p_.motion.mark_force;
        muscle = p_.muscle.trace;
        if (in.in_contact && in.contact_force >= p_.motion.mark_force_threshold) {
          dwell_ += dt;
        } else {
          dwell_ = 0;
        }
        const bool given_up = step_t_ > p_.motion.phase_timeout_s;
        if (dwell_ >= p_.motion.mark_dwell_s || given_up) {
          record_mark(in, given_up && dwell_ < p_.motion.mark_dwell_s);
          out.mark_done_now = true;
          next = true;
        }
        break;
      }
      case Phase::kCoContract:
        base_ = st.to;
        s_here_ = st.s_to;
        press_target = p_.motion.press_force;
        muscle = p_.muscle.clutch;
        out.in_transit = true;
        next = step_t_ >= st.duration;
        break;
      case Phase::kIdle:
      case Phase::kDone:
        next = true;
        break;
    }
    c_target_ = muscle;
    out.phase = st.phase;
    reference = base_;
    if (next) {
      ++step_;
      if (step_ >= plan_.size()) {
        finish(out);
        hold_ = base_ + offset_;  // keep the last offset: no step in the intended point
      } else {
        begin_step();
      }
    }
  } else {
    c_target_ = p_.muscle.rest;
    out.phase = running_ ? Phase::kDone : Phase::kIdle;
    reference = hold_;
  }

  // Noise processes run while a trial runs (the tool is held still otherwise).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (active) {
    // The guiding force felt: its part across the line in the plane of the paper, at the
    // tool's nearest point (warm-started from the last tick's). Along the line the
    // fixture's virtual mass carries the tool, which says nothing about where the line
    // is; the normal part is the paper's and the pressing's business.
    s_felt_ = task_->path.project_local(task_->plane.project(x), s_felt_, 0.01);
    path::Frame felt_frame;
    task_->path.evaluate(s_felt_, felt_frame);
    const Eigen::Vector3d across = task_->plane.normal.cross(felt_frame.e_t).normalized();
    const Eigen::Vector3d felt =
        in.fixture_force.allFinite() ? Eigen::Vector3d(in.fixture_force.dot(across) * across) : Eigen::Vector3d::Zero();
    const double gtau = p_.motion.guidance_filter_s;
    guidance_ += (felt - guidance_) * (gtau > 0 ? 1.0 - std::exp(-dt / gtau) : 1.0);
    const double gn = guidance_.norm();
    const bool guided = gn > p_.motion.guidance_felt;
    // A visual correction step `dc` loses its part against the felt guidance.
    auto along_guidance = [&](Eigen::Vector3d dc) {
      if (guided) {
        const Eigen::Vector3d g = guidance_ / gn;
        const double against = dc.dot(g);
        if (against < 0) dc -= against * g;
      }
      return dc;
    };
    step_tremor(dt);
    drift_ = drift_at(s_here_);
    const double aim_tau = 0.2;
    aim_ += (aim_target_ - aim_) * (1.0 - std::exp(-dt / aim_tau));
    // Pushed back by the corridor, the person learns where the line is (they practised
    // with it: the line lies about a corridor half-width beyond the push): the part of
    // their misjudgement across the line fades while they feel it, and what they learnt
    // stays with them, fading over guidance_memory_s.
    {
      const Eigen::Vector2d a(across.dot(task_->plane.u), across.dot(task_->plane.v));
      if (guided) {
        const double k = 1.0 - std::exp(-dt / p_.motion.guidance_recentre_s);
        calib_ -= k * a.dot(misjudgement()) * a;
      } else {
        calib_ *= std::exp(-dt / p_.motion.guidance_memory_s);
      }
    }
    const Eigen::Vector2d bias = misjudgement();
    // Visual correction while positioning on a target (not once the mark is pressed).
    const Phase ph = step_ < plan_.size() ? plan_[step_].phase : Phase::kDone;
    // Touching down (on a target or the start of the curve) and marking, until pressed.
    const bool positioning = ph == Phase::kTouchDown && !placed_;
    const Eigen::Vector3d& u = task_->plane.u;
    const Eigen::Vector3d& w = task_->plane.v;
    if (positioning && dt > 0) {
      // 3-D: seen from above and from the side (the tool may need a firmer push along its
      // axis to lengthen through the trocar).
      const Eigen::Vector3d aim_point = reference + bias.x() * u + bias.y() * w;
      Eigen::Vector3d e = aim_point - x;
      const double en = e.norm();
      if (en > p_.motion.visual_dead_band) {
        e *= (en - p_.motion.visual_dead_band) / en;
        correction_ += along_guidance(e * (dt / p_.motion.visual_time_constant_s));
      }
      const double cn = correction_.norm();
      if (cn > p_.motion.visual_max_correction) correction_ *= p_.motion.visual_max_correction / cn;
    } else if (ph == Phase::kTrace && dt > 0) {
      // Tracing: the person sees the tip beside the line (where they believe it is: the
      // drift is what they do not see) and corrects across it, beyond the dead band,
      // with a leak so that the correction stays a nudge (the fixture can still hold the
      // tip closer than the hand would).
      path::Frame f;
      task_->path.evaluate(s_ref_, f);
      const Eigen::Vector3d lateral = task_->plane.normal.cross(f.e_t).normalized();
      const Eigen::Vector2d line = drift_ + calib_;
      const double e = (reference + line.x() * u + line.y() * w - x).dot(lateral);
      const double beyond = std::abs(e) - p_.motion.visual_dead_band;
      if (beyond > 0)
        correction_ += along_guidance(std::copysign(beyond, e) * lateral * (dt / p_.motion.visual_time_constant_s));
      correction_ *= std::exp(-dt / kTraceCorrectionLeak);
      const double cn = correction_.norm();
      if (cn > p_.motion.visual_max_correction) correction_ *= p_.motion.visual_max_correction / cn;
    } else if (ph != Phase::kMark && ph != Phase::kTouchDown) {  // pressing: keep it; otherwise forget it slowly
      correction_ *= std::exp(-dt / 0.5);
    }
    offset = tremor_x_ + correction_ + bias.x() * task_->plane.u + bias.y() * task_->plane.v;
    offset_ = offset;
  }

  // The hand means to press: it aims below the surface by F / K (then relaxes the aim).
  const double scale = 1.0 + p_.hand.cocontraction_stiffening * c_;
  const double k = p_.hand.stiffness * scale, d = p_.hand.damping * scale;
  press_ = approach(press_, active ? press_target : 0.0, dt, 0.15);
  Eigen::Vector3d x_d = reference + offset;
  if (task_ != nullptr) x_d -= (press_ / k) * task_->plane.normal;

  Eigen::Vector3d v_d = Eigen::Vector3d::Zero();
  if (have_x_d_ && dt > 0) v_d = (x_d - x_d_prev_) / dt;
  x_d_prev_ = x_d;
  have_x_d_ = true;

  // Feed-forward push along the planned motion (in the plane of the paper).
  Eigen::Vector3d push_target = Eigen::Vector3d::Zero();
  if (active && dt > 0 && task_ != nullptr) {
    if (hover_waiting_) {
      Eigen::Vector3d to = base_ - x;
      to -= to.dot(task_->plane.normal) * task_->plane.normal;
      const double dn = to.norm();
      if (dn > 1e-9) push_target = (p_.motion.push_force + effort_) * to / dn;
    } else {
      Eigen::Vector3d vb = (base_ - base_prev_) / dt;
      vb -= vb.dot(task_->plane.normal) * task_->plane.normal;
      const double speed = vb.norm();
      const double v_ref = 0.3 * p_.motion.trace_speed * speed_scale_;
      if (speed > 1e-6) push_target = (p_.motion.push_force + effort_) * std::min(1.0, speed / v_ref) * vb / speed;
    }
  }
  base_prev_ = base_;
  for (int i = 0; i < 3; ++i) push_[i] = approach(push_[i], push_target[i], dt, 0.1);

  Eigen::Vector3d f = k * (x_d - x) + d * (v_d - v) - p_.hand.mass * accel_ + push_;
  const double fn = f.norm();
  if (fn > p_.hand.max_force) f *= p_.hand.max_force / fn;
  if (!f.allFinite()) f.setZero();

  // Muscle drive: first-order contraction / relaxation, per-channel gains and a slow
  // fluctuation (Ornstein-Uhlenbeck, 50 ms).
  c_ = approach(c_, c_target_, dt, c_target_ > c_ ? p_.muscle.rise_time_s : p_.muscle.relax_time_s);
  if (dt > 0) {
    const double a = std::exp(-dt / 0.05), b = p_.muscle.noise * std::sqrt(1 - a * a);
    for (int ch = 0; ch < kChannels; ++ch) channel_noise_[ch] = a * channel_noise_[ch] + b * normal_(rng_);
  }
  for (int ch = 0; ch < kChannels; ++ch) out.drive[ch] = std::clamp(c_ * channel_gain_[ch] + channel_noise_[ch], 0.0, 1.0);

  out.force = f;
  out.intended = x_d;
  out.reference = reference;
  out.tremor = tremor_x_;
  out.drift = drift_;
  out.misjudgement = misjudgement();
  out.co_contraction = std::clamp(c_, 0.0, 1.0);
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
  if (task_ == nullptr || !running_) {
    out.progress = 0;
  } else if (done_) {
    out.progress = 1;
  } else if (task_->task == 1) {
    const double len = task_->path.length();
    const double s = plan_[std::min(step_, plan_.size() - 1)].phase == Phase::kTrace ? s_ref_ : 0.0;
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
    const double s = st.phase == Phase::kTrace ? (p_.motion.reverse ? len - s_ref_ : s_ref_) : 0.0;
    return head + to_string(st.phase) + " " + std::to_string(static_cast<int>(std::lround(100 * s / len))) + "%";
  }
  const int shown = st.target >= 0 ? st.target + 1 : static_cast<int>(marks_.size()) + 1;
  return head + "target " + std::to_string(std::min(shown, total_targets_)) + "/" + std::to_string(total_targets_) +
         " (" + to_string(st.phase) + ")";
}

}  // namespace avf::sim
