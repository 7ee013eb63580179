// EmgBridge: myo-bridge's source selection and clocks without DDS. Wall clock from
// configure(), sim clock from the first muscle drive (and only its stamps), replay to
// its end, the status it reports, and the parameters it hands to the Myo source.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "avf/emg/emg_bridge.hpp"

namespace avf::emg {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::uint32_t samples_until(EmgBridge& b, std::int64_t now_ns) {
  std::uint32_t n = 0;
  EmgFrame f;
  while (b.poll(now_ns, f)) n += f.count;
  return n;
}

TEST(EmgBridge, SyntheticOnTheWallClockStartsAtConfigure) {
  EmgBridgeParams p;
  EmgBridge b;
  const std::int64_t t0 = 10'000 * kMs;
  b.configure(p, {}, t0);
  EXPECT_EQ(b.kind(), SourceKind::kSynthetic);
  EXPECT_EQ(b.poll_period_ns(), 5 * kMs);
  // 200 Hz: 20 samples are due 100 ms after the start (the first at the start itself).
  const auto n = samples_until(b, t0 + 100 * kMs);
  EXPECT_GE(n, 20u);
  EXPECT_LE(n, 22u);
  const auto st = b.status();
  EXPECT_EQ(st.device, "synthetic");
  EXPECT_FALSE(st.myo);
  EXPECT_FALSE(st.replay_finished);
  EXPECT_EQ(st.detail, std::string(st.source.detail));
}

TEST(EmgBridge, SimClockWaitsForTheFirstDriveAndFollowsItsStamps) {
  EmgBridgeParams p;
  p.clock = "sim";
  EmgBridge b;
  b.configure(p, {}, 0);
  EXPECT_EQ(b.poll_period_ns(), 1 * kMs);
  EXPECT_EQ(samples_until(b, 1'000'000 * kMs), 0u) << "no frame before the first drive";
  b.set_drive(ChannelVector::Constant(0.5), 5'000 * kMs);
  const auto first = samples_until(b, 0);  // the host time is not used on the sim clock
  EXPECT_LE(first, 2u);
  b.set_drive(ChannelVector::Constant(0.5), 5'100 * kMs);
  const auto more = samples_until(b, 0);
  EXPECT_GE(first + more, 20u);
  EXPECT_LE(first + more, 22u);
  EXPECT_EQ(samples_until(b, 1'000'000 * kMs), 0u) << "simulated time did not move on";
}

// Issue 15: the drive's stamps are robot-driver's simulated time, which starts at 0 again
// when the driver is restarted. The simulated stream went silent until the new clock
// reached the old one; now it goes on from where it was.
TEST(EmgBridge, SimClockGoesOnWhenTheDriversClockStartsAgain) {
  EmgBridgeParams p;
  p.clock = "sim";
  EmgBridge b;
  b.configure(p, {}, 0);
  b.set_drive(ChannelVector::Constant(0.5), 60'000 * kMs);
  b.set_drive(ChannelVector::Constant(0.5), 60'100 * kMs);
  const auto before = samples_until(b, 0);
  EXPECT_GE(before, 20u);
  // The restarted driver's first stamp goes on one step (the last one seen, 100 ms) after
  // 60 100 ms, and 100 ms of its time after that: 200 ms of stream, 40 samples.
  b.set_drive(ChannelVector::Constant(0.5), 0);
  b.set_drive(ChannelVector::Constant(0.5), 100 * kMs);
  const auto after = samples_until(b, 0);
  EXPECT_GE(after, 39u) << "the stream waited for the old time";
  EXPECT_LE(after, 41u);
}

TEST(EmgBridge, ReplayToItsEndWithoutLoop) {
  const auto file = std::filesystem::temp_directory_path() / ("avf_bridge_" + std::to_string(::getpid()) + ".csv");
  EmgRecording rec;
  for (std::uint64_t k = 0; k < 40; ++k) {
    EmgSample s;
    s.sample_index = k;
    s.device_time_ns = static_cast<std::int64_t>(k) * 5 * kMs;
    s.channel.fill(static_cast<std::int8_t>(k));
    rec.samples.push_back(s);
  }
  write_emg_csv(file, rec);
  EmgBridgeParams p;
  p.source = "replay";
  p.replay_file = file;
  p.replay_loop = false;
  EmgBridge b;
  b.configure(p, {}, 0);
  std::filesystem::remove(file);
  EXPECT_EQ(b.kind(), SourceKind::kReplay);
  EXPECT_EQ(b.status().device, file.filename().string());
  EXPECT_FALSE(b.status().replay_finished);
  EXPECT_EQ(samples_until(b, 1'000 * kMs), 40u);
  EXPECT_TRUE(b.status().replay_finished);
}

TEST(EmgBridge, AMissingReplayFileFailsConfigure) {
  EmgBridgeParams p;
  p.source = "replay";
  p.replay_file = "/nonexistent/emg.csv";
  EmgBridge b;
  EXPECT_ANY_THROW(b.configure(p, {}, 0));
}

TEST(EmgBridgeParams, MapToTheSources) {
  EmgBridgeParams p;
  p.myo_mac = "aa:bb:cc:dd:ee:0f";
  p.myo_port = "/dev/ttyUSB3";
  p.myo_write_retries = 5;
  p.myo_reopen_backoff_max_s = 3.0;
  const auto m = p.myo();
  EXPECT_EQ(m.serial.path, "/dev/ttyUSB3");
  ASSERT_TRUE(m.link.mac.has_value());
  EXPECT_EQ(m.link.write_retries, 5);
  EXPECT_DOUBLE_EQ(m.reopen_backoff_max_s, 3.0);
  p.myo_mac.clear();
  EXPECT_FALSE(p.myo().link.mac.has_value());

  p.gains[3] = 2.5;
  p.seed = 77;
  const auto s = p.synthetic();
  EXPECT_DOUBLE_EQ(s.gains[3], 2.5);
  EXPECT_EQ(s.seed, 77u);

  p.clock = "sim";
  EXPECT_TRUE(p.sim_clock());
  p.source = "myo";
  EXPECT_FALSE(p.sim_clock()) << "a real armband runs on the wall clock";
}

}  // namespace
}  // namespace avf::emg
