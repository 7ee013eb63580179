#include <cmath>
#include <numbers>
#include <stdexcept>

#include "avf/emg/emg_source.hpp"

namespace avf::emg {

void SyntheticSource::configure(const SyntheticParams& p) {
  const double nyquist = p.sample_rate_hz / 2;
  if (!(p.sample_rate_hz > 0) || !(p.band_low_hz > 0) || !(p.band_high_hz > p.band_low_hz) ||
      !(p.band_high_hz < nyquist)) {
    throw std::invalid_argument("synthetic: need 0 < band_low_hz < band_high_hz < rate/2, got " +
                                std::to_string(p.band_low_hz) + ", " + std::to_string(p.band_high_hz) +
                                " at " + std::to_string(p.sample_rate_hz) + " Hz");
  }
  if (p.frame_samples < 1 || p.frame_samples > kMaxFrameSamples) {
    throw std::invalid_argument("synthetic: frame_samples must be in [1, 32]");
  }
  if (!(p.rest_noise >= 0) || !(p.full_scale >= 0)) {
    throw std::invalid_argument("synthetic: rest_noise and full_scale must be >= 0");
  }
  for (double g : p.gains) {
    if (!(g >= 0 && std::isfinite(g))) throw std::invalid_argument("synthetic: gains must be >= 0");
  }
  p_ = p;
  // Band-pass biquad (constant 0 dB peak gain form of the audio-EQ cookbook) at the
  // geometric centre of the band, Q = f0 / bandwidth.
  const double f0 = std::sqrt(p.band_low_hz * p.band_high_hz);
  const double q = f0 / (p.band_high_hz - p.band_low_hz);
  const double w0 = 2 * std::numbers::pi * f0 / p.sample_rate_hz;
  const double alpha = std::sin(w0) / (2 * q);
  const double a0 = 1 + alpha;
  Biquad proto;
  proto.b0 = alpha / a0;
  proto.b1 = 0;
  proto.b2 = -alpha / a0;
  proto.a1 = -2 * std::cos(w0) / a0;
  proto.a2 = (1 - alpha) / a0;
  // Output variance for unit white input = sum of the squared impulse response.
  Biquad h = proto;
  double energy = 0;
  for (int k = 0; k < 4096; ++k) {
    const double y = h.step(k == 0 ? 1.0 : 0.0);
    energy += y * y;
  }
  unit_scale_ = 1.0 / std::sqrt(energy);
  filters_.fill(proto);
  rng_.seed(p.seed);
  normal_.reset();
  period_ns_ = static_cast<std::int64_t>(std::llround(1e9 / p.sample_rate_hz));
  drive_.setZero();
  started_ = false;
  next_index_ = seq_ = 0;
}

void SyntheticSource::start(std::int64_t start_ns) {
  started_ = true;
  start_ns_ = start_ns;
}

void SyntheticSource::set_drive(const ChannelVector& drive) {
  for (int c = 0; c < static_cast<int>(kChannels); ++c) {
    drive_[c] = std::isfinite(drive[c]) ? std::clamp(drive[c], 0.0, 1.0) : 0.0;
  }
}

double SyntheticSource::sigma(std::size_t c, double drive) const {
  return p_.gains[c] * (p_.rest_noise + p_.full_scale * std::clamp(drive, 0.0, 1.0));
}

bool SyntheticSource::poll(std::int64_t now_ns, EmgFrame& out) {
  if (!started_) start(now_ns);
  const std::uint64_t last = next_index_ + p_.frame_samples - 1;
  if (now_ns < start_ns_ + static_cast<std::int64_t>(last) * period_ns_) return false;
  out.stamp_ns = now_ns;
  out.seq = seq_++;
  out.flags = 0;
  out.lost_samples = 0;
  out.count = p_.frame_samples;
  for (std::uint32_t i = 0; i < p_.frame_samples; ++i) {
    EmgSample& s = out.samples[i];
    s.sample_index = next_index_;
    s.device_time_ns = start_ns_ + static_cast<std::int64_t>(next_index_) * period_ns_;
    for (std::size_t c = 0; c < kChannels; ++c) {
      const double band = filters_[c].step(normal_(rng_)) * unit_scale_;
      // Like the device: rounded to int8 and clipped at +-127.
      const double v = std::clamp(std::round(sigma(c, drive_[static_cast<int>(c)]) * band), -127.0, 127.0);
      s.channel[c] = static_cast<std::int8_t>(v);
      if (saturated_value(s.channel[c])) out.flags |= kFrameSaturated;
    }
    ++next_index_;
  }
  return true;
}

EmgSourceStatus SyntheticSource::status() const {
  EmgSourceStatus s;
  s.connected = true;
  s.measured_rate_hz = p_.sample_rate_hz;
  s.samples_received = next_index_;
  s.detail = started_ ? "streaming" : "ready";
  return s;
}

}  // namespace avf::emg
