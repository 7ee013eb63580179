#include "avf/fixture/virtual_fixture.hpp"

#include <algorithm>
#include <cmath>

namespace avf::fixture {

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

const std::vector<std::string> kShapeNames = {"rectangular", "elliptical", "stadium"};

}  // namespace

const char* to_string(ClutchState s) {
  switch (s) {
    case ClutchState::kNoPath: return "no_path";
    case ClutchState::kEngaged: return "engaged";
    case ClutchState::kShrinking: return "shrinking";
    case ClutchState::kWidening: return "widening";
    case ClutchState::kDisabled: return "disabled";
  }
  return "?";
}

void FixtureParams::declare(config::Section& s) {
  std::string shape_name = kShapeNames[static_cast<std::size_t>(shape)];
  s.string("shape", shape_name, "corridor shape (paper: rectangular; smoother alternatives)",
           kShapeNames);
  shape = static_cast<CorridorShape>(
      std::find(kShapeNames.begin(), kShapeNames.end(), shape_name) - kShapeNames.begin());
  const config::Bounds positive{.min = 0.0, .min_exclusive = true};
  const config::Bounds non_negative{.min = 0.0};
  s.number("virtual_mass", virtual_mass, positive, "kg", "m of the virtual mass on the path");
  s.number("virtual_damping", virtual_damping, non_negative, "N*s/m", "b of the virtual mass");
  s.number("k_t", k_t, positive, "N/m", "tangential coupling stiffness");
  s.number("d_t", d_t, non_negative, "N*s/m", "tangential coupling damping");
  s.number("k_n", k_n, positive, "N/m", "corridor stiffness along e_n (tool axis)");
  s.number("k_b", k_b, positive, "N/m", "corridor stiffness along e_b");
  s.number("d_n", d_n, non_negative, "N*s/m", "corridor damping D_n along e_n");
  s.number("d_b", d_b, non_negative, "N*s/m", "corridor damping D_b along e_b");
  s.number("delta_bar_n", delta_bar_n, {.min = 0.0, .max = 0.1, .min_exclusive = true}, "m",
           "nominal corridor half-width along e_n");
  s.number("delta_bar_b", delta_bar_b, {.min = 0.0, .max = 0.1, .min_exclusive = true}, "m",
           "nominal corridor half-width along e_b");
  s.number("alpha", alpha, {.min = 0.0, .max = 1.0}, "",
           "damping transition band as a fraction of delta (paper's alpha)");
  s.number("f_max", f_max, {.min = 0.0, .max = 100.0, .min_exclusive = true}, "N",
           "saturation of |f_ve|");
  s.number("f_rate_max", f_rate_max, positive, "N/s", "saturation of |d f_ve / dt|");
  s.number("dt_max", dt_max, {.min = 0.0, .max = 0.1, .min_exclusive = true}, "s",
           "time step from the stamps is clamped to this");
  s.number("projection_window", projection_window, {.min = 0.0, .max = 1.0, .min_exclusive = true},
           "m", "local projection searches +- this around the virtual mass");
}

std::vector<config::Issue> FixtureParams::validate() const {
  // Messages are built only for a failing key: validate() of a good set allocates nothing.
  std::vector<config::Issue> issues;
  auto fail = [&](const char* key, const char* rule, double v) {
    issues.push_back({key, std::string(rule) + ", got " + std::to_string(v)});
  };
  auto pos = [&](double v, const char* key) {
    if (!(std::isfinite(v) && v > 0)) fail(key, "must be finite and > 0", v);
  };
  auto nonneg = [&](double v, const char* key) {
    if (!(std::isfinite(v) && v >= 0)) fail(key, "must be finite and >= 0", v);
  };
  if (shape != CorridorShape::kRectangular && shape != CorridorShape::kElliptical &&
      shape != CorridorShape::kStadium) {
    fail("shape", "unknown corridor shape", static_cast<double>(shape));
  }
  pos(virtual_mass, "virtual_mass");
  nonneg(virtual_damping, "virtual_damping");
  pos(k_t, "k_t");
  nonneg(d_t, "d_t");
  pos(k_n, "k_n");
  pos(k_b, "k_b");
  nonneg(d_n, "d_n");
  nonneg(d_b, "d_b");
  pos(delta_bar_n, "delta_bar_n");
  pos(delta_bar_b, "delta_bar_b");
  if (!(std::isfinite(alpha) && alpha >= 0 && alpha <= 1)) fail("alpha", "must be in [0, 1]", alpha);
  pos(f_max, "f_max");
  pos(f_rate_max, "f_rate_max");
  pos(dt_max, "dt_max");
  pos(projection_window, "projection_window");
  return issues;
}

