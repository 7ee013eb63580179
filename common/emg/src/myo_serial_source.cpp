#include "avf/emg/myo_serial_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace avf::emg {

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void MyoSerialSource::configure(const MyoSerialParams& p, Logger log) {
  stop();
  if (p.serial.path.empty()) throw std::invalid_argument("myo: serial port path is empty");
  if (!supported_baud(p.serial.baud)) {
    throw std::invalid_argument("myo: unsupported baud rate " + std::to_string(p.serial.baud));
  }
  if (p.io_poll_ms < 1 || p.io_poll_ms > 100 || p.write_timeout_ms < 1) {
    throw std::invalid_argument("myo: io_poll_ms must be in [1, 100], write_timeout_ms >= 1");
  }
  if (!(std::isfinite(p.reopen_backoff_initial_s) && p.reopen_backoff_initial_s > 0 &&
        p.reopen_backoff_max_s >= p.reopen_backoff_initial_s && std::isfinite(p.reopen_backoff_max_s))) {
    throw std::invalid_argument("myo: need 0 < reopen_backoff_initial_s <= reopen_backoff_max_s");
  }
  if (p.queue_frames < 4) throw std::invalid_argument("myo: queue_frames must be >= 4");
  link_.configure(p.link);  // throws on bad link params
  p_ = p;
  log_ = std::move(log);
  std::lock_guard lock(mutex_);
  queue_.assign(p.queue_frames, EmgFrame{});
  head_ = count_ = 0;
  status_ = EmgSourceStatus{};
  status_.detail = "serial port not open";
  info_ = Info{};
  info_.device = p.serial.path;
}

void MyoSerialSource::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
}

void MyoSerialSource::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(stop_mutex_);
    stop_.store(true);
  }
  stop_cv_.notify_all();
  thread_.join();
}

bool MyoSerialSource::wait_stop(double seconds) {
  std::unique_lock lock(stop_mutex_);
  return stop_cv_.wait_for(lock, std::chrono::duration<double>(seconds), [this] { return stop_.load(); });
}

bool MyoSerialSource::poll(std::int64_t, EmgFrame& out) {
  std::lock_guard lock(mutex_);
  if (count_ == 0) return false;
  out = queue_[head_];
  head_ = (head_ + 1) % queue_.size();
  --count_;
  return true;
}

EmgSourceStatus MyoSerialSource::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

MyoSerialSource::Info MyoSerialSource::info() const {
  std::lock_guard lock(mutex_);
  return info_;
}

void MyoSerialSource::run() {
  auto say = [this](bool warning, const std::string& text) {
    if (log_) log_(warning, text);
  };
  std::vector<std::uint8_t> buf(4096);  // 160 notifications: a reader stalled 1.6 s
  double backoff_s = p_.reopen_backoff_initial_s;
  std::string last_logged_error;
  std::optional<bgapi::Address> announced;
  bgapi::Bytes tx;
  EmgFrame frame;

  auto port_lost = [&](std::int64_t now) {
    link_.transport_lost(now);
    say(true, port_.error() + "; reopening " + p_.serial.path);
    std::lock_guard lock(mutex_);
    ++info_.port_losses;
    info_.port_open = false;
    info_.last_error = port_.error();
  };

  while (!stop_.load(std::memory_order_relaxed)) {
    if (!port_.is_open()) {
      if (!port_.open(p_.serial)) {
        if (port_.error() != last_logged_error) {  // once per distinct problem, not per retry
          last_logged_error = port_.error();
          say(true, port_.error() + "; retrying with backoff up to " + std::to_string(p_.reopen_backoff_max_s) + " s");
        }
        {
          std::lock_guard lock(mutex_);
          info_.last_error = port_.error();
          info_.link_state = link_.state();
          status_ = link_.status();
          status_.connected = false;
          status_.detail = "serial port unavailable";
        }
        if (wait_stop(backoff_s)) break;
        backoff_s = std::min(2 * backoff_s, p_.reopen_backoff_max_s);
        continue;
      }
      backoff_s = p_.reopen_backoff_initial_s;
      last_logged_error.clear();
      say(false, "opened " + p_.serial.path + " at " + std::to_string(p_.serial.baud) + " baud");
      if (!port_.warning().empty()) say(true, port_.warning());
      {
        std::lock_guard lock(mutex_);
        ++info_.port_opens;
        info_.port_open = true;
        info_.last_error.clear();
      }
      link_.start(steady_ns());
    }

    std::size_t got = 0;
    const auto io = port_.read(buf, p_.io_poll_ms, got);
    const std::int64_t now = steady_ns();
    if (io == SerialPort::Io::kDisconnected) {
      port_lost(now);
      continue;
    }
    if (io == SerialPort::Io::kOk) {
      link_.feed({buf.data(), got}, now);
    } else {
      link_.tick(now);
    }
    bool lost = false;
    while (link_.pop_tx(tx)) {
      const auto w = port_.write_all(tx.view(), p_.write_timeout_ms);
      if (w == SerialPort::Io::kDisconnected) {
        lost = true;
        break;
      }
      if (w == SerialPort::Io::kTimeout) say(true, port_.error());  // the link retries what matters
    }
    if (lost) {
      port_lost(now);
      continue;
    }
    if (link_.device() != announced && link_.device()) {
      announced = link_.device();
      say(false, "armband " + myo::format_mac(*announced));
    }
    std::lock_guard lock(mutex_);
    while (link_.poll(now, frame)) {
      if (count_ == queue_.size()) {  // nobody polls: drop the oldest, count it
        head_ = (head_ + 1) % queue_.size();
        --count_;
        ++info_.frames_dropped;
      }
      queue_[(head_ + count_) % queue_.size()] = frame;
      ++count_;
    }
    status_ = link_.status();
    info_.link_state = link_.state();
    if (announced) info_.device = myo::format_mac(*announced);
  }
  port_.close();
  std::lock_guard lock(mutex_);
  info_.port_open = false;
  status_.connected = false;
  status_.detail = "stopped";
}

}  // namespace avf::emg
