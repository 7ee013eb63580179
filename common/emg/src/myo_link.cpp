#include "avf/emg/myo_link.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace avf::emg::myo {

namespace {

constexpr std::int64_t kPeriod = kMyoSamplePeriodNs;  // 5 ms between samples
constexpr std::int64_t kPacketPeriod = 2 * kPeriod;   // 10 ms between notifications
// How long a late packet and those after it are held before their lateness counts as loss.
constexpr std::int64_t kHoldWindow = EmgNotificationDecoder::kHoldWindowMs * 1'000'000;

bool uuid_matches(std::span<const std::uint8_t> u) {
  return u.size() == 16 && std::equal(kUuidTail.begin(), kUuidTail.end(), u.begin()) &&
         u[14] == kUuidHead[0] && u[15] == kUuidHead[1];
}

}  // namespace

bool advertises_myo(std::span<const std::uint8_t> adv) {
  // AD structures: [length][type][length-1 bytes of data].
  std::size_t i = 0;
  while (i < adv.size()) {
    const std::size_t len = adv[i];
    if (len == 0 || i + 1 + len > adv.size()) break;
    const std::uint8_t type = adv[i + 1];
    if (type == 0x06 || type == 0x07) {  // incomplete / complete list of 128-bit UUIDs
      for (std::size_t u = i + 2; u + 16 <= i + 1 + len; u += 16) {
        if (uuid_matches(adv.subspan(u, 16))) return true;
      }
    }
    i += 1 + len;
  }
  return false;
}

std::optional<bgapi::Address> parse_mac(std::string_view text) {
  if (text.size() != 17) return std::nullopt;
  bgapi::Address a{};
  for (std::size_t k = 0; k < 6; ++k) {
    if (k > 0 && text[k * 3 - 1] != ':') return std::nullopt;
    int v = 0;
    for (std::size_t j = 0; j < 2; ++j) {
      const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(text[k * 3 + j])));
      int d = -1;
      if (c >= '0' && c <= '9') d = c - '0';
      if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
      if (d < 0) return std::nullopt;
      v = v * 16 + d;
    }
    a[5 - k] = static_cast<std::uint8_t>(v);  // printed most significant first
  }
  return a;
}

std::string format_mac(const bgapi::Address& a) {
  char buf[18];
  std::snprintf(buf, sizeof buf, "%02x:%02x:%02x:%02x:%02x:%02x", a[5], a[4], a[3], a[2], a[1], a[0]);
  return buf;
}

void EmgNotificationDecoder::reset() noexcept { *this = EmgNotificationDecoder{}; }

void EmgNotificationDecoder::restart() noexcept {
  release(0);
  have_stream_ = false;
}

bool EmgNotificationDecoder::decode(std::uint16_t handle, std::span<const std::uint8_t> value,
                                    std::int64_t now_ns, bool arrival_known) noexcept {
  int ch = -1;
  for (int k = 0; k < 4; ++k) {
    if (kEmgHandles[static_cast<std::size_t>(k)] == handle) ch = k;
  }
  if (ch < 0 || value.size() < 2 * kChannels) return false;
  value = value.first(2 * kChannels);
  if (!have_stream_) {
    std::uint32_t missed_samples = 0;
    bool gap = false;
    if (ever_) {
      // Reconnected: the samples missed meanwhile, from the clock.
      const std::int64_t predicted = origin_ns_ + static_cast<std::int64_t>(next_index_) * kPeriod;
      const std::int64_t first = now_ns - kPeriod;
      const std::int64_t missed = first > predicted ? (first - predicted + kPeriod / 2) / kPeriod : 0;
      next_index_ += static_cast<std::uint64_t>(missed);
      missed_samples = static_cast<std::uint32_t>(missed);
      lost_packets_ += static_cast<std::uint64_t>(missed / 2);
      gap = true;
    }
    // The packet's second sample is taken to be at its arrival.
    origin_ns_ = now_ns - kPeriod - static_cast<std::int64_t>(next_index_) * kPeriod;
    have_stream_ = ever_ = true;
    emit(value, now_ns, missed_samples, gap, false);
    last_char_ = ch;
    return true;
  }
  const int expected = (last_char_ + 1) % 4;
  const int skipped = (ch - expected + 4) % 4;  // packets skipped in the rotation
  last_char_ = ch;
  if (held_count_ > 0) {
    if (now_ns - held_[0].now_ns >= kHoldWindow) {
      release_after_window();
    } else if (held_count_ == kMaxHeld) {
      release(0);  // still catching up: its lateness so far is queueing, no evidence of loss
    }
  }
  // Lateness against the index this packet has if nothing beyond the rotation was lost
  // (held packets before it included). Rounded: a whole lost rotation shows as about 4
  // packet periods.
  const std::int64_t predicted =
      origin_ns_ + static_cast<std::int64_t>(next_index_ + held_samples_ + 1) * kPeriod;
  const std::int64_t late_packets = (now_ns - predicted + kPacketPeriod / 2) / kPacketPeriod - skipped;
  if (held_count_ > 0 || (arrival_known && late_packets >= 4)) {
    Held& h = held_[held_count_++];
    std::copy(value.begin(), value.end(), h.value.begin());
    h.now_ns = now_ns;
    h.skipped = skipped;
    h.arrival_known = arrival_known;
    held_samples_ += static_cast<std::uint64_t>(2 * skipped + 2);
    if (arrival_known) min_late_ = held_count_ == 1 ? late_packets : std::min(min_late_, late_packets);
    // In step again without a lost rotation: the lateness was a backlog draining.
    if (arrival_known && late_packets < 4) release(0);
    return true;
  }
  if (skipped > 0) {
    lost_packets_ += static_cast<std::uint64_t>(skipped);
    next_index_ += static_cast<std::uint64_t>(2 * skipped);
  }
  emit(value, now_ns, static_cast<std::uint32_t>(2 * skipped), skipped > 0, arrival_known);
  return true;
}

