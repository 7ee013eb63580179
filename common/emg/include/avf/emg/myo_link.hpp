// The Myo armband behind a BLED112 dongle: protocol facts, the decoding of EMG
// notifications, and the connection state machine. Pure: the shell (myo-bridge) owns the
// serial port and a thread, feeds received bytes in, writes out what the link asks for,
// and polls frames; every step is driven by decoded events and the clock it passes in.
//
// Facts used (Thalmic's open myohw.h and the open-source BLED112 clients):
//   GATT base UUID d506XXXX-a904-deb9-4748-2c7f4a124842; over the BLED112 the handles are
//   command 0x19, battery level 0x11 (CCCD 0x12), firmware 0x17, EMG0..3 values 0x2b,
//   0x2e, 0x31, 0x34 with CCCDs 0x2c, 0x2f, 0x32, 0x35.
//   Commands to 0x19 are [cmd, payload length, payload...]: set mode raw EMG, no IMU,
//   no classifier 01 03 03 00 00; never sleep 09 01 01; vibrate short 03 01 01.
//   Notifications are enabled by writing 01 00 to a CCCD.
//   An EMG notification holds two samples of 8 x int8, 5 ms apart; the four
//   characteristics take turns (0, 1, 2, 3, 0, ...), 200 samples/s in all; there is no
//   timestamp or counter in the packet.
//   The armband forgets its EMG mode on disconnect; writes sent too fast get lost.
//
// Connection sequence (docs/emg.md, "Myo over BLED112"):
//   kResetting        disconnect 0, 1, 2 (a dongle keeps up to 3 connections)
//   kStartingScan     end any procedure, gap_discover(generic)
//   kScanning         first scan response advertising the Myo service (or the given MAC)
//   kStoppingScan     gap_end_procedure
//   kConnecting       gap_connect_direct -> response with the connection handle
//   kAwaitingConnection  connection_status event with the connected flag
//   kConfiguring      paced writes, each waiting for its procedure_completed:
//                     never sleep, the four EMG CCCDs, battery CCCD, set mode, [vibrate]
//   kStreaming        EMG notifications -> frames; battery notifications -> status
//   kBackoff          after a disconnect or a failure: wait, doubling up to a maximum,
//                     then scan again (same armband once one was chosen) and re-apply
//                     the whole configuration.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "avf/emg/bgapi.hpp"
#include "avf/emg/emg_source.hpp"

namespace avf::emg::myo {

inline constexpr std::uint16_t kCommandHandle = 0x19;
inline constexpr std::uint16_t kBatteryHandle = 0x11;
inline constexpr std::uint16_t kBatteryCccd = 0x12;
inline constexpr std::uint16_t kFirmwareHandle = 0x17;
inline constexpr std::array<std::uint16_t, 4> kEmgHandles{0x2b, 0x2e, 0x31, 0x34};
inline constexpr std::array<std::uint16_t, 4> kEmgCccds{0x2c, 0x2f, 0x32, 0x35};
inline constexpr std::array<std::uint8_t, 5> kSetModeRawEmg{0x01, 0x03, 0x03, 0x00, 0x00};
inline constexpr std::array<std::uint8_t, 3> kNeverSleep{0x09, 0x01, 0x01};
inline constexpr std::array<std::uint8_t, 3> kVibrateShort{0x03, 0x01, 0x01};
inline constexpr std::array<std::uint8_t, 2> kEnableNotifications{0x01, 0x00};
// d506XXXX-a904-deb9-4748-2c7f4a124842 as it appears in advertising data (little-endian):
// bytes 0..11 and 14..15 fixed, 12..13 the 16-bit short UUID.
inline constexpr std::array<std::uint8_t, 12> kUuidTail{0x42, 0x48, 0x12, 0x4a, 0x7f, 0x2c,
                                                        0x48, 0x47, 0xb9, 0xde, 0x04, 0xa9};
inline constexpr std::array<std::uint8_t, 2> kUuidHead{0x06, 0xd5};

// True if advertising data lists a 128-bit service UUID of the Myo family (AD types 0x06
// or 0x07). Malformed AD structures end the search.
bool advertises_myo(std::span<const std::uint8_t> adv_data);
// "aa:bb:cc:dd:ee:ff" (case-insensitive) -> wire order; nullopt if malformed.
std::optional<bgapi::Address> parse_mac(std::string_view text);
std::string format_mac(const bgapi::Address& wire);

// Turns EMG notifications into frames of two samples with reconstructed times.
//   Order: the characteristic index must advance by one (mod 4) per packet; a jump of r
//   means r packets (2r samples) were lost.
//   Whole rotations (4 packets) are invisible to that; the arrival time resolves them:
//   a packet later than predicted by 4 or more packet periods (rounded: 35 ms or more)
//   beyond what the rotation explains adds whole rotations.
//   A late packet may also be the head of a catch-up burst: a sender that stalled sends
//   its backlog at once, and a read can end inside it (or the sender pauses again in the
//   middle of it, on a loaded machine). So a late packet is held, with every packet
//   after it, until one of them, its arrival known, is in step again (less than 4 packet
//   periods late against the index it has if nothing was lost): the lateness was a
//   backlog draining, and the held packets are released with no lost rotation. If none
//   is in step within kHoldWindowMs of the first, the rotations are lost for real: the
//   smallest lateness of the held packets gives them, they are placed before the first
//   held packet (arrival times cannot say where inside a stall they went; a held
//   packet's index may be ahead of its true one by at most what was lost, never behind),
//   and the packets are released in order. At most kMaxHeld packets are held: a longer
//   catch-up releases them with no lost rotation and goes on with the rest. A stream in
//   step is never held; a real loss of a whole rotation delays the frames after it by
//   kHoldWindowMs.
//   Times: sample k is at origin + k * 5 ms. The origin is set from the first packet
//   (its second sample at its arrival) and follows the host clock slowly: an early
//   arrival pulls it earlier by at most 1 ms per packet, lateness pushes it later by
//   1/1000 of the lateness, so times stay monotonic and 5 ms apart.
class EmgNotificationDecoder {
 public:
  static constexpr std::size_t kMaxHeld = 64;
  static constexpr std::int64_t kHoldWindowMs = 300;

