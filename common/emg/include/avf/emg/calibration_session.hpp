// intent-estimator's calibration commands without DDS (vfctl emg calibrate rest|mvc
// --seconds N): a rest recording, then an MVC recording, both from the live stream; the
// calibration made of the two is checked, put in use on the processor and saved to
// intent.calibration.file, so a restarted estimator resumes with it.
//
// Each recording is announced (prompt(): what the subject is asked to do, the lead-in,
// the window) when it starts: the service publishes it on the latched avf/calibration,
// where the console and sim-operator's simulated surgeon get it even if they matched
// late; the window opens calibration.settle_s of stream time after the prompt, so the
// subject is already contracting (or relaxed) when it does. An MVC window in which the
// contraction was not held (calibration.mvc_hold_fraction) or not above rest is refused
// with the reason: the prompt came late or not at all, and the calibration in use stays.
//
// Not thread-safe: the service calls it under the lock that guards its processor.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "avf/emg/calibration.hpp"
#include "avf/emg/emg_processor.hpp"
#include "avf/emg/offline.hpp"

namespace avf::emg {

// The recording under way, as announced (all times of the EMG stream).
struct CalibrationPrompt {
  bool active = false;  // a recording runs (false: none; the others are then meaningless)
  CalibrationRecorder::Kind kind = CalibrationRecorder::Kind::kRest;  // relax, or contract fully
  double lead_in_s = 0;  // from the prompt to the window's opening [s]
  double window_s = 0;   // the window's length [s]
};

struct CalibrationOutcome {
  bool ok = false;
  std::string message;                // what a person reads: the result or every reason of a refusal
  std::optional<Calibration> in_use;  // a calibration newly put in use (publish it)
};

class CalibrationSession {
 public:
  explicit CalibrationSession(const EmgPipelineParams& p)
      : p_(p), criteria_(p.calibration.criteria(p.gamma_channels())) {}

  // The calibration saved by an earlier run, if the file is configured and exists:
  // validated and put in use on `processor`. nullopt when there is no file to load.
  std::optional<CalibrationOutcome> load_saved(EmgProcessor& processor) const;

  // A calibration command: nullopt when the recording started, else the refusal (one
  // already running; a length outside (0, 120] s). `subject` is kept for the MVC's result.
  std::optional<std::string> start(CalibrationRecorder::Kind kind, double seconds, const std::string& subject);
  bool recording() const { return recording_; }
  double progress() const { return recorder_.progress(); }
  // What to announce for the recording under way (inactive when none runs).
  CalibrationPrompt prompt() const;

  // One processed output of the stream (those before warm-up are not recorded). When
  // the recording completes: the rest level is kept for the MVC, or the calibration of
  // both is checked, set on `processor` (stamped `wall_now_ns`) and saved.
  std::optional<CalibrationOutcome> add(const ActivationOutput& out, EmgProcessor& processor,
                                        std::int64_t wall_now_ns);

 private:
  CalibrationOutcome finish(EmgProcessor& processor, std::int64_t wall_now_ns);
  // A refused MVC: why, what stays in use, and what to do.
  CalibrationOutcome refuse_mvc(const EmgProcessor& processor, const std::string& why) const;

  EmgPipelineParams p_;
  CalibrationCriteria criteria_;
  CalibrationRecorder recorder_;
  bool recording_ = false;               // a command's recording runs
  double window_s_ = 0;                  // its length [s]
  std::string subject_;
  std::optional<Calibration> rest_level_;  // rest recorded, waiting for the MVC
};

}  // namespace avf::emg
