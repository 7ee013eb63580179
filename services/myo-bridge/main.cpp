// myo-bridge: EMG acquisition behind one EmgSource interface (avf::emg), publishing the
// same EmgFrame whatever the source, plus the device status at 1 Hz.
//   synthetic — driven by the simulated surgeon's muscle drive (avf/sim/muscle_drive)
//   replay    — a recorded EMG file (docs/emg.md) at its original rate (or scaled)
//   myo       — the Myo armband through a BLED112 dongle on a serial port
//               (avf::emg::MyoSerialSource: MyoLink over SerialPort on its own thread)
// A thin shell around avf::emg::EmgBridge (source selection, clocks); the messages are
// converted by avf/dds/emg_msg.hpp. One loop thread polls the source.
#include "avf/core/escape.hpp"
#include "avf/core/latest.hpp"
#include "avf/dds/emg_msg.hpp"
#include "avf/dds/service.hpp"
#include "avf/emg/emg_bridge.hpp"

namespace avf {
namespace {

struct Params {
  emg::EmgBridgeParams bridge;
  void declare(config::Section& top) {
    top.section("myo_bridge", "myo-bridge", [this](config::Section& s) { bridge.declare(s); });
  }
  std::vector<config::Issue> check_resources() const {
    auto issues = bridge.check_resources();
    for (auto& i : issues) i.key = "myo_bridge." + i.key;
    return issues;
  }
};

void run(ServiceContext& ctx, Params& p) {
  const auto& bp = p.bridge;
  dds::Writer<msg::EmgFrame> frame_writer(ctx.participant());
  dds::Writer<msg::EmgDeviceStatus> status_writer(ctx.participant());
  Latest<msg::MuscleDrive> drive;
  dds::Reader<msg::MuscleDrive> drive_reader(
      ctx.participant(), [&](const msg::MuscleDrive& d, const auto&) { drive.put(d); });
  auto& sent = ctx.counter("samples_sent");
  auto& lost = ctx.counter("samples_lost");
  // Garbage from the serial port (a wrong device or baud rate): counted in the heartbeat,
  // and a warning at most every 10 s once 64 more bytes or packets came (the partial
  // packet a port opened mid-stream begins with is not worth one).
  auto& discarded = ctx.counter("serial_bytes_discarded");
  auto& malformed = ctx.counter("serial_packets_malformed");
  std::uint64_t garbage_warned = 0;
  std::int64_t last_garbage_warning = monotonic_ns() - 10'000'000'000;

  emg::EmgBridge bridge;
  try {
    // The I/O thread reports the port's life (opened, lost, DTR/RTS refused, armband).
    bridge.configure(bp, [&ctx](bool warning, const std::string& text) {
      warning ? ctx.log().warn("myo: {}", text) : ctx.log().info("myo: {}", text);
    }, monotonic_ns());
  } catch (const std::exception& e) {
    throw config::ConfigError("myo_bridge", {{"myo_bridge." + bp.source, e.what()}});
  }

  msg::EmgFrame out;
  out.source(dds::source_to_msg(bridge.kind()));
  out.sample_rate_hz(emg::kMyoSampleRateHz);
  msg::EmgDeviceStatus status;
  status.source(out.source());
  emg::EmgFrame frame;
  msg::MuscleDrive current;
  std::uint64_t drive_seen = 0;
  PeriodicLoop loop(bridge.poll_period_ns());
  ctx.attach_loop(&loop);
  ctx.ready(bp.source == "myo" ? "myo source on " + bp.myo_port : bp.source + " source streaming");
  loop.start();
  std::int64_t next_status = monotonic_ns();
  while (!ctx.stop_requested()) {
    loop.wait_next();
    ctx.alive();
    if (drive.try_take(current, drive_seen)) bridge.set_drive(dds::drive_from_msg(current), current.stamp_ns());
    const std::int64_t now = monotonic_ns();
    while (bridge.poll(now, frame)) {
      out.stamp_ns(wall_clock_ns());
      dds::frame_to_msg(frame, out);
      frame_writer.write(out);
      sent.fetch_add(frame.count, std::memory_order_relaxed);
      lost.fetch_add(frame.lost_samples, std::memory_order_relaxed);
    }
    if (now >= next_status) {
      next_status = now + 1'000'000'000;
      const auto st = bridge.status();
      discarded.store(static_cast<std::int64_t>(st.source.rx_bytes_discarded), std::memory_order_relaxed);
      malformed.store(static_cast<std::int64_t>(st.source.rx_packets_malformed), std::memory_order_relaxed);
      const std::uint64_t garbage = st.source.rx_bytes_discarded + st.source.rx_packets_malformed;
      if (garbage >= garbage_warned + 64 && now - last_garbage_warning >= 10'000'000'000) {
        ctx.log().warn("myo: {} bytes discarded and {} malformed packets from {} so far (+{} since the last report): "
                       "is it a BLED112 dongle at {} baud?", st.source.rx_bytes_discarded,
                       st.source.rx_packets_malformed, escaped(bp.myo_port, 120), garbage - garbage_warned, bp.myo_baud);
        garbage_warned = garbage;
        last_garbage_warning = now;
      }
      dds::status_to_msg(st, status);
      if (st.myo) ctx.set_state(st.source.connected ? msg::PROCESS_RUNNING : msg::PROCESS_DEGRADED, "myo: " + st.detail);
      status_writer.write(status);
      if (st.replay_finished) ctx.set_state(msg::PROCESS_RUNNING, "replay finished");
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("myo-bridge", argc, argv, avf::run);
}