  // Forgets the stream: the next packet starts a new origin. Indexes continue; after a
  // reconnect the samples missed while disconnected are estimated from the clock. Held
  // packets are released first, with no lost rotation (nothing showed one).
  void restart() noexcept;
  void reset() noexcept;
  // handle: one of kEmgHandles; value: 16 bytes. Returns false if the packet is not an
  // EMG notification of the expected size. `arrival_known`: the packet is the last of its
  // read (the others waited in a buffer, their arrival time is unknown). The frames it
  // completes come out of pop(), in stream order.
  bool decode(std::uint16_t handle, std::span<const std::uint8_t> value, std::int64_t now_ns,
              bool arrival_known = true) noexcept;
  // Releases held packets once kHoldWindowMs has passed since the first of them.
  void tick(std::int64_t now_ns) noexcept;
  bool pop(EmgFrame& out) noexcept;
  std::uint64_t packets() const { return packets_; }
  std::uint64_t lost_packets() const { return lost_packets_; }
  // Samples lost: 2 per lost packet, and after a reconnection the clock's estimate
  // (which may be odd).
  std::uint64_t lost_samples() const { return lost_samples_; }
  std::uint64_t samples() const { return next_index_; }
  // Frames pop() never took before the ready queue was full.
  std::uint64_t frames_dropped() const { return frames_dropped_; }

 private:
  struct Held {
    std::array<std::uint8_t, 2 * kChannels> value{};
    std::int64_t now_ns = 0;
    int skipped = 0;                // packets lost in the rotation just before it
    bool arrival_known = false;
  };
  void release(std::int64_t rotations) noexcept;
  void release_after_window() noexcept;
  // One frame of `value` at next_index_ (the caller has added the lost samples before it).
  void emit(std::span<const std::uint8_t> value, std::int64_t now_ns, std::uint32_t lost_samples, bool gap,
            bool follow_clock) noexcept;

  bool have_stream_ = false, ever_ = false;
  int last_char_ = -1;
  std::int64_t origin_ns_ = 0;
  std::uint64_t next_index_ = 0, packets_ = 0, lost_packets_ = 0, lost_samples_ = 0, seq_ = 0;
  std::array<Held, kMaxHeld> held_{};
  std::size_t held_count_ = 0;
  std::uint64_t held_samples_ = 0;  // samples of the held packets and their rotation skips
  std::int64_t min_late_ = 0;       // smallest lateness of the held packets with a known arrival
  // Decoded frames until pop(): room for three whole releases of held packets (1.9 s of
  // stream); a fuller queue drops its oldest, counted.
  struct Ready {
    std::int64_t stamp_ns = 0;
    std::uint64_t seq = 0;
    std::uint32_t flags = 0, lost_samples = 0;
    std::array<EmgSample, 2> samples{};
  };
  std::array<Ready, 3 * kMaxHeld> ready_{};
  std::size_t ready_head_ = 0, ready_count_ = 0;
  std::uint64_t frames_dropped_ = 0;
};

struct MyoLinkParams {
  std::optional<bgapi::Address> mac;    // pick this armband; none: the first Myo seen
  std::uint16_t interval_min = 6;       // connection interval [1.25 ms] (7.5 ms)
  std::uint16_t interval_max = 6;
  std::uint16_t supervision_timeout = 64;  // [10 ms]
  std::uint16_t latency = 0;            // slave latency [intervals]
  double write_pace_s = 0.05;           // gap between configuration writes [s]
  double response_timeout_s = 1.0;      // for a response or a procedure_completed [s]
  int write_retries = 2;                // before giving up the connection
  double scan_timeout_s = 10.0;         // restart discovery after this long [s]
  double connect_timeout_s = 5.0;       // for the connection status after connect [s]
  double stream_timeout_s = 2.0;        // no EMG this long while streaming: reconnect [s]
  double backoff_initial_s = 0.5;
  double backoff_max_s = 8.0;
  double backoff_reset_after_s = 10.0;  // streaming this long resets the backoff [s]
  bool vibrate_on_connect = true;
};

enum class LinkState {
  kIdle, kResetting, kStartingScan, kScanning, kStoppingScan, kConnecting,
  kAwaitingConnection, kConfiguring, kStreaming, kBackoff
};
const char* to_string(LinkState s);

class MyoLink final : public EmgSource {
 public:
  // Throws std::invalid_argument on bad params.
  void configure(const MyoLinkParams& p);
  // Begins the sequence at `now_ns` (disconnect 0..2 first).
  void start(std::int64_t now_ns);

