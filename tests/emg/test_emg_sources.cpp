// The replay and synthetic EMG sources.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "avf/emg/emg_source.hpp"

namespace avf::emg {
namespace {

EmgRecording recording_with_gap() {
  EmgRecording r;
  for (std::uint64_t k = 0; k < 101; ++k) {
    EmgSample s;
    s.sample_index = k < 50 ? k : k + 3;
    s.device_time_ns = 7'000'000'000 + static_cast<std::int64_t>(s.sample_index) * 5'000'000;
    for (std::size_t c = 0; c < kChannels; ++c) s.channel[c] = static_cast<std::int8_t>((k * 13 + c) % 200 - 100);
    r.samples.push_back(s);
  }
  return r;
}

TEST(ReplaySource, IsSampleExactAtTheOriginalRate) {
  const auto rec = recording_with_gap();
  ReplaySource src;
  src.configure(rec, {});
  const std::int64_t start = 1'000'000'000;
  src.start(start);
  std::vector<EmgSample> got;
  std::uint32_t lost = 0, gaps = 0;
  EmgFrame f;
  for (std::int64_t now = start; now <= start + 1'000'000'000; now += 1'000'000) {  // 1 ms ticks
    while (src.poll(now, f)) {
      EXPECT_LE(f.count, 2u);
      for (std::uint32_t i = 0; i < f.count; ++i) {
        // Never early: a sample appears once its recorded time has come.
        EXPECT_GE(now - start, f.samples[i].device_time_ns - rec.samples[0].device_time_ns);
        got.push_back(f.samples[i]);
      }
      lost += f.lost_samples;
      gaps += (f.flags & kFrameGap) ? 1 : 0;
    }
  }
  ASSERT_EQ(got.size(), rec.samples.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].sample_index, rec.samples[i].sample_index);
    EXPECT_EQ(got[i].device_time_ns, rec.samples[i].device_time_ns);
    EXPECT_EQ(got[i].channel, rec.samples[i].channel);
  }
  EXPECT_EQ(lost, 3u);
  EXPECT_EQ(gaps, 1u);
  EXPECT_TRUE(src.finished());
  EXPECT_EQ(src.status().samples_received, rec.samples.size());
}

TEST(ReplaySource, DrivenByAnExternalClockInLargeSteps) {
  const auto rec = recording_with_gap();
  ReplaySource src;
  ReplayParams p;
  p.frame_samples = 4;
  p.loop = true;
  src.configure(rec, p);
  src.start(0);
  EmgFrame f;
  // Nothing is due before the first frame's last sample (3 x 5 ms).
  EXPECT_FALSE(src.poll(14'999'999, f));
  EXPECT_TRUE(src.poll(15'000'000, f));
  EXPECT_EQ(f.count, 4u);
  // One jump of 10 s of simulated time: everything due comes out, in order, looping with
  // indexes and times continuing.
  std::vector<EmgSample> got;
  while (src.poll(10'000'000'000, f)) {
    for (std::uint32_t i = 0; i < f.count; ++i) got.push_back(f.samples[i]);
  }
  ASSERT_GT(got.size(), 2 * rec.samples.size());
  for (std::size_t i = 1; i < got.size(); ++i) {
    EXPECT_GT(got[i].sample_index, got[i - 1].sample_index);
    EXPECT_GT(got[i].device_time_ns, got[i - 1].device_time_ns);
    const std::size_t k = (i + 4) % rec.samples.size();
    EXPECT_EQ(got[i].channel, rec.samples[k].channel) << i;
  }
}

TEST(SyntheticSource, AmplitudeFollowsTheDrive) {
  SyntheticSource src;
  SyntheticParams p;
  p.gains[5] = 0.5;
  src.configure(p);
  EmgFrame f;
  std::int64_t now = 0;
  const double k = std::sqrt(2 / std::numbers::pi);  // MAV / sigma of Gaussian noise
  double previous = 0;
  for (double drive : {0.0, 0.1, 0.25, 0.5, 0.75, 1.0}) {
    src.set_drive(ChannelVector::Constant(drive));
    ChannelVector sum = ChannelVector::Zero();
    std::size_t n = 0, clipped = 0;
    const std::int64_t end = now + 20'000'000'000;  // 20 s: 4000 samples
    for (; now < end; now += 10'000'000) {
      while (src.poll(now, f)) {
        EXPECT_EQ(f.count, 2u);
        for (std::uint32_t i = 0; i < f.count; ++i, ++n) {
          for (std::size_t c = 0; c < kChannels; ++c) {
            sum[static_cast<int>(c)] += std::abs(f.samples[i].channel[c]);
            clipped += std::abs(f.samples[i].channel[c]) >= 127 ? 1 : 0;
          }
        }
      }
    }
    const ChannelVector mav = sum / static_cast<double>(n);
    // Rounding adds about 1/12 to the variance: negligible except at rest.
    const double expect0 = k * src.sigma(0, drive);
    EXPECT_NEAR(mav[0], expect0, 0.06 * expect0 + 0.1) << "drive " << drive;
    EXPECT_NEAR(mav[5], k * src.sigma(5, drive), 0.06 * k * src.sigma(5, drive) + 0.1) << "drive " << drive;
    EXPECT_GT(mav[0], previous);
    previous = mav[0];
    // Clipping at +-127 starts to matter only near full drive (sigma 62: 127 is 2 sigma).
    if (drive <= 0.75) {
      EXPECT_LT(clipped, n * kChannels / 100) << "drive " << drive;
    }
  }
}

TEST(SyntheticSource, ClipsAtTheRailsAndKeepsTheCadence) {
  SyntheticSource src;
  SyntheticParams p;
  p.full_scale = 400;  // far beyond the converter
  src.configure(p);
  src.set_drive(ChannelVector::Ones());
  EmgFrame f;
  int min = 0, max = 0;
  std::uint64_t frames = 0, expected_index = 0;
  for (std::int64_t now = 0; now < 1'000'000'000; now += 1'000'000) {
    while (src.poll(now, f)) {
      ++frames;
      for (std::uint32_t i = 0; i < f.count; ++i) {
        EXPECT_EQ(f.samples[i].sample_index, expected_index);
        EXPECT_EQ(f.samples[i].device_time_ns, static_cast<std::int64_t>(expected_index) * 5'000'000);
        ++expected_index;
        for (auto v : f.samples[i].channel) {
          min = std::min<int>(min, v);
          max = std::max<int>(max, v);
        }
      }
      EXPECT_TRUE(f.flags & kFrameSaturated);
    }
  }
  EXPECT_EQ(min, -127);
  EXPECT_EQ(max, 127);
  EXPECT_EQ(frames, 100u);  // 200 samples/s in frames of 2
  SyntheticParams bad;
  bad.band_high_hz = 150;  // above Nyquist at 200 Hz
  EXPECT_THROW(src.configure(bad), std::invalid_argument);
}

}  // namespace
}  // namespace avf::emg