void EmgNotificationDecoder::tick(std::int64_t now_ns) noexcept {
  if (held_count_ > 0 && now_ns - held_[0].now_ns >= kHoldWindow) release_after_window();
}

void EmgNotificationDecoder::release_after_window() noexcept {
  // No held packet came back in step: the smallest lateness is rotations really lost.
  release(min_late_ >= 4 ? min_late_ / 4 : 0);
}

void EmgNotificationDecoder::release(std::int64_t rotations) noexcept {
  for (std::size_t i = 0; i < held_count_; ++i) {
    const Held& h = held_[i];
    const std::int64_t lost = h.skipped + (i == 0 ? 4 * rotations : 0);
    if (lost > 0) {
      lost_packets_ += static_cast<std::uint64_t>(lost);
      next_index_ += static_cast<std::uint64_t>(2 * lost);
    }
    emit(h.value, h.now_ns, static_cast<std::uint32_t>(2 * lost), lost > 0, h.arrival_known);
  }
  held_count_ = 0;
  held_samples_ = 0;
}

void EmgNotificationDecoder::emit(std::span<const std::uint8_t> value, std::int64_t now_ns,
                                  std::uint32_t lost_samples, bool gap, bool follow_clock) noexcept {
  // Follow the host clock slowly (see the header).
  if (follow_clock) {
    const std::int64_t late = now_ns - (origin_ns_ + static_cast<std::int64_t>(next_index_ + 1) * kPeriod);
    origin_ns_ += late < 0 ? std::max<std::int64_t>(late, -1'000'000) : late / 1000;
  }
  if (ready_count_ == ready_.size()) {  // nobody pops: the oldest goes, counted
    ready_head_ = (ready_head_ + 1) % ready_.size();
    --ready_count_;
    ++frames_dropped_;
  }
  Ready& out = ready_[(ready_head_ + ready_count_) % ready_.size()];
  ++ready_count_;
  out.stamp_ns = now_ns;
  out.seq = seq_++;
  out.flags = gap ? kFrameGap : 0;
  out.lost_samples = lost_samples;
  for (std::size_t k = 0; k < 2; ++k) {
    EmgSample& s = out.samples[k];
    s.sample_index = next_index_ + k;
    s.device_time_ns = origin_ns_ + static_cast<std::int64_t>(s.sample_index) * kPeriod;
    for (std::size_t c = 0; c < kChannels; ++c) {
      s.channel[c] = static_cast<std::int8_t>(value[k * kChannels + c]);
      if (saturated_value(s.channel[c])) out.flags |= kFrameSaturated;
    }
  }
  lost_samples_ += lost_samples;
  next_index_ += 2;
  ++packets_;
}

