// MyoLink against a scripted dongle: the connection sequence, the exact configuration
// writes with pacing, EMG streaming with sample order, times and lost packets, and the
// reconnection that re-applies the configuration.
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <set>
#include <vector>

#include "avf/emg/myo_link.hpp"

namespace avf::emg {
namespace {

using myo::LinkState;
using myo::MyoLink;
using Bytes = std::vector<std::uint8_t>;

constexpr std::int64_t kMs = 1'000'000;

const bgapi::Address kMyoMac = *myo::parse_mac("c8:2f:0a:1b:2c:3d");
const bgapi::Address kOtherMac = *myo::parse_mac("00:11:22:33:44:55");

// Plays the dongle: collects what the link writes, answers as the script says.
struct Script {
  MyoLink link;
  std::int64_t now = 0;
  std::deque<Bytes> sent;

  void collect() {
    bgapi::Bytes b;
    while (link.pop_tx(b)) sent.emplace_back(b.data.begin(), b.data.begin() + static_cast<long>(b.size));
  }
  void deliver(const bgapi::Packet& p) {
    const auto b = bgapi::encode(p);
    link.feed(b.view(), now);
    collect();
  }
  void advance(std::int64_t dt) {
    now += dt;
    link.tick(now);
    collect();
  }
  Bytes next() {
    collect();
    if (sent.empty()) {
      ADD_FAILURE() << "the link sent nothing (state " << to_string(link.state()) << ")";
      return {};
    }
    Bytes b = sent.front();
    sent.pop_front();
    return b;
  }
  void respond(std::uint8_t cls, std::uint8_t id, Bytes payload) {
    advance(kMs);
    deliver(bgapi::response(cls, id, payload));
  }
};

Bytes bytes_of(const bgapi::Packet& p) {
  const auto b = bgapi::encode(p);
  return {b.data.begin(), b.data.begin() + static_cast<long>(b.size)};
}

bgapi::Packet myo_advert(const bgapi::Address& a) {
  bgapi::ScanResponse s;
  const std::uint8_t adv[] = {0x02, 0x01, 0x06, 0x11, 0x06, 0x42, 0x48, 0x12, 0x4a, 0x7f, 0x2c, 0x48,
                              0x47, 0xb9, 0xde, 0x04, 0xa9, 0x01, 0x00, 0x06, 0xd5};
  std::copy(std::begin(adv), std::end(adv), s.adv_data.begin());
  s.data_length = sizeof adv;
  s.rssi = -55;
  s.packet_type = 4;
  s.sender = a;
  return bgapi::scan_response_event(s);
}

bgapi::Packet plain_advert(const bgapi::Address& a) {
  bgapi::ScanResponse s;
  const std::uint8_t adv[] = {0x02, 0x01, 0x06, 0x03, 0x03, 0x0f, 0x18};  // battery service only
  std::copy(std::begin(adv), std::end(adv), s.adv_data.begin());
  s.data_length = sizeof adv;
  s.sender = a;
  return bgapi::scan_response_event(s);
}

// The configuration every connection must receive, in order.
std::vector<Bytes> expected_configuration() {
  using namespace myo;
  std::vector<Bytes> w;
  w.push_back(bytes_of(bgapi::attribute_write(0, kCommandHandle, kNeverSleep)));
  for (auto cccd : kEmgCccds) w.push_back(bytes_of(bgapi::attribute_write(0, cccd, kEnableNotifications)));
  w.push_back(bytes_of(bgapi::attribute_write(0, kBatteryCccd, kEnableNotifications)));
  w.push_back(bytes_of(bgapi::attribute_write(0, kCommandHandle, kSetModeRawEmg)));
  w.push_back(bytes_of(bgapi::attribute_write(0, kCommandHandle, kVibrateShort)));
  return w;
}

// Scan start (end procedure, discover) and connection up to the connection status.
void scan_and_connect(Script& s) {
  EXPECT_EQ(s.next(), bytes_of(bgapi::gap_end_procedure()));
  s.respond(6, 4, {0x81, 0x01});  // "no procedure running": ignored
  EXPECT_EQ(s.next(), bytes_of(bgapi::gap_discover(1)));
  s.respond(6, 2, {0x00, 0x00});
  EXPECT_EQ(s.link.state(), LinkState::kScanning);
  s.advance(50 * kMs);
  s.deliver(plain_advert(kOtherMac));  // not a Myo
  EXPECT_TRUE(s.sent.empty());
  s.deliver(myo_advert(kMyoMac));
  EXPECT_EQ(s.next(), bytes_of(bgapi::gap_end_procedure()));
  s.respond(6, 4, {0x00, 0x00});
  // Exactly: address (wire order), public, interval 6..6 (7.5 ms), timeout 64 (640 ms), latency 0.
  EXPECT_EQ(s.next(), (Bytes{0x00, 0x0f, 0x06, 0x03, 0x3d, 0x2c, 0x1b, 0x0a, 0x2f, 0xc8, 0x00, 0x06, 0x00,
                             0x06, 0x00, 0x40, 0x00, 0x00, 0x00}));
  s.respond(6, 3, {0x00, 0x00, 0x00});  // result 0, connection 0
  EXPECT_EQ(s.link.state(), LinkState::kAwaitingConnection);
  s.advance(30 * kMs);
  bgapi::ConnectionStatus cs;
  cs.flags = 0x05;
  cs.address = kMyoMac;
  cs.interval = 6;
  cs.timeout = 64;
  s.deliver(bgapi::connection_status_event(cs));
  EXPECT_EQ(s.link.state(), LinkState::kConfiguring);
}

// Answers every configuration write, checking bytes and pacing; `lose_first` leaves the
// first write unanswered (a lost write) so that it must be sent again.
void configure(Script& s, double pace_s, bool lose_first) {
  const auto expected = expected_configuration();
  const auto pace = static_cast<std::int64_t>(pace_s * 1e9);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(s.next(), expected[i]) << "write " << i;
    if (lose_first && i == 0) {
      s.advance(999 * kMs);
      EXPECT_TRUE(s.sent.empty());
      s.advance(1 * kMs);  // response timeout 1 s: retried after the pacing gap, same bytes
      s.advance(pace - kMs);
      EXPECT_TRUE(s.sent.empty());
      s.advance(kMs);
      EXPECT_EQ(s.next(), expected[0]) << "retry";
    }
    s.respond(4, 5, {0x00, 0x00, 0x00});
    s.advance(5 * kMs);
    s.deliver(bgapi::procedure_completed_event({0, 0, expected[i][5]}));
    if (i + 1 < expected.size()) {
      // Paced: nothing before write_pace_s has passed since the completion.
      s.advance(pace - kMs);
      EXPECT_TRUE(s.sent.empty()) << "write " << i + 1 << " sent too early";
      s.advance(kMs);
    }
  }
  EXPECT_EQ(s.link.state(), LinkState::kStreaming);
  EXPECT_EQ(s.next(), bytes_of(bgapi::read_by_handle(0, myo::kBatteryHandle)));
}

std::array<std::uint8_t, 16> emg_payload(std::uint64_t packet) {
  // Sample j of the stream has channel c = (3j + c) mod 200 - 100: order is checkable.
  std::array<std::uint8_t, 16> v{};
  for (std::size_t k = 0; k < 2; ++k) {
    const std::uint64_t j = 2 * packet + k;
    for (std::size_t c = 0; c < 8; ++c) {
      v[k * 8 + c] = static_cast<std::uint8_t>(static_cast<std::int8_t>(static_cast<int>((3 * j + c) % 200) - 100));
    }
  }
  return v;
}

TEST(MyoLink, ConnectsConfiguresStreamsAndReconnects) {
  Script s;
  myo::MyoLinkParams p;
  p.write_pace_s = 0.05;
  s.link.configure(p);
  s.link.start(s.now);
  // Disconnect 0..2, whatever the answers.
  for (std::uint8_t c = 0; c < 3; ++c) {
    EXPECT_EQ(s.next(), bytes_of(bgapi::connection_disconnect(c)));
    if (c == 1) {
      s.advance(1000 * kMs);  // no answer at all: the timeout moves on
    } else {
      s.respond(3, 0, {c, 0x86, 0x01});  // "not connected"
    }
  }
  scan_and_connect(s);
  configure(s, p.write_pace_s, false);
  s.advance(5 * kMs);
  const std::uint8_t battery[] = {87};
  s.deliver(bgapi::attribute_value_event(0, myo::kBatteryHandle, 0, battery));
  EXPECT_EQ(s.link.status().battery_percent, 87);
  EXPECT_TRUE(s.link.status().connected);

  // 2 s of EMG, the four characteristics in turn, 10 ms apart with a few ms of jitter.
  // Packets 10 (one in the rotation) and 20..23 (a whole rotation) are lost.
  std::vector<EmgSample> got;
  std::uint32_t lost = 0;
  EmgFrame f;
  const std::int64_t t0 = s.now;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const std::int64_t arrival = t0 + static_cast<std::int64_t>(k) * 10 * kMs + static_cast<std::int64_t>(k % 3) * 2 * kMs;
    if (k == 10 || (k >= 20 && k < 24)) continue;
    s.now = arrival;
    const auto payload = emg_payload(k);
    s.deliver(bgapi::attribute_value_event(0, myo::kEmgHandles[k % 4], 1, payload));
    while (s.link.poll(s.now, f)) {
      lost += f.lost_samples;
      for (std::uint32_t i = 0; i < f.count; ++i) got.push_back(f.samples[i]);
    }
  }
  ASSERT_EQ(got.size(), 2u * (200 - 5));
  EXPECT_EQ(lost, 10u);
  EXPECT_EQ(s.link.status().samples_lost, 10u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::uint64_t j = got[i].sample_index;
    for (std::size_t c = 0; c < 8; ++c) {
      ASSERT_EQ(got[i].channel[c], static_cast<std::int8_t>(static_cast<int>((3 * j + c) % 200) - 100))
          << "sample " << i << " index " << j;
    }
    if (i > 0) {
      const auto di = got[i].sample_index - got[i - 1].sample_index;
      const auto dt = got[i].device_time_ns - got[i - 1].device_time_ns;
      EXPECT_GE(di, 1u);
      // 5 ms per index step, within the clock-following correction (< 1 ms).
      EXPECT_NEAR(static_cast<double>(dt), 5e6 * static_cast<double>(di), 1.01e6) << i;
    }
  }
  EXPECT_EQ(got.back().sample_index, 399u);  // 200 packets x 2, losses included
  EXPECT_EQ(s.link.status().samples_received, 2u * (200 - 5));
  // Measured over the last whole second of the link's clock (part of it before streaming).
  s.advance(1000 * kMs);
  EXPECT_GT(s.link.status().measured_rate_hz, 50.0);
  EXPECT_LE(s.link.status().measured_rate_hz, 200.0);

