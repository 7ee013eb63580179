#include "avf/emg/emg_bridge.hpp"

namespace avf::emg {

void EmgBridgeParams::declare(config::Section& s) {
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
}

std::vector<config::Issue> EmgBridgeParams::check_resources() const {
  if (source != "replay") return {};
  try {
    EmgBridge probe;  // a replay source only: no thread, no device
    probe.configure(*this, {}, 0);
  } catch (const std::exception& e) {
    return {{"replay.file", e.what()}};
  }
  return {};
}

SyntheticParams EmgBridgeParams::synthetic() const {
  SyntheticParams sp;
  sp.rest_noise = rest_noise;
  sp.full_scale = full_scale;
  for (std::size_t i = 0; i < 8; ++i) sp.gains[i] = gains[i];
  sp.seed = static_cast<std::uint64_t>(seed);
  return sp;
}

MyoSerialParams EmgBridgeParams::myo() const {
  MyoSerialParams mp;
  mp.serial.path = myo_port;
  mp.serial.baud = myo_baud;
  mp.serial.set_dtr_rts = myo_dtr_rts;
  if (!myo_mac.empty()) mp.link.mac = myo::parse_mac(myo_mac);
  mp.link.vibrate_on_connect = myo_vibrate;
  mp.link.write_pace_s = myo_write_pace_s;
  mp.link.response_timeout_s = myo_response_timeout_s;
  mp.link.write_retries = static_cast<int>(myo_write_retries);
  mp.link.scan_timeout_s = myo_scan_timeout_s;
  mp.link.connect_timeout_s = myo_connect_timeout_s;
  mp.link.stream_timeout_s = myo_stream_timeout_s;
  mp.link.backoff_initial_s = myo_backoff_initial_s;
  mp.link.backoff_max_s = myo_backoff_max_s;
  mp.reopen_backoff_initial_s = myo_reopen_backoff_initial_s;
  mp.reopen_backoff_max_s = myo_reopen_backoff_max_s;
  return mp;
}

void EmgBridge::configure(const EmgBridgeParams& p, MyoSerialSource::Logger myo_log, std::int64_t now_ns) {
  sim_clock_ = p.sim_clock();
  if (p.source == "synthetic") {
    synthetic_.configure(p.synthetic());
    if (!sim_clock_) synthetic_.start(now_ns);
    source_ = &synthetic_;
    device_ = "synthetic";
  } else if (p.source == "myo") {
    myo_.configure(p.myo(), std::move(myo_log));
    myo_.start();
    source_ = &myo_;
    device_ = p.myo_port;
  } else {
    replay_.configure(read_emg_csv(p.replay_file),
                      {.frame_samples = 2, .loop = p.replay_loop, .rate_scale = p.replay_rate_scale});
    if (!sim_clock_) replay_.start(now_ns);
    source_ = &replay_;
    device_ = p.replay_file.filename().string();
  }
}

void EmgBridge::set_drive(const ChannelVector& drive, std::int64_t stamp_ns) {
  synthetic_.set_drive(drive);
  // The drive's stamps are robot-driver's simulated time: continued across its restarts,
  // so that the simulated EMG stream goes on instead of waiting for the old time.
  drive_stamp_ns_ = drive_clock_.continue_stamp(stamp_ns);
  stamp_ns = drive_stamp_ns_;
  if (sim_clock_ && !sim_started_) {
    // The sim clock starts at the first drive: the source's time zero is the simulation's.
    if (source_ == &synthetic_) synthetic_.start(stamp_ns);
    else replay_.start(stamp_ns);
    sim_started_ = true;
  }
}

bool EmgBridge::poll(std::int64_t now_ns, EmgFrame& out) {
  if (!sim_clock_) return source_->poll(now_ns, out);
  return sim_started_ && source_->poll(drive_stamp_ns_, out);
}

EmgBridgeStatus EmgBridge::status() const {
  EmgBridgeStatus st;
  st.source = source_->status();
  st.device = device_;
  st.detail = st.source.detail;
  if (source_ == &myo_) {
    st.myo = true;
    const auto info = myo_.info();
    st.device = info.device;
    if (!info.port_open && !info.last_error.empty()) st.detail += ": " + info.last_error;
  }
  st.replay_finished = source_ == &replay_ && replay_.finished();
  return st;
}

}  // namespace avf::emg
