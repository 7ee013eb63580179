// fixture-controller: answers every RobotState with a FixtureCommand carrying the same
// sequence number, and publishes FixtureState for telemetry. Inputs: the latched path,
// the activation (gamma, clutch) and live parameters.
// The fixture law itself arrives with issue 3; until then it renders no force
// (engaged = false), which is the defined output while it has no path.
#include "avf/latest.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  void declare(config::Section& top) {
    top.section("fixture", "fixture-controller", [](config::Section&) {});
  }
};

void run(ServiceContext& ctx, Params&) {
  dds::Writer<msg::FixtureCommand> command_writer(ctx.participant());
  dds::Writer<msg::FixtureState> state_writer(ctx.participant());
  auto& answered = ctx.counter("commands_sent");
  auto& paths = ctx.counter("paths_received");
  auto& activations = ctx.counter("activations_received");

  Latest<msg::Activation> activation;
  std::mutex path_mutex;
  std::string path_id;
  std::uint32_t path_version = 0;

  msg::FixtureCommand command;
  msg::FixtureState telemetry;
  dds::Reader<msg::RobotState> state_reader(
      ctx.participant(), [&](const msg::RobotState& s, const auto&) {
        command.stamp_ns(s.stamp_ns());
        command.seq(s.seq());
        command.f_ve({0.0, 0.0, 0.0});
        command.engaged(false);
        command.path_version(0);
        command_writer.write(command);
        answered.fetch_add(1, std::memory_order_relaxed);
        telemetry.stamp_ns(s.stamp_ns());
        telemetry.seq(s.seq());
        telemetry.clutch(msg::CLUTCH_NO_PATH);
        state_writer.write(telemetry);
      });
  dds::Reader<msg::Path> path_reader(ctx.participant(), [&](const msg::Path& p, const auto&) {
    std::lock_guard lock(path_mutex);
    path_id = p.path_id().to_string();
    path_version = p.version();
    paths.fetch_add(1);
  });
  dds::Reader<msg::Activation> activation_reader(
      ctx.participant(), [&](const msg::Activation& a, const auto&) {
        activation.put(a);
        activations.fetch_add(1, std::memory_order_relaxed);
      });
  dds::Reader<msg::FixtureParameters> parameter_reader(
      ctx.participant(), [](const msg::FixtureParameters&, const auto&) {});

  ctx.ready("no path: rendering no force");
  while (ctx.wait_for_stop(std::chrono::milliseconds(200))) {
    std::lock_guard lock(path_mutex);
    if (path_version != 0) {
      ctx.set_state(msg::PROCESS_RUNNING, "path " + path_id + " v" + std::to_string(path_version));
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("fixture-controller", argc, argv, avf::run);
}