  // The armband goes away: backoff, then everything again, with a lost write retried.
  s.deliver(bgapi::disconnected_event({0, 0x0208}));
  EXPECT_EQ(s.link.state(), LinkState::kBackoff);
  EXPECT_FALSE(s.link.status().connected);
  s.advance(499 * kMs);
  EXPECT_TRUE(s.sent.empty());
  s.advance(1 * kMs);
  scan_and_connect(s);
  configure(s, p.write_pace_s, true);
  EXPECT_EQ(s.link.status().reconnects, 1u);
  // Streaming resumes; the samples missed while away are counted from the clock.
  s.advance(10 * kMs);
  const auto payload = emg_payload(0);
  s.deliver(bgapi::attribute_value_event(0, myo::kEmgHandles[0], 1, payload));
  ASSERT_TRUE(s.link.poll(s.now, f));
  EXPECT_TRUE(f.flags & kFrameGap);
  EXPECT_GT(f.samples[0].sample_index, 400u);
  EXPECT_GT(f.samples[0].device_time_ns, got.back().device_time_ns);
  // A clean dongle: nothing discarded, nothing malformed (late responses are ignored).
  EXPECT_EQ(s.link.rx_counters().bytes_discarded, 0u);
  EXPECT_EQ(s.link.rx_counters().packets_malformed, 0u);
  EXPECT_EQ(s.link.status().rx_bytes_discarded, 0u);
}

