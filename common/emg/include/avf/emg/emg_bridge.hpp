// myo-bridge's core without DDS: its configuration (the "myo_bridge" section), the one
// EMG source it selects (synthetic, replay or the Myo armband, avf/emg/emg_source.hpp)
// and the clock that source runs on. The service polls it from its loop thread and
// converts what it returns (avf/dds/emg_msg.hpp).
//
// Clocks: "wall" runs synthetic and replay on the host's monotonic clock from
// configure(); "sim" runs them on the simulated time of the muscle drive
// (avf/sim/muscle_drive), from the first drive received, so a lockstep simulation
// faster than real time keeps the EMG chain's delays in simulated time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "avf/core/continued_clock.hpp"
#include "avf/core/config.hpp"
#include "avf/emg/emg_source.hpp"
#include "avf/emg/myo_serial_source.hpp"

namespace avf::emg {

struct EmgBridgeParams {
  std::string source = "synthetic";  // synthetic | replay | myo
  std::string clock = "wall";        // wall | sim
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

  // Declares the keys inside the service's section (myo_bridge.*).
  void declare(config::Section& s);
  // What the start needs of the files named, for --check-config and the start alike
  // (keys relative to the section): a replay's recording loads as configure() loads it.
  // A serial port is not checked: the armband's dongle may be plugged in later, and the
  // source keeps trying to open it (docs/emg.md).
  std::vector<config::Issue> check_resources() const;
  SyntheticParams synthetic() const;
  MyoSerialParams myo() const;
  bool sim_clock() const { return clock == "sim" && source != "myo"; }
};

// What the device-status topic reports.
struct EmgBridgeStatus {
  EmgSourceStatus source;       // as the source reports it
  std::string device;           // "synthetic", the replay file's name, or the armband's MAC (else its port)
  std::string detail;           // the source's detail; a closed port's last error appended (myo)
  bool myo = false;             // a real device: its connection decides the process state
  bool replay_finished = false; // a replay without loop has sent its last sample
};

class EmgBridge {
 public:
  // Builds the configured source and starts it: synthetic and replay on the wall clock at
  // `now_ns`, on the sim clock at the first drive; myo starts its I/O thread (which
  // reports through `myo_log`). Throws (std::invalid_argument, csv::CsvError, ...) with
  // the reason when the source cannot be configured.
  void configure(const EmgBridgeParams& p, MyoSerialSource::Logger myo_log, std::int64_t now_ns);

  SourceKind kind() const { return source_->kind(); }
  // Loop period: the frame period of the device on the wall clock (5 ms); 1 ms on the sim
  // clock, which may run several times faster than real time.
  std::int64_t poll_period_ns() const { return sim_clock_ ? 1'000'000 : 5'000'000; }

  // A muscle drive (the synthetic source follows it); `stamp_ns` is the simulation's time
  // (robot-driver's, continued across its restarts: ContinuedClock).
  void set_drive(const ChannelVector& drive, std::int64_t stamp_ns);
  // A frame due at host time `now_ns` (on the sim clock: at the newest drive's stamp, none
  // before the first drive). Call until it returns false. Never blocks.
  bool poll(std::int64_t now_ns, EmgFrame& out);

  EmgBridgeStatus status() const;

 private:
  SyntheticSource synthetic_;
  ReplaySource replay_;
  MyoSerialSource myo_;
  EmgSource* source_ = &synthetic_;
  std::string device_ = "synthetic";
  bool sim_clock_ = false;
  bool sim_started_ = false;
  std::int64_t drive_stamp_ns_ = 0;
  ContinuedClock drive_clock_;
};

}  // namespace avf::emg
