#include "avf/robot/sim_plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace avf::robot {

void DrawingPlaneParams::declare(config::Section& s) {
  const config::Bounds non_negative{.min = 0.0};
  s.boolean("enabled", enabled, "simulate the drawing plane");
  s.numbers("point", point, 3, {.min = -2.0, .max = 2.0}, "m", "a point of the plane (base frame)");
  s.numbers("normal", normal, 3, {.min = -1.0, .max = 1.0}, "",
            "plane normal pointing toward the tool (normalised on use)");
  s.number("stiffness", stiffness, {.min = 0.0, .max = 1e6, .min_exclusive = true}, "N/m",
           "penalty contact stiffness");
  s.number("damping", damping, non_negative, "N*s/m", "contact damping while pressing");
  s.number("friction", friction, {.min = 0.0, .max = 2.0}, "", "Coulomb friction coefficient");
  s.number("slip_velocity", slip_velocity, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "m/s",
           "regularisation velocity of the friction law");
}

void SimParams::declare(config::Section& s, bool with_period) {
  if (with_period)
    s.number("period_s", period_s, {.min = 1e-5, .max = 0.01}, "s", "control period (one step)");
  s.integer("substeps", substeps, {.min = 1, .max = 100}, "", "integration steps per period");
  s.string("integrator", integrator, "integration scheme", {"rk4", "semi_implicit"});
  s.number("friction_velocity", friction_velocity, {.min = 0.0, .max = 1.0, .min_exclusive = true},
           "rad/s", "regularisation velocity of joint Coulomb friction");
  s.number("friction_scale", friction_scale, {.min = 0.0, .max = 10.0}, "",
           "scales the URDF joint Coulomb friction (0: off)");
  s.number("torque_noise", torque_noise, {.min = 0.0, .max = 10.0}, "N*m",
           "standard deviation of the measured-torque noise");
  s.integer("seed", seed, {.min = 0}, "", "noise generator seed");
  s.number("stop_stiffness", stop_stiffness, {.min = 0.0}, "N*m/rad", "end-stop stiffness beyond the limits");
  s.number("stop_damping", stop_damping, {.min = 0.0}, "N*m*s/rad", "end-stop damping");
  s.numbers("initial_q", initial_q, kDof, {.min = -6.3, .max = 6.3}, "rad; m",
            "joint positions at reset");
  s.section("plane", "the drawing plane the tool tip touches",
            [this](config::Section& p) { plane.declare(p); });
}

std::vector<config::Issue> SimParams::validate() const {
  std::vector<config::Issue> issues;
  if (!(period_s > 0 && period_s <= 0.01)) issues.push_back({"period_s", "must be in (0, 0.01] s"});
  if (!(friction_scale >= 0 && std::isfinite(friction_scale)))
    issues.push_back({"friction_scale", "must be finite and >= 0"});
  if (substeps < 1) issues.push_back({"substeps", "must be >= 1"});
  if (integrator != "rk4" && integrator != "semi_implicit")
    issues.push_back({"integrator", "must be rk4 or semi_implicit, got " + integrator});
  if (substeps >= 1 && !(period_s / substeps <= 0.001 + 1e-12))
    issues.push_back({"substeps", "integration step period_s/substeps must be <= 1 ms (>= 1 kHz)"});
  const Eigen::Vector3d n(plane.normal[0], plane.normal[1], plane.normal[2]);
  if (!(n.norm() > 1e-6)) issues.push_back({"plane.normal", "must not be zero"});
  for (double qi : initial_q)
    if (!std::isfinite(qi)) issues.push_back({"initial_q", "must be finite"});
  return issues;
}

void SimPlant::configure(const ModelParams& model, const SimParams& params) {
  RobotModel m;
  m.configure(model);
  configure(std::move(m), params);
}

void SimPlant::configure(RobotModel model, const SimParams& params) {
  auto issues = params.validate();
  if (!issues.empty()) throw config::ConfigError("simulation", std::move(issues));
  if (!model.configured()) throw std::runtime_error("simulation: model not configured");
  model_ = std::move(model);
  p_ = params;
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kDof; ++i) {
    const JointInfo& j = model_.joints()[static_cast<std::size_t>(i)];
    damping_(i) = j.damping;
    coulomb_(i) = j.friction * p_.friction_scale;
    lower_(i) = std::isfinite(j.lower) ? j.lower : -inf;
    upper_(i) = std::isfinite(j.upper) ? j.upper : inf;
  }
  plane_point_ = Eigen::Vector3d(p_.plane.point);
  plane_normal_ = Eigen::Vector3d(p_.plane.normal).normalized();
  rng_.seed(static_cast<std::uint64_t>(p_.seed));
  reset();
}

void SimPlant::reset(const VectorJ& q_in, const VectorJ& qd_in) {
  const VectorJ q = q_in, qd = qd_in;  // the arguments may alias s_ (reset(state().q, ...))
  s_ = SimState{};
  s_.q = q;
  s_.qd = qd;
  tau_motor_.setZero();
  model_.compute(q, qd, RobotModel::What{.dynamics = true, .coriolis = false, .flange = false}, k_);
  s_.p_tcp = k_.p_tcp;
  s_.v_tcp = k_.J_tcp.topRows<3>() * qd;
  s_.tau_motor = k_.g;        // as if gravity-compensated
  s_.tau_measured = k_.g;
}

void SimPlant::reposition() {
  const double t = s_.t;
  reset();
  s_.t = t;
  rng_.seed(static_cast<std::uint64_t>(p_.seed));
  noise_.reset();
}

void SimPlant::set_hand_wrench(const Eigen::Vector3d& force, const Eigen::Vector3d& moment) {
  s_.f_hand_base = force.allFinite() ? force : Eigen::Vector3d::Zero();
  s_.m_hand_base = moment.allFinite() ? moment : Eigen::Vector3d::Zero();
}

