// Value types shared by the EMG chain (paper Sec. III-A): one sample of the armband's
// eight channels, a frame of samples as a source delivers them, and the source status.
// Fixed-size and allocation-free, so they cross the real-time path by value.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace avf::emg {

inline constexpr std::size_t kChannels = 8;           // Myo armband electrodes
inline constexpr double kMyoSampleRateHz = 200.0;     // 4 characteristics x 2 samples x 25 Hz
inline constexpr std::int64_t kMyoSamplePeriodNs = 5'000'000;
// Most samples one frame holds (idl/Emg.idl: sequence<EmgSample, 32>).
inline constexpr std::size_t kMaxFrameSamples = 32;

using ChannelVector = Eigen::Matrix<double, static_cast<int>(kChannels), 1>;
using ChannelMask = std::uint32_t;  // bit i: channel i

// One sample of all channels in device units (int8, -128..127).
struct EmgSample {
  std::int64_t device_time_ns = 0;  // reconstructed from the device cadence [ns]
  std::uint64_t sample_index = 0;   // device sample counter since the stream started
  std::array<std::int8_t, kChannels> channel{};
};

// Flags of a frame (the same bits as idl/Emg.idl EMG_FLAG_*).
inline constexpr std::uint32_t kFrameGap = 1;        // samples were lost before this frame
inline constexpr std::uint32_t kFrameSaturated = 2;  // a sample in this frame is at +-127/-128

enum class SourceKind { kMyo = 0, kReplay = 1, kSynthetic = 2 };

// A batch of samples in time order, as the device delivers them (a Myo notification: 2).
struct EmgFrame {
  std::int64_t stamp_ns = 0;      // clock of the caller when the frame was produced [ns]
  std::uint64_t seq = 0;          // frame counter of the source
  std::uint32_t flags = 0;        // kFrame* bits
  std::uint32_t lost_samples = 0; // samples lost since the previous frame
  std::uint32_t count = 0;        // valid entries of `samples`
  std::array<EmgSample, kMaxFrameSamples> samples{};
};

// Health of a source, for the device-status topic.
struct EmgSourceStatus {
  bool connected = false;
  int battery_percent = -1;          // -1: unknown
  double measured_rate_hz = 0;       // samples per second over the last second
  std::uint64_t samples_received = 0;
  std::uint64_t samples_lost = 0;
  std::uint32_t reconnects = 0;
  const char* detail = "idle";       // static string: "scanning", "streaming", ...
  // The myo source: what came from the port but could not be used (bgapi::Decoder's
  // discarded bytes; packets too short for the message they name). 0 for the others.
  std::uint64_t rx_bytes_discarded = 0;
  std::uint64_t rx_packets_malformed = 0;
};

// True when a sample value is at the converter's rail (the Myo clips at +-127; -128 too).
constexpr bool saturated_value(std::int8_t v) { return v >= 127 || v <= -127; }

}  // namespace avf::emg