// Issue 15: a sender that stalls sends its backlog as a burst, and a read can end inside
// it. The old decoder judged the lateness of each read's last packet alone and counted
// whole rotations that all arrived (88 false lost samples in a loaded CI run). Now the
// lateness of the packet after which the stream keeps its pace decides. Each case: 300
// packets at 10 ms with 0-4 ms of jitter; the sender stalls before packet 100 and then
// sends what fell due meanwhile in reads of `per_read` packets, 1 ms apart; `lost` are
// packets never sent. Exactly the lost packets are counted, and every sample index
// outside the burst is the stream's. Inside a burst, arrival times say nothing about
// where a whole rotation went: the decoder puts it before the burst, so a burst packet's
// index may be up to the burst's lost samples ahead of its own, never behind.
struct BurstCase {
  const char* name;
  std::int64_t stall_ms;
  std::size_t per_read;
  std::set<std::uint64_t> lost;
  std::int64_t read_gap_ms = 1;  // between the reads of the backlog (a sender paused again)
};

void PrintTo(const BurstCase& c, std::ostream* os) { *os << c.name; }

class CatchUpBurst : public ::testing::TestWithParam<BurstCase> {};

TEST_P(CatchUpBurst, OnlyWhatNeverArrivedIsLost) {
  const BurstCase& bc = GetParam();
  Script s;
  myo::MyoLinkParams p;
  p.write_pace_s = 0.05;
  s.link.configure(p);
  s.link.start(s.now);
  for (std::uint8_t c = 0; c < 3; ++c) {
    EXPECT_EQ(s.next(), bytes_of(bgapi::connection_disconnect(c)));
    s.respond(3, 0, {c, 0x86, 0x01});
  }
  scan_and_connect(s);
  configure(s, p.write_pace_s, false);
  std::vector<EmgSample> got;
  std::uint64_t lost = 0;
  EmgFrame f;
  auto drain = [&] {
    while (s.link.poll(s.now, f)) {
      lost += f.lost_samples;
      for (std::uint32_t i = 0; i < f.count; ++i) got.push_back(f.samples[i]);
    }
  };
  auto packet_bytes = [](std::uint64_t k) {
    const auto payload = emg_payload(k);
    const auto b = bgapi::encode(bgapi::attribute_value_event(0, myo::kEmgHandles[k % 4], 1, payload));
    return Bytes(b.data.begin(), b.data.begin() + static_cast<long>(b.size));
  };
  const std::int64_t t0 = s.now + 10 * kMs;
  auto due = [&](std::uint64_t k) {
    return t0 + static_cast<std::int64_t>(k) * 10 * kMs + static_cast<std::int64_t>(k % 3) * 2 * kMs;
  };
  constexpr std::uint64_t kStallAt = 100, kPackets = 300;
  const std::int64_t resume = due(kStallAt) + bc.stall_ms * kMs;
  std::uint64_t burst_end = kStallAt;  // the first packet after the catch-up
  std::uint64_t k = 0;
  while (k < kPackets) {
    if (k == kStallAt) {
      // The backlog: everything due by the time of each read, per_read packets a read,
      // read_gap_ms apart, until the sender has caught up.
      std::int64_t t = resume;
      while (k < kPackets && due(k) <= t) {
        Bytes read;
        for (std::size_t n = 0; n < bc.per_read && k < kPackets && due(k) <= t; ++k) {
          if (bc.lost.count(k)) continue;
          const Bytes b = packet_bytes(k);
          read.insert(read.end(), b.begin(), b.end());
          ++n;
        }
        s.now = t;
        if (!read.empty()) s.link.feed(read, s.now);
        drain();
        t += bc.read_gap_ms * kMs;
      }
      burst_end = k;
      s.now = std::max(s.now, t - bc.read_gap_ms * kMs);
      continue;
    }
    // Half-way to the next packet the link is polled, as myo-bridge does.
    s.now = std::max(s.now, due(k) - 5 * kMs);
    drain();
    s.now = std::max(s.now, due(k));
    if (!bc.lost.count(k)) s.link.feed(packet_bytes(k), s.now);
    drain();
    ++k;
  }
  s.now += 20 * kMs;
  drain();
  ASSERT_EQ(got.size(), 2 * (kPackets - bc.lost.size())) << bc.name;
  EXPECT_EQ(lost, 2 * bc.lost.size()) << bc.name;
  EXPECT_EQ(s.link.status().samples_lost, 2 * bc.lost.size()) << bc.name;
  std::size_t i = 0;
  std::uint64_t lost_in_burst = 0;
  for (auto pk : bc.lost) lost_in_burst += bc.stall_ms > 0 && pk >= kStallAt && pk < burst_end ? 2 : 0;
  for (std::uint64_t pk = 0; pk < kPackets; ++pk) {
    if (bc.lost.count(pk)) continue;
    const bool in_burst = bc.stall_ms > 0 && pk >= kStallAt && pk < burst_end;
    if (in_burst) {
      ASSERT_GE(got[i].sample_index, 2 * pk) << bc.name << ": packet " << pk;
      ASSERT_LE(got[i].sample_index, 2 * pk + lost_in_burst) << bc.name << ": packet " << pk;
    } else {
      ASSERT_EQ(got[i].sample_index, 2 * pk) << bc.name << ": packet " << pk;
    }
    ASSERT_EQ(got[i + 1].sample_index, got[i].sample_index + 1) << bc.name << ": packet " << pk;
    for (std::size_t c = 0; c < 8; ++c) {
      ASSERT_EQ(got[i].channel[c], static_cast<std::int8_t>(static_cast<int>((6 * pk + c) % 200) - 100));
    }
    if (i > 0) {
      EXPECT_GT(got[i].device_time_ns, got[i - 1].device_time_ns) << bc.name << ": packet " << pk;
    }
    i += 2;
  }
  EXPECT_EQ(s.link.frames_overflowed(), 0u);
}

