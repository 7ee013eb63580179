// The Myo armband through a BLED112 dongle on a serial port: MyoLink (the pure state
// machine) driven by a SerialPort on a thread of its own. The thread reads what the
// dongle sends (waiting in poll() at most io_poll_ms), feeds it to the link, writes what
// the link asks for, and hands the EMG frames to poll() through a bounded queue.
// If the port cannot be opened or goes away (unplugged dongle), the thread reopens it
// with a backoff (reopen_backoff_initial_s doubling to reopen_backoff_max_s) and starts
// the link's whole sequence again.
//
// No DDS here (myo-bridge is the shell). poll() and status() are called from the
// bridge's loop thread: they take a mutex that the I/O thread holds only to copy a
// frame or the status (the bridge's 5 ms loop is not a 1 kHz path).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "avf/emg/myo_link.hpp"
#include "avf/emg/serial_port.hpp"

namespace avf::emg {

struct MyoSerialParams {
  SerialParams serial;
  myo::MyoLinkParams link;
  int io_poll_ms = 5;                     // longest wait in poll() between ticks [ms]
  int write_timeout_ms = 500;             // for one packet to leave [ms]
  double reopen_backoff_initial_s = 0.2;  // after the port failed to open or went away [s]
  double reopen_backoff_max_s = 5.0;
  std::size_t queue_frames = 256;         // frames held for poll() (1.3 s of EMG)
};

class MyoSerialSource final : public EmgSource {
 public:
  // Receives the port's messages (opened, lost, DTR/RTS warning, chosen armband) on the
  // I/O thread; must not block for long.
  using Logger = std::function<void(bool warning, const std::string& text)>;

  MyoSerialSource() = default;
  ~MyoSerialSource() override { stop(); }
  MyoSerialSource(const MyoSerialSource&) = delete;
  MyoSerialSource& operator=(const MyoSerialSource&) = delete;

  // Throws std::invalid_argument on bad params (MyoLink's checks, baud, backoff).
  void configure(const MyoSerialParams& p, Logger log = {});
  // Starts the I/O thread. Clock: steady (monotonic) nanoseconds, as monotonic_ns().
  void start();
  void stop();

  bool poll(std::int64_t now_ns, EmgFrame& out) override;
  EmgSourceStatus status() const override;
  SourceKind kind() const override { return SourceKind::kMyo; }

  // Counters and facts for the device status and the tests.
  struct Info {
    bool port_open = false;
    std::uint32_t port_opens = 0;       // successful opens
    std::uint32_t port_losses = 0;      // times the open port went away
    std::uint64_t frames_dropped = 0;   // queue full: poll() not called often enough
    std::string device;                 // the armband's MAC once chosen, else the port path
    std::string last_error;             // the port's last error, "" if none
    myo::LinkState link_state = myo::LinkState::kIdle;
  };
  Info info() const;

 private:
  void run();
  bool wait_stop(double seconds);

  MyoSerialParams p_;
  Logger log_;
  myo::MyoLink link_;  // touched by the I/O thread only
  SerialPort port_;    // touched by the I/O thread only
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;

  mutable std::mutex mutex_;  // guards everything below
  std::vector<EmgFrame> queue_;
  std::size_t head_ = 0, count_ = 0;
  EmgSourceStatus status_;
  Info info_;
};

}  // namespace avf::emg
