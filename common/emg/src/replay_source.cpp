#include <stdexcept>

#include "avf/emg/emg_source.hpp"

namespace avf::emg {

void ReplaySource::configure(EmgRecording recording, const ReplayParams& p) {
  if (recording.samples.empty()) throw std::invalid_argument("replay: the recording is empty");
  if (p.frame_samples < 1 || p.frame_samples > kMaxFrameSamples) {
    throw std::invalid_argument("replay: frame_samples must be in [1, " +
                                std::to_string(kMaxFrameSamples) + "], got " +
                                std::to_string(p.frame_samples));
  }
  if (!(p.rate_scale > 0 && p.rate_scale <= 1000)) {
    throw std::invalid_argument("replay: rate_scale must be in (0, 1000], got " +
                                std::to_string(p.rate_scale));
  }
  rec_ = std::move(recording);
  p_ = p;
  const auto& first = rec_.samples.front();
  const auto& last = rec_.samples.back();
  const auto period_ns = static_cast<std::int64_t>(1e9 / rec_.sample_rate_hz);
  loop_span_ns_ = last.device_time_ns - first.device_time_ns + period_ns;
  loop_index_span_ = last.sample_index - first.sample_index + 1;
  started_ = false;
  next_ = 0;
  loops_ = seq_ = emitted_ = lost_ = 0;
  have_last_ = false;
}

void ReplaySource::start(std::int64_t start_ns) {
  started_ = true;
  start_ns_ = start_ns;
}

bool ReplaySource::poll(std::int64_t now_ns, EmgFrame& out) {
  if (rec_.samples.empty()) return false;
  if (!started_) start(now_ns);
  if (p_.loop && next_ >= rec_.samples.size()) {
    next_ = 0;
    ++loops_;
  }
  if (next_ >= rec_.samples.size()) return false;
  const std::size_t n = std::min<std::size_t>(p_.frame_samples, rec_.samples.size() - next_);
  const std::int64_t t0 = rec_.samples.front().device_time_ns;
  const auto offset_ns = static_cast<std::int64_t>(loops_) * loop_span_ns_;
  const auto& last = rec_.samples[next_ + n - 1];
  const double since_start = static_cast<double>(last.device_time_ns - t0 + offset_ns) / p_.rate_scale;
  if (now_ns < start_ns_ + static_cast<std::int64_t>(since_start)) return false;

  out.stamp_ns = now_ns;
  out.seq = seq_++;
  out.flags = 0;
  out.lost_samples = 0;
  out.count = static_cast<std::uint32_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    EmgSample s = rec_.samples[next_ + i];
    s.device_time_ns += offset_ns;
    s.sample_index += loops_ * loop_index_span_;
    if (have_last_ && s.sample_index > last_index_ + 1) {
      const auto gap = static_cast<std::uint32_t>(s.sample_index - last_index_ - 1);
      out.flags |= kFrameGap;
      out.lost_samples += gap;
      lost_ += gap;
    }
    have_last_ = true;
    last_index_ = s.sample_index;
    for (auto v : s.channel) {
      if (saturated_value(v)) out.flags |= kFrameSaturated;
    }
    out.samples[i] = s;
  }
  next_ += n;
  emitted_ += n;
  return true;
}

EmgSourceStatus ReplaySource::status() const {
  EmgSourceStatus s;
  s.connected = !finished();
  s.measured_rate_hz = rec_.sample_rate_hz * p_.rate_scale;
  s.samples_received = emitted_;
  s.samples_lost = lost_;
  s.detail = finished() ? "finished" : (started_ ? "replaying" : "ready");
  return s;
}

}  // namespace avf::emg
