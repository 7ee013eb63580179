#include "avf/emg/clutch_decision.hpp"

#include <cmath>
#include <string>

namespace avf::emg {

std::vector<config::Issue> ClutchParams::validate() const {
  std::vector<config::Issue> issues;
  auto check = [&](bool ok, const char* key, const char* rule, double v) {
    if (!ok) issues.push_back({key, std::string(rule) + ", got " + std::to_string(v)});
  };
  check(std::isfinite(threshold_open) && threshold_open > 0 && threshold_open <= 1, "threshold_open",
        "must be in (0, 1]", threshold_open);
  check(std::isfinite(threshold_close) && threshold_close >= 0 && threshold_close <= 1 &&
            threshold_close <= threshold_open,
        "threshold_close", "must be in [0, threshold_open]", threshold_close);
  check(std::isfinite(min_dwell_s) && min_dwell_s >= 0 && min_dwell_s <= 5, "min_dwell_s",
        "must be in [0, 5]", min_dwell_s);
  return issues;
}

void ClutchDecision::configure(const ClutchParams& p) {
  auto issues = p.validate();
  if (!issues.empty()) throw config::ConfigError("clutch parameters", std::move(issues));
  p_ = p;
  dwell_ns_ = static_cast<std::int64_t>(p.min_dwell_s * 1e9);
  reset();
}

void ClutchDecision::reset() noexcept {
  open_ = false;
  have_transition_ = false;
  last_transition_ns_ = 0;
  transitions_ = 0;
}

bool ClutchDecision::update(std::int64_t t_ns, double gamma, bool allowed) noexcept {
  bool want = false;
  if (allowed) {
    // Paper Sec. III-B: the clutch opens while gamma >= gamma_bar. Two thresholds give
    // hysteresis: once open it stays open down to threshold_close.
    want = open_ ? gamma >= p_.threshold_close : gamma >= p_.threshold_open;
  }
  if (want != open_) {
    // Safety first: a forced close (no usable activation) ignores the dwell time; any
    // other change waits until the current state has lasted min_dwell_s.
    const bool forced = !allowed;
    if (forced || !have_transition_ || t_ns - last_transition_ns_ >= dwell_ns_) {
      open_ = want;
      have_transition_ = true;
      last_transition_ns_ = t_ns;
      ++transitions_;
    }
  }
  return open_;
}

}  // namespace avf::emg