INSTANTIATE_TEST_SUITE_P(
    MyoLink, CatchUpBurst,
    ::testing::Values(
        BurstCase{"150 ms stall, 15 packets in reads of 4", 150, 4, {}},
        BurstCase{"150 ms stall, reads of 1", 150, 1, {}},
        BurstCase{"150 ms stall, all in one read", 150, 100, {}},
        BurstCase{"400 ms stall, reads of 7", 400, 7, {}},
        BurstCase{"1.2 s stall (more than the decoder holds), reads of 10", 1200, 10, {}},
        BurstCase{"a whole rotation lost in the stall", 150, 4, {104, 105, 106, 107}},
        BurstCase{"a rotation and one more lost in the stall", 150, 4, {104, 105, 106, 107, 108}},
        BurstCase{"a whole rotation lost at the stall's end", 150, 4, {112, 113, 114, 115}},
        BurstCase{"a whole rotation lost at pace, no stall", 0, 1, {200, 201, 202, 203}},
        BurstCase{"two rotations lost at pace, and a stall", 150, 3, {40, 41, 42, 43, 44, 45, 46, 47}},
        // The CI failure of the first version of this rule: the sender paused again in the
        // middle of its backlog (on a loaded machine), longer than the 5 ms it allowed.
        BurstCase{"150 ms stall, reads of 3 with 8 ms pauses", 150, 3, {}, 8},
        BurstCase{"300 ms stall, reads of 2 with 9 ms pauses", 300, 2, {}, 9},
        BurstCase{"300 ms stall, reads of 3 with 7 ms pauses, a rotation lost", 300, 3, {130, 131, 132, 133}, 7}),
    [](const ::testing::TestParamInfo<BurstCase>& param) { return "case" + std::to_string(param.index); });

