// BGAPI, the binary protocol of the Silicon Labs (Bluegiga) BLED112 USB dongle, as far
// as a Myo client needs it. Pure encoding and decoding, no I/O, no allocation.
//
// Framing: a 4-byte header and a payload.
//   byte 0  bit 7: message type (0 command/response, 1 event); bits 6..3: technology
//           (0 = Bluetooth Smart); bits 2..0: bits 10..8 of the payload length
//   byte 1  bits 7..0 of the payload length
//   byte 2  class, byte 3  command/event id
// Multi-byte fields are little-endian; Bluetooth addresses are sent least significant
// byte first (the reverse of "aa:bb:cc:dd:ee:ff").
//
// Messages used (class, id):
//   cmd  gap_discover        6 2  {mode u8}                       rsp {result u16}
//   cmd  gap_end_procedure   6 4  {}                              rsp {result u16}
//   cmd  gap_connect_direct  6 3  {addr[6], addr_type u8, interval_min u16, interval_max u16,
//                                  timeout u16, latency u16}      rsp {result u16, conn u8}
//   cmd  connection_disconnect 3 0 {conn u8}                      rsp {conn u8, result u16}
//   cmd  attclient_attribute_write 4 5 {conn u8, handle u16, len u8, data}
//                                                                 rsp {conn u8, result u16}
//   cmd  attclient_read_by_handle 4 4 {conn u8, handle u16}       rsp {conn u8, result u16}
//   evt  gap_scan_response   6 0  {rssi i8, packet_type u8, sender[6], addr_type u8, bond u8,
//                                  len u8, data}
//   evt  connection_status   3 0  {conn u8, flags u8, addr[6], addr_type u8, interval u16,
//                                  timeout u16, latency u16, bonding u8}
//   evt  connection_disconnected 3 4 {conn u8, reason u16}
//   evt  attclient_procedure_completed 4 1 {conn u8, result u16, handle u16}
//   evt  attclient_attribute_value 4 5 {conn u8, handle u16, type u8, len u8, value}
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace avf::emg::bgapi {

// Largest payload accepted (BGAPI allows 2047; Bluetooth Smart messages of the BLED112
// stay far below). A longer packet is skipped and counted by the decoder.
inline constexpr std::size_t kMaxPayload = 255;
inline constexpr std::size_t kHeaderSize = 4;
inline constexpr std::size_t kMaxPacket = kHeaderSize + kMaxPayload;

using Address = std::array<std::uint8_t, 6>;  // as on the wire: least significant byte first

struct Packet {
  bool event = false;
  std::uint8_t cls = 0;
  std::uint8_t id = 0;
  std::uint16_t length = 0;
  std::array<std::uint8_t, kMaxPayload> payload{};

  std::span<const std::uint8_t> data() const { return {payload.data(), length}; }
  bool is(bool evt, std::uint8_t c, std::uint8_t i) const { return event == evt && cls == c && id == i; }
};

// Serialised bytes of one packet.
struct Bytes {
  std::array<std::uint8_t, kMaxPacket> data{};
  std::size_t size = 0;
  std::span<const std::uint8_t> view() const { return {data.data(), size}; }
};

namespace cls {
inline constexpr std::uint8_t kSystem = 0, kConnection = 3, kAttClient = 4, kGap = 6;
}

// Header + payload. Precondition: p.length <= kMaxPayload.
Bytes encode(const Packet& p);

// Streaming decoder: feed bytes as the serial port delivers them, complete packets come
// out. A header whose technology bits are not 0 is not a packet start: the decoder drops
// one byte and looks again (resynchronisation), counting the dropped bytes.
class Decoder {
 public:
  // Consumes one byte; returns true when `out` holds a complete packet.
  bool push(std::uint8_t byte, Packet& out) noexcept;
  // Drops a partial packet (call after a silence longer than a packet takes).
  void reset() noexcept { have_ = 0; }
  bool idle() const { return have_ == 0; }
  std::uint64_t dropped_bytes() const { return dropped_; }        // resynchronisation
  std::uint64_t oversize_packets() const { return oversize_; }
  // Every byte that went into no packet: dropped while resynchronising, plus the header
  // and payload bytes of oversize packets (garbage on the port shows here first).
  std::uint64_t discarded_bytes() const { return dropped_ + kHeaderSize * oversize_ + skipped_; }

 private:
  std::array<std::uint8_t, kHeaderSize> header_{};
  std::size_t have_ = 0;          // bytes of the current packet so far
  std::size_t expected_ = 0;      // its payload length
  std::size_t skip_ = 0;          // payload bytes of an oversize packet still to skip
  Packet building_{};
  std::uint64_t dropped_ = 0, oversize_ = 0, skipped_ = 0;
};

// True for the events a Myo client uses (the parse_* below); a packet that is one of them
// but fails its parse_* is malformed, any other event is ignored.
bool used_event(const Packet& p) noexcept;

// Commands.
Packet gap_discover(std::uint8_t mode);  // mode 1: generic discovery
Packet gap_end_procedure();
Packet gap_connect_direct(const Address& a, std::uint8_t addr_type, std::uint16_t interval_min,
                          std::uint16_t interval_max, std::uint16_t timeout, std::uint16_t latency);
Packet connection_disconnect(std::uint8_t conn);
// Precondition: data.size() <= kMaxPayload - 4.
Packet attribute_write(std::uint8_t conn, std::uint16_t handle, std::span<const std::uint8_t> data);
Packet read_by_handle(std::uint8_t conn, std::uint16_t handle);

// Events the client reacts to. parse_* return nullopt if `p` is not that message or is
// too short for it.
struct ScanResponse {
  std::int8_t rssi = 0;
  std::uint8_t packet_type = 0;
  Address sender{};
  std::uint8_t address_type = 0;
  std::uint8_t bond = 0;
  std::uint8_t data_length = 0;
  std::array<std::uint8_t, 64> adv_data{};  // advertising / scan response data (<= 31 in BLE 4)
};
struct ConnectionStatus {
  std::uint8_t conn = 0;
  std::uint8_t flags = 0;  // bit 0: connected, 1: encrypted, 2: completed, 3: parameters changed
  Address address{};
  std::uint8_t address_type = 0;
  std::uint16_t interval = 0, timeout = 0, latency = 0;
  std::uint8_t bonding = 0;
  bool connected() const { return (flags & 0x01) != 0; }
};
struct Disconnected {
  std::uint8_t conn = 0;
  std::uint16_t reason = 0;
};
struct ProcedureCompleted {
  std::uint8_t conn = 0;
  std::uint16_t result = 0;
  std::uint16_t handle = 0;
};
struct AttributeValue {
  std::uint8_t conn = 0;
  std::uint16_t handle = 0;
  std::uint8_t type = 0;  // 1: notification, 2: indication, 0: read response
  std::uint8_t length = 0;
  std::array<std::uint8_t, 32> value{};  // Myo EMG: 16 bytes
};
// Responses carrying a result (and maybe a connection handle).
struct Response {
  std::uint16_t result = 0;  // 0: success
  std::uint8_t conn = 0;
};

std::optional<ScanResponse> parse_scan_response(const Packet& p);
std::optional<ConnectionStatus> parse_connection_status(const Packet& p);
std::optional<Disconnected> parse_disconnected(const Packet& p);
std::optional<ProcedureCompleted> parse_procedure_completed(const Packet& p);
std::optional<AttributeValue> parse_attribute_value(const Packet& p);
// The response to a command (cls, id), nullopt otherwise. Shapes differ per command.
std::optional<Response> parse_response(const Packet& p, std::uint8_t cls, std::uint8_t id);

// Event builders, for the emulated dongle in the tests.
Packet scan_response_event(const ScanResponse& s);
Packet connection_status_event(const ConnectionStatus& s);
Packet disconnected_event(const Disconnected& d);
Packet procedure_completed_event(const ProcedureCompleted& e);
Packet attribute_value_event(std::uint8_t conn, std::uint16_t handle, std::uint8_t type,
                             std::span<const std::uint8_t> value);
Packet response(std::uint8_t cls, std::uint8_t id, std::span<const std::uint8_t> payload);

}  // namespace avf::emg::bgapi
