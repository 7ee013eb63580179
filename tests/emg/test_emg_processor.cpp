// EmgProcessor: MAV, smoothing, normalisation, gamma, clutch, health and staleness
// against hand-computed values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "avf/emg/emg_processor.hpp"
#include "avf/emg/emg_source.hpp"
#include "emg_test_util.hpp"

namespace avf::emg {
namespace {

using test::constant;
using test::sample;

EmgProcessingParams small_params() {
  // 100 Hz, MAV over 3 samples, boxcar over 4: small enough to compute by hand.
  EmgProcessingParams p;
  p.sample_rate_hz = 100;
  p.mav_window_s = 0.03;
  p.smoothing_window_s = 0.04;
  return p;
}

TEST(EmgProcessor, MavAndBoxcarMatchHandComputedValues) {
  EmgProcessor proc;
  proc.configure(small_params());
  ASSERT_EQ(proc.params().mav_samples(), 3u);
  ASSERT_EQ(proc.params().boxcar_samples(), 4u);
  const int x[] = {3, -6, 9, 0, -3, 12};
  // |x| windows of 3 (zero initial state): 1, 3, 6, 5, 4, 5;
  // their boxcar of 4: 0.25, 1, 2.5, 3.75, 4.5, 5.
  const double mav[] = {1, 3, 6, 5, 4, 5};
  const double smooth[] = {0.25, 1, 2.5, 3.75, 4.5, 5};
  ActivationOutput out;
  for (int k = 0; k < 6; ++k) {
    proc.update(sample(static_cast<std::uint64_t>(k), 100, {x[k], -x[k], 0, 0, 0, 0, 0, 0}), k, out);
    EXPECT_DOUBLE_EQ(out.mav_window[0], mav[k]) << k;
    EXPECT_DOUBLE_EQ(out.mav_window[1], mav[k]) << k;  // sign does not matter
    EXPECT_DOUBLE_EQ(out.mav[0], smooth[k]) << k;
    EXPECT_DOUBLE_EQ(out.mav[2], 0.0);
  }
  // Warm-up: M + N - 1 = 6 samples.
  EXPECT_TRUE(out.warmed_up);
}

TEST(EmgProcessor, ExponentialEnvelopeFollowsTheRecursion) {
  auto p = small_params();
  p.smoothing = Smoothing::kExponential;
  p.smoothing_tau_s = 0.05;
  EmgProcessor proc;
  proc.configure(p);
  const double a = 1 - std::exp(-1.0 / (100 * 0.05));
  double y = 0;
  const int x[] = {3, -6, 9, 0, -3, 12};
  const double mav[] = {1, 3, 6, 5, 4, 5};
  ActivationOutput out;
  for (int k = 0; k < 6; ++k) {
    proc.update(sample(static_cast<std::uint64_t>(k), 100, {x[k], 0, 0, 0, 0, 0, 0, 0}), k, out);
    y += a * (mav[k] - y);
    EXPECT_NEAR(out.mav[0], y, 1e-12);
  }
}

TEST(EmgProcessor, BoxcarStaysExactOverLongRuns) {
  // Integer running sums: after a million samples a constant input gives exactly it.
  EmgProcessor proc;
  proc.configure(EmgProcessingParams{});
  ActivationOutput out;
  for (std::uint64_t k = 0; k < 1'000'000; ++k) {
    proc.update(constant(k, 200, (k % 7 == 0) ? -5 : 5), static_cast<std::int64_t>(k * 5'000'000), out);
  }
  EXPECT_EQ(out.mav[0], 5.0);
}

TEST(EmgProcessor, ProcessingDelayOfEachSmoothing) {
  EmgProcessingParams p;  // 200 Hz, 10-sample MAV, 100-sample boxcar
  // Boxcar: (10-1)/2 + (100-1)/2 = 54 samples = 270 ms; the 0.5 s boxcar alone 247.5 ms.
  EXPECT_NEAR(p.processing_delay_s(), 0.270, 1e-12);
  p.mav_window_s = 0.005;
  EXPECT_NEAR(p.processing_delay_s(), 0.2475, 1e-12);
  // Exponential, tau 75 ms: (1-a)/a = 14.506 samples + 4.5 = 95.0 ms.
  p.mav_window_s = 0.05;
  p.smoothing = Smoothing::kExponential;
  const double a = 1 - std::exp(-1.0 / 15.0);
  EXPECT_NEAR(p.processing_delay_s(), ((1 - a) / a + 4.5) / 200.0, 1e-12);
  EXPECT_NEAR(p.processing_delay_s(), 0.095, 0.001);
}

TEST(EmgProcessor, NormalisesWithTheCalibrationAndClampsGamma) {
  auto p = small_params();
  EmgProcessor proc;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(2, 12));
  ActivationOutput out;
  std::uint64_t k = 0;
  auto run = [&](int amplitude, int n) {
    for (int i = 0; i < n; ++i, ++k) {
      // Alternating sign, constant |x|: MAV = amplitude once the windows are full.
      proc.update(constant(k, 100, (k % 2) ? amplitude : -amplitude), static_cast<std::int64_t>(k), out);
    }
  };
  run(7, 20);
  EXPECT_TRUE(out.calibrated);
  EXPECT_DOUBLE_EQ(out.mav[0], 7.0);
  EXPECT_DOUBLE_EQ(out.mav_normalised[3], 0.5);  // (7 - 2) / (12 - 2)
  EXPECT_DOUBLE_EQ(out.gamma, 0.5);
  run(50, 20);  // above MVC
  EXPECT_DOUBLE_EQ(out.gamma, 1.0);
  EXPECT_DOUBLE_EQ(out.mav_normalised[0], 1.0);
  run(1, 20);  // below rest
  EXPECT_DOUBLE_EQ(out.gamma, 0.0);
  EXPECT_DOUBLE_EQ(out.mav_normalised[0], 0.0);
}

TEST(EmgProcessor, GammaCombinesSelectedChannels) {
  auto p = small_params();
  p.channel_weights = {1, 0, 1, 0, 0, 0, 0, 0};  // channels 0 and 2 only
  EmgProcessor proc;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  ActivationOutput out;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const int s = (k % 2) ? 1 : -1;
    proc.update(sample(k, 100, {2 * s, 10 * s, 6 * s, 10 * s, 10 * s, 10 * s, 10 * s, 10 * s}),
                static_cast<std::int64_t>(k), out);
  }
  EXPECT_DOUBLE_EQ(out.gamma, (0.2 + 0.6) / 2);
  p.combination = GammaCombination::kMax;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  for (std::uint64_t k = 0; k < 20; ++k) {
    const int s = (k % 2) ? 1 : -1;
    proc.update(sample(k, 100, {2 * s, 10 * s, 6 * s, 10 * s, 10 * s, 10 * s, 10 * s, 10 * s}),
                static_cast<std::int64_t>(k), out);
  }
  EXPECT_DOUBLE_EQ(out.gamma, 0.6);
}

