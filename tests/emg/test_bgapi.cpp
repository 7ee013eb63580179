// BGAPI framing and the messages of a Myo client, byte for byte.
#include <gtest/gtest.h>

#include <vector>

#include "avf/emg/bgapi.hpp"
#include "avf/emg/myo_link.hpp"

namespace avf::emg {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(const bgapi::Packet& p) {
  const auto b = bgapi::encode(p);
  return {b.data.begin(), b.data.begin() + static_cast<long>(b.size)};
}

std::vector<bgapi::Packet> decode_all(const Bytes& in, bgapi::Decoder& d) {
  std::vector<bgapi::Packet> out;
  bgapi::Packet p;
  for (auto b : in) {
    if (d.push(b, p)) out.push_back(p);
  }
  return out;
}

TEST(Bgapi, ConfigurationWritesHaveTheExactBytes) {
  using namespace myo;
  // attclient_attribute_write {conn 0, handle, len, data}: header 00 <len> 04 05.
  EXPECT_EQ(bytes_of(bgapi::attribute_write(0, kCommandHandle, kSetModeRawEmg)),
            (Bytes{0x00, 0x09, 0x04, 0x05, 0x00, 0x19, 0x00, 0x05, 0x01, 0x03, 0x03, 0x00, 0x00}));
  EXPECT_EQ(bytes_of(bgapi::attribute_write(0, kCommandHandle, kNeverSleep)),
            (Bytes{0x00, 0x07, 0x04, 0x05, 0x00, 0x19, 0x00, 0x03, 0x09, 0x01, 0x01}));
  EXPECT_EQ(bytes_of(bgapi::attribute_write(1, kCommandHandle, kVibrateShort)),
            (Bytes{0x00, 0x07, 0x04, 0x05, 0x01, 0x19, 0x00, 0x03, 0x03, 0x01, 0x01}));
  const std::uint8_t cccds[] = {0x2c, 0x2f, 0x32, 0x35};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(bytes_of(bgapi::attribute_write(0, kEmgCccds[i], kEnableNotifications)),
              (Bytes{0x00, 0x06, 0x04, 0x05, 0x00, cccds[i], 0x00, 0x02, 0x01, 0x00}));
  }
  EXPECT_EQ(bytes_of(bgapi::attribute_write(0, kBatteryCccd, kEnableNotifications)),
            (Bytes{0x00, 0x06, 0x04, 0x05, 0x00, 0x12, 0x00, 0x02, 0x01, 0x00}));
}

