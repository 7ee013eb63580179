// Rest / maximum-voluntary-contraction calibration of the EMG envelope (paper Sec. III-A:
// "finally normalized"): per channel the smoothed MAV at rest and at MVC, so that
// n_c = (mav_c - rest_c) / (mvc_c - rest_c), clamped to [0, 1].
//
// Procedure (docs/emg.md): record rest for N seconds, then MVC for N seconds; each
// recording feeds the processor's smoothed MAV into a CalibrationRecorder, which drops
// the first settle_s (the lead-in: from the prompt to the window's opening, the
// subject's reaction and the smoothing's transient) and reduces the rest to a mean (or a
// percentile) and the MVC to a high percentile, which survives a contraction that is
// not held for the whole recording. validate() requires MVC to exceed rest by a margin
// on every channel that contributes to gamma; held_fraction() tells how much of an MVC
// window the contraction was held, so that one begun late (a prompt seen late) is
// refused rather than taken from its ramp. Files are JSON, written atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/emg/emg_types.hpp"

namespace avf::emg {

struct Calibration {
  std::string subject;              // who it belongs to ("" if unknown)
  std::int64_t stamp_ns = 0;        // when it was made [ns, wall clock]
  ChannelVector rest = ChannelVector::Zero();  // smoothed MAV at rest [device units]
  ChannelVector mvc = ChannelVector::Zero();   // smoothed MAV at MVC [device units]
  std::string smoothing;            // description of the chain it was recorded with
};

struct CalibrationCriteria {
  double min_margin = 2.0;  // mvc - rest at least this [device units]
  double min_ratio = 1.5;   // mvc / rest at least this
  ChannelMask required_channels = 0xFF;  // channels that must pass (those gamma uses)
};

struct CalibrationParams {
  double settle_s = 0.5;          // lead-in: from the prompt to the window's opening, not recorded [s]
  double rest_percentile = 50.0;  // statistic of the rest recording (50: median)
  double mvc_percentile = 90.0;   // statistic of the MVC recording
  double mvc_hold_fraction = 0.5; // share of the MVC window the contraction must be held (0: not checked)
  double min_margin = 2.0;
  double min_ratio = 1.5;
  std::filesystem::path file;     // where the calibration is persisted ("" : nowhere)

  void declare(config::Section& s);
  CalibrationCriteria criteria(ChannelMask required) const {
    return {min_margin, min_ratio, required};
  }
};

class CalibrationError : public std::runtime_error {
 public:
  CalibrationError(const std::string& what, std::vector<std::string> reasons);
  const std::vector<std::string>& reasons() const { return reasons_; }

 private:
  std::vector<std::string> reasons_;
};

// Every reason `c` fails `criteria` (non-finite or negative levels, too small a margin,
// per channel with its values); empty when usable.
std::vector<std::string> validate(const Calibration& c, const CalibrationCriteria& criteria);

// Writes `c` as JSON to `file` atomically (temporary file, fsync, rename). Throws
// CalibrationError on I/O failure.
void save_calibration(const std::filesystem::path& file, const Calibration& c);
// Reads and validates; throws CalibrationError naming the file and every problem
// (missing file, malformed JSON, wrong format/version, wrong array sizes, failed criteria).
Calibration load_calibration(const std::filesystem::path& file,
                             const CalibrationCriteria& criteria);

// Collects the smoothed MAV of one recording (rest or MVC) and reduces it per channel.
// start() allocates for the whole recording; add() does not.
class CalibrationRecorder {
 public:
  enum class Kind { kRest, kMvc };
  // seconds: recording length after the settle time; sample_rate_hz: of the stream.
  void start(Kind kind, double seconds, double sample_rate_hz, const CalibrationParams& p);
  // Returns true once the recording is complete.
  bool add(const ChannelVector& smoothed_mav) noexcept;
  bool active() const { return active_; }
  bool complete() const { return count_ >= needed_; }
  double progress() const;
  Kind kind() const { return kind_; }
  // The per-channel statistic; throws CalibrationError if the recording is incomplete.
  ChannelVector result() const;
  // Share in [0, 1] of the recorded samples at which the contraction was held: the mean
  // over `channels` (those with mvc > rest) of (mav - rest) / (mvc - rest) at least
  // kHeldLevel. 0 when nothing was recorded or no channel has mvc > rest.
  double held_fraction(const ChannelVector& rest, const ChannelVector& mvc, ChannelMask channels) const;
  static constexpr double kHeldLevel = 0.5;  // half of the way from rest to MVC

 private:
  Kind kind_ = Kind::kRest;
  bool active_ = false;
  std::size_t skip_ = 0, needed_ = 0, count_ = 0, skipped_ = 0;
  double percentile_ = 50;
  std::vector<ChannelVector> values_;
};

// Percentile (0..100, linear interpolation) of each channel over `values`.
ChannelVector channel_percentile(std::vector<ChannelVector> values, double percentile);

}  // namespace avf::emg