TEST(EmgProcessor, UncalibratedKeepsTheClutchClosed) {
  EmgProcessor proc;
  proc.configure(small_params());
  ActivationOutput out;
  for (std::uint64_t k = 0; k < 50; ++k) proc.update(constant(k, 100, 100), static_cast<std::int64_t>(k), out);
  EXPECT_FALSE(out.calibrated);
  EXPECT_FALSE(out.clutch_open);
  EXPECT_EQ(out.gamma, 0.0);
  EXPECT_DOUBLE_EQ(out.mav[0], 100.0);  // the envelope is still reported
  proc.set_calibration(test::uniform_calibration(2, 40));
  proc.update(constant(50, 100, 100), 50, out);
  EXPECT_TRUE(out.clutch_open);
  proc.clear_calibration();
  proc.update(constant(51, 100, 100), 51, out);
  EXPECT_FALSE(out.clutch_open);
  EXPECT_FALSE(out.calibrated);
}

TEST(EmgProcessor, ClutchWaitsForWarmUp) {
  EmgProcessor proc;
  proc.configure(small_params());
  proc.set_calibration(test::uniform_calibration(0, 10));
  ActivationOutput out;
  for (std::uint64_t k = 0; k < proc.warmup_samples() - 1; ++k) {
    proc.update(constant(k, 100, 100), static_cast<std::int64_t>(k), out);
    EXPECT_FALSE(out.clutch_open) << k;
  }
  proc.update(constant(99, 100, 100), 99, out);
  EXPECT_TRUE(out.clutch_open);
}