bool EmgNotificationDecoder::pop(EmgFrame& out) noexcept {
  if (ready_count_ == 0) return false;
  const Ready& r = ready_[ready_head_];
  out.stamp_ns = r.stamp_ns;
  out.seq = r.seq;
  out.flags = r.flags;
  out.lost_samples = r.lost_samples;
  out.count = 2;
  out.samples[0] = r.samples[0];
  out.samples[1] = r.samples[1];
  ready_head_ = (ready_head_ + 1) % ready_.size();
  --ready_count_;
  return true;
}

const char* to_string(LinkState s) {
  switch (s) {
    case LinkState::kIdle: return "idle";
    case LinkState::kResetting: return "resetting dongle";
    case LinkState::kStartingScan: return "starting scan";
    case LinkState::kScanning: return "scanning";
    case LinkState::kStoppingScan: return "stopping scan";
    case LinkState::kConnecting: return "connecting";
    case LinkState::kAwaitingConnection: return "awaiting connection";
    case LinkState::kConfiguring: return "configuring";
    case LinkState::kStreaming: return "streaming";
    case LinkState::kBackoff: return "waiting to reconnect";
  }
  return "?";
}

void MyoLink::configure(const MyoLinkParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(p.write_pace_s) && p.write_pace_s != 0) throw std::invalid_argument("myo: write_pace_s must be >= 0");
  if (!positive(p.response_timeout_s) || !positive(p.scan_timeout_s) || !positive(p.connect_timeout_s) ||
      !positive(p.stream_timeout_s) || !positive(p.backoff_initial_s) ||
      !(p.backoff_max_s >= p.backoff_initial_s) || p.write_retries < 0) {
    throw std::invalid_argument("myo: timeouts and backoff must be > 0, backoff_max_s >= backoff_initial_s");
  }
  if (p.interval_min < 6 || p.interval_max < p.interval_min || p.interval_max > 3200) {
    throw std::invalid_argument("myo: need 6 <= interval_min <= interval_max <= 3200");
  }
  *this = MyoLink{};
  p_ = p;
  backoff_s_ = p.backoff_initial_s;
  target_ = p.mac;
}

void MyoLink::start(std::int64_t now_ns) {
  state_ = LinkState::kResetting;
  reset_conn_ = 0;
  rate_window_start_ = now_ns;
  send(bgapi::connection_disconnect(0), now_ns, true);
}

void MyoLink::send(const bgapi::Packet& p, std::int64_t now_ns, bool await_response) {
  if (tx_count_ < tx_.size()) {
    tx_[(tx_head_ + tx_count_) % tx_.size()] = bgapi::encode(p);
    ++tx_count_;
  }
  if (await_response) {
    awaiting_ = true;
    await_cls_ = p.cls;
    await_id_ = p.id;
    await_deadline_ = now_ns + ns(p_.response_timeout_s);
  }
}

bool MyoLink::pop_tx(bgapi::Bytes& out) noexcept {
  if (tx_count_ == 0) return false;
  out = tx_[tx_head_];
  tx_head_ = (tx_head_ + 1) % tx_.size();
  --tx_count_;
  return true;
}

void MyoLink::feed(std::span<const std::uint8_t> bytes, std::int64_t now_ns) noexcept {
  // How many packets complete in this read (on a copy of the decoder): all but the last
  // waited in a buffer, so their arrival time is unknown.
  bgapi::Decoder probe = rx_;
  std::size_t total = 0;
  for (auto b : bytes) {
    if (probe.push(b, rx_packet_)) ++total;
  }
  std::size_t k = 0;
  for (auto b : bytes) {
    if (rx_.push(b, rx_packet_)) {
      arrival_known_ = ++k == total;
      handle(rx_packet_, now_ns);
    }
  }
  arrival_known_ = true;
  tick(now_ns);
}

void MyoLink::transport_lost(std::int64_t now_ns) noexcept {
  rx_.reset();
  tx_count_ = 0;
  tx_head_ = 0;
  awaiting_ = false;
  write_in_flight_ = false;
  connected_ = false;
  decoder_.restart();
  state_ = LinkState::kIdle;
  rate_window_start_ = now_ns;
  rate_window_packets_ = decoder_.packets();
  measured_rate_hz_ = 0;
}

void MyoLink::start_scan(std::int64_t now_ns) {
  // End whatever procedure the dongle may still run, then discover.
  state_ = LinkState::kStartingScan;
  start_phase_ = 0;
  send(bgapi::gap_end_procedure(), now_ns, true);
}

