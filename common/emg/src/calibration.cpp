#include "avf/emg/calibration.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace avf::emg {

namespace {

constexpr const char* kFormat = "avf-emg-calibration";
constexpr int kVersion = 1;

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& r : v) s += (s.empty() ? "" : "; ") + r;
  return s;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}

}  // namespace

CalibrationError::CalibrationError(const std::string& what, std::vector<std::string> reasons)
    : std::runtime_error(reasons.empty() ? what : what + ": " + join(reasons)),
      reasons_(std::move(reasons)) {}

void CalibrationParams::declare(config::Section& s) {
  s.number("settle_s", settle_s, {.min = 0.0, .max = 10.0}, "s",
           "lead-in of each calibration recording: from the prompt (announced on avf/calibration) to the "
           "window's opening, not recorded (the subject's reaction and the smoothing's transient)");
  s.number("rest_percentile", rest_percentile, {.min = 0.0, .max = 100.0}, "%",
           "statistic of the rest recording per channel (50: median)");
  s.number("mvc_percentile", mvc_percentile, {.min = 0.0, .max = 100.0}, "%",
           "statistic of the MVC recording per channel");
  s.number("mvc_hold_fraction", mvc_hold_fraction, {.min = 0.0, .max = 1.0}, "",
           "share of the MVC window in which the contraction must be held (gamma's channels at least half "
           "of the way from rest to MVC on average): less is refused as begun late, e.g. a prompt seen "
           "late; 0: not checked");
  s.number("min_margin", min_margin, {.min = 0.0}, "device units",
           "MVC must exceed rest by at least this on every channel gamma uses");
  s.number("min_ratio", min_ratio, {.min = 1.0}, "", "MVC / rest must be at least this");
  s.path("file", file, "calibration file (JSON); empty: not persisted");
}

std::vector<std::string> validate(const Calibration& c, const CalibrationCriteria& k) {
  std::vector<std::string> reasons;
  for (std::size_t ch = 0; ch < kChannels; ++ch) {
    const int i = static_cast<int>(ch);
    const double rest = c.rest[i], mvc = c.mvc[i];
    const std::string name = "channel " + std::to_string(ch);
    if (!std::isfinite(rest) || !std::isfinite(mvc) || rest < 0 || mvc < 0) {
      reasons.push_back(name + ": rest " + num(rest) + " and mvc " + num(mvc) +
                        " must be finite and >= 0");
      continue;
    }
    if ((k.required_channels & (1u << ch)) == 0) continue;
    if (mvc - rest < k.min_margin) {
      reasons.push_back(name + ": mvc " + num(mvc) + " exceeds rest " + num(rest) + " by " +
                        num(mvc - rest) + ", less than the margin " + num(k.min_margin));
    } else if (mvc < k.min_ratio * rest) {
      reasons.push_back(name + ": mvc/rest = " + num(mvc / rest) + " (mvc " + num(mvc) +
                        ", rest " + num(rest) + ") is below the ratio " + num(k.min_ratio));
    }
  }
  return reasons;
}

void save_calibration(const std::filesystem::path& file, const Calibration& c) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["subject"] = c.subject;
  j["stamp_ns"] = c.stamp_ns;
  j["smoothing"] = c.smoothing;
  j["rest"] = std::vector<double>(c.rest.data(), c.rest.data() + kChannels);
  j["mvc"] = std::vector<double>(c.mvc.data(), c.mvc.data() + kChannels);
  const std::string text = j.dump(2) + "\n";

  // Atomic replacement: a reader sees the old file or the new one, never a torn write.
  if (file.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
  }
  const std::string tmp = file.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw CalibrationError(file.string() + ": cannot write", {std::strerror(errno)});
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw CalibrationError(file.string() + ": write failed", {why});
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!synced || ::rename(tmp.c_str(), file.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw CalibrationError(file.string() + ": cannot replace", {why});
  }
}

