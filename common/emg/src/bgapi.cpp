#include "avf/emg/bgapi.hpp"

#include <algorithm>
#include <cassert>

namespace avf::emg::bgapi {

namespace {

constexpr std::uint8_t kHighestClass = 8;  // BGAPI classes 0 (system) .. 8 (test)

struct Writer {
  Packet p;
  Writer(bool event, std::uint8_t c, std::uint8_t i) {
    p.event = event;
    p.cls = c;
    p.id = i;
  }
  Writer& u8(std::uint8_t v) {
    assert(p.length < kMaxPayload);
    p.payload[p.length++] = v;
    return *this;
  }
  Writer& u16(std::uint16_t v) { return u8(static_cast<std::uint8_t>(v & 0xFF)).u8(static_cast<std::uint8_t>(v >> 8)); }
  Writer& bytes(std::span<const std::uint8_t> b) {
    for (auto v : b) u8(v);
    return *this;
  }
};

std::uint16_t le16(const Packet& p, std::size_t at) {
  return static_cast<std::uint16_t>(p.payload[at] | (p.payload[at + 1] << 8));
}

}  // namespace

Bytes encode(const Packet& p) {
  assert(p.length <= kMaxPayload);
  Bytes b;
  // Byte 0: type bit, technology 0 (Bluetooth Smart), length bits 10..8.
  b.data[0] = static_cast<std::uint8_t>((p.event ? 0x80 : 0x00) | ((p.length >> 8) & 0x07));
  b.data[1] = static_cast<std::uint8_t>(p.length & 0xFF);
  b.data[2] = p.cls;
  b.data[3] = p.id;
  std::copy_n(p.payload.begin(), p.length, b.data.begin() + kHeaderSize);
  b.size = kHeaderSize + p.length;
  return b;
}

bool Decoder::push(std::uint8_t byte, Packet& out) noexcept {
  if (skip_ > 0) {
    --skip_;
    ++skipped_;
    return false;
  }
  if (have_ < kHeaderSize) {
    header_[have_++] = byte;
    // Resynchronise: while what we hold cannot start a header, drop its first byte.
    auto valid = [this] {
      if (have_ >= 1 && (header_[0] & 0x78) != 0) return false;
      if (have_ >= 3 && header_[2] > kHighestClass) return false;
      return true;
    };
    while (have_ > 0 && !valid()) {
      std::copy(header_.begin() + 1, header_.begin() + static_cast<long>(have_), header_.begin());
      --have_;
      ++dropped_;
    }
    if (have_ < kHeaderSize) return false;
    expected_ = static_cast<std::size_t>(((header_[0] & 0x07) << 8) | header_[1]);
    building_.event = (header_[0] & 0x80) != 0;
    building_.cls = header_[2];
    building_.id = header_[3];
    building_.length = static_cast<std::uint16_t>(expected_);
    if (expected_ > kMaxPayload) {
      ++oversize_;
      skip_ = expected_;
      have_ = 0;
      return false;
    }
    if (expected_ > 0) return false;
  } else {
    building_.payload[have_ - kHeaderSize] = byte;
    ++have_;
    if (have_ < kHeaderSize + expected_) return false;
  }
  out = building_;
  have_ = 0;
  return true;
}

bool used_event(const Packet& p) noexcept {
  return p.is(true, cls::kGap, 0) || p.is(true, cls::kConnection, 0) || p.is(true, cls::kConnection, 4) ||
         p.is(true, cls::kAttClient, 1) || p.is(true, cls::kAttClient, 5);
}

Packet gap_discover(std::uint8_t mode) { return Writer(false, cls::kGap, 2).u8(mode).p; }
Packet gap_end_procedure() { return Writer(false, cls::kGap, 4).p; }
Packet gap_connect_direct(const Address& a, std::uint8_t addr_type, std::uint16_t interval_min,
                          std::uint16_t interval_max, std::uint16_t timeout, std::uint16_t latency) {
  return Writer(false, cls::kGap, 3)
      .bytes(a)
      .u8(addr_type)
      .u16(interval_min)
      .u16(interval_max)
      .u16(timeout)
      .u16(latency)
      .p;
}
Packet connection_disconnect(std::uint8_t conn) { return Writer(false, cls::kConnection, 0).u8(conn).p; }
Packet attribute_write(std::uint8_t conn, std::uint16_t handle, std::span<const std::uint8_t> data) {
  assert(data.size() <= kMaxPayload - 4);
  return Writer(false, cls::kAttClient, 5)
      .u8(conn)
      .u16(handle)
      .u8(static_cast<std::uint8_t>(data.size()))
      .bytes(data)
      .p;
}
Packet read_by_handle(std::uint8_t conn, std::uint16_t handle) {
  return Writer(false, cls::kAttClient, 4).u8(conn).u16(handle).p;
}

std::optional<ScanResponse> parse_scan_response(const Packet& p) {
  if (!p.is(true, cls::kGap, 0) || p.length < 11) return std::nullopt;
  ScanResponse s;
  s.rssi = static_cast<std::int8_t>(p.payload[0]);
  s.packet_type = p.payload[1];
  std::copy_n(p.payload.begin() + 2, 6, s.sender.begin());
  s.address_type = p.payload[8];
  s.bond = p.payload[9];
  const std::size_t n = p.payload[10];
  if (p.length < 11 + n || n > s.adv_data.size()) return std::nullopt;
  s.data_length = static_cast<std::uint8_t>(n);
  std::copy_n(p.payload.begin() + 11, n, s.adv_data.begin());
  return s;
}

std::optional<ConnectionStatus> parse_connection_status(const Packet& p) {
  if (!p.is(true, cls::kConnection, 0) || p.length < 16) return std::nullopt;
  ConnectionStatus s;
  s.conn = p.payload[0];
  s.flags = p.payload[1];
  std::copy_n(p.payload.begin() + 2, 6, s.address.begin());
  s.address_type = p.payload[8];
  s.interval = le16(p, 9);
  s.timeout = le16(p, 11);
  s.latency = le16(p, 13);
  s.bonding = p.payload[15];
  return s;
}

std::optional<Disconnected> parse_disconnected(const Packet& p) {
  if (!p.is(true, cls::kConnection, 4) || p.length < 3) return std::nullopt;
  return Disconnected{p.payload[0], le16(p, 1)};
}

std::optional<ProcedureCompleted> parse_procedure_completed(const Packet& p) {
  if (!p.is(true, cls::kAttClient, 1) || p.length < 5) return std::nullopt;
  return ProcedureCompleted{p.payload[0], le16(p, 1), le16(p, 3)};
}

std::optional<AttributeValue> parse_attribute_value(const Packet& p) {
  if (!p.is(true, cls::kAttClient, 5) || p.length < 5) return std::nullopt;
  AttributeValue v;
  v.conn = p.payload[0];
  v.handle = le16(p, 1);
  v.type = p.payload[3];
  const std::size_t n = p.payload[4];
  if (p.length < 5 + n || n > v.value.size()) return std::nullopt;
  v.length = static_cast<std::uint8_t>(n);
  std::copy_n(p.payload.begin() + 5, n, v.value.begin());
  return v;
}

std::optional<Response> parse_response(const Packet& p, std::uint8_t c, std::uint8_t i) {
  if (!p.is(false, c, i)) return std::nullopt;
  // {conn u8, result u16}: disconnect, attribute write, read by handle.
  const bool conn_first = (c == cls::kConnection && i == 0) || c == cls::kAttClient;
  if (conn_first) {
    if (p.length < 3) return std::nullopt;
    return Response{le16(p, 1), p.payload[0]};
  }
  if (p.length < 2) return std::nullopt;
  Response r{le16(p, 0), 0};
  if (c == cls::kGap && i == 3 && p.length >= 3) r.conn = p.payload[2];  // connect_direct
  return r;
}

Packet scan_response_event(const ScanResponse& s) {
  return Writer(true, cls::kGap, 0)
      .u8(static_cast<std::uint8_t>(s.rssi))
      .u8(s.packet_type)
      .bytes(s.sender)
      .u8(s.address_type)
      .u8(s.bond)
      .u8(s.data_length)
      .bytes({s.adv_data.data(), s.data_length})
      .p;
}
Packet connection_status_event(const ConnectionStatus& s) {
  return Writer(true, cls::kConnection, 0)
      .u8(s.conn)
      .u8(s.flags)
      .bytes(s.address)
      .u8(s.address_type)
      .u16(s.interval)
      .u16(s.timeout)
      .u16(s.latency)
      .u8(s.bonding)
      .p;
}
Packet disconnected_event(const Disconnected& d) {
  return Writer(true, cls::kConnection, 4).u8(d.conn).u16(d.reason).p;
}
Packet procedure_completed_event(const ProcedureCompleted& e) {
  return Writer(true, cls::kAttClient, 1).u8(e.conn).u16(e.result).u16(e.handle).p;
}
Packet attribute_value_event(std::uint8_t conn, std::uint16_t handle, std::uint8_t type,
                             std::span<const std::uint8_t> value) {
  return Writer(true, cls::kAttClient, 5)
      .u8(conn)
      .u16(handle)
      .u8(type)
      .u8(static_cast<std::uint8_t>(value.size()))
      .bytes(value)
      .p;
}
Packet response(std::uint8_t c, std::uint8_t i, std::span<const std::uint8_t> payload) {
  return Writer(false, c, i).bytes(payload).p;
}

}  // namespace avf::emg::bgapi
