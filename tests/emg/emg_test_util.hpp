// Helpers shared by the EMG tests.
#pragma once

#include <cstdint>
#include <initializer_list>

#include "avf/emg/emg_processor.hpp"
#include "avf/emg/emg_source.hpp"

namespace avf::emg::test {

inline EmgSample sample(std::uint64_t index, double rate_hz, std::initializer_list<int> values) {
  EmgSample s;
  s.sample_index = index;
  s.device_time_ns = static_cast<std::int64_t>(static_cast<double>(index) * 1e9 / rate_hz);
  std::size_t c = 0;
  for (int v : values) s.channel[c++] = static_cast<std::int8_t>(v);
  return s;
}

inline EmgSample constant(std::uint64_t index, double rate_hz, int value) {
  EmgSample s;
  s.sample_index = index;
  s.device_time_ns = static_cast<std::int64_t>(static_cast<double>(index) * 1e9 / rate_hz);
  s.channel.fill(static_cast<std::int8_t>(value));
  return s;
}

inline Calibration uniform_calibration(double rest, double mvc) {
  Calibration c;
  c.rest.setConstant(rest);
  c.mvc.setConstant(mvc);
  return c;
}

}  // namespace avf::emg::test
