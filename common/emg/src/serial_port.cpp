#include "avf/emg/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace avf::emg {

namespace {

struct BaudEntry {
  std::int64_t baud;
  speed_t code;
};
constexpr BaudEntry kBauds[] = {
    {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
    {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
    {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
    {3500000, B3500000}, {4000000, B4000000}};

bool baud_code(std::int64_t baud, speed_t& code) {
  for (const auto& e : kBauds) {
    if (e.baud == baud) {
      code = e.code;
      return true;
    }
  }
  return false;
}

std::string describe(const std::string& path, const char* what, int err) {
  return path + ": " + what + ": " + std::strerror(err);
}

// The errors that mean "the device is gone" rather than "try again".
bool unplugged(int err) { return err == EIO || err == ENXIO || err == ENODEV || err == EBADF; }

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

bool supported_baud(std::int64_t baud) {
  speed_t c{};
  return baud_code(baud, c);
}

bool SerialPort::open(const SerialParams& p) {
  close();
  error_.clear();
  warning_.clear();
  speed_t speed{};
  if (!baud_code(p.baud, speed)) {
    error_ = p.path + ": unsupported baud rate " + std::to_string(p.baud);
    return false;
  }
  // O_NOCTTY: the dongle must never become our controlling terminal; O_NONBLOCK: reads
  // wait in poll() with a timeout, never in read().
  const int fd = ::open(p.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    error_ = describe(p.path, "open", errno);
    if (errno == EACCES) error_ += " (is the user in the dialout group? docs/emg.md, udev)";
    return false;
  }
  auto give_up = [&](const char* what) {
    error_ = describe(p.path, what, errno);
    ::close(fd);
    return false;
  };
  if (p.exclusive && ::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) {
      error_ = p.path + ": in use by another process (flock)";
      ::close(fd);
      return false;
    }
    return give_up("flock");
  }
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return give_up("tcgetattr (not a terminal?)");
  ::cfmakeraw(&t);                            // no echo, no line editing, no CR/LF mapping
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;          // 8N1, ignore modem control lines
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);  // BGAPI is binary: no XON/XOFF
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0) return give_up("cfsetspeed");
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return give_up("tcsetattr");
  ::tcflush(fd, TCIOFLUSH);  // stale bytes from before we opened would desynchronise the decoder
  if (p.set_dtr_rts) {
    int bits = TIOCM_DTR | TIOCM_RTS;
    if (::ioctl(fd, TIOCMBIS, &bits) != 0) {
      // A pseudo-terminal has no modem lines (ENOTTY/EINVAL): harmless, but say so.
      warning_ = describe(p.path, "DTR/RTS not set", errno) + " (a pseudo-terminal has none; harmless)";
    }
  }
  fd_ = fd;
  return true;
}

void SerialPort::close() noexcept {
  if (fd_ >= 0) ::close(fd_);  // also releases the flock
  fd_ = -1;
}

SerialPort::Io SerialPort::lost(const char* what, int err) {
  error_ = std::string("serial port ") + what + ": " + (err ? std::strerror(err) : "hang-up");
  close();
  return Io::kDisconnected;
}

SerialPort::Io SerialPort::read(std::span<std::uint8_t> buf, int timeout_ms, std::size_t& got) {
  got = 0;
  if (fd_ < 0) {
    error_ = "serial port not open";
    return Io::kDisconnected;
  }
  pollfd pfd{fd_, POLLIN, 0};
  for (;;) {
    const int n = ::poll(&pfd, 1, timeout_ms);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return lost("poll", errno);
    if (n == 0) return Io::kTimeout;
    break;
  }
  // Read first even on POLLHUP: the last bytes before an unplug are still valid.
  for (;;) {
    const ssize_t r = ::read(fd_, buf.data(), buf.size());
    if (r > 0) {
      got = static_cast<std::size_t>(r);
      return Io::kOk;
    }
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      if (pfd.revents & (POLLHUP | POLLERR | POLLNVAL)) return lost("hang-up", 0);
      return Io::kTimeout;
    }
    if (r < 0 && !unplugged(errno)) return lost("read", errno);
    // r == 0 after poll said readable, EIO, ENXIO, ENODEV: the device went away.
    return lost("read", r < 0 ? errno : 0);
  }
}

SerialPort::Io SerialPort::write_all(std::span<const std::uint8_t> bytes, int timeout_ms) {
  if (fd_ < 0) {
    error_ = "serial port not open";
    return Io::kDisconnected;
  }
  const std::int64_t deadline = now_ms() + timeout_ms;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return lost("write", errno);
    // Output buffer full: wait for room.
    const std::int64_t left = deadline - now_ms();
    if (left <= 0) {
      error_ = "serial port write timed out";
      return Io::kTimeout;
    }
    pollfd pfd{fd_, POLLOUT, 0};
    const int n = ::poll(&pfd, 1, static_cast<int>(left));
    if (n < 0 && errno != EINTR) return lost("poll", errno);
    if (n > 0 && (pfd.revents & (POLLHUP | POLLERR | POLLNVAL))) return lost("hang-up", 0);
  }
  return Io::kOk;
}

}  // namespace avf::emg
