// sim-operator: the simulated surgeon (issue 7). Here: the I/O skeleton: a hand wrench
// answering every robot state, the muscle drive at 100 Hz, the pedal at 10 Hz.
#include "avf/latest.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  bool pedal_pressed = true;
  void declare(config::Section& top) {
    top.section("sim_operator", "sim-operator", [this](config::Section& s) {
      s.boolean("pedal_pressed", pedal_pressed, "hold the enable pedal");
    });
  }
};

void run(ServiceContext& ctx, Params& p) {
  dds::Writer<msg::HandWrench> wrench_writer(ctx.participant());
  dds::Writer<msg::MuscleDrive> drive_writer(ctx.participant());
  dds::Writer<msg::Pedal> pedal_writer(ctx.participant());
  msg::HandWrench wrench;
  dds::Reader<msg::RobotState> state_reader(
      ctx.participant(), [&](const msg::RobotState& s, const auto&) {
        wrench.stamp_ns(s.stamp_ns());
        wrench.seq(s.seq());
        wrench_writer.write(wrench);
      });
  dds::Reader<msg::Path> path_reader(ctx.participant(), [](const msg::Path&, const auto&) {});
  msg::MuscleDrive drive;
  msg::Pedal pedal;
  pedal.source("sim-operator");
  PeriodicLoop loop(10'000'000);
  ctx.attach_loop(&loop);
  ctx.ready("idle");
  loop.start();
  for (std::uint64_t seq = 0; !ctx.stop_requested(); ++seq) {
    loop.wait_next();
    ctx.alive();
    drive.stamp_ns(wall_clock_ns());
    drive.seq(seq);
    drive_writer.write(drive);
    if (seq % 10 == 0) {
      pedal.stamp_ns(wall_clock_ns());
      pedal.seq(seq / 10);
      pedal.pressed(p.pedal_pressed);
      pedal_writer.write(pedal);
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("sim-operator", argc, argv, avf::run);
}
