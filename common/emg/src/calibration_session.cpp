#include "avf/emg/calibration_session.hpp"

#include <cmath>

#include "avf/core/format.hpp"

namespace avf::emg {

std::optional<CalibrationOutcome> CalibrationSession::load_saved(EmgProcessor& processor) const {
  const auto& file = p_.calibration.file;
  if (file.empty() || !std::filesystem::exists(file)) return std::nullopt;
  try {
    const auto c = load_calibration(file, criteria_);
    processor.set_calibration(c, criteria_);
    return CalibrationOutcome{true, "calibration loaded from " + file.string(), c};
  } catch (const std::exception& e) {
    return CalibrationOutcome{false, e.what(), std::nullopt};
  }
}

std::optional<std::string> CalibrationSession::start(CalibrationRecorder::Kind kind, double seconds,
                                                     const std::string& subject) {
  if (recording_) return "a calibration recording is already running";
  if (!(seconds > 0 && seconds <= 120)) {
    return "calibration length must be in (0, 120] s, got " + std::to_string(seconds);
  }
  recorder_.start(kind, seconds, p_.processing.sample_rate_hz, p_.calibration);
  recording_ = true;
  window_s_ = seconds;
  subject_ = subject;
  return std::nullopt;
}

CalibrationPrompt CalibrationSession::prompt() const {
  if (!recording_) return {};
  // The recorder skips settle_s of samples before it keeps any: that is the lead-in.
  return {true, recorder_.kind(), p_.calibration.settle_s, window_s_};
}

std::optional<CalibrationOutcome> CalibrationSession::add(const ActivationOutput& out, EmgProcessor& processor,
                                                          std::int64_t wall_now_ns) {
  if (!recording_ || !recorder_.active() || !out.warmed_up || !recorder_.add(out.mav)) return std::nullopt;
  recording_ = false;
  return finish(processor, wall_now_ns);
}

CalibrationOutcome CalibrationSession::finish(EmgProcessor& processor, std::int64_t wall_now_ns) {
  try {
    const auto level = recorder_.result();
    if (recorder_.kind() == CalibrationRecorder::Kind::kRest) {
      Calibration c;
      c.rest = level;
      rest_level_ = c;
      return {true, "rest recorded; now: vfctl emg calibrate mvc --seconds N", std::nullopt};
    }
    if (!rest_level_) throw CalibrationError("MVC recorded before rest", {"record rest first"});
    Calibration c = *rest_level_;
    c.mvc = level;
    c.subject = subject_;
    c.stamp_ns = wall_now_ns;
    c.smoothing = to_string(p_.processing.smoothing);
    if (const auto reasons = validate(c, criteria_); !reasons.empty()) {
      // The first channel and a count: the reply holds 512 characters, eight reasons do not fit.
      std::string why = "MVC refused: the window holds no contraction above rest (" + reasons.front();
      if (reasons.size() > 1) why += "; and " + std::to_string(reasons.size() - 1) + " more channels";
      return refuse_mvc(processor, why + "): the subject did not contract while it was open");
    }
    // The high percentile alone would take a contraction begun in the window's last part
    // from its ramp: a calibration too low. Half of the window held keeps the level to the
    // held part (docs/emg.md, Calibration).
    const double held = recorder_.held_fraction(c.rest, c.mvc, criteria_.required_channels);
    if (held < p_.calibration.mvc_hold_fraction) {
      const auto percent = [](double f) { return std::to_string(static_cast<int>(std::lround(100 * f))) + "%"; };
      return refuse_mvc(processor, "MVC refused: the contraction was held (at least half of the way from rest to MVC) "
                                   "for " + percent(held) + " of the " + format_number(window_s_) + " s window, "
                                   "calibration.mvc_hold_fraction asks for " +
                                   percent(p_.calibration.mvc_hold_fraction) + ": it began late");
    }
    processor.set_calibration(c, criteria_);  // validated above
    const auto& file = p_.calibration.file;
    if (!file.empty()) save_calibration(file, c);
    return {true,
            "calibration in use" + (file.empty() ? std::string(" (not persisted: intent.calibration.file is empty)")
                                                 : " and saved to " + file.string()),
            c};
  } catch (const CalibrationError& e) {
    return {false, e.what(), std::nullopt};  // what() names every reason
  }
}

CalibrationOutcome CalibrationSession::refuse_mvc(const EmgProcessor& processor, const std::string& why) const {
  return {false,
          why + " (was the prompt seen? it is announced on avf/calibration, the window opening " +
              format_number(p_.calibration.settle_s) + " s after it). " +
              (processor.calibrated() ? "The calibration in use is unchanged"
                                      : "No calibration is in use: the clutch stays closed") +
              "; record it again with the subject contracting from the prompt: vfctl emg calibrate mvc --seconds " +
              format_number(window_s_),
          std::nullopt};
}

}  // namespace avf::emg
