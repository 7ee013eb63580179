// The intent estimator's signal chain (paper Sec. III-A and the clutch of Sec. III-B),
// one sample at a time:
//
//   x_c[k] (int8) -> |x_c| -> MAV over mav_window_s -> smoothing -> normalisation with the
//   stored calibration -> activation gamma in [0, 1] -> clutch (threshold, hysteresis,
//   minimum dwell: ClutchDecision) ; plus per-channel health (flat-lined, saturated) and a stale stream.
//
// Smoothing is a configured choice (docs/emg.md, "Latency"):
//   boxcar       the paper's 0.5 s moving average: group delay (N-1)/2 samples, 247.5 ms
//                at 200 Hz, plus the MAV window's own (M-1)/2 samples.
//   exponential  a one-pole envelope y += a (mav - y), a = 1 - exp(-T/tau); group delay at
//                low frequency (1-a)/a samples, about tau - T/2. tau = 75 ms with the
//                50 ms MAV gives about 95 ms, near the 100-125 ms Farrell & Weir found best.
//
// Real-time contract: configure() and set_calibration() allocate and may throw;
// update() and update_idle() do neither (tests/emg/test_emg_alloc.cpp counts).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/emg/calibration.hpp"
#include "avf/emg/clutch_decision.hpp"
#include "avf/emg/emg_types.hpp"

namespace avf::emg {

enum class Smoothing { kBoxcar = 0, kExponential = 1 };
enum class GammaCombination { kMean = 0, kMax = 1 };

struct EmgProcessingParams {
  double sample_rate_hz = kMyoSampleRateHz;  // nominal rate of the stream [Hz]
  double mav_window_s = 0.05;                // MAV window [s] (10 samples at 200 Hz)
  Smoothing smoothing = Smoothing::kBoxcar;  // the paper's moving average
  double smoothing_window_s = 0.5;           // boxcar length [s] (paper: 0.5 s)
  double smoothing_tau_s = 0.075;            // exponential time constant [s]
  // gamma = sum_i w_i n_i / sum_i w_i (mean) or max_i over w_i > 0 of n_i (max); weight 0
  // leaves a channel out.
  GammaCombination combination = GammaCombination::kMean;
  std::array<double, kChannels> channel_weights{1, 1, 1, 1, 1, 1, 1, 1};
  bool exclude_flat_channels = true;     // a flat-lined electrode does not pull gamma down
  // Clutch: opens when gamma >= threshold_open, closes when gamma < threshold_close.
  // threshold_close == threshold_open is the paper's single threshold gamma_bar.
  double threshold_open = 0.3;
  double threshold_close = 0.3;
  double min_dwell_s = 0.0;              // a clutch state lasts at least this long [s]
  double stale_timeout_s = 0.2;          // no sample for this long: stale, clutch closed [s]
  double health_window_s = 1.0;          // window of the flat/saturation checks [s]
  double flat_variance_max = 0.05;       // variance at or below this: flat-lined [units^2]
  double saturation_fraction = 0.05;     // share of |x| >= 127 at or above this: saturated

  void declare(config::Section& s);
  std::vector<config::Issue> validate() const;
  // The three clutch keys above, for ClutchDecision (and `vfctl fixture replay`).
  ClutchParams clutch() const { return {threshold_open, threshold_close, min_dwell_s}; }

  // Window lengths in samples (at least 1).
  std::size_t mav_samples() const;
  std::size_t boxcar_samples() const;
  std::size_t health_samples() const;
  double exponential_alpha() const;
  // Group delay of MAV + smoothing at low frequency [s]: what the clutch decision lags
  // the muscle by, before the threshold crossing itself.
  double processing_delay_s() const;
};

const char* to_string(Smoothing s);

// Everything the chain knows after a sample (idl/Emg.idl Activation).
struct ActivationOutput {
  std::int64_t device_time_ns = 0;  // of the last sample processed
  std::uint64_t sample_index = 0;
  ChannelVector mav_window = ChannelVector::Zero();   // MAV over the short window [units]
  ChannelVector mav = ChannelVector::Zero();          // smoothed MAV (the envelope) [units]
  ChannelVector mav_normalised = ChannelVector::Zero();  // (mav-rest)/(mvc-rest) in [0,1]
  double gamma = 0;                  // activation index in [0, 1]; 0 when uncalibrated
  bool clutch_open = false;
  bool calibrated = false;           // a valid calibration is in use
  bool warmed_up = false;            // the windows have filled; before: clutch closed
  bool stale = false;                // no sample for stale_timeout_s: clutch forced closed
  ChannelMask flat_channels = 0;
  ChannelMask saturated_channels = 0;
  ChannelMask bad_channels = 0;      // flat | saturated
  std::uint64_t clutch_transitions = 0;  // since reset()
  double processing_delay_s = 0;
};

class EmgProcessor {
 public:
  // Throws config::ConfigError (every issue) if `p` is invalid. Allocates the windows.
  void configure(const EmgProcessingParams& p);
  const EmgProcessingParams& params() const { return p_; }

  // Installs a calibration; throws CalibrationError listing every channel that fails
  // `criteria` (the clutch stays closed until one is installed).
  void set_calibration(const Calibration& c, const CalibrationCriteria& criteria = {});
  void clear_calibration();
  bool calibrated() const { return calibrated_; }
  const Calibration& calibration() const { return calibration_; }

  // Empties the windows, closes the clutch, forgets the last sample time.
  void reset();

  // Processes one sample received at host time `now_ns` (offline: the sample's own time).
  void update(const EmgSample& s, std::int64_t now_ns, ActivationOutput& out) noexcept;
  // All samples of a frame; `out` describes the state after the last one.
  void update(const EmgFrame& f, std::int64_t now_ns, ActivationOutput& out) noexcept;
  // No sample arrived: checks for a stale stream at `now_ns`. `out` keeps the last
  // values, with `stale` and the clutch updated.
  void update_idle(std::int64_t now_ns, ActivationOutput& out) noexcept;

  std::size_t warmup_samples() const { return warmup_samples_; }

 private:
  void decide_clutch(std::int64_t t_ns, ActivationOutput& out) noexcept;
  void fill_common(ActivationOutput& out) const noexcept;

  EmgProcessingParams p_;
  std::size_t mav_n_ = 1, box_n_ = 1, health_n_ = 1, raw_n_ = 1, warmup_samples_ = 1;
  double alpha_ = 1;

  // Raw ring (the longer of the MAV and health windows), MAV-sum ring for the boxcar.
  std::vector<std::array<std::int8_t, kChannels>> raw_;
  std::vector<std::array<std::int32_t, kChannels>> mav_sum_ring_;
  std::size_t raw_pos_ = 0, box_pos_ = 0;
  std::uint64_t samples_seen_ = 0;
  // Integer running sums: exact, so they never drift.
  std::array<std::int32_t, kChannels> abs_sum_{};     // sum |x| over the MAV window
  std::array<std::int64_t, kChannels> box_sum_{};     // sum of abs_sum_ over the boxcar
  std::array<std::int64_t, kChannels> health_sum_{}, health_sq_{};
  std::array<std::int32_t, kChannels> health_sat_{};
  ChannelVector envelope_ = ChannelVector::Zero();    // exponential state

  Calibration calibration_;
  bool calibrated_ = false;
  ChannelVector rest_ = ChannelVector::Zero(), span_ = ChannelVector::Ones();

  ClutchDecision clutch_;  // paper Sec. III-B, shared with `vfctl fixture replay`
  bool have_sample_ = false;
  std::int64_t last_arrival_ns_ = 0;
};

}  // namespace avf::emg
