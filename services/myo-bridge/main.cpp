// myo-bridge: EMG acquisition behind one EmgSource interface (avf::emg), publishing the
// same EmgFrame whatever the source, plus the device status at 1 Hz.
//   synthetic — driven by the simulated surgeon's muscle drive (avf/sim/muscle_drive)
//   replay    — a recorded EMG file (docs/emg.md) at its original rate (or scaled)
//   myo       — the Myo armband through a BLED112 dongle on a serial port
//               (avf::emg::MyoSerialSource: MyoLink over SerialPort on its own thread)
#include "avf/emg/emg_recording.hpp"
#include "avf/emg/emg_source.hpp"
#include "avf/emg/myo_serial_source.hpp"
#include "avf/latest.hpp"
#include "avf/service.hpp"

namespace avf {
namespace {

struct Params {
  std::string source = "synthetic";
  std::string clock = "wall";
  std::filesystem::path replay_file;
  bool replay_loop = true;
  double replay_rate_scale = 1.0;
  double rest_noise = 2.0;
  double full_scale = 60.0;
  double gains[8] = {1, 1, 1, 1, 1, 1, 1, 1};
  std::int64_t seed = 1;
  // source "myo": the serial port and the link (defaults: avf::emg::MyoLinkParams).
  std::string myo_port = "/dev/ttyACM0";
  std::string myo_mac;
  std::int64_t myo_baud = 115200;
  bool myo_dtr_rts = true;
  bool myo_vibrate = true;
  double myo_write_pace_s = 0.05;
  double myo_response_timeout_s = 1.0;
  std::int64_t myo_write_retries = 2;
  double myo_scan_timeout_s = 10.0;
  double myo_connect_timeout_s = 5.0;
  double myo_stream_timeout_s = 2.0;
  double myo_backoff_initial_s = 0.5;
  double myo_backoff_max_s = 8.0;
  double myo_reopen_backoff_initial_s = 0.2;
  double myo_reopen_backoff_max_s = 5.0;

