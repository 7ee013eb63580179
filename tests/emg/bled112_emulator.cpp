#include "bled112_emulator.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "avf/emg/myo_link.hpp"

namespace avf::emg::test {

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kPacketPeriodNs = 10 * kMs;  // 2 samples per notification, 200 Hz

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

[[noreturn]] void sys_fail(const char* what) { throw std::system_error(errno, std::generic_category(), what); }

std::uint16_t le16(const bgapi::Packet& p, std::size_t at) {
  return static_cast<std::uint16_t>(p.payload[at] | (p.payload[at + 1] << 8));
}

bgapi::ScanResponse advert(const bgapi::Address& a, bool myo) {
  bgapi::ScanResponse s;
  // Flags, then (the armband) the complete list of 128-bit UUIDs with d5060001-a904-...
  // little-endian, or (another device) the 16-bit battery service only.
  const std::uint8_t myo_adv[] = {0x02, 0x01, 0x06, 0x11, 0x07, 0x42, 0x48, 0x12, 0x4a, 0x7f, 0x2c,
                                  0x48, 0x47, 0xb9, 0xde, 0x04, 0xa9, 0x01, 0x00, 0x06, 0xd5};
  const std::uint8_t other_adv[] = {0x02, 0x01, 0x06, 0x03, 0x03, 0x0f, 0x18};
  const std::span<const std::uint8_t> adv = myo ? std::span<const std::uint8_t>(myo_adv)
                                                : std::span<const std::uint8_t>(other_adv);
  std::copy(adv.begin(), adv.end(), s.adv_data.begin());
  s.data_length = static_cast<std::uint8_t>(adv.size());
  s.rssi = myo ? -52 : -80;
  s.packet_type = 0;
  s.sender = a;
  s.address_type = 0;
  s.bond = 0xff;
  return s;
}

}  // namespace

Bled112Emulator::Bled112Emulator(EmulatorScript script) : s_(std::move(script)) {
  open_pty();
  thread_ = std::thread([this] { run(); });
}

Bled112Emulator::~Bled112Emulator() {
  stop_.store(true);
  thread_.join();
  close_pty();
  if (!s_.link_path.empty()) {
    std::error_code ec;
    std::filesystem::remove(s_.link_path, ec);
  }
}

void Bled112Emulator::open_pty() {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master_ < 0) sys_fail("posix_openpt");
  if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0) sys_fail("grantpt/unlockpt");
  char name[128];
  if (::ptsname_r(master_, name, sizeof name) != 0) sys_fail("ptsname_r");
  slave_name_ = name;
  // Keep a slave open ourselves: with none open, the master reads EIO and polls POLLHUP
  // while the bridge is between two opens. Raw mode, so nothing is echoed or mapped
  // before the bridge configures the port itself.
  slave_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_ < 0) sys_fail("open pty slave");
  termios t{};
  if (::tcgetattr(slave_, &t) != 0) sys_fail("tcgetattr");
  ::cfmakeraw(&t);
  if (::tcsetattr(slave_, TCSANOW, &t) != 0) sys_fail("tcsetattr");
  if (!s_.link_path.empty()) {
    const std::string tmp = s_.link_path + ".new";
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0) sys_fail("symlink");
    if (::rename(tmp.c_str(), s_.link_path.c_str()) != 0) sys_fail("rename");
  }
}

void Bled112Emulator::close_pty() {
  if (master_ >= 0) ::close(master_);
  if (slave_ >= 0) ::close(slave_);
  master_ = slave_ = -1;
}

std::string Bled112Emulator::port() const {
  std::lock_guard lock(mutex_);
  return s_.link_path.empty() ? slave_name_ : s_.link_path;
}

EmulatorCounts Bled112Emulator::counts() const {
  std::lock_guard lock(mutex_);
  return c_;
}

std::vector<SentPacket> Bled112Emulator::sent() const {
  std::lock_guard lock(mutex_);
  return sent_;
}

