// myo-bridge: EMG acquisition (issue 5: Myo armband over BLED112, replay, synthetic).
// Here: the I/O skeleton with the synthetic source's cadence: EMG frames of two samples
// at 100 Hz (200 samples/s, as the Myo), amplitude following the muscle drive.
#include <random>

#include "avf/latest.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  double rest_noise = 2.0;
  double full_scale = 100.0;
  void declare(config::Section& top) {
    top.section("myo_bridge", "myo-bridge", [this](config::Section& s) {
      s.number("rest_noise", rest_noise, {.min = 0.0, .max = 127.0}, "device units",
               "standard deviation of the resting noise floor");
      s.number("full_scale", full_scale, {.min = 0.0, .max = 127.0}, "device units",
               "standard deviation at full muscle drive");
    });
  }
};

void run(ServiceContext& ctx, Params& p) {
  dds::Writer<msg::EmgFrame> frame_writer(ctx.participant());
  dds::Writer<msg::EmgDeviceStatus> status_writer(ctx.participant());
  Latest<msg::MuscleDrive> drive;
  dds::Reader<msg::MuscleDrive> drive_reader(
      ctx.participant(), [&](const msg::MuscleDrive& d, const auto&) { drive.put(d); });
  auto& sent = ctx.counter("samples_sent");

  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  msg::EmgFrame frame;
  frame.source(msg::EMG_SOURCE_SYNTHETIC);
  frame.sample_rate_hz(200.0);
  frame.samples().resize(2);
  msg::EmgDeviceStatus status;
  status.source(msg::EMG_SOURCE_SYNTHETIC);
  status.device("synthetic");
  status.connected(true);
  status.battery_percent(-1);

  msg::MuscleDrive current;
  std::uint64_t seen = 0, sample_index = 0;
  PeriodicLoop loop(10'000'000);  // one frame of two 5 ms samples every 10 ms
  ctx.attach_loop(&loop);
  ctx.ready("synthetic source streaming");
  loop.start();
  const std::int64_t t0 = monotonic_ns();
  for (std::uint64_t seq = 0; !ctx.stop_requested(); ++seq) {
    const std::int64_t deadline = loop.wait_next();
    ctx.alive();
    drive.try_take(current, seen);
    frame.stamp_ns(wall_clock_ns());
    frame.seq(seq);
    for (int k = 0; k < 2; ++k) {
      auto& s = frame.samples()[static_cast<std::size_t>(k)];
      s.device_time_ns(deadline - t0 + k * 5'000'000);
      s.sample_index(sample_index++);
      for (std::size_t c = 0; c < 8; ++c) {
        const double sd = p.rest_noise + p.full_scale * std::clamp(current.drive()[c], 0.0, 1.0);
        s.channel()[c] = static_cast<std::int8_t>(std::clamp(std::round(sd * noise(rng)), -128.0, 127.0));
      }
    }
    frame_writer.write(frame);
    sent.fetch_add(2, std::memory_order_relaxed);
    if (seq % 100 == 0) {
      status.stamp_ns(wall_clock_ns());
      status.samples_received(sample_index);
      status.measured_rate_hz(loop.peek().rate_hz() * 2.0);
      status.detail("streaming");
      status_writer.write(status);
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("myo-bridge", argc, argv, avf::run);
}
