// Offline processing: the intent estimator's chain over a recorded file, for
// `vfctl emg process EMG.csv --config CFG.json -o OUT.csv`.
//
// CFG.json is either the intent-estimator's service configuration (the "intent" section
// is used, everything else ignored) or that section on its own:
//   { "processing": { EmgProcessingParams keys }, "calibration": { CalibrationParams keys } }
// calibration.file, relative to CFG.json's directory, names the rest/MVC calibration;
// without one every row says calibrated=0, gamma=0 and the clutch closed.
//
// OUT.csv has one row per input sample:
//   t,seq,mav0..mav7,gamma,clutch_open,calibrated,stale,warmed_up,bad_channels
// with mav the smoothed MAV (the envelope that is normalised) in device units.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "avf/core/config.hpp"
#include "avf/emg/calibration.hpp"
#include "avf/emg/emg_processor.hpp"
#include "avf/emg/emg_recording.hpp"

namespace avf::emg {

// The intent estimator's parameters: the "intent" section of its configuration.
struct EmgPipelineParams {
  EmgProcessingParams processing;
  CalibrationParams calibration;
  void declare(config::Section& s);
  // Channels gamma uses (weight > 0): those the calibration must pass.
  ChannelMask gamma_channels() const;
};

// Reads CFG.json as described above; throws config::ConfigError.
EmgPipelineParams load_pipeline_params(const std::filesystem::path& cfg);

// Runs `processor` (configured, calibrated or not) over every sample; one output each.
std::vector<ActivationOutput> process_recording(const EmgRecording& rec, EmgProcessor& processor);

// Column names and one row of OUT.csv.
std::vector<std::string> output_columns();
std::vector<double> output_row(const ActivationOutput& a);

struct OfflineSummary {
  std::size_t samples = 0;
  bool calibrated = false;
  std::uint64_t clutch_transitions = 0;
  double clutch_open_fraction = 0;   // share of samples with the clutch open
  double processing_delay_s = 0;
  std::string input_format;          // "avf" or "libemg"
};

// The whole command. Throws config::ConfigError, csv::CsvError or CalibrationError.
OfflineSummary process_emg_csv(const std::filesystem::path& in, const std::filesystem::path& cfg,
                               const std::filesystem::path& out);

}  // namespace avf::emg
