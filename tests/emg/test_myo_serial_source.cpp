// The myo source (MyoSerialSource: MyoLink over SerialPort on its own thread) against the
// emulated BLED112 + Myo on a pseudo-terminal, streaming a real recording (LibEMG's Myo
// test data): the samples arrive bit-exact and in order, the configuration is applied on
// every connection, a dropped connection is reconnected with backoff and the samples
// missed meanwhile are counted, dropped notifications are counted as lost, an unplugged
// dongle is reopened. Waits are for conditions (generous timeouts), never fixed sleeps.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>

#include "avf/emg/emg_recording.hpp"
#include "avf/emg/myo_serial_source.hpp"
#include "bled112_emulator.hpp"

namespace avf::emg {
namespace {

using test::Bled112Emulator;
using test::EmulatorScript;
using Row = std::array<std::int8_t, kChannels>;

std::vector<Row> recording() {
  const auto rec = read_emg_csv(std::filesystem::path(AVF_EMG_TEST_DATA) / "libemg_emg_data_myo.csv");
  std::vector<Row> rows;
  for (const auto& s : rec.samples) rows.push_back(s.channel);
  return rows;
}

// Polls the source (as myo-bridge's loop does) until `done` or the timeout.
struct Collector {
  MyoSerialSource& source;
  std::vector<EmgFrame> frames;
  std::vector<EmgSample> samples;
  bool until(const std::function<bool()>& done, double timeout_s = 30) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    EmgFrame f;
    while (std::chrono::steady_clock::now() < end) {
      while (source.poll(0, f)) {
        frames.push_back(f);
        for (std::uint32_t i = 0; i < f.count; ++i) samples.push_back(f.samples[i]);
      }
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  std::uint64_t lost() const {
    std::uint64_t n = 0;
    for (const auto& f : frames) n += f.lost_samples;
    return n;
  }
  int gap_frames() const {
    int n = 0;
    for (const auto& f : frames) n += (f.flags & kFrameGap) ? 1 : 0;
    return n;
  }
};

struct Log {
  std::mutex m;
  std::vector<std::string> lines;
  MyoSerialSource::Logger fn() {
    return [this](bool warning, const std::string& t) {
      std::lock_guard l(m);
      lines.push_back((warning ? "W " : "I ") + t);
    };
  }
  bool has(const std::string& s) {
    std::lock_guard l(m);
    for (const auto& x : lines)
      if (x.find(s) != std::string::npos) return true;
    return false;
  }
};

MyoSerialParams params(const std::string& port) {
  MyoSerialParams p;
  p.serial.path = port;
  return p;
}

// The samples the emulator sent, in order.
std::vector<Row> sent_rows(const Bled112Emulator& emu, const std::vector<Row>& rec) {
  std::vector<Row> rows;
  for (const auto& s : emu.sent()) {
    rows.push_back(rec[s.first_sample % rec.size()]);
    rows.push_back(rec[(s.first_sample + 1) % rec.size()]);
  }
  return rows;
}

void expect_configured(const test::EmulatorCounts& c, int times) {
  EXPECT_EQ(c.never_sleep, times);
  EXPECT_EQ(c.set_mode, times);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(c.emg_cccd[k], times) << "EMG CCCD " << k;
  EXPECT_EQ(c.battery_cccd, times);
  EXPECT_EQ(c.vibrate, times);
  EXPECT_EQ(c.configured, times);
  EXPECT_EQ(c.connects, times);
  EXPECT_GE(c.min_write_gap_s, 0.045);  // write_pace_s = 50 ms between configuration writes
  EXPECT_TRUE(c.problems.empty()) << c.problems.front();
}

TEST(MyoSerialSource, StreamsTheRecordingBitExactInOrder) {
  const auto rec = recording();
  ASSERT_EQ(rec.size(), 500u);
  EmulatorScript script;
  script.samples = rec;
  Bled112Emulator emu(script);
  MyoSerialSource source;
  Log log;
  source.configure(params(emu.port()), log.fn());
  source.start();
  Collector c{source, {}, {}};
  ASSERT_TRUE(c.until([&] { return emu.counts().stream_done && c.samples.size() >= 500; }))
      << "got " << c.samples.size() << " samples, state " << myo::to_string(source.info().link_state);
  const auto counts = emu.counts();
  EXPECT_EQ(counts.packets_sent, 250u);
  ASSERT_EQ(c.samples.size(), 500u);
  for (std::size_t i = 0; i < rec.size(); ++i) {
    ASSERT_EQ(c.samples[i].channel, rec[i]) << "sample " << i;
    EXPECT_EQ(c.samples[i].sample_index, i);
    if (i > 0) {
      EXPECT_GT(c.samples[i].device_time_ns, c.samples[i - 1].device_time_ns);
    }
  }
  EXPECT_EQ(c.lost(), 0u);
  EXPECT_EQ(c.gap_frames(), 0);
  expect_configured(counts, 1);
  EXPECT_GE(counts.disconnect_commands, 3);  // connections 0, 1, 2 reset first
  EXPECT_EQ(counts.battery_reads, 1);
  const auto st = source.status();
  EXPECT_TRUE(st.connected);
  EXPECT_EQ(st.battery_percent, 87);
  EXPECT_EQ(st.samples_received, 500u);
  EXPECT_EQ(st.samples_lost, 0u);
  EXPECT_EQ(st.reconnects, 0u);
  EXPECT_STREQ(st.detail, "streaming");
  // The last whole second of the link's clock lay inside the 2.5 s of streaming.
  EXPECT_GT(st.measured_rate_hz, 170.0);
  EXPECT_LT(st.measured_rate_hz, 230.0);
  const auto info = source.info();
  EXPECT_EQ(info.device, "c8:2f:0a:1b:2c:3d");
  EXPECT_EQ(info.port_opens, 1u);
  EXPECT_TRUE(log.has("DTR/RTS"));  // a pty refuses them: reported, not fatal
  source.stop();
  EXPECT_FALSE(source.status().connected);
}

TEST(MyoSerialSource, ReconnectsAfterADisconnectAndCountsTheMissedSamples) {
  const auto rec = recording();
  EmulatorScript script;
  script.samples = rec;
  script.loop = true;
  script.disconnect_at = {100};
  Bled112Emulator emu(script);
  MyoSerialSource source;
  source.configure(params(emu.port()));
  source.start();
  Collector c{source, {}, {}};
  // 100 packets before the drop, then 100 more after the reconnection.
  ASSERT_TRUE(c.until([&] { return emu.counts().configured == 2 && c.samples.size() >= 400; }))
      << "configured " << emu.counts().configured << ", got " << c.samples.size();
  const auto counts = emu.counts();
  expect_configured(counts, 2);  // mode, never sleep and CCCDs applied again
  EXPECT_EQ(counts.disconnects_sent, 1);
  EXPECT_GE(counts.rescan_delay_s, 0.45);  // backoff_initial_s = 0.5 s before scanning again
  EXPECT_LT(counts.rescan_delay_s, 5.0);
  // Everything sent arrived, in order, bit-exact.
  const auto rows = sent_rows(emu, rec);
  ASSERT_GE(rows.size(), c.samples.size());
  for (std::size_t i = 0; i < c.samples.size(); ++i) ASSERT_EQ(c.samples[i].channel, rows[i]) << i;
  // One gap, flagged on the first frame after the reconnection; the missed samples are
  // estimated from the clock: within 5 samples (25 ms) of what the emulator skipped.
  ASSERT_EQ(c.gap_frames(), 1);
  std::size_t gap = 0;
  while (!(c.frames[gap].flags & kFrameGap)) ++gap;
  EXPECT_EQ(gap, 100u);
  const double missed = 2.0 * static_cast<double>(counts.packets_missed_disconnected);
  EXPECT_GT(missed, 80.0);  // the reconnection took > 0.4 s
  EXPECT_NEAR(static_cast<double>(c.frames[gap].lost_samples), missed, 5.0);
  EXPECT_EQ(c.frames[gap].samples[0].sample_index,
            c.frames[gap - 1].samples[1].sample_index + 1 + c.frames[gap].lost_samples);
  const auto st = source.status();
  EXPECT_EQ(st.reconnects, 1u);
  EXPECT_EQ(st.samples_lost, c.lost());
  EXPECT_TRUE(st.connected);
}

TEST(MyoSerialSource, DroppedNotificationsAreCountedAsLost) {
  const auto rec = recording();
  EmulatorScript script;
  script.samples = rec;
  // One packet, a whole rotation of four (seen only in the timing), two, one: 8 packets.
  script.drop_packets = {30, 60, 61, 62, 63, 90, 91, 150};
  Bled112Emulator emu(script);
  MyoSerialSource source;
  source.configure(params(emu.port()));
  source.start();
  Collector c{source, {}, {}};
  ASSERT_TRUE(c.until([&] {
    const auto k = emu.counts();
    return k.stream_done && c.samples.size() >= 2 * k.packets_sent;
  }));
  const auto counts = emu.counts();
  EXPECT_EQ(counts.packets_dropped, 8u);
  EXPECT_EQ(counts.packets_sent, 242u);
  ASSERT_EQ(c.samples.size(), 2 * 242u);
  const auto rows = sent_rows(emu, rec);
  const auto sent = emu.sent();
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    ASSERT_EQ(c.samples[i].channel, rows[i]) << i;
    // The device index of each sample is the recording's: the losses were placed right.
    EXPECT_EQ(c.samples[i].sample_index, sent[i / 2].first_sample + i % 2) << i;
  }
  EXPECT_EQ(c.lost(), 16u);
  EXPECT_EQ(c.gap_frames(), 4);
  EXPECT_EQ(source.status().samples_lost, 16u);
  EXPECT_EQ(source.status().samples_received, 484u);
}

// Issue 15: under load the emulated dongle stalled and then sent its backlog in a burst
// that reached the link over several reads; the link counted 88 samples lost that all
// arrived. Here the sender stalls twice (150 ms and 300 ms) and writes the backlog three
// packets at a time; in the second run a whole rotation inside the second stall never
// leaves the armband.
TEST(MyoSerialSource, AStalledSendersBurstIsNotALoss) {
  const auto rec = recording();
  for (const bool lose : {false, true}) {
    EmulatorScript script;
    script.samples = rec;
    script.stall_ms_at = {{50, 150}, {120, 300}};
    script.burst_packets_per_write = 3;
    if (lose) script.drop_packets = {130, 131, 132, 133};
    Bled112Emulator emu(script);
    MyoSerialSource source;
    source.configure(params(emu.port()));
    source.start();
    Collector c{source, {}, {}};
    ASSERT_TRUE(c.until([&] {
      const auto k = emu.counts();
      return k.stream_done && c.samples.size() >= 2 * k.packets_sent;
    })) << "lose " << lose;
    const auto counts = emu.counts();
    ASSERT_EQ(c.samples.size(), 2 * counts.packets_sent) << "lose " << lose;
    const auto rows = sent_rows(emu, rec);
    const auto sent = emu.sent();
    for (std::size_t i = 0; i < c.samples.size(); ++i) {
      ASSERT_EQ(c.samples[i].channel, rows[i]) << i;
      // Outside the second burst every index is the recording's; inside it a lost rotation
      // may be placed before the burst (arrival times cannot say where it went).
      const std::uint64_t truth = sent[i / 2].first_sample + i % 2;
      if (sent[i / 2].packet >= 120 && sent[i / 2].packet < 150) {
        EXPECT_GE(c.samples[i].sample_index, truth) << i;
        EXPECT_LE(c.samples[i].sample_index, truth + (lose ? 8 : 0)) << i;
      } else {
        EXPECT_EQ(c.samples[i].sample_index, truth) << i;
      }
    }
    EXPECT_EQ(c.lost(), lose ? 8u : 0u);
    EXPECT_EQ(source.status().samples_lost, lose ? 8u : 0u);
    EXPECT_EQ(c.gap_frames(), lose ? 1 : 0);
    source.stop();
  }
}

TEST(MyoSerialSource, AnUnpluggedDongleIsReopenedAndTheArmbandReconfigured) {
  const auto rec = recording();
  const auto dir = std::filesystem::temp_directory_path() / ("avf-myo-unplug-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  EmulatorScript script;
  script.samples = rec;
  script.loop = true;
  script.link_path = (dir / "ttyMYO").string();
  Bled112Emulator emu(script);
  MyoSerialSource source;
  Log log;
  source.configure(params(emu.port()), log.fn());
  source.start();
  Collector c{source, {}, {}};
  ASSERT_TRUE(c.until([&] { return c.samples.size() >= 100; }));
  emu.unplug();
  ASSERT_TRUE(c.until([&] { return source.info().port_losses == 1 && emu.counts().configured == 2 && c.samples.size() >= 300; }))
      << "losses " << source.info().port_losses << " opens " << source.info().port_opens;
  const auto info = source.info();
  EXPECT_EQ(info.port_opens, 2u);
  EXPECT_TRUE(info.port_open);
  EXPECT_TRUE(log.has("reopening"));
  const auto st = source.status();
  EXPECT_EQ(st.reconnects, 1u);
  EXPECT_TRUE(st.connected);
  EXPECT_EQ(c.gap_frames(), 1);
  EXPECT_GT(c.lost(), 0u);
  EXPECT_EQ(st.samples_lost, c.lost());
  source.stop();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace avf::emg