// gamma near the threshold with noise: synthetic EMG at a drive whose envelope sits at
// threshold_open, through a short exponential envelope so that gamma is noisy.
std::uint64_t transitions_near_threshold(EmgProcessingParams p, std::vector<double>* open_durations) {
  p.smoothing = Smoothing::kExponential;
  p.smoothing_tau_s = 0.03;
  SyntheticSource src;
  SyntheticParams sp;
  sp.seed = 7;
  src.configure(sp);
  // Calibration from the model: MAV = sigma sqrt(2/pi).
  const double k = std::sqrt(2 / std::numbers::pi);
  EmgProcessor proc;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(k * src.sigma(0, 0), k * src.sigma(0, 1)));
  ChannelVector drive = ChannelVector::Constant(0.3);
  src.set_drive(drive);
  ActivationOutput out;
  EmgFrame f;
  bool was_open = false;
  std::int64_t opened_at = 0;
  for (std::int64_t t = 0; t <= 60'000'000'000; t += 10'000'000) {
    while (src.poll(t, f)) {
      for (std::uint32_t i = 0; i < f.count; ++i) {
        proc.update(f.samples[i], t, out);
        if (out.clutch_open != was_open) {
          if (was_open && open_durations) {
            open_durations->push_back(static_cast<double>(f.samples[i].device_time_ns - opened_at) * 1e-9);
          }
          opened_at = f.samples[i].device_time_ns;
          was_open = out.clutch_open;
        }
      }
    }
  }
  return out.clutch_transitions;
}

TEST(EmgProcessor, HysteresisAndDwellSuppressChatter) {
  EmgProcessingParams single;  // the paper's single threshold 0.3
  const auto n_single = transitions_near_threshold(single, nullptr);
  EmgProcessingParams hysteresis = single;
  hysteresis.threshold_open = 0.36;
  hysteresis.threshold_close = 0.24;
  const auto n_hyst = transitions_near_threshold(hysteresis, nullptr);
  EmgProcessingParams dwell = single;
  dwell.min_dwell_s = 0.5;
  std::vector<double> open_durations;
  const auto n_dwell = transitions_near_threshold(dwell, &open_durations);
  std::printf("clutch transitions in 60 s at gamma ~ threshold: single %llu, hysteresis 0.24/0.36 %llu, "
              "dwell 0.5 s %llu\n",
              static_cast<unsigned long long>(n_single), static_cast<unsigned long long>(n_hyst),
              static_cast<unsigned long long>(n_dwell));
  EXPECT_GT(n_single, 200u);           // chatter: several per second
  EXPECT_LT(n_hyst, n_single / 10);
  EXPECT_LE(n_dwell, 60 / 0.5 + 1);    // at most one per dwell time
  for (double d : open_durations) EXPECT_GE(d, 0.5 - 1e-9);
}

TEST(EmgProcessor, StaleStreamClosesTheClutch) {
  EmgProcessor proc;
  auto p = small_params();
  p.stale_timeout_s = 0.2;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  ActivationOutput out;
  proc.update_idle(0, out);
  EXPECT_TRUE(out.stale);  // no stream yet
  std::int64_t now = 0;
  for (std::uint64_t k = 0; k < 20; ++k, now += 10'000'000) proc.update(constant(k, 100, 50), now, out);
  ASSERT_TRUE(out.clutch_open);
  proc.update_idle(now + 150'000'000, out);
  EXPECT_FALSE(out.stale);
  EXPECT_TRUE(out.clutch_open);
  proc.update_idle(now + 250'000'000, out);
  EXPECT_TRUE(out.stale);
  EXPECT_FALSE(out.clutch_open);
  // Samples again: the stream is fresh and the clutch may open.
  proc.update(constant(20, 100, 50), now + 260'000'000, out);
  EXPECT_FALSE(out.stale);
  EXPECT_TRUE(out.clutch_open);
}