TEST(Bgapi, GapAndConnectionCommandsHaveTheExactBytes) {
  EXPECT_EQ(bytes_of(bgapi::gap_discover(1)), (Bytes{0x00, 0x01, 0x06, 0x02, 0x01}));
  EXPECT_EQ(bytes_of(bgapi::gap_end_procedure()), (Bytes{0x00, 0x00, 0x06, 0x04}));
  EXPECT_EQ(bytes_of(bgapi::connection_disconnect(2)), (Bytes{0x00, 0x01, 0x03, 0x00, 0x02}));
  const auto mac = myo::parse_mac("C8:2F:0A:1B:2C:3D");
  ASSERT_TRUE(mac);
  EXPECT_EQ(myo::format_mac(*mac), "c8:2f:0a:1b:2c:3d");
  EXPECT_EQ(bytes_of(bgapi::gap_connect_direct(*mac, 0, 6, 6, 64, 0)),
            (Bytes{0x00, 0x0f, 0x06, 0x03, 0x3d, 0x2c, 0x1b, 0x0a, 0x2f, 0xc8, 0x00, 0x06, 0x00, 0x06, 0x00,
                   0x40, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytes_of(bgapi::read_by_handle(0, myo::kBatteryHandle)), (Bytes{0x00, 0x03, 0x04, 0x04, 0x00, 0x11, 0x00}));
  EXPECT_FALSE(myo::parse_mac("c8:2f:0a:1b:2c"));
  EXPECT_FALSE(myo::parse_mac("c8-2f-0a-1b-2c-3d"));
  EXPECT_FALSE(myo::parse_mac("g8:2f:0a:1b:2c:3d"));
}

TEST(Bgapi, EventsRoundTrip) {
  bgapi::Decoder d;
  // Connection status: conn 0, flags 05, address, public, interval 6, timeout 64, latency 0.
  bgapi::ConnectionStatus cs;
  cs.flags = 0x05;
  cs.address = *myo::parse_mac("c8:2f:0a:1b:2c:3d");
  cs.interval = 6;
  cs.timeout = 64;
  const Bytes cs_bytes = bytes_of(bgapi::connection_status_event(cs));
  EXPECT_EQ(cs_bytes, (Bytes{0x80, 0x10, 0x03, 0x00, 0x00, 0x05, 0x3d, 0x2c, 0x1b, 0x0a, 0x2f, 0xc8, 0x00,
                             0x06, 0x00, 0x40, 0x00, 0x00, 0x00, 0x00}));
  auto pk = decode_all(cs_bytes, d);
  ASSERT_EQ(pk.size(), 1u);
  const auto cs2 = bgapi::parse_connection_status(pk[0]);
  ASSERT_TRUE(cs2);
  EXPECT_TRUE(cs2->connected());
  EXPECT_EQ(cs2->address, cs.address);
  EXPECT_EQ(cs2->timeout, 64);
  EXPECT_FALSE(bgapi::parse_disconnected(pk[0]));

  EXPECT_EQ(bytes_of(bgapi::disconnected_event({0, 0x0208})), (Bytes{0x80, 0x03, 0x03, 0x04, 0x00, 0x08, 0x02}));
  EXPECT_EQ(bytes_of(bgapi::procedure_completed_event({0, 0, 0x19})),
            (Bytes{0x80, 0x05, 0x04, 0x01, 0x00, 0x00, 0x00, 0x19, 0x00}));

  std::array<std::uint8_t, 16> emg{};
  for (std::size_t i = 0; i < 16; ++i) emg[i] = static_cast<std::uint8_t>(0xF0 + i);
  const auto av = bgapi::attribute_value_event(0, 0x2b, 1, emg);
  const Bytes av_bytes = bytes_of(av);
  ASSERT_EQ(av_bytes.size(), 4u + 5 + 16);
  EXPECT_EQ((Bytes{av_bytes.begin(), av_bytes.begin() + 9}), (Bytes{0x80, 0x15, 0x04, 0x05, 0x00, 0x2b, 0x00, 0x01, 0x10}));
  // Fed one byte at a time, after line noise that is not a header.
  Bytes noisy = {0x13, 0x7f, 0x00, 0x01, 0x42};  // 0x13/0x7f: technology bits set; 00 01 42: class 0x42 > 8
  noisy.insert(noisy.end(), av_bytes.begin(), av_bytes.end());
  pk = decode_all(noisy, d);
  ASSERT_EQ(pk.size(), 1u);
  EXPECT_GE(d.dropped_bytes(), 3u);
  const auto v = bgapi::parse_attribute_value(pk[0]);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->handle, 0x2b);
  EXPECT_EQ(v->type, 1);
  EXPECT_EQ(v->length, 16);
  EXPECT_EQ(v->value[15], 0xFF);
}

TEST(Bgapi, LengthHighBitsAndOversizePackets) {
  // A 300-byte event (length bits 10..8 = 1): skipped whole, the next packet is intact.
  Bytes in = {0x81, 0x2c, 0x04, 0x05};
  in.insert(in.end(), 300, 0xAA);
  const Bytes next = bytes_of(bgapi::gap_end_procedure());
  in.insert(in.end(), next.begin(), next.end());
  bgapi::Decoder d;
  const auto pk = decode_all(in, d);
  ASSERT_EQ(pk.size(), 1u);
  EXPECT_EQ(d.oversize_packets(), 1u);
  EXPECT_TRUE(pk[0].is(false, 6, 4));
  // A 255-byte payload encodes its length in byte 1 only.
  bgapi::Packet big;
  big.cls = 4;
  big.id = 5;
  big.length = 255;
  const auto b = bgapi::encode(big);
  EXPECT_EQ(b.data[0], 0x00);
  EXPECT_EQ(b.data[1], 0xff);
}

TEST(Bgapi, ResponsesAndScanResults) {
  // gap_connect_direct response {result u16, connection u8}.
  const std::uint8_t rsp[] = {0x00, 0x00, 0x01};
  const auto r = bgapi::parse_response(bgapi::response(6, 3, rsp), 6, 3);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->result, 0);
  EXPECT_EQ(r->conn, 1);
  // attribute_write response {connection u8, result u16}.
  const std::uint8_t wr[] = {0x00, 0x81, 0x01};
  EXPECT_EQ(bgapi::parse_response(bgapi::response(4, 5, wr), 4, 5)->result, 0x0181);
  EXPECT_FALSE(bgapi::parse_response(bgapi::response(4, 5, wr), 4, 4));

  // A Myo's advertising data: flags, then the 128-bit control service UUID d5060001-...
  bgapi::ScanResponse s;
  const std::uint8_t adv[] = {0x02, 0x01, 0x06, 0x11, 0x06, 0x42, 0x48, 0x12, 0x4a, 0x7f, 0x2c, 0x48,
                              0x47, 0xb9, 0xde, 0x04, 0xa9, 0x01, 0x00, 0x06, 0xd5};
  std::copy(std::begin(adv), std::end(adv), s.adv_data.begin());
  s.data_length = sizeof adv;
  s.rssi = -60;
  s.sender = *myo::parse_mac("c8:2f:0a:1b:2c:3d");
  bgapi::Decoder d;
  const auto pk = decode_all(bytes_of(bgapi::scan_response_event(s)), d);
  ASSERT_EQ(pk.size(), 1u);
  const auto s2 = bgapi::parse_scan_response(pk[0]);
  ASSERT_TRUE(s2);
  EXPECT_EQ(s2->rssi, -60);
  EXPECT_EQ(s2->sender, s.sender);
  EXPECT_TRUE(myo::advertises_myo({s2->adv_data.data(), s2->data_length}));
  // Another device, and a truncated AD structure.
  std::uint8_t other[sizeof adv];
  std::copy(std::begin(adv), std::end(adv), other);
  other[20] = 0xd6;
  EXPECT_FALSE(myo::advertises_myo(other));
  EXPECT_FALSE(myo::advertises_myo(std::span<const std::uint8_t>(adv, 10)));
}

}  // namespace
}  // namespace avf::emg