// Issue 15: garbage on the port (a wrong device, a wrong baud rate) went uncounted and
// unlogged. Every byte that is no packet and every packet too short for the message it
// names is counted, and reaches status() for myo-bridge's heartbeat and warning.
TEST(MyoLink, CountsWhatItCannotParse) {
  Script s;
  s.link.configure({});
  s.link.start(s.now);
  // Bytes whose technology bits are not 0 never start a packet: all discarded.
  const Bytes noise(1000, 0x55);  // 0b01010101: technology bits 1010
  s.link.feed(noise, s.now);
  EXPECT_EQ(s.link.rx_counters().bytes_discarded, 1000u);
  // A header announcing 0x7ff payload bytes (oversize): header and payload discarded.
  Bytes oversize = {0x87, 0xff, 4, 5};
  oversize.resize(4 + 0x7ff, 0x00);
  s.link.feed(oversize, s.now);
  EXPECT_EQ(s.link.rx_counters().bytes_discarded, 1000u + 4 + 0x7ff);
  // A connection_status event (3, 0) with 2 of its 16 bytes: malformed; an event we do
  // not use (system boot, 0 0): ignored, not garbage.
  s.link.feed(Bytes{0x80, 0x02, 0x03, 0x00, 0x00, 0x01}, s.now);
  s.link.feed(Bytes{0x80, 0x00, 0x00, 0x00}, s.now);
  EXPECT_EQ(s.link.rx_counters().packets_malformed, 1u);
  EXPECT_EQ(s.link.rx_counters().packets_ignored, 1u);
  EXPECT_EQ(s.link.status().rx_bytes_discarded, 1000u + 4 + 0x7ff);
  EXPECT_EQ(s.link.status().rx_packets_malformed, 1u);
  // Random bytes: most of them are discarded, and the link keeps waiting (no state change
  // from garbage, no crash).
  std::uint32_t x = 12345;
  Bytes random(100000);
  for (auto& b : random) b = static_cast<std::uint8_t>((x = x * 1103515245u + 12345u) >> 24);
  const auto before = s.link.rx_counters().bytes_discarded;
  s.link.feed(random, s.now);
  EXPECT_GT(s.link.rx_counters().bytes_discarded - before, 80000u);
  EXPECT_FALSE(s.link.status().connected);
}