void VirtualFixture::configure(const FixtureParams& params) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("fixture parameters", std::move(issues));
  p_ = params;
  gains_ = {p_.shape, p_.k_n, p_.k_b, p_.d_n, p_.d_b, p_.alpha};
  nominal_ = {p_.delta_bar_n, p_.delta_bar_b};
}

void VirtualFixture::set_path(const path::Path* path) {
  if (path != path_) engaged_ = false;
  path_ = path;
}

void VirtualFixture::reset() { engaged_ = false; }

void VirtualFixture::frame_and_deviation(const Eigen::Vector3d& x, const Eigen::Vector3d& x_dot,
                                         FixtureOutput& out) const {
  path_->evaluate(s_, out.frame);
  const auto& f = out.frame;
  const Eigen::Vector3d dev = x - f.position;
  // x~' = x' - e_t s' (the frame's rotation is second order here and left out).
  const Eigen::Vector3d rate = x_dot - f.e_t * s_dot_;
  out.deviation = {f.e_t.dot(dev), f.e_n.dot(dev), f.e_b.dot(dev)};
  out.deviation_rate = {f.e_t.dot(rate), f.e_n.dot(rate), f.e_b.dot(rate)};
}

void VirtualFixture::engage(const FixtureInput& in) {
  // Paper contribution iii: start at the projection, with the tool's tangential speed
  // (zero velocity relative to it), the corridor at the current deviation.
  s_ = path_->project_global(in.x);
  path::Frame f;
  path_->evaluate(s_, f);
  s_dot_ = f.e_t.dot(in.x_dot);
  const Eigen::Vector3d dev = in.x - f.position;
  const Eigen::Vector2d dev_nb(f.e_n.dot(dev), f.e_b.dot(dev));
  previous_reach_ = containing_scale(p_.shape, dev_nb, nominal_);
  scale_ = previous_reach_.cwiseMax(1.0);
  engaged_ = true;
}

void VirtualFixture::limit(const Eigen::Vector3d& wanted, double dt, Eigen::Vector3d& out) {
  Eigen::Vector3d f = wanted;
  const double n = f.norm();
  if (n > p_.f_max) f *= p_.f_max / n;
  const Eigen::Vector3d step = f - f_last_;
  const double max_step = p_.f_rate_max * dt;
  const double sn = step.norm();
  if (sn > max_step) f = f_last_ + step * (max_step / sn);
  f_last_ = f;
  out = f;
}