void MyoLink::fail(std::int64_t now_ns, bool disconnect) {
  if (disconnect && connected_) send(bgapi::connection_disconnect(conn_), now_ns, false);
  connected_ = false;
  awaiting_ = false;
  write_in_flight_ = false;
  decoder_.restart();
  state_ = LinkState::kBackoff;
  backoff_until_ = now_ns + ns(backoff_s_);
  backoff_s_ = std::min(backoff_s_ * 2, p_.backoff_max_s);
}

void MyoLink::begin_configuration(std::int64_t now_ns) {
  // The armband forgets its mode on every disconnect: all of this on every connection.
  write_count_ = 0;
  auto add = [this](std::uint16_t handle, std::span<const std::uint8_t> data) {
    Write& w = writes_[write_count_++];
    w.handle = handle;
    w.size = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), w.data.begin());
  };
  add(kCommandHandle, kNeverSleep);
  for (auto cccd : kEmgCccds) add(cccd, kEnableNotifications);
  add(kBatteryCccd, kEnableNotifications);
  add(kCommandHandle, kSetModeRawEmg);
  if (p_.vibrate_on_connect) add(kCommandHandle, kVibrateShort);
  write_next_ = 0;
  write_attempts_ = 0;
  write_in_flight_ = false;
  next_write_at_ = now_ns;
  state_ = LinkState::kConfiguring;
  decoder_.restart();
}

void MyoLink::send_write(std::int64_t now_ns) {
  const Write& w = writes_[write_next_];
  send(bgapi::attribute_write(conn_, w.handle, {w.data.data(), w.size}), now_ns, true);
  write_in_flight_ = true;
  write_rsp_ok_ = false;
  ++write_attempts_;
  state_deadline_ = now_ns + ns(p_.response_timeout_s);
}

void MyoLink::on_response(std::optional<bgapi::Response> r, std::int64_t now_ns) {
  // r empty: the response timed out.
  const bool ok = r && r->result == 0;
  switch (state_) {
    case LinkState::kResetting:
      // Any answer (including "not connected") or none: go on with the next handle.
      if (++reset_conn_ < 3) {
        send(bgapi::connection_disconnect(static_cast<std::uint8_t>(reset_conn_)), now_ns, true);
      } else {
        start_scan(now_ns);
      }
      break;
    case LinkState::kStartingScan:
      if (start_phase_ == 0) {
        start_phase_ = 1;
        send(bgapi::gap_discover(1), now_ns, true);
      } else if (ok) {
        state_ = LinkState::kScanning;
        state_deadline_ = now_ns + ns(p_.scan_timeout_s);
      } else {
        fail(now_ns, false);
      }
      break;
    case LinkState::kStoppingScan:
      state_ = LinkState::kConnecting;
      send(bgapi::gap_connect_direct(*target_, target_type_, p_.interval_min, p_.interval_max,
                                     p_.supervision_timeout, p_.latency),
           now_ns, true);
      break;
    case LinkState::kConnecting:
      if (ok) {
        conn_ = r->conn;
        state_ = LinkState::kAwaitingConnection;
        state_deadline_ = now_ns + ns(p_.connect_timeout_s);
      } else {
        fail(now_ns, false);
      }
      break;
    case LinkState::kConfiguring:
      if (ok) {
        write_rsp_ok_ = true;  // now wait for procedure_completed
      } else {
        write_in_flight_ = false;  // retried by tick() (or given up)
        next_write_at_ = now_ns + ns(p_.write_pace_s);
      }
      break;
    default:
      break;
  }
}

