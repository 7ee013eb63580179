// fixture-controller: the shell around avf::fixture::VirtualFixture.
//
// Every RobotState is answered, in the middleware's listener thread, with a
// FixtureCommand carrying the same seq, and a FixtureState for telemetry. The path,
// the activation and live parameters arrive on other threads and are handed to the
// control callback through try-lock boxes (avf/latest.hpp); nothing in the callback
// allocates, blocks or logs. Zero force while there is no path, no valid state, the
// operator enable is released, the fixture is switched off, or the clutch is open.
#include <deque>

#include "avf/dds/fixture_msg.hpp"
#include "avf/dds/path_msg.hpp"
#include "avf/latest.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  fixture::FixtureParams fixture;
  bool enabled_at_start = true;
  bool require_robot_enable = true;
  double activation_timeout_s = 0.25;

  void declare(config::Section& top) {
    top.section("fixture", "fixture-controller", [this](config::Section& s) {
      fixture.declare(s);
      s.boolean("enabled_at_start", enabled_at_start,
                "render the fixture from the start (vfctl switches it for free/vf trials)");
      s.boolean("require_robot_enable", require_robot_enable,
                "render only while the robot state reports the operator enable (pedal)");
      s.number("activation_timeout_s", activation_timeout_s, {.min = 0.0, .max = 10.0, .min_exclusive = true},
               "s", "an activation older than this counts as stale: clutch closed, gamma 0");
      const auto issues = fixture.validate();
      for (const auto& i : issues) s.require(false, i.key, i.reason);
    });
  }
};

struct ActivationBox {
  double gamma = 0;
  bool clutch_open = false;
  std::int64_t received_ns = 0;  // monotonic
};

std::array<double, 3> arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

