#include "avf/dds/fixture_msg.hpp"

#include <cstring>

namespace avf::dds {

namespace {

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

void copy3(const std::array<double, 3>& from, double (&to)[3]) { std::memcpy(to, from.data(), sizeof(to)); }

Eigen::Vector3d vec(const double (&a)[3]) { return {a[0], a[1], a[2]}; }

struct Renamed {
  const char* config_key;
  const char* field;
};
constexpr Renamed kRenamed[] = {{"k_coupling", "k_t"}, {"d_coupling", "d_t"}, {"f_ve_max", "f_max"}};

}  // namespace

void params_to_msg(const fixture::FixtureParams& p, std::uint32_t revision, msg::FixtureParameters& m) {
  m.revision(revision);
  m.request_id(0);  // the set in force, not a request
  m.requester("");
  m.shape(static_cast<msg::CorridorShape>(p.shape));
  m.virtual_mass(p.virtual_mass);
  m.virtual_damping(p.virtual_damping);
  m.k_t(p.k_coupling);
  m.d_t(p.d_coupling);
  m.k_n(p.k_n);
  m.k_b(p.k_b);
  m.d_n(p.d_n);
  m.d_b(p.d_b);
  m.delta_bar_n(p.delta_bar_n);
  m.delta_bar_b(p.delta_bar_b);
  m.alpha(p.alpha);
  m.f_max(p.f_ve_max);
  m.f_rate_max(p.f_rate_max);
}

fixture::FixtureParams params_from_msg(const msg::FixtureParameters& m, fixture::FixtureParams base) {
  base.shape = static_cast<fixture::CorridorShape>(m.shape());
  base.virtual_mass = m.virtual_mass();
  base.virtual_damping = m.virtual_damping();
  base.k_coupling = m.k_t();
  base.d_coupling = m.d_t();
  base.k_n = m.k_n();
  base.k_b = m.k_b();
  base.d_n = m.d_n();
  base.d_b = m.d_b();
  base.delta_bar_n = m.delta_bar_n();
  base.delta_bar_b = m.delta_bar_b();
  base.alpha = m.alpha();
  base.f_ve_max = m.f_max();
  base.f_rate_max = m.f_rate_max();
  return base;
}

std::string message_field(const std::string& config_key) {
  for (const auto& r : kRenamed) {
    if (config_key == r.config_key) return r.field;
  }
  return config_key;
}

std::string params_refusal(const std::vector<config::Issue>& issues) {
  std::string why;
  for (const auto& i : issues) {
    if (!why.empty()) why += "; ";
    why += i.key;
    const std::string field = message_field(i.key);
    if (field != i.key) why += " (field " + field + ")";
    why += ": " + i.reason;
  }
  return why;
}

fixture::ForceBudget budget_from_msg(const msg::ForceBudget& m) {
  return {.f_ve_limit = m.f_ve_limit(),
          .f_ve_rate_limit = m.f_ve_rate_limit(),
          .period_s = m.period_s(),
          .k_max = m.k_max(),
          .d_max = m.d_max()};
}

std::string outcome_text(const std::string& message, const std::vector<config::Issue>& issues) {
  return issues.empty() ? message : message + ": " + params_refusal(issues);
}

void from_msg(const msg::RobotState& m, RobotStateSample& out) {
  out.seq = m.seq();
  out.stamp_ns = m.stamp_ns();
  copy3(m.tip_position(), out.tip_position);
  copy3(m.tip_velocity(), out.tip_velocity);
  copy3(m.f_h(), out.f_h);
  out.enabled = m.enabled();
}

void to_input(const RobotStateSample& s, fixture::FixtureInput& in) {
  in.stamp_ns = s.stamp_ns;
  in.x = vec(s.tip_position);
  in.x_dot = vec(s.tip_velocity);
  in.f_h = vec(s.f_h);
}

void to_input(const RobotStateSample& s, double gamma, bool clutch_open, bool enabled,
              fixture::FixtureInput& in) {
  to_input(s, in);
  in.gamma = gamma;
  in.clutch_open = clutch_open;
  in.enabled = enabled;
}

void to_msg(const fixture::FixtureOutput& out, std::int64_t stamp_ns, std::uint64_t seq,
            std::uint32_t path_version, msg::FixtureCommand& m) {
  m.stamp_ns(stamp_ns);
  m.seq(seq);
  m.f_ve(arr(out.f_ve));
  m.engaged(out.engaged);
  m.path_version(path_version);
}

void to_msg(const FixtureTelemetry& t, msg::FixtureState& m) {
  const auto& out = t.out;
  m.stamp_ns(t.stamp_ns);
  m.seq(t.seq);
  m.path_id(t.path.c_str());  // fixed_string: copies, no allocation
  m.path_version(t.path.version);
  m.clutch(static_cast<msg::ClutchMode>(out.state));
  m.s(out.s);
  m.s_dot(out.s_dot);
  m.x_d(arr(out.frame.position));
  m.e_t(arr(out.frame.e_t));
  m.e_n(arr(out.frame.e_n));
  m.e_b(arr(out.frame.e_b));
  m.deviation(arr(out.deviation));
  m.deviation_rate(arr(out.deviation_rate));
  m.delta_n(out.delta_n);
  m.delta_b(out.delta_b);
  m.gamma(t.gamma);
  m.f_ve(arr(out.f_ve));
  m.f_ve_tnb(arr(out.f_ve_tnb));
  m.f_h_tnb(arr(out.f_h_tnb));
}

}  // namespace avf::dds