TEST(MyoLink, PicksTheConfiguredArmband) {
  Script s;
  myo::MyoLinkParams p;
  p.mac = kMyoMac;
  s.link.configure(p);
  s.link.start(0);
  for (std::uint8_t c = 0; c < 3; ++c) {
    s.next();
    s.respond(3, 0, {c, 0x86, 0x01});
  }
  s.next();
  s.respond(6, 4, {0, 0});
  s.next();
  s.respond(6, 2, {0, 0});
  s.deliver(myo_advert(kOtherMac));  // a Myo, but not ours
  EXPECT_TRUE(s.sent.empty());
  EXPECT_EQ(s.link.state(), LinkState::kScanning);
  s.deliver(plain_advert(kMyoMac));  // ours, whatever it advertises in this packet
  EXPECT_EQ(s.next(), bytes_of(bgapi::gap_end_procedure()));
  EXPECT_EQ(s.link.state(), LinkState::kStoppingScan);
}

TEST(MyoLink, SilentStreamReconnectsWithGrowingBackoff) {
  Script s;
  myo::MyoLinkParams p;
  s.link.configure(p);
  s.link.start(0);
  for (std::uint8_t c = 0; c < 3; ++c) {
    s.next();
    s.respond(3, 0, {c, 0, 0});
  }
  scan_and_connect(s);
  configure(s, p.write_pace_s, false);
  // No EMG for stream_timeout_s: the link drops the connection and waits.
  s.advance(static_cast<std::int64_t>(p.stream_timeout_s * 1e9));
  EXPECT_EQ(s.next(), bytes_of(bgapi::connection_disconnect(0)));
  EXPECT_EQ(s.link.state(), LinkState::kBackoff);
  EXPECT_DOUBLE_EQ(s.link.current_backoff_s(), 1.0);  // 0.5 s now, 1 s the next time
  // A connection attempt that never completes: cancelled after connect_timeout_s.
  s.advance(500 * kMs);
  EXPECT_EQ(s.next(), bytes_of(bgapi::gap_end_procedure()));
  s.respond(6, 4, {0, 0});
  s.next();
  s.respond(6, 2, {0, 0});
  s.deliver(myo_advert(kMyoMac));
  s.next();
  s.respond(6, 4, {0, 0});
  s.next();
  s.respond(6, 3, {0, 0, 0});
  s.advance(static_cast<std::int64_t>(p.connect_timeout_s * 1e9));
  EXPECT_EQ(s.next(), bytes_of(bgapi::gap_end_procedure()));
  EXPECT_EQ(s.link.state(), LinkState::kBackoff);
  EXPECT_DOUBLE_EQ(s.link.current_backoff_s(), 2.0);
}

}  // namespace
}  // namespace avf::emg
