// The chain on real Myo recordings (LibEMG test data, tests/emg/data/): calibrate on
// repetition 0 (rest, then the contractions), evaluate on repetition 1. Rest and
// contraction must give clearly separated gamma, and the clutch must open only on the
// contractions.
#include <gtest/gtest.h>

#include <cstdio>

#include "avf/core/csv.hpp"
#include "avf/emg/offline.hpp"

namespace avf::emg {
namespace {

constexpr std::size_t kSegment = 300;  // 1.5 s per segment, see the file's header

struct Segments {
  EmgRecording rec;
  std::vector<int> rep, label;  // per sample
};

Segments load() {
  const std::string file = std::string(AVF_EMG_TEST_DATA) + "/libemg_myo_segments.csv";
  Segments s;
  s.rec = read_emg_csv(file);
  const auto t = csv::read(file, {"rep", "label"});
  for (const auto& row : t.rows) {
    s.rep.push_back(static_cast<int>(row[t.column("rep")]));
    s.label.push_back(static_cast<int>(row[t.column("label")]));
  }
  return s;
}

struct SegmentStats {
  double gamma_mean = 0, gamma_min = 1, gamma_max = 0, open_fraction = 0;
};

// Statistics over the part of each segment after the smoothing has settled.
SegmentStats stats(const std::vector<ActivationOutput>& out, std::size_t begin, std::size_t settle) {
  SegmentStats s;
  std::size_t n = 0, open = 0;
  for (std::size_t i = begin + settle; i < begin + kSegment; ++i) {
    s.gamma_mean += out[i].gamma;
    s.gamma_min = std::min(s.gamma_min, out[i].gamma);
    s.gamma_max = std::max(s.gamma_max, out[i].gamma);
    open += out[i].clutch_open ? 1 : 0;
    ++n;
  }
  s.gamma_mean /= static_cast<double>(n);
  s.open_fraction = static_cast<double>(open) / static_cast<double>(n);
  return s;
}

void run(Smoothing smoothing, const char* name) {
  const Segments seg = load();
  ASSERT_EQ(seg.rec.samples.size(), 6 * kSegment);
  EmgProcessingParams p;
  p.smoothing = smoothing;
  p.threshold_open = 0.3;
  p.threshold_close = 0.2;
  EmgProcessor proc;
  proc.configure(p);
  const auto settle = static_cast<std::size_t>(std::ceil(2 * p.processing_delay_s() * p.sample_rate_hz));

  // Calibration from repetition 0: rest = median envelope of segment 0, MVC = 90th
  // percentile over the two contraction segments (each class drives other channels).
  const auto uncal = process_recording(seg.rec, proc);
  std::vector<ChannelVector> rest, mvc;
  for (std::size_t i = 0; i < 3 * kSegment; ++i) {
    if (i % kSegment < settle) continue;
    (seg.label[i] == 2 ? rest : mvc).push_back(uncal[i].mav);
  }
  Calibration cal;
  cal.rest = channel_percentile(rest, 50);
  cal.mvc = channel_percentile(mvc, 90);
  CalibrationCriteria criteria;
  const auto reasons = validate(cal, criteria);
  for (const auto& r : reasons) ADD_FAILURE() << r;
  proc.configure(p);
  proc.set_calibration(cal, criteria);
  const auto out = process_recording(seg.rec, proc);

  const SegmentStats rest1 = stats(out, 3 * kSegment, settle);
  const SegmentStats c0 = stats(out, 4 * kSegment, settle);
  const SegmentStats c3 = stats(out, 5 * kSegment, settle);
  std::printf("[%s, delay %.1f ms] rep 1 gamma: rest mean %.3f max %.3f | class 0 mean %.3f min %.3f |"
              " class 3 mean %.3f min %.3f | clutch open: rest %.0f %%, class 0 %.0f %%, class 3 %.0f %%\n",
              name, 1e3 * p.processing_delay_s(), rest1.gamma_mean, rest1.gamma_max, c0.gamma_mean,
              c0.gamma_min, c3.gamma_mean, c3.gamma_min, 100 * rest1.open_fraction,
              100 * c0.open_fraction, 100 * c3.open_fraction);
  EXPECT_LT(rest1.gamma_max, 0.1);
  EXPECT_GT(c0.gamma_mean, 0.3);
  EXPECT_GT(c3.gamma_mean, 0.3);
  EXPECT_GT(std::min(c0.gamma_mean, c3.gamma_mean), 4 * rest1.gamma_max);
  EXPECT_EQ(rest1.open_fraction, 0.0);
  EXPECT_GT(c0.open_fraction, 0.9);
  EXPECT_GT(c3.open_fraction, 0.9);
}

TEST(EmgRealData, RestAndContractionGiveSeparatedGammaBoxcar) { run(Smoothing::kBoxcar, "boxcar 0.5 s"); }
TEST(EmgRealData, RestAndContractionGiveSeparatedGammaExponential) {
  run(Smoothing::kExponential, "exponential 75 ms");
}

}  // namespace
}  // namespace avf::emg