  void declare(config::Section& top) {
    top.section("myo_bridge", "myo-bridge", [this](config::Section& s) {
      s.string("source", source, "EMG source", {"synthetic", "replay", "myo"});
      s.section("myo", "Myo armband through a BLED112 dongle (source myo)", [this](config::Section& m) {
        m.string("port", myo_port, "serial device of the BLED112 (USB CDC), e.g. /dev/ttyACM0 or a udev symlink");
        m.string("mac", myo_mac, "armband address aa:bb:cc:dd:ee:ff; empty: the first Myo seen");
        m.integer("baud", myo_baud, {.min = 9600, .max = 4000000}, "baud",
                  "serial rate (nominal: the BLED112 is USB CDC)");
        m.boolean("dtr_rts", myo_dtr_rts, "raise DTR and RTS after opening (refused by a pseudo-terminal: a warning)");
        m.boolean("vibrate_on_connect", myo_vibrate, "short vibration once the armband is configured");
        m.number("write_pace_s", myo_write_pace_s, {.min = 0.0, .max = 1.0}, "s",
                 "gap between configuration writes (writes sent too fast get lost)");
        m.number("response_timeout_s", myo_response_timeout_s, {.min = 0.05, .max = 10.0}, "s",
                 "wait for a response or a write's completion before retrying");
        m.integer("write_retries", myo_write_retries, {.min = 0, .max = 10}, "", "retries of a lost write before reconnecting");
        m.number("scan_timeout_s", myo_scan_timeout_s, {.min = 0.5, .max = 120.0}, "s", "restart discovery after this long");
        m.number("connect_timeout_s", myo_connect_timeout_s, {.min = 0.5, .max = 60.0}, "s",
                 "wait for the connection after connect_direct");
        m.number("stream_timeout_s", myo_stream_timeout_s, {.min = 0.1, .max = 60.0}, "s",
                 "no EMG this long while streaming: reconnect");
        m.number("backoff_initial_s", myo_backoff_initial_s, {.min = 0.01, .max = 60.0}, "s",
                 "first wait before reconnecting the armband (doubles per failure)");
        m.number("backoff_max_s", myo_backoff_max_s, {.min = 0.01, .max = 600.0}, "s", "longest reconnection wait");
        m.number("reopen_backoff_initial_s", myo_reopen_backoff_initial_s, {.min = 0.01, .max = 60.0}, "s",
                 "first wait before reopening a missing or unplugged serial port (doubles)");
        m.number("reopen_backoff_max_s", myo_reopen_backoff_max_s, {.min = 0.01, .max = 600.0}, "s",
                 "longest wait between reopening attempts");
        m.require(source != "myo" || !myo_port.empty(), "port", "required when source is myo");
        m.require(myo_mac.empty() || emg::myo::parse_mac(myo_mac).has_value(), "mac",
                  "must be six hex pairs aa:bb:cc:dd:ee:ff or empty, got '" + myo_mac + "'");
        m.require(emg::supported_baud(myo_baud), "baud",
                  "not a termios rate (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, ...), got " +
                      std::to_string(myo_baud));
        m.require(myo_backoff_max_s >= myo_backoff_initial_s, "backoff_max_s",
                  "must be >= backoff_initial_s (" + std::to_string(myo_backoff_initial_s) + ")");
        m.require(myo_reopen_backoff_max_s >= myo_reopen_backoff_initial_s, "reopen_backoff_max_s",
                  "must be >= reopen_backoff_initial_s (" + std::to_string(myo_reopen_backoff_initial_s) + ")");
      });
      s.string("clock", clock,
               "synthetic and replay: wall (samples at 200 Hz of real time) or sim (samples at 200 Hz "
               "of simulated time, the stamps of avf/sim/muscle_drive: a lockstep simulation faster "
               "than real time keeps the EMG chain's delays in simulated time)",
               {"wall", "sim"});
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
      s.require(clock == "wall" || source != "myo", "clock", "a real armband runs on the wall clock");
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
  emg::MyoSerialSource myo;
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
      if (p.clock == "wall") synthetic.start(monotonic_ns());  // sim: at the first drive's stamp
      source = &synthetic;
      device = "synthetic";
    } else if (p.source == "myo") {
      emg::MyoSerialParams mp;
      mp.serial.path = p.myo_port;
      mp.serial.baud = p.myo_baud;
      mp.serial.set_dtr_rts = p.myo_dtr_rts;
      if (!p.myo_mac.empty()) mp.link.mac = emg::myo::parse_mac(p.myo_mac);
      mp.link.vibrate_on_connect = p.myo_vibrate;
      mp.link.write_pace_s = p.myo_write_pace_s;
      mp.link.response_timeout_s = p.myo_response_timeout_s;
      mp.link.write_retries = static_cast<int>(p.myo_write_retries);
      mp.link.scan_timeout_s = p.myo_scan_timeout_s;
      mp.link.connect_timeout_s = p.myo_connect_timeout_s;
      mp.link.stream_timeout_s = p.myo_stream_timeout_s;
      mp.link.backoff_initial_s = p.myo_backoff_initial_s;
      mp.link.backoff_max_s = p.myo_backoff_max_s;
      mp.reopen_backoff_initial_s = p.myo_reopen_backoff_initial_s;
      mp.reopen_backoff_max_s = p.myo_reopen_backoff_max_s;
      // The I/O thread reports the port's life (opened, lost, DTR/RTS refused, armband).
      myo.configure(mp, [&ctx](bool warning, const std::string& text) {
        warning ? ctx.log().warn("myo: {}", text) : ctx.log().info("myo: {}", text);
      });
      myo.start();
      source = &myo;
      device = p.myo_port;
    } else {
      replay.configure(emg::read_emg_csv(p.replay_file),
                       {.frame_samples = 2, .loop = p.replay_loop, .rate_scale = p.replay_rate_scale});
      if (p.clock == "wall") replay.start(monotonic_ns());
      source = &replay;
      device = p.replay_file.filename().string();
    }
  } catch (const std::exception& e) {
    throw config::ConfigError("myo_bridge", {{"myo_bridge." + p.source, e.what()}});
  }

  msg::EmgFrame out;
  out.source(p.source == "synthetic" ? msg::EMG_SOURCE_SYNTHETIC
             : p.source == "myo"     ? msg::EMG_SOURCE_MYO
                                     : msg::EMG_SOURCE_REPLAY);
  out.sample_rate_hz(emg::kMyoSampleRateHz);
  msg::EmgDeviceStatus status;
  status.source(out.source());
  status.device(device.substr(0, 63));
  emg::EmgFrame frame;
  msg::MuscleDrive current;
  std::uint64_t drive_seen = 0;
  emg::ChannelVector d;
  // Poll at the sample period; frames come when due. With the sim clock, faster: the
  // simulation may run several times faster than real time.
  const bool sim_clock = p.clock == "sim" && p.source != "myo";
  PeriodicLoop loop(sim_clock ? 1'000'000 : 5'000'000);
  bool sim_started = false;
  ctx.attach_loop(&loop);
  ctx.ready(p.source == "myo" ? "myo source on " + p.myo_port : p.source + " source streaming");
  loop.start();
  std::int64_t next_status = monotonic_ns();
  while (!ctx.stop_requested()) {
    loop.wait_next();
    ctx.alive();
    const bool new_drive = drive.try_take(current, drive_seen);
    if (new_drive) {
      for (std::size_t i = 0; i < 8; ++i) d[static_cast<int>(i)] = current.drive()[i];
      synthetic.set_drive(d);
    }
    const std::int64_t now = monotonic_ns();
    std::int64_t source_now = now;
    if (sim_clock) {
      if (new_drive && !sim_started) {
        if (p.source == "synthetic") synthetic.start(current.stamp_ns());
        else replay.start(current.stamp_ns());
        sim_started = true;
      }
      source_now = sim_started ? current.stamp_ns() : 0;
    }
    while ((!sim_clock || sim_started) && source->poll(source_now, frame)) {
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
      if (p.source == "myo") {
        const auto info = myo.info();
        status.device(info.device.substr(0, 63));
        std::string detail = st.detail;
        if (!info.port_open && !info.last_error.empty()) detail += ": " + info.last_error;
        status.detail(detail.substr(0, 127));
        ctx.set_state(st.connected ? msg::PROCESS_RUNNING : msg::PROCESS_DEGRADED, "myo: " + detail);
      }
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