void MyoLink::handle(const bgapi::Packet& p, std::int64_t now_ns) noexcept {
  if (!p.event) {
    if (awaiting_ && p.cls == await_cls_ && p.id == await_id_) {
      awaiting_ = false;
      const auto r = bgapi::parse_response(p, p.cls, p.id);
      if (!r) ++malformed_packets_;  // handled as no answer, as before
      on_response(r, now_ns);
    } else {
      ++ignored_packets_;
    }
    return;
  }
  if (auto s = bgapi::parse_scan_response(p)) {
    if (state_ != LinkState::kScanning) return;
    const bool wanted = target_ ? s->sender == *target_
                                : advertises_myo({s->adv_data.data(), s->data_length});
    if (!wanted) return;
    target_ = s->sender;  // stay with this armband from now on
    target_type_ = s->address_type;
    state_ = LinkState::kStoppingScan;
    send(bgapi::gap_end_procedure(), now_ns, true);
    return;
  }
  if (auto c = bgapi::parse_connection_status(p)) {
    if (state_ == LinkState::kAwaitingConnection && c->conn == conn_ && c->connected()) {
      connected_ = true;
      if (ever_streamed_) ++reconnects_;
      begin_configuration(now_ns);
    }
    return;
  }
  if (auto d = bgapi::parse_disconnected(p)) {
    const bool ours = connected_ || state_ == LinkState::kAwaitingConnection;
    if (ours && d->conn == conn_) {
      connected_ = false;
      fail(now_ns, false);
    }
    return;
  }
  if (auto e = bgapi::parse_procedure_completed(p)) {
    if (state_ == LinkState::kConfiguring && write_in_flight_ && e->conn == conn_) {
      write_in_flight_ = false;
      awaiting_ = false;
      if (e->result == 0) {
        ++write_next_;
        write_attempts_ = 0;
      }
      next_write_at_ = now_ns + ns(p_.write_pace_s);  // pacing: writes sent too fast get lost
      if (write_next_ >= write_count_) {
        send(bgapi::read_by_handle(conn_, kBatteryHandle), now_ns, false);
        state_ = LinkState::kStreaming;
        streaming_since_ns_ = now_ns;
        last_emg_ns_ = now_ns;
      }
    }
    return;
  }
  if (auto v = bgapi::parse_attribute_value(p)) {
    if (!connected_ || v->conn != conn_) return;
    if (v->handle == kBatteryHandle && v->length >= 1) {
      battery_ = std::min<int>(v->value[0], 100);
      return;
    }
    if (decoder_.decode(v->handle, {v->value.data(), v->length}, now_ns, arrival_known_)) {
      last_emg_ns_ = now_ns;
      ever_streamed_ = true;
    }
    return;
  }
  // None of the events we use parsed: one of them too short, or another event.
  ++(bgapi::used_event(p) ? malformed_packets_ : ignored_packets_);
}

void MyoLink::tick(std::int64_t now_ns) noexcept {
  decoder_.tick(now_ns);
  if (now_ns - rate_window_start_ >= 1'000'000'000) {
    measured_rate_hz_ = 2.0 * static_cast<double>(decoder_.packets() - rate_window_packets_) * 1e9 /
                        static_cast<double>(now_ns - rate_window_start_);
    rate_window_packets_ = decoder_.packets();
    rate_window_start_ = now_ns;
  }
  if (awaiting_ && now_ns >= await_deadline_) {
    awaiting_ = false;
    on_response(std::nullopt, now_ns);
  }
  switch (state_) {
    case LinkState::kScanning:
      if (now_ns >= state_deadline_) start_scan(now_ns);
      break;
    case LinkState::kAwaitingConnection:
      if (now_ns >= state_deadline_) {
        send(bgapi::gap_end_procedure(), now_ns, false);  // cancels the connection attempt
        fail(now_ns, false);
      }
      break;
    case LinkState::kConfiguring:
      if (write_in_flight_ && now_ns >= state_deadline_) write_in_flight_ = false;  // lost: retry
      if (!write_in_flight_ && now_ns >= next_write_at_) {
        if (write_attempts_ > p_.write_retries) {
          fail(now_ns, true);
        } else {
          send_write(now_ns);
        }
      }
      break;
    case LinkState::kStreaming:
      if (now_ns - streaming_since_ns_ >= ns(p_.backoff_reset_after_s)) backoff_s_ = p_.backoff_initial_s;
      if (now_ns - last_emg_ns_ >= ns(p_.stream_timeout_s)) fail(now_ns, true);
      break;
    case LinkState::kBackoff:
      if (now_ns >= backoff_until_) start_scan(now_ns);
      break;
    default:
      break;
  }
}

bool MyoLink::poll(std::int64_t now_ns, EmgFrame& out) {
  tick(now_ns);
  return decoder_.pop(out);
}

EmgSourceStatus MyoLink::status() const {
  EmgSourceStatus s;
  s.connected = connected_;
  s.battery_percent = battery_;
  s.measured_rate_hz = measured_rate_hz_;
  s.samples_received = 2 * decoder_.packets();
  s.samples_lost = decoder_.lost_samples();
  s.reconnects = reconnects_;
  s.detail = to_string(state_);
  s.rx_bytes_discarded = rx_.discarded_bytes();
  s.rx_packets_malformed = malformed_packets_;
  return s;
}

}  // namespace avf::emg::myo