void Bled112Emulator::unplug() {
  std::lock_guard lock(mutex_);
  if (s_.link_path.empty()) throw std::logic_error("unplug() needs link_path");
  close_pty();
  // Whatever the armband had is gone with the dongle.
  scanning_ = connected_ = streaming_ = false;
  scheduled_.clear();
  rx_.reset();
  open_pty();
}

void Bled112Emulator::send(const bgapi::Packet& p) {
  const auto b = bgapi::encode(p);
  out_.insert(out_.end(), b.data.begin(), b.data.begin() + static_cast<long>(b.size));
}

void Bled112Emulator::later(std::int64_t due_ns, const bgapi::Packet& p) {
  scheduled_.push_back({due_ns, bgapi::encode(p)});
}

void Bled112Emulator::drop_connection(std::uint16_t reason) {
  connected_ = streaming_ = false;
  ++c_.disconnects_sent;
  send(bgapi::disconnected_event({0, reason}));
  disconnected_at_ns_ = steady_ns();
}

void Bled112Emulator::on_command(const bgapi::Packet& p, std::int64_t now) {
  using namespace bgapi;
  if (p.event) {
    c_.problems.push_back("an event from the host");
    return;
  }
  const std::uint8_t ok2[] = {0, 0};
  if (p.cls == cls::kConnection && p.id == 0 && p.length == 1) {  // disconnect
    ++c_.disconnect_commands;
    const std::uint8_t conn = p.payload[0];
    if (conn == 0 && connected_) {
      const std::uint8_t rsp[] = {conn, 0, 0};
      send(response(cls::kConnection, 0, rsp));
      connected_ = streaming_ = false;
      ++c_.disconnects_sent;
      later(now + 5 * kMs, disconnected_event({0, 0x0216}));  // connection terminated by local host
    } else {
      const std::uint8_t rsp[] = {conn, 0x86, 0x01};  // not connected
      send(response(cls::kConnection, 0, rsp));
    }
  } else if (p.cls == cls::kGap && p.id == 4 && p.length == 0) {  // end procedure
    const std::uint8_t wrong_state[] = {0x81, 0x01};
    send(response(cls::kGap, 4, scanning_ ? std::span<const std::uint8_t>(ok2) : wrong_state));
    scanning_ = false;
  } else if (p.cls == cls::kGap && p.id == 2 && p.length == 1) {  // discover
    if (p.payload[0] != 1) c_.problems.push_back("discover mode " + std::to_string(p.payload[0]));
    ++c_.scans;
    if (disconnected_at_ns_ >= 0) c_.rescan_delay_s = static_cast<double>(now - disconnected_at_ns_) * 1e-9;
    disconnected_at_ns_ = -1;
    scanning_ = true;
    next_advert_ns_ = now + 10 * kMs;
    send(response(cls::kGap, 2, ok2));
  } else if (p.cls == cls::kGap && p.id == 3 && p.length == 15) {  // connect direct
    Address a{};
    std::copy_n(p.payload.begin(), 6, a.begin());
    if (a != s_.mac) c_.problems.push_back("connect to another address " + myo::format_mac(a));
    if (scanning_) c_.problems.push_back("connect while scanning");
    ++c_.connects;
    const std::uint8_t rsp[] = {0, 0, 0};  // result 0, connection 0
    send(response(cls::kGap, 3, rsp));
    ConnectionStatus cs;
    cs.conn = 0;
    cs.flags = 0x05;  // connected, completed
    cs.address = a;
    cs.address_type = p.payload[6];
    cs.interval = le16(p, 7);
    cs.timeout = le16(p, 11);
    cs.latency = le16(p, 13);
    cs.bonding = 0xff;
    later(now + 20 * kMs, connection_status_event(cs));
    connected_ = true;
    never_sleep_ = mode_ = streaming_ = false;
    cccd_.fill(false);
  } else if (p.cls == cls::kAttClient && p.id == 5 && p.length >= 4) {  // attribute write
    const std::uint8_t conn = p.payload[0];
    const std::uint16_t handle = le16(p, 1);
    const std::size_t n = p.payload[3];
    if (p.length != 4 + n || !connected_ || conn != 0) {
      c_.problems.push_back("bad attribute write (length, connection)");
      const std::uint8_t rsp[] = {conn, 0x86, 0x01};
      send(response(cls::kAttClient, 5, rsp));
      return;
    }
    const std::span<const std::uint8_t> data(p.payload.data() + 4, n);
    auto is = [&](std::span<const std::uint8_t> want) { return std::equal(data.begin(), data.end(), want.begin(), want.end()); };
    if (last_completed_ns_ >= 0) {
      c_.min_write_gap_s = std::min(c_.min_write_gap_s, static_cast<double>(now - last_completed_ns_) * 1e-9);
    }
    if (handle == myo::kCommandHandle && is(myo::kNeverSleep)) {
      ++c_.never_sleep;
      never_sleep_ = true;
    } else if (handle == myo::kCommandHandle && is(myo::kSetModeRawEmg)) {
      ++c_.set_mode;
      mode_ = true;
    } else if (handle == myo::kCommandHandle && is(myo::kVibrateShort)) {
      ++c_.vibrate;
    } else if (handle == myo::kBatteryCccd && is(myo::kEnableNotifications)) {
      ++c_.battery_cccd;
    } else {
      bool known = false;
      for (std::size_t k = 0; k < 4; ++k) {
        if (handle == myo::kEmgCccds[k] && is(myo::kEnableNotifications)) {
          ++c_.emg_cccd[k];
          cccd_[k] = known = true;
        }
      }
      if (!known) c_.problems.push_back("unexpected write to handle " + std::to_string(handle));
    }
    const std::uint8_t rsp[] = {conn, 0, 0};
    send(response(cls::kAttClient, 5, rsp));
    later(now + 3 * kMs, procedure_completed_event({conn, 0, handle}));
    last_completed_ns_ = now + 3 * kMs;
    const bool all = never_sleep_ && mode_ && std::all_of(cccd_.begin(), cccd_.end(), [](bool b) { return b; });
    if (all && !streaming_) {
      streaming_ = true;
      ++c_.configured;
      if (!stream_started_) {
        stream_started_ = true;
        stream_t0_ = now + 10 * kMs;
        next_packet_ = 0;
      }
    }
  } else if (p.cls == cls::kAttClient && p.id == 4 && p.length == 3) {  // read by handle
    const std::uint8_t conn = p.payload[0];
    const std::uint8_t rsp[] = {conn, 0, 0};
    send(response(cls::kAttClient, 4, rsp));
    if (le16(p, 1) == myo::kBatteryHandle) {
      ++c_.battery_reads;
      const std::uint8_t level[] = {static_cast<std::uint8_t>(s_.battery)};
      later(now + 5 * kMs, attribute_value_event(conn, myo::kBatteryHandle, 0, level));
    }
  } else {
    c_.problems.push_back("unknown command class " + std::to_string(p.cls) + " id " + std::to_string(p.id) +
                          " length " + std::to_string(p.length));
  }
}

