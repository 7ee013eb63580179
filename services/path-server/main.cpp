// path-server: kinesthetic-teaching recording, the path library and the latched active
// path (issue 6). Here: the I/O skeleton (robot state in, session commands in, the
// latched path writer, command replies out).
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  std::filesystem::path library_dir = "paths";
  void declare(config::Section& top) {
    top.section("path_server", "path-server", [this](config::Section& s) {
      s.path("library_dir", library_dir, "directory of the path library");
    });
  }
};

void run(ServiceContext& ctx, Params&) {
  dds::Writer<msg::Path> path_writer(ctx.participant());
  dds::Writer<msg::CommandReply> reply_writer(ctx.participant());
  auto& states = ctx.counter("robot_states_received");
  auto& commands = ctx.counter("commands_received");
  dds::Reader<msg::RobotState> state_reader(
      ctx.participant(),
      [&](const msg::RobotState&, const auto&) { states.fetch_add(1, std::memory_order_relaxed); });
  dds::Reader<msg::SessionCommand> command_reader(
      ctx.participant(), [&](const msg::SessionCommand&, const auto&) { commands.fetch_add(1); });
  ctx.ready("no active path");
  while (ctx.wait_for_stop(std::chrono::milliseconds(200))) {
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("path-server", argc, argv, avf::run);
}
