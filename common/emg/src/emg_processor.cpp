#include "avf/emg/emg_processor.hpp"

#include <algorithm>
#include <cmath>

namespace avf::emg {

namespace {

const std::vector<std::string> kSmoothingNames = {"boxcar", "exponential"};
const std::vector<std::string> kCombinationNames = {"mean", "max"};

std::size_t samples_of(double seconds, double rate_hz) {
  const double n = std::round(seconds * rate_hz);
  return n < 1.0 ? 1 : static_cast<std::size_t>(n);
}

}  // namespace

const char* to_string(Smoothing s) {
  return s == Smoothing::kExponential ? "exponential" : "boxcar";
}

void EmgProcessingParams::declare(config::Section& s) {
  s.number("sample_rate_hz", sample_rate_hz, {.min = 0.0, .max = 10000.0, .min_exclusive = true},
           "Hz", "nominal sample rate of the EMG stream (Myo: 200)");
  s.number("mav_window_s", mav_window_s, {.min = 0.0, .max = 2.0, .min_exclusive = true}, "s",
           "window of the mean absolute value");
  std::string smoothing_name = kSmoothingNames[static_cast<std::size_t>(smoothing)];
  s.string("smoothing", smoothing_name,
           "envelope smoothing: boxcar (paper, 0.5 s) or exponential (low latency)",
           kSmoothingNames);
  smoothing = smoothing_name == "exponential" ? Smoothing::kExponential : Smoothing::kBoxcar;
  s.number("smoothing_window_s", smoothing_window_s, {.min = 0.0, .max = 5.0, .min_exclusive = true},
           "s", "boxcar moving-average length (group delay about half of it)");
  s.number("smoothing_tau_s", smoothing_tau_s, {.min = 0.0, .max = 5.0, .min_exclusive = true}, "s",
           "time constant of the exponential envelope (group delay about tau)");
  std::string combination_name = kCombinationNames[static_cast<std::size_t>(combination)];
  s.string("combination", combination_name,
           "gamma from the normalised channels: weighted mean or maximum", kCombinationNames);
  combination = combination_name == "max" ? GammaCombination::kMax : GammaCombination::kMean;
  s.numbers("channel_weights", channel_weights.data(), kChannels, {.min = 0.0}, "",
            "weight of each channel in gamma (0 leaves it out)");
  s.boolean("exclude_flat_channels", exclude_flat_channels,
            "leave flat-lined channels out of gamma");
  s.number("threshold_open", threshold_open, {.min = 0.0, .max = 1.0, .min_exclusive = true}, "",
           "clutch opens when gamma >= this (paper's gamma_bar)");
  s.number("threshold_close", threshold_close, {.min = 0.0, .max = 1.0}, "",
           "clutch closes when gamma < this (= threshold_open: no hysteresis)");
  s.number("min_dwell_s", min_dwell_s, {.min = 0.0, .max = 5.0}, "s",
           "a clutch state lasts at least this long");
  s.number("stale_timeout_s", stale_timeout_s, {.min = 0.0, .max = 10.0, .min_exclusive = true}, "s",
           "no sample for this long: stream stale, clutch closed");
  s.number("health_window_s", health_window_s, {.min = 0.0, .max = 10.0, .min_exclusive = true}, "s",
           "window of the flat-line and saturation checks");
  s.number("flat_variance_max", flat_variance_max, {.min = 0.0}, "units^2",
           "variance at or below this over the window: channel flat-lined");
  s.number("saturation_fraction", saturation_fraction, {.min = 0.0, .max = 1.0, .min_exclusive = true},
           "", "share of samples at |x| >= 127 that marks a channel saturated");
  s.require(threshold_close <= threshold_open, "threshold_close",
            "must not exceed threshold_open (" + std::to_string(threshold_open) + "), got " +
                std::to_string(threshold_close));
}

std::vector<config::Issue> EmgProcessingParams::validate() const {
  std::vector<config::Issue> issues;
  auto check = [&](bool ok, const char* key, const char* rule, double v) {
    if (!ok) issues.push_back({key, std::string(rule) + ", got " + std::to_string(v)});
  };
  auto in = [](double v, double lo, double hi, bool lo_open) {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  };
  check(in(sample_rate_hz, 0, 10000, true), "sample_rate_hz", "must be in (0, 10000]", sample_rate_hz);
  check(in(mav_window_s, 0, 2, true), "mav_window_s", "must be in (0, 2]", mav_window_s);
  check(in(smoothing_window_s, 0, 5, true), "smoothing_window_s", "must be in (0, 5]",
        smoothing_window_s);
  check(in(smoothing_tau_s, 0, 5, true), "smoothing_tau_s", "must be in (0, 5]", smoothing_tau_s);
  check(smoothing == Smoothing::kBoxcar || smoothing == Smoothing::kExponential, "smoothing",
        "unknown smoothing", static_cast<double>(smoothing));
  double weight_sum = 0;
  for (std::size_t c = 0; c < kChannels; ++c) {
    const double w = channel_weights[c];
    if (!(std::isfinite(w) && w >= 0)) {
      issues.push_back({"channel_weights[" + std::to_string(c) + "]",
                        "must be finite and >= 0, got " + std::to_string(w)});
    } else {
      weight_sum += w;
    }
  }
  check(weight_sum > 0, "channel_weights", "at least one weight must be > 0; sum", weight_sum);
  for (auto& issue : clutch().validate()) issues.push_back(std::move(issue));
  check(in(stale_timeout_s, 0, 10, true), "stale_timeout_s", "must be in (0, 10]", stale_timeout_s);
  check(in(health_window_s, 0, 10, true), "health_window_s", "must be in (0, 10]", health_window_s);
  check(std::isfinite(flat_variance_max) && flat_variance_max >= 0, "flat_variance_max",
        "must be finite and >= 0", flat_variance_max);
  check(in(saturation_fraction, 0, 1, true), "saturation_fraction", "must be in (0, 1]",
        saturation_fraction);
  return issues;
}

std::size_t EmgProcessingParams::mav_samples() const { return samples_of(mav_window_s, sample_rate_hz); }
std::size_t EmgProcessingParams::boxcar_samples() const {
  return samples_of(smoothing_window_s, sample_rate_hz);
}
std::size_t EmgProcessingParams::health_samples() const {
  return samples_of(health_window_s, sample_rate_hz);
}
double EmgProcessingParams::exponential_alpha() const {
  return 1.0 - std::exp(-1.0 / (sample_rate_hz * smoothing_tau_s));
}

double EmgProcessingParams::processing_delay_s() const {
  // Group delay of a causal N-tap boxcar is (N-1)/2 samples; of the one-pole filter at
  // low frequency (1-a)/a samples. The chain's delays add.
  const double mav_delay = (static_cast<double>(mav_samples()) - 1.0) / 2.0;
  double smooth_delay = 0;
  if (smoothing == Smoothing::kBoxcar) {
    smooth_delay = (static_cast<double>(boxcar_samples()) - 1.0) / 2.0;
  } else {
    const double a = exponential_alpha();
    smooth_delay = (1.0 - a) / a;
  }
  return (mav_delay + smooth_delay) / sample_rate_hz;
}

void EmgProcessor::configure(const EmgProcessingParams& p) {
  auto issues = p.validate();
  if (!issues.empty()) throw config::ConfigError("emg processing parameters", std::move(issues));
  p_ = p;
  mav_n_ = p.mav_samples();
  box_n_ = p.smoothing == Smoothing::kBoxcar ? p.boxcar_samples() : 1;
  health_n_ = p.health_samples();
  raw_n_ = std::max(mav_n_, health_n_);
  alpha_ = p.exponential_alpha();
  // Warm-up: until the MAV window and the boxcar are full, or the exponential envelope
  // has covered 95 % of a step (3 tau), the envelope is biased low by the zero state.
  warmup_samples_ = p.smoothing == Smoothing::kBoxcar
                        ? mav_n_ + box_n_ - 1
                        : mav_n_ + static_cast<std::size_t>(std::ceil(3.0 * p.smoothing_tau_s *
                                                                      p.sample_rate_hz));
  raw_.assign(raw_n_, {});
  mav_sum_ring_.assign(box_n_, {});
  clutch_.configure(p.clutch());
  reset();
}

void EmgProcessor::set_calibration(const Calibration& c, const CalibrationCriteria& criteria) {
  auto reasons = validate(c, criteria);
  if (!reasons.empty()) throw CalibrationError("calibration rejected", std::move(reasons));
  calibration_ = c;
  rest_ = c.rest;
  span_ = c.mvc - c.rest;
  calibrated_ = true;
}

void EmgProcessor::clear_calibration() {
  calibrated_ = false;
  calibration_ = Calibration{};
}

void EmgProcessor::reset() {
  for (auto& r : raw_) r.fill(0);
  for (auto& r : mav_sum_ring_) r.fill(0);
  raw_pos_ = box_pos_ = 0;
  samples_seen_ = 0;
  abs_sum_.fill(0);
  box_sum_.fill(0);
  health_sum_.fill(0);
  health_sq_.fill(0);
  health_sat_.fill(0);
  envelope_.setZero();
  clutch_.reset();
  have_sample_ = false;
  last_arrival_ns_ = 0;
}

void EmgProcessor::update(const EmgSample& s, std::int64_t now_ns, ActivationOutput& out) noexcept {
  if (raw_.empty()) {  // not configured: nothing to compute, the clutch stays closed
    fill_common(out);
    return;
  }
  const std::size_t pos = raw_pos_;
  const bool mav_full = samples_seen_ >= mav_n_;
  const bool health_full = samples_seen_ >= health_n_;
  const auto& leaving_mav = raw_[(pos + raw_n_ - mav_n_) % raw_n_];
  const auto& leaving_health = raw_[(pos + raw_n_ - health_n_) % raw_n_];
  for (std::size_t c = 0; c < kChannels; ++c) {
    const std::int32_t x = s.channel[c];
    // Rectification and the MAV window's running sum (integers: exact).
    if (mav_full) abs_sum_[c] -= std::abs(static_cast<std::int32_t>(leaving_mav[c]));
    abs_sum_[c] += std::abs(x);
    if (health_full) {
      const std::int32_t old = leaving_health[c];
      health_sum_[c] -= old;
      health_sq_[c] -= old * old;
      health_sat_[c] -= saturated_value(leaving_health[c]) ? 1 : 0;
    }
    health_sum_[c] += x;
    health_sq_[c] += x * x;
    health_sat_[c] += saturated_value(s.channel[c]) ? 1 : 0;
  }
  raw_[pos] = s.channel;
  raw_pos_ = (pos + 1) % raw_n_;

  const double mav_scale = 1.0 / static_cast<double>(mav_n_);
  for (std::size_t c = 0; c < kChannels; ++c) {
    out.mav_window[static_cast<int>(c)] = abs_sum_[c] * mav_scale;
  }
  if (p_.smoothing == Smoothing::kBoxcar) {
    // Paper: moving average of the MAV. The boxcar sums the integer MAV sums, so the
    // envelope is exact: sum / (M N).
    const bool box_full = samples_seen_ >= box_n_;
    auto& slot = mav_sum_ring_[box_pos_];
    for (std::size_t c = 0; c < kChannels; ++c) {
      if (box_full) box_sum_[c] -= slot[c];
      slot[c] = abs_sum_[c];
      box_sum_[c] += abs_sum_[c];
    }
    box_pos_ = (box_pos_ + 1) % box_n_;
    const double scale = 1.0 / (static_cast<double>(mav_n_) * static_cast<double>(box_n_));
    for (std::size_t c = 0; c < kChannels; ++c) {
      envelope_[static_cast<int>(c)] = static_cast<double>(box_sum_[c]) * scale;
    }
  } else {
    envelope_ += alpha_ * (out.mav_window - envelope_);
  }
  ++samples_seen_;
  out.mav = envelope_;

  // Health over the window, once it is full.
  out.flat_channels = 0;
  out.saturated_channels = 0;
  if (samples_seen_ >= health_n_) {
    const double n = static_cast<double>(health_n_);
    for (std::size_t c = 0; c < kChannels; ++c) {
      const double mean = static_cast<double>(health_sum_[c]) / n;
      const double var = static_cast<double>(health_sq_[c]) / n - mean * mean;
      if (var <= p_.flat_variance_max) out.flat_channels |= 1u << c;
      if (static_cast<double>(health_sat_[c]) >= p_.saturation_fraction * n) {
        out.saturated_channels |= 1u << c;
      }
    }
  }
  out.bad_channels = out.flat_channels | out.saturated_channels;

  // Normalisation and the activation index.
  double num = 0, den = 0, peak = 0;
  for (std::size_t c = 0; c < kChannels; ++c) {
    const int i = static_cast<int>(c);
    double n = 0;
    const bool usable = calibrated_ && span_[i] > 0;
    if (usable) n = std::clamp((envelope_[i] - rest_[i]) / span_[i], 0.0, 1.0);
    out.mav_normalised[i] = n;
    const double w = p_.channel_weights[c];
    const bool excluded = p_.exclude_flat_channels && (out.flat_channels & (1u << c)) != 0;
    if (!usable || w <= 0 || excluded) continue;
    num += w * n;
    den += w;
    peak = std::max(peak, n);
  }
  double gamma = 0;
  if (den > 0) gamma = p_.combination == GammaCombination::kMean ? num / den : peak;
  out.gamma = std::clamp(gamma, 0.0, 1.0);

  have_sample_ = true;
  last_arrival_ns_ = now_ns;
  out.stale = false;
  out.device_time_ns = s.device_time_ns;
  out.sample_index = s.sample_index;
  decide_clutch(s.device_time_ns, out);
}

void EmgProcessor::update(const EmgFrame& f, std::int64_t now_ns, ActivationOutput& out) noexcept {
  const std::uint32_t n = std::min<std::uint32_t>(f.count, kMaxFrameSamples);
  for (std::uint32_t i = 0; i < n; ++i) update(f.samples[i], now_ns, out);
  if (n == 0) update_idle(now_ns, out);
}

void EmgProcessor::update_idle(std::int64_t now_ns, ActivationOutput& out) noexcept {
  const auto timeout_ns = static_cast<std::int64_t>(p_.stale_timeout_s * 1e9);
  out.stale = !have_sample_ || now_ns - last_arrival_ns_ > timeout_ns;
  decide_clutch(out.device_time_ns, out);
}

void EmgProcessor::decide_clutch(std::int64_t t_ns, ActivationOutput& out) noexcept {
  out.warmed_up = samples_seen_ >= warmup_samples_;
  // Uncalibrated, warming up or stale: a forced close (ClutchDecision ignores the dwell).
  const bool allowed = calibrated_ && out.warmed_up && !out.stale;
  clutch_.update(t_ns, out.gamma, allowed);
  fill_common(out);
}

void EmgProcessor::fill_common(ActivationOutput& out) const noexcept {
  out.clutch_open = clutch_.open();
  out.calibrated = calibrated_;
  out.clutch_transitions = clutch_.transitions();
  out.processing_delay_s = p_.processing_delay_s();
  if (!calibrated_) {
    out.gamma = 0;
    out.mav_normalised.setZero();
  }
}

}  // namespace avf::emg
