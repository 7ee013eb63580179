// A serial port for the BLED112 dongle (a USB CDC ACM device, /dev/ttyACM*): raw 8N1,
// non-blocking, reads that wait with poll() and a timeout, writes that write everything.
// POSIX termios only, no DDS, no threads; the caller (MyoSerialSource) owns the thread.
//
// The BLED112 is USB CDC: the baud rate is nominal (any value works), but DTR/RTS
// matter to some CDC stacks, so they are raised. A pseudo-terminal (the emulated dongle
// in tests/emg) refuses those ioctls with ENOTTY/EINVAL: that is not an error, it is
// reported through warning().
//
// Unplugging the dongle shows as POLLHUP/POLLERR, EIO, ENXIO or ENODEV: the port closes
// itself and reports kDisconnected; the caller reopens it (with a backoff) when the
// device node comes back.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace avf::emg {

struct SerialParams {
  std::string path;           // e.g. /dev/ttyACM0 or a symlink to it
  std::int64_t baud = 115200; // must be supported_baud()
  bool set_dtr_rts = true;    // raise DTR and RTS after opening (failure is not fatal)
  bool exclusive = true;      // flock(LOCK_EX): a second bridge on the same dongle fails
};

// True for the rates termios can set (9600 ... 4000000).
bool supported_baud(std::int64_t baud);

class SerialPort {
 public:
  enum class Io { kOk, kTimeout, kDisconnected };

  SerialPort() = default;
  ~SerialPort() { close(); }
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens and configures the port. Returns false with error() set (the port stays
  // closed); warning() is set when DTR/RTS could not be raised (non-fatal).
  bool open(const SerialParams& p);
  void close() noexcept;
  bool is_open() const { return fd_ >= 0; }

  // Waits up to timeout_ms for data, then reads what is there (at most buf.size()).
  // kOk: `got` > 0 bytes; kTimeout: nothing came; kDisconnected: the device went away
  // (the port is closed, error() says why). Retries EINTR.
  Io read(std::span<std::uint8_t> buf, int timeout_ms, std::size_t& got);
  // Writes all of `bytes`, waiting for room up to timeout_ms in total. kTimeout: not
  // everything was written in time (the port stays open); kDisconnected as for read.
  Io write_all(std::span<const std::uint8_t> bytes, int timeout_ms);

  const std::string& error() const { return error_; }
  const std::string& warning() const { return warning_; }
  int fd() const { return fd_; }

 private:
  Io lost(const char* what, int err);
  int fd_ = -1;
  std::string error_, warning_;
};

}  // namespace avf::emg