void VirtualFixture::update(const FixtureInput& in, FixtureOutput& out) {
  double dt = 0;
  if (have_stamp_) dt = std::clamp(static_cast<double>(in.stamp_ns - last_stamp_ns_) * 1e-9, 0.0, p_.dt_max);
  have_stamp_ = true;
  last_stamp_ns_ = in.stamp_ns;
  out.input_rejected = false;

  const bool valid = finite(in.x) && finite(in.x_dot) && finite(in.f_h) && std::isfinite(in.gamma);
  if (path_ == nullptr || path_->empty() || !valid || !in.enabled) {
    out.state = (path_ == nullptr || path_->empty() || !valid) ? ClutchState::kNoPath
                                                                : ClutchState::kDisabled;
    out.input_rejected = !valid;
    out.engaged = false;
    engaged_ = false;
    limit(Eigen::Vector3d::Zero(), dt, out.f_ve);
    if (!valid) {  // never carry a force computed before a bad input
      f_last_.setZero();
      out.f_ve.setZero();
    }
    out.f_ve_tnb.setZero();
    out.delta_n = nominal_[0];
    out.delta_b = nominal_[1];
    return;
  }
  if (!engaged_) engage(in);

  Eigen::Vector3d f_wanted = Eigen::Vector3d::Zero();
  if (in.clutch_open) {
    // Manual widening: the mass follows the tool's projection, the corridor opens to
    // the deviation, and the constraint force is null. The projection is global: with
    // the clutch open the tool may leave the path and come back to it anywhere (Task 3's
    // transits cut across the curve), and a local search from the old point stays
    // behind a corner, so the corridor would re-engage far from the tool.
    s_ = path_->project_global(in.x);
    path::Frame f;
    path_->evaluate(s_, f);
    s_dot_ = f.e_t.dot(in.x_dot);
    frame_and_deviation(in.x, in.x_dot, out);
    previous_reach_ = containing_scale(p_.shape, out.deviation.tail<2>(), nominal_);
    scale_ = previous_reach_.cwiseMax(1.0);
    out.state = ClutchState::kWidening;
  } else {
    frame_and_deviation(in.x, in.x_dot, out);
    // Automatic shrinking: follow the deviation only while it decreases, never below
    // nominal, so re-engagement produces no elastic force.
    const Eigen::Vector2d reach = containing_scale(p_.shape, out.deviation.tail<2>(), nominal_);
    for (int i = 0; i < 2; ++i) {
      if (reach[i] < previous_reach_[i]) scale_[i] = std::max(1.0, std::min(scale_[i], reach[i]));
    }
    previous_reach_ = reach;
    const Eigen::Vector2d delta = nominal_.cwiseProduct(scale_);
    const double f_t = -(p_.k_t * out.deviation[0] + p_.d_t * out.deviation_rate[0]);
    const Eigen::Vector2d f_nb =
        corridor_force(gains_, out.deviation.tail<2>(), out.deviation_rate.tail<2>(), delta);
    f_wanted = f_t * out.frame.e_t + f_nb[0] * out.frame.e_n + f_nb[1] * out.frame.e_b;
    out.state = (scale_.array() > 1.0 + 1e-9).any() ? ClutchState::kShrinking : ClutchState::kEngaged;
  }

  limit(f_wanted, dt, out.f_ve);
  const auto& fr = out.frame;
  out.f_ve_tnb = {fr.e_t.dot(out.f_ve), fr.e_n.dot(out.f_ve), fr.e_b.dot(out.f_ve)};
  out.f_h_tnb = {fr.e_t.dot(in.f_h), fr.e_n.dot(in.f_h), fr.e_b.dot(in.f_h)};

  if (!in.clutch_open) {
    // Paper eq. (MassDynamics): m s'' + b s' = f_h,t - f_ve,t, semi-implicit Euler.
    const double s_ddot = (out.f_h_tnb[0] - out.f_ve_tnb[0] - p_.virtual_damping * s_dot_) / p_.virtual_mass;
    s_dot_ += s_ddot * dt;
    s_ += s_dot_ * dt;
    if (!path_->closed()) {
      if (s_ <= 0.0) { s_ = 0.0; s_dot_ = std::max(0.0, s_dot_); }
      if (s_ >= path_->length()) { s_ = path_->length(); s_dot_ = std::min(0.0, s_dot_); }
    } else {
      s_ = path_->normalise(s_);
    }
  }
  out.s = s_;
  out.s_dot = s_dot_;
  out.delta_n = nominal_[0] * scale_[0];
  out.delta_b = nominal_[1] * scale_[1];
  out.engaged = out.state == ClutchState::kEngaged || out.state == ClutchState::kShrinking;
}

}  // namespace avf::fixture
