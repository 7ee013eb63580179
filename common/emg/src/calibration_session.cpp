#include "avf/emg/calibration_session.hpp"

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
  subject_ = subject;
  return std::nullopt;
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
    processor.set_calibration(c, criteria_);  // throws with every failing channel
    const auto& file = p_.calibration.file;
    if (!file.empty()) save_calibration(file, c);
    return {true,
            "calibration in use" + (file.empty() ? std::string(" (not persisted: intent.calibration.file is empty)")
                                                 : " and saved to " + file.string()),
            c};
  } catch (const CalibrationError& e) {
    std::string why = e.what();
    for (const auto& r : e.reasons()) why += "; " + r;
    return {false, why, std::nullopt};
  }
}

}  // namespace avf::emg