TEST(EmgProcessor, StaleCloseIgnoresTheDwellTime) {
  auto p = small_params();
  p.min_dwell_s = 2.0;
  EmgProcessor proc;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  ActivationOutput out;
  for (std::uint64_t k = 0; k < 20; ++k) proc.update(constant(k, 100, 50), static_cast<std::int64_t>(k * 10'000'000), out);
  ASSERT_TRUE(out.clutch_open);
  proc.update_idle(190'000'000 + 300'000'000, out);
  EXPECT_FALSE(out.clutch_open);
}

TEST(EmgProcessor, DetectsFlatAndSaturatedChannels) {
  auto p = small_params();  // 100 Hz, health window 1 s = 100 samples
  EmgProcessor proc;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  ActivationOutput out;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const int noise = static_cast<int>((k * 7919) % 11) - 5;
    // ch3 stuck at 5; ch1 at the rail on 10 % of samples; ch6 on 2 %.
    const int ch1 = (k % 10 == 0) ? 127 : noise;
    const int ch6 = (k % 50 == 0) ? -128 : noise;
    proc.update(sample(k, 100, {noise, ch1, noise, 5, noise, noise, ch6, noise}), static_cast<std::int64_t>(k), out);
    if (k < 99) {
      EXPECT_EQ(out.bad_channels, 0u) << "window not full yet at " << k;
    }
  }
  EXPECT_EQ(out.flat_channels, 1u << 3);
  EXPECT_EQ(out.saturated_channels, 1u << 1);
  EXPECT_EQ(out.bad_channels, (1u << 3) | (1u << 1));
  // Excluded from gamma: the flat channel (normalised 0.5) does not count.
  // Recovery: noise on ch3 clears the flag once the window has moved on.
  for (std::uint64_t k = 100; k < 200; ++k) {
    const int noise = static_cast<int>((k * 7919) % 11) - 5;
    proc.update(sample(k, 100, {noise, noise, noise, noise, noise, noise, noise, noise}), static_cast<std::int64_t>(k), out);
  }
  EXPECT_EQ(out.bad_channels, 0u);
}

TEST(EmgProcessor, FlatChannelIsLeftOutOfGamma) {
  auto p = small_params();
  EmgProcessor proc;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  ActivationOutput out;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const int s = (k % 2) ? 1 : -1;
    // Seven channels at MAV 4 (n = 0.4), channel 7 flat at 0.
    proc.update(sample(k, 100, {4 * s, 4 * s, 4 * s, 4 * s, 4 * s, 4 * s, 4 * s, 0}), static_cast<std::int64_t>(k), out);
  }
  EXPECT_EQ(out.flat_channels, 1u << 7);
  EXPECT_DOUBLE_EQ(out.gamma, 0.4);
  p.exclude_flat_channels = false;
  proc.configure(p);
  proc.set_calibration(test::uniform_calibration(0, 10));
  for (std::uint64_t k = 0; k < 200; ++k) {
    const int s = (k % 2) ? 1 : -1;
    proc.update(sample(k, 100, {4 * s, 4 * s, 4 * s, 4 * s, 4 * s, 4 * s, 4 * s, 0}), static_cast<std::int64_t>(k), out);
  }
  EXPECT_DOUBLE_EQ(out.gamma, 0.4 * 7 / 8);
}

