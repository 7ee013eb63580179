#include "avf/path/recorder.hpp"

#include <cstdio>

namespace avf::path {

void Recorder::start(const std::string& name) {
  demo_.clear();
  demo_.reserve(std::min<std::size_t>(limits_.max_samples, 120'000));
  name_ = name;
  lost_ = 0;
  worst_gap_ = 0;
  overflow_ = false;
  recording_ = true;
}

void Recorder::add(std::uint64_t seq, double t, const Eigen::Vector3d& tip, const Eigen::Vector3d& axis) {
  if (!recording_) return;
  if (demo_.size() >= limits_.max_samples) {
    overflow_ = true;
    return;
  }
  if (!demo_.empty() && seq > last_seq_ + 1) {
    const std::uint64_t gap = seq - last_seq_ - 1;
    lost_ += gap;
    worst_gap_ = std::max(worst_gap_, gap);
  }
  if (!demo_.empty() && seq <= last_seq_) return;  // duplicate or reordered: keep time order
  last_seq_ = seq;
  demo_.push_back({t, tip, axis});
}

Recorder::Result Recorder::stop() {
  recording_ = false;
  Result r{name_, std::move(demo_), lost_};
  demo_ = {};
  if (overflow_) {
    throw PathError("the recording is too long: more than " + std::to_string(limits_.max_samples) +
                    " samples (" + std::to_string(limits_.max_samples / 1000) + " s at 1 kHz)");
  }
  if (r.demonstration.empty()) throw PathError("nothing was recorded: no robot state arrived while recording");
  const double total = static_cast<double>(r.demonstration.size() + r.lost);
  if (r.lost > 0 && (static_cast<double>(r.lost) > limits_.max_lost_fraction * total || worst_gap_ > limits_.max_gap)) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "gaps in the sequence numbers: %llu of %.0f robot states lost (%.1f%%), the longest "
                  "gap %llu states; record again (limits: %.1f%%, %llu states)",
                  static_cast<unsigned long long>(r.lost), total, 100.0 * static_cast<double>(r.lost) / total,
                  static_cast<unsigned long long>(worst_gap_), 100.0 * limits_.max_lost_fraction,
                  static_cast<unsigned long long>(limits_.max_gap));
    throw PathError(buf);
  }
  return r;
}

void Recorder::abort() {
  recording_ = false;
  demo_.clear();
}

}  // namespace avf::path
