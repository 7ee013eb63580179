#include "avf/dds/ports.hpp"

#include <fastdds/rtps/common/PortParameters.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace avf::dds {

namespace {
// Fast DDS's defaults, the mapping every participant of ours uses (configs/qos sets none).
const eprosima::fastrtps::rtps::PortParameters kPorts;
int domain_base(int domain_id) { return static_cast<int>(kPorts.portBase + kPorts.domainIDGain * domain_id); }
}  // namespace

DomainPorts domain_ports(int domain_id, int participants) {
  const int base = domain_base(domain_id);
  return {base + static_cast<int>(kPorts.offsetd0), base + static_cast<int>(kPorts.offsetd1),
          base + static_cast<int>(kPorts.offsetd3 + kPorts.participantIDGain * (participants - 1))};
}

std::string udp_port_unshareable(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return {};  // no socket to probe with: nothing to say about the port
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  const bool bound = ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  const int err = errno;
  ::close(fd);
  if (bound || err != EADDRINUSE) return {};
  const std::string p = std::to_string(port);
  return "UDP port " + p + " is held by a socket that does not share it (`ss -uapn 'sport = :" + p +
         "'` names the program)";
}

namespace {
// "8080,9148,50000-50010" -> whether `port` is in it.
bool in_port_list(const std::string& list, int port) {
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    int lo = 0, hi = 0;
    char dash = 0;
    std::stringstream one(item);
    if (!(one >> lo)) continue;
    hi = lo;
    if (one >> dash && dash == '-' && !(one >> hi)) continue;
    if (port >= lo && port <= hi) return true;
  }
  return false;
}
}  // namespace

std::string ephemeral_port_warning(int domain_id, const DomainPorts& ports, const std::filesystem::path& sysctl_dir) {
  std::ifstream range(sysctl_dir / "ip_local_port_range");
  int lo = 0, hi = 0;
  if (!(range >> lo >> hi) || lo > hi) return {};
  std::string reserved;
  std::ifstream(sysctl_dir / "ip_local_reserved_ports") >> reserved;
  std::vector<int> exposed;
  auto consider = [&](int port) {
    if (port >= lo && port <= hi && !in_port_list(reserved, port)) exposed.push_back(port);
  };
  consider(ports.discovery);
  for (int p = ports.first; p <= ports.last; ++p) consider(p);
  if (exposed.empty()) return {};
  // The highest domain whose ports, spread as these are, all lie below the range.
  const int top_domain = (lo - 1 - domain_base(0) - (ports.last - domain_base(domain_id))) /
                         static_cast<int>(kPorts.domainIDGain);
  std::ostringstream out;
  out << "DDS domain " << domain_id << " uses UDP ports " << ports.discovery << " and " << ports.first << "-"
      << ports.last << ", " << exposed.size() << " of them inside this host's ephemeral range " << lo << "-" << hi
      << " (net.ipv4.ip_local_port_range): any program's outgoing socket may take one, and a taken discovery port ("
      << ports.discovery << ") leaves this process hearing nobody. Use a domain of 0-" << top_domain
      << ", or reserve the ports: sysctl -w net.ipv4.ip_local_reserved_ports=" << ports.discovery << "-"
      << ports.last << " (docs/running.md, \"DDS domains and ports\")";
  return out.str();
}

}  // namespace avf::dds