Calibration load_calibration(const std::filesystem::path& file, const CalibrationCriteria& k) {
  std::ifstream in(file);
  if (!in) throw CalibrationError(file.string() + ": cannot open", {"no such file or unreadable"});
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse_error; out_of_range for 1e400
    throw CalibrationError(file.string() + ": malformed JSON", {e.what()});
  }
  std::vector<std::string> reasons;
  Calibration c;
  if (!j.is_object()) {
    throw CalibrationError(file.string() + ": not a calibration", {"top level is not an object"});
  }
  if (j.value("format", std::string()) != kFormat) {
    reasons.push_back("format must be \"" + std::string(kFormat) + "\"");
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != kVersion) {
    reasons.push_back("version must be " + std::to_string(kVersion));
  }
  auto array = [&](const char* key, ChannelVector& v) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_array() || it->size() != kChannels) {
      reasons.push_back(std::string(key) + " must be an array of " + std::to_string(kChannels) +
                        " numbers");
      return;
    }
    for (std::size_t i = 0; i < kChannels; ++i) {
      if (!(*it)[i].is_number()) {
        reasons.push_back(std::string(key) + "[" + std::to_string(i) + "] is not a number");
        return;
      }
      v[static_cast<int>(i)] = (*it)[i].get<double>();
    }
  };
  array("rest", c.rest);
  array("mvc", c.mvc);
  if (j.contains("subject") && j["subject"].is_string()) c.subject = j["subject"];
  if (j.contains("smoothing") && j["smoothing"].is_string()) c.smoothing = j["smoothing"];
  if (j.contains("stamp_ns") && j["stamp_ns"].is_number_integer()) c.stamp_ns = j["stamp_ns"];
  if (reasons.empty()) reasons = validate(c, k);
  if (!reasons.empty()) throw CalibrationError(file.string() + ": invalid calibration", reasons);
  return c;
}

ChannelVector channel_percentile(std::vector<ChannelVector> values, double percentile) {
  ChannelVector out = ChannelVector::Zero();
  if (values.empty()) return out;
  std::vector<double> column(values.size());
  const double q = std::clamp(percentile, 0.0, 100.0) / 100.0 * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(q));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = q - static_cast<double>(lo);
  for (int c = 0; c < static_cast<int>(kChannels); ++c) {
    for (std::size_t i = 0; i < values.size(); ++i) column[i] = values[i][c];
    std::sort(column.begin(), column.end());
    out[c] = column[lo] + frac * (column[hi] - column[lo]);
  }
  return out;
}

void CalibrationRecorder::start(Kind kind, double seconds, double sample_rate_hz,
                                const CalibrationParams& p) {
  if (!(seconds > 0 && std::isfinite(seconds) && sample_rate_hz > 0)) {
    throw CalibrationError("calibration recording", {"seconds (" + num(seconds) +
                                                     ") and sample rate must be > 0"});
  }
  kind_ = kind;
  skip_ = static_cast<std::size_t>(std::round(p.settle_s * sample_rate_hz));
  needed_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::round(seconds * sample_rate_hz)));
  percentile_ = kind == Kind::kRest ? p.rest_percentile : p.mvc_percentile;
  values_.clear();
  values_.reserve(needed_);
  count_ = skipped_ = 0;
  active_ = true;
}

bool CalibrationRecorder::add(const ChannelVector& v) noexcept {
  if (!active_) return complete();
  if (skipped_ < skip_) {
    ++skipped_;
    return false;
  }
  if (count_ < needed_) {
    values_.push_back(v);  // capacity reserved in start(): no allocation
    ++count_;
  }
  if (count_ >= needed_) active_ = false;
  return count_ >= needed_;
}

double CalibrationRecorder::progress() const {
  const double total = static_cast<double>(skip_ + needed_);
  return total > 0 ? static_cast<double>(skipped_ + count_) / total : 0.0;
}

ChannelVector CalibrationRecorder::result() const {
  if (needed_ == 0 || count_ < needed_) {
    throw CalibrationError("calibration recording",
                           {"incomplete: " + std::to_string(count_) + " of " +
                            std::to_string(needed_) + " samples"});
  }
  return channel_percentile(values_, percentile_);
}

double CalibrationRecorder::held_fraction(const ChannelVector& rest, const ChannelVector& mvc,
                                          ChannelMask channels) const {
  if (values_.empty()) return 0.0;
  std::size_t held = 0;
  for (const ChannelVector& v : values_) {
    double sum = 0;
    int n = 0;
    for (int c = 0; c < static_cast<int>(kChannels); ++c) {
      const double span = mvc[c] - rest[c];
      if ((channels & (1u << c)) == 0 || !(span > 0)) continue;
      sum += (v[c] - rest[c]) / span;
      ++n;
    }
    if (n > 0 && sum / n >= kHeldLevel) ++held;
  }
  return static_cast<double>(held) / static_cast<double>(values_.size());
}

}  // namespace avf::emg
