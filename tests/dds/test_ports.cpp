// A domain's UDP ports, a discovery port another program holds, and the warning for
// domains whose ports lie in the host's ephemeral range (common/dds ports.hpp).
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>

#include "avf/dds/participant.hpp"
#include "avf/dds/ports.hpp"

namespace avf::dds {
namespace {

TEST(DomainPorts, FollowRtpsDefaultMapping) {
  const DomainPorts d0 = domain_ports(0);
  EXPECT_EQ(d0.discovery, 7400);
  EXPECT_EQ(d0.first, 7410);
  EXPECT_EQ(d0.last, 7441);  // user unicast port of participant 15: 7400 + 11 + 2 x 15
  const DomainPorts d101 = domain_ports(101, 16);
  EXPECT_EQ(d101.discovery, 32650);
  EXPECT_EQ(d101.last, 32691);
  EXPECT_EQ(domain_ports(5, 1).last, 7400 + 1250 + 11);
}

struct SysctlDir : ::testing::Test {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("avf_ports_" + std::to_string(::getpid()));
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }
  void write(const char* file, const std::string& text) { std::ofstream(dir / file) << text; }
};

TEST_F(SysctlDir, NoWarningBelowTheEphemeralRange) {
  write("ip_local_port_range", "32768\t60999\n");
  write("ip_local_reserved_ports", "\n");
  EXPECT_EQ(ephemeral_port_warning(0, domain_ports(0), dir), "");
  EXPECT_EQ(ephemeral_port_warning(101, domain_ports(101), dir), "");
}

TEST_F(SysctlDir, WarnsInsideTheRangeAndNamesTheRemedy) {
  write("ip_local_port_range", "32768\t60999\n");
  write("ip_local_reserved_ports", "\n");
  const std::string w = ephemeral_port_warning(153, domain_ports(153), dir);
  EXPECT_NE(w.find("DDS domain 153"), std::string::npos) << w;
  EXPECT_NE(w.find("45650"), std::string::npos) << w;  // 7400 + 250 x 153
  EXPECT_NE(w.find("33 of them"), std::string::npos) << w;  // the discovery port and 32 unicast ports
  EXPECT_NE(w.find("domain of 0-101"), std::string::npos) << w;
  EXPECT_NE(w.find("ip_local_reserved_ports=45650-45691"), std::string::npos) << w;
}

TEST_F(SysctlDir, ReservedPortsAreNotExposed) {
  write("ip_local_port_range", "32768 60999");
  write("ip_local_reserved_ports", "8080,45650-45691");
  EXPECT_EQ(ephemeral_port_warning(153, domain_ports(153), dir), "");
  write("ip_local_reserved_ports", "45650,45660-45670");
  const std::string w = ephemeral_port_warning(153, domain_ports(153), dir);
  EXPECT_NE(w.find("21 of them"), std::string::npos) << w;  // 45671-45691
}

TEST_F(SysctlDir, AnotherRangeMovesTheLimit) {
  write("ip_local_port_range", "49152 65535");
  EXPECT_EQ(ephemeral_port_warning(150, domain_ports(150), dir), "");  // up to 44941
  const std::string w = ephemeral_port_warning(170, domain_ports(170), dir);
  EXPECT_NE(w.find("domain of 0-166"), std::string::npos) << w;  // 7400 + 250 x 166 + 41 = 48941
}

TEST_F(SysctlDir, UnreadableOrMalformedSaysNothing) {
  EXPECT_EQ(ephemeral_port_warning(153, domain_ports(153), dir / "absent"), "");
  write("ip_local_port_range", "sixty");
  EXPECT_EQ(ephemeral_port_warning(153, domain_ports(153), dir), "");
}

// A UDP socket bound to a port the kernel chooses, with or without SO_REUSEADDR.
struct Held {
  int fd = -1;
  int port = 0;
  explicit Held(bool shared, int want = 0) {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    const int one = 1;
    if (shared) ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(want));
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~Held() { ::close(fd); }
};

TEST(UdpPort, AnUnsharedHolderIsNamed) {
  int port = 0;
  {
    Held exclusive(false);
    ASSERT_GT(exclusive.port, 0);
    port = exclusive.port;
    const std::string why = udp_port_unshareable(port);
    EXPECT_NE(why.find("UDP port " + std::to_string(port) + " is held"), std::string::npos) << why;
    EXPECT_NE(why.find("ss -uapn"), std::string::npos) << why;
  }
  EXPECT_EQ(udp_port_unshareable(port), "");  // closed: free again
  Held shared(true);
  ASSERT_GT(shared.port, 0);
  EXPECT_EQ(udp_port_unshareable(shared.port), "");  // shared, as Fast DDS shares it
}

// Domain 29 is this test's own (tests/README.md, "DDS domains").
TEST(UdpPort, AParticipantWhoseDiscoveryPortIsHeldRefusesToStart) {
  ParticipantOptions o;
  o.domain_id = 29;
  o.name = "ports-test";
  o.profiles_file = AVF_QOS_FILE;
  {
    Participant fine(o);  // nothing holds the port: it joins
    EXPECT_EQ(fine.domain_id(), 29);
  }
  Held exclusive(false, domain_ports(29).discovery);
  ASSERT_EQ(exclusive.port, domain_ports(29).discovery) << "port 14650 busy on this host";
  try {
    Participant refused(o);
    FAIL() << "a participant that cannot hear its domain was created";
  } catch (const DdsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot discover anyone on DDS domain 29"), std::string::npos) << what;
    EXPECT_NE(what.find("UDP port 14650 is held"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace avf::dds
