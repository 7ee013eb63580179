// EMG recordings on disk: the CSV format of replay, of experiment-logger's export and of
// `vfctl emg process` (docs/emg.md, "The EMG CSV format").
//
//   # avf-emg-recording v1; sample_rate_hz=200          <- optional comment lines
//   t,seq,ch0,ch1,ch2,ch3,ch4,ch5,ch6,ch7
//   0.000000000,0,-3,1,1,-8,0,3,3,2
//
//   t       device time of the sample [s] (EmgSample::device_time_ns / 1e9), increasing
//   seq     device sample index (optional; absent: the row number). A jump is a gap.
//   ch0..7  raw EMG in device units, integers in [-128, 127]
// Other columns are ignored. The LibEMG Myo files (eight integer columns, no header, no
// time) are read too, with t = row / 200 Hz.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "avf/emg/emg_types.hpp"

namespace avf::emg {

struct EmgRecording {
  double sample_rate_hz = kMyoSampleRateHz;
  std::vector<EmgSample> samples;  // in time order
  std::string format;              // "avf" or "libemg" (what was read)
};

// Reads either format; throws csv::CsvError naming the file, line and column of the
// first problem (missing column, non-integer or out-of-range value, time not increasing).
// `libemg_rate_hz` is the rate assumed for a file without time column.
EmgRecording read_emg_csv(const std::filesystem::path& file,
                          double libemg_rate_hz = kMyoSampleRateHz);

// Writes the avf format (atomically: temporary file and rename). Throws csv::CsvError.
void write_emg_csv(const std::filesystem::path& file, const EmgRecording& r);

}  // namespace avf::emg
