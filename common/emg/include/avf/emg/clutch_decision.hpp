// The EMG virtual clutch's decision (paper Sec. III-B): open while the activation
// gamma(t) >= gamma_bar, closed below it. Two thresholds give hysteresis, a minimum dwell
// time holds each state, and a forced close (no usable activation) ignores the dwell.
//
// One unit for every place that turns gamma into "clutch open": EmgProcessor
// (intent-estimator, `vfctl emg process`) and `vfctl fixture replay`, so the offline
// replay decides exactly as the live chain does.
//
// Real-time contract: configure() may throw; update() neither allocates nor throws.
#pragma once

#include <cstdint>
#include <vector>

#include "avf/core/config.hpp"

namespace avf::emg {

// The clutch's parameters. They are declared (JSON keys, bounds, docs) by
// EmgProcessingParams, under the same names, in the intent-estimator's configuration.
struct ClutchParams {
  double threshold_open = 0.3;   // opens when gamma >= this (the paper's gamma_bar) [-]
  double threshold_close = 0.3;  // closes when gamma < this; = threshold_open: no hysteresis [-]
  double min_dwell_s = 0.0;      // a state lasts at least this long, except a forced close [s]

  // Every problem with its key (threshold_open, threshold_close, min_dwell_s); empty when valid.
  std::vector<config::Issue> validate() const;
};

class ClutchDecision {
 public:
  // Throws config::ConfigError (every issue) if `p` is invalid; the previous parameters
  // stay. Resets the state (clutch closed, no transition).
  void configure(const ClutchParams& p);
  const ClutchParams& params() const { return p_; }

  // Clutch closed, transitions 0, the dwell timer forgotten (the next change is immediate).
  void reset() noexcept;

  // One decision at time `t_ns` (any monotonic clock, the same for every call) from the
  // activation `gamma`. `allowed` false (uncalibrated, warming up, stale stream) wants the
  // clutch closed, at once: safety first, the dwell does not delay it. Returns open().
  bool update(std::int64_t t_ns, double gamma, bool allowed) noexcept;

  bool open() const noexcept { return open_; }
  std::uint64_t transitions() const noexcept { return transitions_; }  // since reset()

 private:
  ClutchParams p_;
  std::int64_t dwell_ns_ = 0;
  bool open_ = false;
  bool have_transition_ = false;
  std::int64_t last_transition_ns_ = 0;
  std::uint64_t transitions_ = 0;
};

}  // namespace avf::emg
