// intent-estimator: EMG frames in, activation gamma and the clutch decision out
// (issue 5). Here: the I/O skeleton; with no calibration the clutch stays closed,
// which is the specified behaviour until one exists.
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  void declare(config::Section& top) {
    top.section("intent", "intent-estimator", [](config::Section&) {});
  }
};

void run(ServiceContext& ctx, Params&) {
  dds::Writer<msg::Activation> activation_writer(ctx.participant());
  dds::Writer<msg::Calibration> calibration_writer(ctx.participant());
  auto& frames = ctx.counter("emg_frames_received");
  msg::Activation activation;
  std::uint64_t seq = 0;
  dds::Reader<msg::EmgFrame> frame_reader(
      ctx.participant(), [&](const msg::EmgFrame& f, const auto&) {
        frames.fetch_add(1, std::memory_order_relaxed);
        activation.stamp_ns(f.stamp_ns());
        activation.seq(seq++);
        activation.gamma(0.0);
        activation.clutch_open(false);
        activation.calibrated(false);
        activation_writer.write(activation);
      });
  dds::Reader<msg::SessionCommand> command_reader(ctx.participant(),
                                                  [](const msg::SessionCommand&, const auto&) {});
  ctx.ready("no calibration: clutch closed");
  while (ctx.wait_for_stop(std::chrono::milliseconds(200))) {
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("intent-estimator", argc, argv, avf::run);
}