void Bled112Emulator::stream(std::int64_t now) {
  if (!stream_started_ || c_.stream_done || now < stream_t0_) return;
  const auto due_until = static_cast<std::uint64_t>((now - stream_t0_) / kPacketPeriodNs) + 1;
  const std::size_t n = s_.samples.size();
  if (now < stalled_until_ns_) return;
  std::size_t this_write = 0;
  while (next_packet_ < due_until) {
    const std::uint64_t p = next_packet_;
    if (auto st = s_.stall_ms_at.find(p); st != s_.stall_ms_at.end() && !stalls_done_.count(p)) {
      stalls_done_.insert(p);
      stalled_until_ns_ = stream_t0_ + static_cast<std::int64_t>(p) * kPacketPeriodNs + st->second * kMs;
      if (now < stalled_until_ns_) return;
    }
    if (s_.burst_packets_per_write > 0 && this_write == s_.burst_packets_per_write) return;
    ++this_write;
    const std::uint64_t first = 2 * p;
    if (!s_.loop && first + 1 >= n) {
      c_.stream_done = true;
      return;
    }
    ++next_packet_;
    if (connected_ && s_.disconnect_at.count(p)) drop_connection(0x0208);  // supervision timeout
    if (!(connected_ && streaming_)) {
      ++c_.packets_missed_disconnected;
      continue;
    }
    if (s_.drop_packets.count(p)) {
      ++c_.packets_dropped;
      continue;
    }
    std::array<std::uint8_t, 16> v{};
    for (std::size_t k = 0; k < 2; ++k) {
      const auto& row = s_.samples[(first + k) % n];
      for (std::size_t ch = 0; ch < kChannels; ++ch) v[k * kChannels + ch] = static_cast<std::uint8_t>(row[ch]);
    }
    send(bgapi::attribute_value_event(0, myo::kEmgHandles[p % 4], 1, v));
    sent_.push_back({p, first % n});
    ++c_.packets_sent;
  }
}

