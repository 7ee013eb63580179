// ClutchDecision: the EMG virtual clutch's threshold, hysteresis, dwell and forced close
// (paper Sec. III-B), shared by EmgProcessor and `vfctl fixture replay`.
#include "avf/emg/clutch_decision.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace avf::emg {
namespace {

constexpr std::int64_t kMs = 1'000'000;

ClutchDecision make(double open, double close, double dwell_s) {
  ClutchDecision c;
  c.configure({.threshold_open = open, .threshold_close = close, .min_dwell_s = dwell_s});
  return c;
}

TEST(ClutchDecision, SingleThresholdIsThePapersGammaBar) {
  auto c = make(0.3, 0.3, 0.0);
  EXPECT_FALSE(c.open());
  EXPECT_FALSE(c.update(0, 0.29, true));
  EXPECT_TRUE(c.update(1 * kMs, 0.3, true));  // gamma >= gamma_bar opens
  EXPECT_TRUE(c.update(2 * kMs, 0.3, true));
  EXPECT_FALSE(c.update(3 * kMs, 0.2999, true));  // gamma < gamma_bar closes
  EXPECT_EQ(c.transitions(), 2u);
}

TEST(ClutchDecision, HysteresisKeepsItOpenDownToThresholdClose) {
  auto c = make(0.3, 0.25, 0.0);
  EXPECT_TRUE(c.update(0, 0.4, true));
  EXPECT_TRUE(c.update(1 * kMs, 0.28, true));   // below open, above close: stays open
  EXPECT_TRUE(c.update(2 * kMs, 0.25, true));   // at close: still open
  EXPECT_FALSE(c.update(3 * kMs, 0.24, true));  // below close: closes
  EXPECT_FALSE(c.update(4 * kMs, 0.28, true));  // closed: needs threshold_open again
  EXPECT_TRUE(c.update(5 * kMs, 0.31, true));
  EXPECT_EQ(c.transitions(), 3u);
}

TEST(ClutchDecision, DwellHoldsEachStateButNotTheFirstChange) {
  auto c = make(0.3, 0.3, 0.1);
  EXPECT_TRUE(c.update(5 * kMs, 0.5, true));     // the first change is immediate
  EXPECT_TRUE(c.update(50 * kMs, 0.1, true));    // wants closed, 45 ms into the dwell
  EXPECT_TRUE(c.update(104 * kMs, 0.1, true));   // 99 ms
  EXPECT_FALSE(c.update(105 * kMs, 0.1, true));  // 100 ms: the dwell is over
  EXPECT_FALSE(c.update(150 * kMs, 0.9, true));  // closed for 45 ms only
  EXPECT_TRUE(c.update(205 * kMs, 0.9, true));
  EXPECT_EQ(c.transitions(), 3u);
}

TEST(ClutchDecision, DwellLetsABriefDipThrough) {
  // gamma at 0.4 with dips to 0.28, one threshold 0.3 and a 50 ms dwell: a dip within
  // the dwell after opening is held open; a later dip closes at once, and the dwell then
  // holds it closed.
  auto c = make(0.3, 0.3, 0.05);
  EXPECT_TRUE(c.update(0, 0.4, true));
  EXPECT_TRUE(c.update(20 * kMs, 0.28, true));   // 20 ms after opening: held open
  EXPECT_TRUE(c.update(40 * kMs, 0.4, true));    // the dip is over within the dwell
  EXPECT_FALSE(c.update(200 * kMs, 0.28, true));  // a late dip: closes at once
  EXPECT_FALSE(c.update(220 * kMs, 0.4, true));   // held closed for the dwell
  EXPECT_TRUE(c.update(250 * kMs, 0.4, true));
}

TEST(ClutchDecision, ForcedCloseIgnoresTheDwell) {
  auto c = make(0.3, 0.3, 2.0);
  ASSERT_TRUE(c.update(0, 0.9, true));
  EXPECT_TRUE(c.update(10 * kMs, 0.1, true));    // an ordinary close waits 2 s
  EXPECT_FALSE(c.update(20 * kMs, 0.9, false));  // not allowed (stale): closed at once
  EXPECT_EQ(c.transitions(), 2u);
  // The forced close starts a dwell of its own: reopening waits for it.
  EXPECT_FALSE(c.update(30 * kMs, 0.9, true));
  EXPECT_TRUE(c.update(2020 * kMs, 0.9, true));
}

TEST(ClutchDecision, NotAllowedNeverOpens) {
  auto c = make(0.3, 0.3, 0.0);
  for (std::int64_t t = 0; t < 10; ++t) EXPECT_FALSE(c.update(t * kMs, 1.0, false));
  EXPECT_EQ(c.transitions(), 0u);
}

TEST(ClutchDecision, ResetClosesAndForgetsTheDwell) {
  auto c = make(0.3, 0.3, 1.0);
  ASSERT_TRUE(c.update(0, 0.9, true));
  c.reset();
  EXPECT_FALSE(c.open());
  EXPECT_EQ(c.transitions(), 0u);
  EXPECT_TRUE(c.update(1 * kMs, 0.9, true));  // no dwell since the reset
}

TEST(ClutchDecision, ConfigureRejectsBadParametersAndKeepsThePrevious) {
  auto c = make(0.4, 0.3, 0.2);
  try {
    c.configure({.threshold_open = 0.3, .threshold_close = 0.35, .min_dwell_s = 6.0});
    FAIL() << "accepted threshold_close > threshold_open and min_dwell_s = 6";
  } catch (const config::ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 2u);
    EXPECT_EQ(e.issues()[0].key, "threshold_close");
    EXPECT_EQ(e.issues()[1].key, "min_dwell_s");
  }
  EXPECT_EQ(c.params().threshold_open, 0.4);
  EXPECT_EQ(c.params().min_dwell_s, 0.2);
  EXPECT_FALSE(ClutchParams{.threshold_open = 0.0}.validate().empty());  // (0, 1]
  EXPECT_TRUE(ClutchParams{}.validate().empty());
}

// Cross-check against the decision as EmgProcessor wrote it inline before it was
// extracted (written out again here), on a noisy gamma with random stale gaps: the
// same state after every step.
TEST(ClutchDecision, MatchesTheInlineDecisionItReplaced) {
  const ClutchParams p{.threshold_open = 0.34, .threshold_close = 0.27, .min_dwell_s = 0.035};
  ClutchDecision c;
  c.configure(p);
  bool open = false, have_transition = false;
  std::int64_t last_transition_ns = 0;
  std::uint64_t transitions = 0;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_int_distribution<int> stale(0, 99);
  for (std::int64_t k = 0; k < 20000; ++k) {
    const std::int64_t t_ns = k * 5 * kMs;  // 200 Hz
    const double gamma = 0.3 + 0.1 * std::sin(static_cast<double>(k) * 0.01) + noise(rng);
    const bool allowed = stale(rng) != 0;
    bool want = allowed && (open ? gamma >= p.threshold_close : gamma >= p.threshold_open);
    if (want != open) {
      const auto dwell_ns = static_cast<std::int64_t>(p.min_dwell_s * 1e9);
      if (!allowed || !have_transition || t_ns - last_transition_ns >= dwell_ns) {
        open = want;
        have_transition = true;
        last_transition_ns = t_ns;
        ++transitions;
      }
    }
    ASSERT_EQ(c.update(t_ns, gamma, allowed), open) << "step " << k;
  }
  EXPECT_EQ(c.transitions(), transitions);
  EXPECT_GT(transitions, 100u);  // the sequence does exercise the decision
}

}  // namespace
}  // namespace avf::emg
