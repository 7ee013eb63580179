// SerialPort on a pseudo-terminal: raw 8N1 at the configured rate, DTR/RTS refused as a
// warning only, reads with timeouts, write_all larger than the kernel buffer, the
// "unplugged" error path and exclusive access.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cstdlib>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "avf/emg/serial_port.hpp"

namespace avf::emg {
namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    EXPECT_GE(master, 0);
    EXPECT_EQ(::grantpt(master), 0);
    EXPECT_EQ(::unlockpt(master), 0);
    char name[128];
    EXPECT_EQ(::ptsname_r(master, name, sizeof name), 0);
    slave = name;
  }
  ~Pty() { close(); }
  void close() {
    if (master >= 0) ::close(master);
    master = -1;
  }
};

TEST(SerialPort, OpensAPtyRawWithDtrRtsRefusedAsAWarning) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open({.path = pty.slave, .baud = 230400})) << port.error();
  EXPECT_TRUE(port.is_open());
  EXPECT_NE(port.warning().find("DTR/RTS"), std::string::npos) << port.warning();
  termios t{};
  ASSERT_EQ(::tcgetattr(port.fd(), &t), 0);
  EXPECT_EQ(t.c_lflag & (ECHO | ICANON | ISIG), 0u);
  EXPECT_EQ(t.c_oflag & OPOST, 0u);
  EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_EQ(t.c_cflag & (PARENB | CSTOPB | CRTSCTS), 0u);
  EXPECT_EQ(::cfgetospeed(&t), static_cast<speed_t>(B230400));
  EXPECT_EQ(::cfgetispeed(&t), static_cast<speed_t>(B230400));

  SerialPort quiet;  // with set_dtr_rts off nothing is tried, nothing reported
  ASSERT_TRUE(quiet.open({.path = pty.slave, .set_dtr_rts = false, .exclusive = false})) << quiet.error();
  EXPECT_TRUE(quiet.warning().empty());
}

TEST(SerialPort, ReadsWithTimeoutAndWritesEverything) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open({.path = pty.slave})) << port.error();
  std::array<std::uint8_t, 64> buf{};
  std::size_t got = 99;
  EXPECT_EQ(port.read(buf, 20, got), SerialPort::Io::kTimeout);
  EXPECT_EQ(got, 0u);
  // Binary bytes pass untouched (no CR/LF mapping, no XON/XOFF, no signals).
  const std::uint8_t bytes[] = {0x80, 0x0d, 0x0a, 0x11, 0x13, 0x03, 0x00, 0xff};
  ASSERT_EQ(::write(pty.master, bytes, sizeof bytes), static_cast<ssize_t>(sizeof bytes));
  std::vector<std::uint8_t> in;
  while (in.size() < sizeof bytes) {
    ASSERT_EQ(port.read(buf, 2000, got), SerialPort::Io::kOk);
    in.insert(in.end(), buf.begin(), buf.begin() + static_cast<long>(got));
  }
  EXPECT_EQ(in, std::vector<std::uint8_t>(std::begin(bytes), std::end(bytes)));

  // 64 KiB: far more than the pty buffer, so write_all must wait for room.
  std::vector<std::uint8_t> big(65536);
  std::iota(big.begin(), big.end(), std::uint8_t{0});
  std::vector<std::uint8_t> received;
  std::thread reader([&] {
    std::array<std::uint8_t, 4096> b{};
    while (received.size() < big.size()) {
      pollfd pfd{pty.master, POLLIN, 0};
      if (::poll(&pfd, 1, 5000) <= 0) break;
      const ssize_t r = ::read(pty.master, b.data(), b.size());
      if (r <= 0) break;
      received.insert(received.end(), b.begin(), b.begin() + r);
    }
  });
  EXPECT_EQ(port.write_all(big, 10000), SerialPort::Io::kOk) << port.error();
  reader.join();
  EXPECT_EQ(received, big);
}

TEST(SerialPort, UnpluggedDeviceClosesThePortAndReopeningReportsWhy) {
  auto pty = std::make_unique<Pty>();
  SerialPort port;
  ASSERT_TRUE(port.open({.path = pty->slave})) << port.error();
  pty.reset();  // the master goes away: what an unplugged USB CDC device looks like
  std::array<std::uint8_t, 16> buf{};
  std::size_t got = 0;
  EXPECT_EQ(port.read(buf, 2000, got), SerialPort::Io::kDisconnected);
  EXPECT_FALSE(port.is_open());
  EXPECT_FALSE(port.error().empty());
  EXPECT_EQ(port.write_all(buf, 100), SerialPort::Io::kDisconnected);

  EXPECT_FALSE(port.open({.path = "/nonexistent/ttyACM9"}));
  EXPECT_NE(port.error().find("/nonexistent/ttyACM9"), std::string::npos) << port.error();
  EXPECT_NE(port.error().find("No such file"), std::string::npos) << port.error();
  EXPECT_FALSE(port.open({.path = "/dev/null"}));  // not a terminal
  EXPECT_NE(port.error().find("tcgetattr"), std::string::npos) << port.error();
  Pty again;
  EXPECT_FALSE(port.open({.path = again.slave, .baud = 12345}));
  EXPECT_NE(port.error().find("12345"), std::string::npos);
  EXPECT_TRUE(port.open({.path = again.slave})) << port.error();
  EXPECT_TRUE(supported_baud(115200));
  EXPECT_FALSE(supported_baud(115201));
}

TEST(SerialPort, ASecondOpenOfTheSameDongleFails) {
  Pty pty;
  SerialPort a, b;
  ASSERT_TRUE(a.open({.path = pty.slave})) << a.error();
  EXPECT_FALSE(b.open({.path = pty.slave}));
  EXPECT_NE(b.error().find("in use"), std::string::npos) << b.error();
  a.close();
  EXPECT_TRUE(b.open({.path = pty.slave})) << b.error();
}

}  // namespace
}  // namespace avf::emg