void Bled112Emulator::run() {
  std::array<std::uint8_t, 512> buf{};
  bgapi::Packet packet;
  while (!stop_.load()) {
    int fd;
    {
      std::lock_guard lock(mutex_);
      fd = master_;
    }
    pollfd pfd{fd, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, 1);
    const std::int64_t now = steady_ns();
    std::lock_guard lock(mutex_);
    if (fd != master_) continue;  // unplugged meanwhile
    if (ready > 0 && (pfd.revents & POLLIN)) {
      const ssize_t r = ::read(master_, buf.data(), buf.size());
      for (ssize_t i = 0; i < r; ++i) {
        if (rx_.push(buf[static_cast<std::size_t>(i)], packet) && !s_.mute) on_command(packet, now);
      }
    }
    if (s_.garbage_bytes_per_s > 0) {
      if (garbage_t0_ < 0) garbage_t0_ = now;
      const auto due = static_cast<std::uint64_t>(s_.garbage_bytes_per_s * static_cast<double>(now - garbage_t0_) * 1e-9);
      for (; c_.garbage_bytes_sent < due; ++c_.garbage_bytes_sent) {
        garbage_state_ ^= garbage_state_ << 13;
        garbage_state_ ^= garbage_state_ >> 17;
        garbage_state_ ^= garbage_state_ << 5;
        out_.push_back(static_cast<std::uint8_t>(garbage_state_));
      }
    }
    if (scanning_ && now >= next_advert_ns_) {
      // Another device first, then the armband, alternating every 20 ms.
      const bool myo_turn = (advert_turn_++ % 2) == 1;
      bgapi::Address other{0x55, 0x44, 0x33, 0x22, 0x11, 0x00};
      send(bgapi::scan_response_event(advert(myo_turn ? s_.mac : other, myo_turn)));
      next_advert_ns_ = now + 20 * kMs;
    }
    for (std::size_t i = 0; i < scheduled_.size();) {
      if (scheduled_[i].due_ns <= now) {
        const auto& b = scheduled_[i].bytes;
        out_.insert(out_.end(), b.data.begin(), b.data.begin() + static_cast<long>(b.size));
        scheduled_.erase(scheduled_.begin() + static_cast<long>(i));
      } else {
        ++i;
      }
    }
    stream(now);
    if (!out_.empty()) {
      // One write for everything due now. Non-blocking: if nobody reads, bytes are dropped
      // rather than the emulator hanging.
      std::size_t done = 0;
      while (done < out_.size()) {
        const ssize_t w = ::write(master_, out_.data() + done, out_.size() - done);
        if (w <= 0) break;
        done += static_cast<std::size_t>(w);
      }
      out_.clear();
    }
  }
}

}  // namespace avf::emg::test