TEST(EmgProcessor, RejectsBadParametersWithEveryKey) {
  EmgProcessingParams p;
  p.threshold_open = 0.2;
  p.threshold_close = 0.4;
  p.mav_window_s = -1;
  p.channel_weights.fill(0);
  EmgProcessor proc;
  try {
    proc.configure(p);
    FAIL() << "configure accepted bad parameters";
  } catch (const config::ConfigError& e) {
    std::string keys;
    for (const auto& i : e.issues()) keys += i.key + " ";
    EXPECT_NE(keys.find("threshold_close"), std::string::npos) << keys;
    EXPECT_NE(keys.find("mav_window_s"), std::string::npos) << keys;
    EXPECT_NE(keys.find("channel_weights"), std::string::npos) << keys;
  }
}

TEST(EmgProcessor, DeclaresItsParametersFromJson) {
  const auto j = nlohmann::json::parse(R"({"smoothing": "exponential", "smoothing_tau_s": 0.1,
      "threshold_open": 0.4, "threshold_close": 0.3, "channel_weights": [1,1,0,0,0,0,0,0]})");
  EmgProcessingParams p;
  config::bind_or_throw(j, ".", "test", [&](config::Section& s) { p.declare(s); });
  EXPECT_EQ(p.smoothing, Smoothing::kExponential);
  EXPECT_DOUBLE_EQ(p.smoothing_tau_s, 0.1);
  EXPECT_DOUBLE_EQ(p.channel_weights[2], 0.0);
  const auto bad = nlohmann::json::parse(R"({"threshold_open": 0.2, "threshold_close": 0.3, "smoothin": 1})");
  EmgProcessingParams q;
  EXPECT_THROW(config::bind_or_throw(bad, ".", "test", [&](config::Section& s) { q.declare(s); }),
               config::ConfigError);
}

}  // namespace
}  // namespace avf::emg

namespace avf::emg {
namespace {

// Step in muscle drive (0 -> 0.6) to clutch opening (threshold 0.3), synthetic EMG,
// median over seeds: the latency the configuration adds before the fixture lets go.
double step_latency_ms(Smoothing sm) {
  std::vector<double> lat;
  for (std::uint64_t seed = 1; seed <= 9; ++seed) {
    SyntheticSource src;
    SyntheticParams sp;
    sp.seed = seed;
    src.configure(sp);
    const double k = std::sqrt(2 / std::numbers::pi);
    EmgProcessingParams p;
    p.smoothing = sm;
    EmgProcessor proc;
    proc.configure(p);
    proc.set_calibration(test::uniform_calibration(k * src.sigma(0, 0), k * src.sigma(0, 1)));
    ActivationOutput out;
    EmgFrame f;
    const std::int64_t step_at = 3'000'000'000;
    double opened = -1;
    for (std::int64_t t = 0; t < 6'000'000'000 && opened < 0; t += 5'000'000) {
      if (t == step_at) src.set_drive(ChannelVector::Constant(0.6));
      while (src.poll(t, f)) {
        proc.update(f, t, out);
        if (t >= step_at && out.clutch_open) opened = static_cast<double>(t - step_at) * 1e-6;
      }
    }
    lat.push_back(opened);
  }
  std::sort(lat.begin(), lat.end());
  return lat[lat.size() / 2];
}

TEST(EmgProcessor, StepToClutchLatencyOfEachSmoothing) {
  const double boxcar = step_latency_ms(Smoothing::kBoxcar);
  const double exponential = step_latency_ms(Smoothing::kExponential);
  std::printf("drive step 0 -> 0.6, threshold 0.3: clutch opens after %.0f ms (boxcar 0.5 s), "
              "%.0f ms (exponential 75 ms)\n", boxcar, exponential);
  // The boxcar crosses half-way to the new level after about half its length plus the
  // MAV's; the exponential after about tau ln 2 plus the MAV's, well under 125 ms.
  EXPECT_GT(boxcar, 200);
  EXPECT_LT(boxcar, 320);
  EXPECT_LT(exponential, 125);
  EXPECT_LT(exponential, boxcar / 2);
}

}  // namespace
}  // namespace avf::emg
