// myo-bridge: EMG acquisition behind one EmgSource interface (avf::emg), publishing the
// same EmgFrame whatever the source, plus the device status at 1 Hz.
//   synthetic — driven by the simulated surgeon's muscle drive (avf/sim/muscle_drive)
//   replay    — a recorded EMG file (docs/emg.md) at its original rate (or scaled)
// The Myo armband over a BLED112 dongle (avf::emg::myo::MyoLink) needs the serial
// transport, which is not wired yet; the configuration refuses "myo" until it is.
#include "avf/emg/emg_recording.hpp"
#include "avf/emg/emg_source.hpp"
#include "avf/latest.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  std::string source = "synthetic";
  std::filesystem::path replay_file;
  bool replay_loop = true;
  double replay_rate_scale = 1.0;
  double rest_noise = 2.0;
  double full_scale = 60.0;
  double gains[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  std::int64_t seed = 1;

  void declare(config::Section& top) {
    top.section("myo_bridge", "myo-bridge", [this](config::Section& s) {
      s.string("source", source, "EMG source", {"synthetic", "replay"});
      s.section("replay", "replay of a recording", [this](config::Section& r) {
        r.path("file", replay_file, "EMG recording (avf CSV t,seq,ch0..ch7, or a libemg file)");
        r.boolean("loop", replay_loop, "start again at the end");
        r.number("rate_scale", replay_rate_scale, {.min = 0.01, .max = 100.0}, "", "1: original rate");
      });
      s.section("synthetic", "synthetic EMG from the muscle drive", [this](config::Section& y) {
        y.number("rest_noise", rest_noise, {.min = 0.0, .max = 127.0}, "device units",
                 "standard deviation of the resting noise floor");
        y.number("full_scale", full_scale, {.min = 0.0, .max = 127.0}, "device units",
                 "added standard deviation at full drive");
        y.numbers("gains", gains, 8, {.min = 0.0, .max = 10.0}, "", "per-channel gain");
        y.integer("seed", seed, {.min = 0, .max = 1e15}, "", "noise seed (runs are repeatable)");
      });
      s.require(source != "replay" || !replay_file.empty(), "replay.file", "required when source is replay");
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
  auto& lost = ctx.counter("samples_lost");

  emg::SyntheticSource synthetic;
  emg::ReplaySource replay;
  emg::EmgSource* source = nullptr;
  std::string device;
  try {
    if (p.source == "synthetic") {
      emg::SyntheticParams sp;
      sp.rest_noise = p.rest_noise;
      sp.full_scale = p.full_scale;
      for (std::size_t i = 0; i < 8; ++i) sp.gains[i] = p.gains[i];
      sp.seed = static_cast<std::uint64_t>(p.seed);
      synthetic.configure(sp);
      synthetic.start(monotonic_ns());
      source = &synthetic;
      device = "synthetic";
    } else {
      replay.configure(emg::read_emg_csv(p.replay_file),
                       {.frame_samples = 2, .loop = p.replay_loop, .rate_scale = p.replay_rate_scale});
      replay.start(monotonic_ns());
      source = &replay;
      device = p.replay_file.filename().string();
    }
  } catch (const std::exception& e) {
    throw config::ConfigError("myo_bridge", {{"myo_bridge." + p.source, e.what()}});
  }

  msg::EmgFrame out;
  out.source(p.source == "synthetic" ? msg::EMG_SOURCE_SYNTHETIC : msg::EMG_SOURCE_REPLAY);
  out.sample_rate_hz(emg::kMyoSampleRateHz);
  msg::EmgDeviceStatus status;
  status.source(out.source());
  status.device(device.substr(0, 63));
  emg::EmgFrame frame;
  msg::MuscleDrive current;
  std::uint64_t drive_seen = 0;
  emg::ChannelVector d;
  PeriodicLoop loop(5'000'000);  // poll at the sample period; frames come when due
  ctx.attach_loop(&loop);
  ctx.ready(p.source + " source streaming");
  loop.start();
  std::int64_t next_status = monotonic_ns();
  while (!ctx.stop_requested()) {
    loop.wait_next();
    ctx.alive();
    if (drive.try_take(current, drive_seen)) {
      for (std::size_t i = 0; i < 8; ++i) d[static_cast<int>(i)] = current.drive()[i];
      synthetic.set_drive(d);
    }
    const std::int64_t now = monotonic_ns();
    while (source->poll(now, frame)) {
      out.stamp_ns(wall_clock_ns());
      out.seq(frame.seq);
      out.flags(frame.flags);
      out.lost_samples(frame.lost_samples);
      out.samples().resize(frame.count);
      for (std::uint32_t k = 0; k < frame.count; ++k) {
        out.samples()[k].device_time_ns(frame.samples[k].device_time_ns);
        out.samples()[k].sample_index(frame.samples[k].sample_index);
        out.samples()[k].channel(frame.samples[k].channel);
      }
      frame_writer.write(out);
      sent.fetch_add(frame.count, std::memory_order_relaxed);
      lost.fetch_add(frame.lost_samples, std::memory_order_relaxed);
    }
    if (now >= next_status) {
      next_status = now + 1'000'000'000;
      const auto st = source->status();
      status.stamp_ns(wall_clock_ns());
      status.connected(st.connected);
      status.battery_percent(st.battery_percent);
      status.measured_rate_hz(st.measured_rate_hz);
      status.samples_received(st.samples_received);
      status.samples_lost(st.samples_lost);
      status.reconnects(st.reconnects);
      status.detail(st.detail);
      status_writer.write(status);
      if (p.source == "replay" && replay.finished()) ctx.set_state(msg::PROCESS_RUNNING, "replay finished");
    }
  }
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  return avf::run_service<avf::Params>("myo-bridge", argc, argv, avf::run);
}
