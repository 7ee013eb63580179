// Recording of a kinesthetic-teaching demonstration (issue 6): the tool-tip position
// and tool axis of every robot state between start and stop, with the sequence numbers
// checked for gaps. stop() hands the samples over for fitting, or refuses them with a
// reason a person understands.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "avf/path/path.hpp"

namespace avf::path {

struct RecorderLimits {
  std::size_t max_samples = 600'000;   // 10 min at 1 kHz; more is refused at stop
  double max_lost_fraction = 0.01;     // more lost samples than this: refused
  std::uint64_t max_gap = 50;          // a single gap longer than this (samples): refused
};

class Recorder {
 public:
  explicit Recorder(RecorderLimits limits = {}) : limits_(limits) {}

  void start(const std::string& name);
  bool recording() const { return recording_; }
  const std::string& name() const { return name_; }
  std::size_t size() const { return demo_.size(); }

  // One robot state. Non-finite values are kept and refused by the fit with the index.
  void add(std::uint64_t seq, double t, const Eigen::Vector3d& tip, const Eigen::Vector3d& axis);

  struct Result {
    std::string name;
    std::vector<DemoSample> demonstration;
    std::uint64_t lost = 0;
  };
  // Ends the recording; throws PathError if samples were lost beyond the limits or none
  // were recorded. The recorder is idle afterwards either way.
  Result stop();
  void abort();

 private:
  RecorderLimits limits_;
  bool recording_ = false;
  bool overflow_ = false;
  std::string name_;
  std::vector<DemoSample> demo_;
  std::uint64_t last_seq_ = 0;
  std::uint64_t lost_ = 0;
  std::uint64_t worst_gap_ = 0;
};

}  // namespace avf::path