void SimPlant::set_tip_anchor(bool enabled, const Eigen::Vector3d& point, double stiffness,
                              double damping) {
  anchor_on_ = enabled;
  anchor_point_ = point;
  anchor_k_ = stiffness;
  anchor_d_ = damping;
}

VectorJ SimPlant::friction(const VectorJ& qd) const {
  // Viscous plus Coulomb, regularised with tanh so the ODE stays smooth.
  return -damping_.cwiseProduct(qd) -
         coulomb_.cwiseProduct((qd / p_.friction_velocity).array().tanh().matrix());
}

void SimPlant::acceleration(const VectorJ& q, const VectorJ& qd, VectorJ& qdd, Tip& tip) {
  model_.compute(q, qd, RobotModel::What{.dynamics = true, .coriolis = true, .flange = false}, k_);
  contact(k_.p_tcp, k_.J_tcp.topRows<3>() * qd, tip);

  Eigen::Matrix<double, 6, 1> wrench;
  wrench.head<3>() = s_.f_hand_base + tip.f_plane + tip.f_anchor;
  wrench.tail<3>() = s_.m_hand_base;
  VectorJ tau = tau_motor_ + friction(qd) + k_.J_tcp.transpose() * wrench - k_.c - k_.g;
  for (int i = 0; i < kDof; ++i) {  // end stops
    if (q(i) > upper_(i)) tau(i) -= p_.stop_stiffness * (q(i) - upper_(i)) + p_.stop_damping * qd(i);
    if (q(i) < lower_(i)) tau(i) -= p_.stop_stiffness * (q(i) - lower_(i)) + p_.stop_damping * qd(i);
  }
  llt_.compute(k_.M);
  qdd = llt_.solve(tau);
}

void SimPlant::contact(const Eigen::Vector3d& p, const Eigen::Vector3d& v, Tip& tip) const {
  tip.f_plane.setZero();
  tip.in_contact = false;
  tip.penetration = 0;
  if (p_.plane.enabled) {
    const double depth = (plane_point_ - p).dot(plane_normal_);
    if (depth > 0) {
      const double vn = v.dot(plane_normal_);
      const double fn = std::max(0.0, p_.plane.stiffness * depth - p_.plane.damping * vn);
      const Eigen::Vector3d vt = v - vn * plane_normal_;
      const double slip = std::sqrt(vt.squaredNorm() + p_.plane.slip_velocity * p_.plane.slip_velocity);
      tip.f_plane = fn * plane_normal_ - (p_.plane.friction * fn / slip) * vt;
      tip.in_contact = fn > 0;
      tip.penetration = depth;
    }
  }
  tip.f_anchor.setZero();
  if (anchor_on_) tip.f_anchor = -anchor_k_ * (p - anchor_point_) - anchor_d_ * v;
}

bool SimPlant::step(const VectorJ& tau_motor, double dt) {
  if (!tau_motor.allFinite() || !(dt > 0) || !std::isfinite(dt)) return false;
  tau_motor_ = tau_motor;
  const double h = dt / p_.substeps;
  VectorJ q = s_.q, qd = s_.qd;
  VectorJ a1, a2, a3, a4;
  Tip tip{};
  const bool rk4 = p_.integrator == "rk4";
  for (int i = 0; i < p_.substeps; ++i) {
    if (rk4) {
      acceleration(q, qd, a1, tip);
      const VectorJ q2 = q + 0.5 * h * qd, qd2 = qd + 0.5 * h * a1;
      acceleration(q2, qd2, a2, tip);
      const VectorJ q3 = q + 0.5 * h * qd2, qd3 = qd + 0.5 * h * a2;
      acceleration(q3, qd3, a3, tip);
      const VectorJ q4 = q + h * qd3, qd4 = qd + h * a3;
      acceleration(q4, qd4, a4, tip);
      q += (h / 6.0) * (qd + 2.0 * qd2 + 2.0 * qd3 + qd4);
      qd += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    } else {
      acceleration(q, qd, a1, tip);
      qd += h * a1;
      q += h * qd;
    }
  }
  if (!q.allFinite() || !qd.allFinite()) return false;
  s_.q = q;
  s_.qd = qd;
  s_.t += dt;
  // Outputs at the new state (tip forces evaluated there, not at the last stage).
  model_.compute(q, qd, RobotModel::What{.dynamics = false, .coriolis = false, .flange = false}, k_);
  contact(k_.p_tcp, k_.J_tcp.topRows<3>() * qd, tip);
  s_.p_tcp = k_.p_tcp;
  s_.v_tcp = k_.J_tcp.topRows<3>() * qd;
  s_.f_plane_base = tip.f_plane;
  s_.f_anchor_base = tip.f_anchor;
  s_.f_contact_base = tip.f_plane + tip.f_anchor;
  s_.in_contact = tip.in_contact;
  s_.penetration = tip.penetration;
  s_.tau_motor = tau_motor_;
  s_.tau_measured = tau_motor_ + friction(qd);
  if (p_.torque_noise > 0) {
    for (int i = 0; i < kDof; ++i) s_.tau_measured(i) += p_.torque_noise * noise_(rng_);
  }
  return true;
}

bool SimBackend::read(BackendState& state) {
  const SimState& s = plant_.state();
  state.stamp_ns = static_cast<std::int64_t>(std::llround(s.t * 1e9));
  state.q = s.q;
  state.qd = s.qd;
  state.tau_measured = s.tau_measured;
  state.in_contact = s.in_contact;
  state.contact_force = std::max(0.0, s.f_plane_base.dot(plant_.plane_normal()));
  return true;
}

}  // namespace avf::robot