void run(ServiceContext& ctx, Params& p) {
  dds::Writer<msg::FixtureCommand> command_writer(ctx.participant());
  dds::Writer<msg::FixtureState> state_writer(ctx.participant());
  dds::Writer<msg::FixtureParameters> parameter_writer(ctx.participant());
  dds::Writer<msg::CommandReply> reply_writer(ctx.participant());
  auto& answered = ctx.counter("commands_sent");
  auto& paths_applied = ctx.counter("paths_applied");
  auto& paths_rejected = ctx.counter("paths_rejected");
  auto& params_rejected = ctx.counter("parameters_rejected");
  auto& inputs_rejected = ctx.counter("states_rejected");

  fixture::VirtualFixture vf;
  vf.configure(p.fixture);

  // Paths are built (allocating) in the path listener; the control callback only swaps
  // a pointer. Old paths stay alive here so none is freed inside the control callback.
  struct PathBox {
    const path::Path* path = nullptr;
    eprosima::fastrtps::fixed_string<64> id;  // fixed: copying it never allocates
    std::uint32_t version = 0;
  };
  std::deque<std::shared_ptr<const path::Path>> keep_alive;
  Latest<PathBox> path_box;
  Latest<ActivationBox> activation_box;
  Latest<fixture::FixtureParams> params_box;
  std::atomic<bool> fixture_on{p.enabled_at_start};
  std::uint32_t applied_revision = 1;
  msg::FixtureParameters params_msg;
  dds::params_to_msg(p.fixture, applied_revision, params_msg);
  parameter_writer.write(params_msg);  // latched: shows every reader what is in force

  // Control-callback state (touched only by the RobotState listener).
  PathBox current_path;
  std::uint64_t path_seen = 0, activation_seen = 0, params_seen = 0;
  ActivationBox activation;
  fixture::FixtureInput in;
  fixture::FixtureOutput out;
  msg::FixtureCommand command;
  msg::FixtureState telemetry;
  const auto activation_timeout_ns = static_cast<std::int64_t>(p.activation_timeout_s * 1e9);

  dds::Reader<msg::RobotState> state_reader(
      ctx.participant(), [&](const msg::RobotState& s, const auto&) {
        if (path_box.try_take(current_path, path_seen)) vf.set_path(current_path.path);
        activation_box.try_take(activation, activation_seen);
        fixture::FixtureParams next;
        if (params_box.try_take(next, params_seen)) vf.configure(next);  // validated upstream
        const bool fresh = monotonic_ns() - activation.received_ns < activation_timeout_ns;
        in.stamp_ns = s.stamp_ns();
        in.x = vec(s.tip_position());
        in.x_dot = vec(s.tip_velocity());
        in.f_h = vec(s.f_h());
        in.gamma = fresh ? activation.gamma : 0.0;
        in.clutch_open = fresh && activation.clutch_open;
        in.enabled = fixture_on.load(std::memory_order_relaxed) &&
                     (!p.require_robot_enable || s.enabled());
        vf.update(in, out);
        if (out.input_rejected) inputs_rejected.fetch_add(1, std::memory_order_relaxed);

        command.stamp_ns(s.stamp_ns());
        command.seq(s.seq());
        command.f_ve(arr(out.f_ve));
        command.engaged(out.engaged);
        command.path_version(current_path.version);
        command_writer.write(command);
        answered.fetch_add(1, std::memory_order_relaxed);

        telemetry.stamp_ns(s.stamp_ns());
        telemetry.seq(s.seq());
        telemetry.path_id(current_path.id);  // fixed_string: copies, no allocation
        telemetry.path_version(current_path.version);
        telemetry.clutch(static_cast<msg::ClutchMode>(out.state));
        telemetry.s(out.s);
        telemetry.s_dot(out.s_dot);
        telemetry.x_d(arr(out.frame.position));
        telemetry.e_t(arr(out.frame.e_t));
        telemetry.e_n(arr(out.frame.e_n));
        telemetry.e_b(arr(out.frame.e_b));
        telemetry.deviation(arr(out.deviation));
        telemetry.deviation_rate(arr(out.deviation_rate));
        telemetry.delta_n(out.delta_n);
        telemetry.delta_b(out.delta_b);
        telemetry.gamma(in.gamma);
        telemetry.f_ve(arr(out.f_ve));
        telemetry.f_ve_tnb(arr(out.f_ve_tnb));
        telemetry.f_h_tnb(arr(out.f_h_tnb));
        state_writer.write(telemetry);
      });

  std::mutex path_mutex;  // guards keep_alive and the status text
  std::string status = "no path: rendering no force";
  dds::Reader<msg::Path> path_reader(ctx.participant(), [&](const msg::Path& m, const auto&) {
    if (m.version() == 0 || m.samples().empty()) {  // "no active path"
      path_box.put({nullptr, "", 0});
      std::lock_guard lock(path_mutex);
      status = "no path: rendering no force";
      return;
    }
    try {
      auto built = std::make_shared<const path::Path>(dds::path_from_msg(m));
      PathBox box{built.get(), m.path_id().to_string(), m.version()};
      std::lock_guard lock(path_mutex);
      keep_alive.push_back(built);
      while (keep_alive.size() > 4) keep_alive.pop_front();  // the control side holds at most the newest
      path_box.put(box);
      paths_applied.fetch_add(1);
      status = "path " + box.id.to_string() + " v" + std::to_string(box.version) + ", " +
               std::to_string(built->length()) + " m";
    } catch (const path::PathError& e) {
      paths_rejected.fetch_add(1);
      ctx.diagnostic(msg::DIAG_ERROR, "path_rejected",
                     "path " + m.path_id().to_string() + " v" + std::to_string(m.version()) +
                         " rejected, keeping the previous one: " + e.what());
    }
  });
  dds::Reader<msg::Activation> activation_reader(
      ctx.participant(), [&](const msg::Activation& a, const auto&) {
        activation_box.put({a.gamma(), a.clutch_open() && !a.stale(), monotonic_ns()});
      });
  std::mutex params_mutex;
  fixture::FixtureParams live = p.fixture;
  dds::Reader<msg::FixtureParameters> parameter_reader(
      ctx.participant(), [&](const msg::FixtureParameters& m, const auto&) {
        std::lock_guard lock(params_mutex);
        if (m.revision() <= applied_revision) return;  // our own echo or an old set
        const auto next = dds::params_from_msg(m, live);
        const auto issues = next.validate();
        if (!issues.empty()) {
          params_rejected.fetch_add(1);
          std::string why;
          for (const auto& i : issues) why += " " + i.key + ": " + i.reason + ";";
          ctx.diagnostic(msg::DIAG_ERROR, "parameters_rejected",
                         "revision " + std::to_string(m.revision()) + " rejected, keeping " +
                             std::to_string(applied_revision) + ":" + why);
          return;
        }
        live = next;
        applied_revision = m.revision();
        params_box.put(live);
        dds::params_to_msg(live, applied_revision, params_msg);
        parameter_writer.write(params_msg);
        ctx.log().info("parameters revision {} applied", applied_revision);
      });
  dds::Reader<msg::SessionCommand> command_reader(
      ctx.participant(), [&](const msg::SessionCommand& c, const auto&) {
        if (c.kind() != msg::COMMAND_FIXTURE_ENABLE) return;
        fixture_on.store(c.value() != 0.0);
        msg::CommandReply r;
        r.stamp_ns(wall_clock_ns());
        r.command_id(c.command_id());
        r.responder("fixture-controller");
        r.ok(true);
        r.message(c.value() != 0.0 ? "fixture on" : "fixture off");
        reply_writer.write(r);
        ctx.log().info("{}", r.message().to_string());
      });

  ctx.ready(status);
  while (ctx.wait_for_stop(std::chrono::milliseconds(200))) {
    std::lock_guard lock(path_mutex);
    ctx.set_state(msg::PROCESS_RUNNING, (fixture_on ? "" : "fixture off; ") + status);
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("fixture-controller", argc, argv, avf::run);
}
