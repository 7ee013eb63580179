// Where EMG comes from (myo-bridge): one interface, three implementations selected by
// configuration — the Myo armband over a BLED112 dongle (MyoLink, avf/emg/myo_link.hpp),
// a recorded file (ReplaySource) and the simulated surgeon's muscle drive
// (SyntheticSource). A BlueZ D-Bus transport would be another MyoLink-like class behind
// the same interface.
//
// All three are pure: they advance on a clock the caller passes in (the host's monotonic
// clock, or the simulation clock in lockstep), so they run in tests without threads,
// serial ports or sleeping.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "avf/emg/emg_recording.hpp"
#include "avf/emg/emg_types.hpp"

namespace avf::emg {

class EmgSource {
 public:
  virtual ~EmgSource() = default;
  // Advances to `now_ns`; fills `out` and returns true if a frame is due. Call until it
  // returns false to drain everything due. Never blocks, never allocates.
  virtual bool poll(std::int64_t now_ns, EmgFrame& out) = 0;
  virtual EmgSourceStatus status() const = 0;
  virtual SourceKind kind() const = 0;
};

// Replays a recording sample-exactly: every sample once, in order, with its recorded
// values, index and device time; sample i is due at start + (t_i - t_0). Frames hold
// `frame_samples` consecutive samples (2, as the Myo delivers them) and are due when
// their last sample is. A jump in the recorded index is reported as a gap.
struct ReplayParams {
  std::uint32_t frame_samples = 2;  // 1..kMaxFrameSamples
  bool loop = false;                // start again at the end (indexes and times continue)
  double rate_scale = 1.0;          // 1: original rate; 2: twice as fast
};

class ReplaySource final : public EmgSource {
 public:
  // Throws std::invalid_argument for an empty recording or bad params.
  void configure(EmgRecording recording, const ReplayParams& p);
  // The first poll() after start() (or the first poll ever) sets the start time.
  void start(std::int64_t start_ns);
  bool poll(std::int64_t now_ns, EmgFrame& out) override;
  EmgSourceStatus status() const override;
  SourceKind kind() const override { return SourceKind::kReplay; }
  bool finished() const { return !p_.loop && next_ >= rec_.samples.size(); }

 private:
  EmgRecording rec_;
  ReplayParams p_;
  bool started_ = false;
  std::int64_t start_ns_ = 0;
  std::size_t next_ = 0;
  std::uint64_t loops_ = 0, seq_ = 0, emitted_ = 0, lost_ = 0;
  std::int64_t loop_span_ns_ = 0;
  std::uint64_t loop_index_span_ = 0;
  bool have_last_ = false;
  std::uint64_t last_index_ = 0;
};

// Synthetic EMG following a muscle drive: per channel, band-limited Gaussian noise
// (a band-pass biquad, default 20-80 Hz at 200 Hz, scaled to unit variance) with
// standard deviation  gain_c * (rest_noise + full_scale * drive_c),  rounded and clipped
// to [-127, 127] like the device. The MAV of Gaussian noise is sigma * sqrt(2/pi), so the
// MAV follows the drive linearly until clipping.
struct SyntheticParams {
  double sample_rate_hz = kMyoSampleRateHz;
  std::uint32_t frame_samples = 2;
  double rest_noise = 2.0;       // standard deviation at rest [device units]
  double full_scale = 60.0;      // added standard deviation at drive 1 [device units]
  std::array<double, kChannels> gains{1, 1, 1, 1, 1, 1, 1, 1};
  double band_low_hz = 20.0;
  double band_high_hz = 80.0;
  std::uint64_t seed = 1;
};

class SyntheticSource final : public EmgSource {
 public:
  // Throws std::invalid_argument on bad params (band outside (0, rate/2), ...).
  void configure(const SyntheticParams& p);
  void start(std::int64_t start_ns);
  // Muscle drive per channel in [0, 1] (clamped; non-finite values are taken as 0).
  void set_drive(const ChannelVector& drive);
  bool poll(std::int64_t now_ns, EmgFrame& out) override;
  EmgSourceStatus status() const override;
  SourceKind kind() const override { return SourceKind::kSynthetic; }
  // Standard deviation of the channel at a drive, before quantisation [device units].
  double sigma(std::size_t channel, double drive) const;

 private:
  struct Biquad {
    double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
    double z1 = 0, z2 = 0;
    double step(double x) {
      const double y = b0 * x + z1;
      z1 = b1 * x - a1 * y + z2;
      z2 = b2 * x - a2 * y;
      return y;
    }
  };
  SyntheticParams p_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::array<Biquad, kChannels> filters_{};
  double unit_scale_ = 1.0;
  ChannelVector drive_ = ChannelVector::Zero();
  bool started_ = false;
  std::int64_t start_ns_ = 0, period_ns_ = kMyoSamplePeriodNs;
  std::uint64_t next_index_ = 0, seq_ = 0;
};

}  // namespace avf::emg
