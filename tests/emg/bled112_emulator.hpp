// An emulated BLED112 dongle with a Myo armband behind it, on a pseudo-terminal: the
// test fixture for the myo source (MyoSerialSource in-process, avf-myo-bridge as a
// process through avf_bled112_emulator).
//
// It parses the BGAPI commands the bridge writes and answers like the dongle: responses,
// scan responses (a device without the Myo service, then the armband advertising
// d506xxxx-... with its MAC), connection status after connect_direct, a response and a
// procedure_completed per attribute write, the battery level for a read, disconnected
// events. It records what the bridge applied on each connection (never sleep, the four
// EMG CCCDs, set mode, vibrate) and how far apart the writes came, and once never sleep,
// the EMG CCCDs and the raw-EMG mode are applied it streams EMG notifications on the
// four handles in turn, 2 samples per packet, one packet per 10 ms (200 samples/s),
// from a recording.
//
// Stream time runs from the first configured connection: packet p is due at
// t0 + p * 10 ms whether or not a connection exists, so what passes while disconnected
// is lost as it would be with the armband. Packets that fall due together (the emulator
// was descheduled) are written with one write(), as a USB CDC device delivers a buffer.
#pragma once

#include <atomic>
#include <map>
#include <cstdint>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "avf/emg/bgapi.hpp"
#include "avf/emg/emg_types.hpp"

namespace avf::emg::test {

struct EmulatorScript {
  bgapi::Address mac{0x3d, 0x2c, 0x1b, 0x0a, 0x2f, 0xc8};  // c8:2f:0a:1b:2c:3d
  int battery = 87;
  std::vector<std::array<std::int8_t, kChannels>> samples;  // the recording, 2 per packet
  bool loop = false;                                        // else: stop at its end
  std::set<std::uint64_t> drop_packets;       // stream packets not sent (lost on the air)
  std::set<std::uint64_t> disconnect_at;      // stream packets at which the link drops
  // The sender stalls (the dongle or the emulator descheduled) when this packet falls due,
  // for the given milliseconds, then sends the backlog, at most `burst_packets_per_write`
  // packets per write about 1 ms apart (0: all in one write), so that reads can end
  // inside the burst.
  std::map<std::uint64_t, int> stall_ms_at;
  std::size_t burst_packets_per_write = 0;
  std::string link_path;                      // "": none; else a symlink to the pty
  // Line noise (a wrong device on the port, a wrong baud rate): random bytes at this rate
  // between the answers; with `mute` the emulator answers nothing at all (not a BLED112).
  double garbage_bytes_per_s = 0;
  bool mute = false;
};

// One sent EMG packet: stream packet index and the recording's first sample index.
struct SentPacket {
  std::uint64_t packet = 0;
  std::uint64_t first_sample = 0;
};

struct EmulatorCounts {
  int disconnect_commands = 0, scans = 0, connects = 0, disconnects_sent = 0;
  int never_sleep = 0, set_mode = 0, vibrate = 0, battery_cccd = 0, battery_reads = 0;
  std::array<int, 4> emg_cccd{};
  int configured = 0;        // connections on which never sleep, 4 CCCDs and mode were applied
  double min_write_gap_s = 1e9;  // shortest time from a procedure_completed to the next write
  std::uint64_t packets_sent = 0, packets_dropped = 0, packets_missed_disconnected = 0;
  double rescan_delay_s = -1;  // from the last disconnected event to the next discover
  bool stream_done = false;  // the recording has been played to its end
  std::vector<std::string> problems;  // unexpected or malformed commands
  std::uint64_t garbage_bytes_sent = 0;
};

class Bled112Emulator {
 public:
  explicit Bled112Emulator(EmulatorScript script);  // opens the pty, starts the thread
  ~Bled112Emulator();
  Bled112Emulator(const Bled112Emulator&) = delete;
  Bled112Emulator& operator=(const Bled112Emulator&) = delete;

  // The pty's slave device (or link_path if set): what the bridge opens.
  std::string port() const;
  EmulatorCounts counts() const;
  std::vector<SentPacket> sent() const;
  // The dongle is unplugged: the pty closes (the bridge reads EIO) and a new one is
  // created; link_path then points to it. Precondition: link_path set.
  void unplug();

 private:
  struct Scheduled {
    std::int64_t due_ns;
    bgapi::Bytes bytes;
  };
  void open_pty();
  void close_pty();
  void run();
  void on_command(const bgapi::Packet& p, std::int64_t now);
  void send(const bgapi::Packet& p);
  void later(std::int64_t due_ns, const bgapi::Packet& p);
  void stream(std::int64_t now);
  void drop_connection(std::uint16_t reason);

  EmulatorScript s_;
  int master_ = -1, slave_ = -1;
  std::string slave_name_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex mutex_;  // guards everything below and the fds
  bgapi::Decoder rx_;
  std::vector<Scheduled> scheduled_;
  std::vector<std::uint8_t> out_;  // bytes to write in this turn
  EmulatorCounts c_;
  std::vector<SentPacket> sent_;
  bool scanning_ = false, connected_ = false;
  std::int64_t next_advert_ns_ = 0;
  int advert_turn_ = 0;
  // What this connection has applied.
  bool never_sleep_ = false, mode_ = false;
  std::array<bool, 4> cccd_{};
  bool streaming_ = false, stream_started_ = false;
  std::int64_t stream_t0_ = 0;
  std::uint64_t next_packet_ = 0;
  std::int64_t stalled_until_ns_ = -1;
  std::set<std::uint64_t> stalls_done_;
  std::int64_t last_completed_ns_ = -1;
  std::int64_t disconnected_at_ns_ = -1;
  std::int64_t garbage_t0_ = -1;
  std::uint32_t garbage_state_ = 2463534242u;  // xorshift32
};

}  // namespace avf::emg::test