  // Bytes received from the dongle (one read of the serial port); complete packets are
  // handled at once. Only the last packet of a read counts as having arrived at now_ns
  // (EmgNotificationDecoder: the others were buffered).
  void feed(std::span<const std::uint8_t> bytes, std::int64_t now_ns) noexcept;
  // The serial port went away (unplugged dongle): forgets the connection, the pending
  // writes and any partial packet, and waits idle; start() again once the port is back
  // (the whole sequence, since the dongle may have been reset). Counts as a reconnect
  // when the stream comes back, and the samples missed meanwhile as lost.
  void transport_lost(std::int64_t now_ns) noexcept;
  // One decoded packet (what feed() calls; tests may call it directly).
  void handle(const bgapi::Packet& p, std::int64_t now_ns) noexcept;
  // Timeouts, pacing, backoff. feed() and poll() call it too.
  void tick(std::int64_t now_ns) noexcept;
  // The next packet to write to the serial port, in order.
  bool pop_tx(bgapi::Bytes& out) noexcept;

  bool poll(std::int64_t now_ns, EmgFrame& out) override;
  EmgSourceStatus status() const override;
  SourceKind kind() const override { return SourceKind::kMyo; }

  LinkState state() const { return state_; }
  std::optional<bgapi::Address> device() const { return target_; }
  std::uint8_t connection() const { return conn_; }
  double current_backoff_s() const { return backoff_s_; }
  std::uint64_t frames_overflowed() const { return decoder_.frames_dropped(); }
  // What the dongle sent that was of no use, since configure(): garbage on the port (a
  // wrong device or baud rate) shows as discarded bytes and malformed packets (also in
  // status()); ignored packets are well formed but not for us (other events, responses
  // to no pending command).
  struct RxCounters {
    std::uint64_t bytes_discarded = 0;   // bgapi::Decoder::discarded_bytes()
    std::uint64_t packets_malformed = 0; // a used event or an awaited response too short to parse
    std::uint64_t packets_ignored = 0;
  };
  RxCounters rx_counters() const { return {rx_.discarded_bytes(), malformed_packets_, ignored_packets_}; }

 private:
  struct Write {
    std::uint16_t handle = 0;
    std::array<std::uint8_t, 8> data{};
    std::uint8_t size = 0;
  };
  void send(const bgapi::Packet& p, std::int64_t now_ns, bool await_response);
  void on_response(std::optional<bgapi::Response> r, std::int64_t now_ns);
  void start_scan(std::int64_t now_ns);
  void begin_configuration(std::int64_t now_ns);
  void send_write(std::int64_t now_ns);
  void fail(std::int64_t now_ns, bool disconnect);
  static std::int64_t ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

  MyoLinkParams p_;
  LinkState state_ = LinkState::kIdle;
  bgapi::Decoder rx_;
  bgapi::Packet rx_packet_;
  bool arrival_known_ = true;  // the packet being handled is the last of its read
  // Outgoing packets (ring).
  std::array<bgapi::Bytes, 16> tx_{};
  std::size_t tx_head_ = 0, tx_count_ = 0;
  // The command awaiting its response.
  bool awaiting_ = false;
  std::uint8_t await_cls_ = 0, await_id_ = 0;
  std::int64_t await_deadline_ = 0;
  std::int64_t state_deadline_ = 0;
  int reset_conn_ = 0, start_phase_ = 0;
  std::optional<bgapi::Address> target_;
  std::uint8_t target_type_ = 0;
  std::uint8_t conn_ = 0;
  bool connected_ = false;
  // Configuration writes.
  std::array<Write, 10> writes_{};
  std::size_t write_count_ = 0, write_next_ = 0;
  bool write_in_flight_ = false, write_rsp_ok_ = false;
  int write_attempts_ = 0;
  std::int64_t next_write_at_ = 0;
  // Streaming.
  EmgNotificationDecoder decoder_;
  std::int64_t last_emg_ns_ = 0, streaming_since_ns_ = 0;
  std::uint64_t malformed_packets_ = 0, ignored_packets_ = 0;
  // Backoff and status.
  double backoff_s_ = 0.5;
  std::int64_t backoff_until_ = 0;
  bool ever_streamed_ = false;
  std::uint32_t reconnects_ = 0;
  int battery_ = -1;
  std::int64_t rate_window_start_ = 0;
  std::uint64_t rate_window_packets_ = 0;  // decoder_.packets() at rate_window_start_
  double measured_rate_hz_ = 0;
};

}  // namespace avf::emg::myo
