// The UDP ports a DDS domain uses on a host, and two ways the host can take them from
// it. RTPS maps a domain to fixed ports (Fast DDS's defaults: 7400 + 250 x domain for
// the discovery multicast, then two ports per participant), and Fast DDS binds the
// discovery port with SO_REUSEADDR so that every process of the domain shares it. A
// socket of another program bound to that port without sharing it makes Fast DDS's bind
// fail without an error, and the process then hears no other participant at all (seen
// in CI: logger_outages, a logger nobody discovered for 20 s). From domain 102 up, the
// ports lie inside Linux's default ephemeral range (32768-60999), where any program's
// outgoing socket may land on them by chance. docs/running.md, "DDS domains and ports".
#pragma once

#include <filesystem>
#include <string>

namespace avf::dds {

// A domain's ports: the discovery multicast port and the span of the unicast ports of
// its first `participants` participants on one host.
struct DomainPorts {
  int discovery = 0;
  int first = 0;
  int last = 0;
};
// Fast DDS's default port mapping (its PortParameters: PB 7400, DG 250, PG 2, d0 0,
// d1 10, d3 11), the one Participant's discovery-port check reads from the QoS too.
DomainPorts domain_ports(int domain_id, int participants = 16);

// Empty when a socket sharing the address (SO_REUSEADDR, as Fast DDS's) can bind UDP
// `port` on this host; else why not, naming the port and how to find the holder.
std::string udp_port_unshareable(int port);

// Empty when none of `ports` lies in the host's ephemeral range (read from
// `sysctl_dir`/ip_local_port_range) outside its reserved ports (ip_local_reserved_ports);
// else a warning that says which ports and what to do. Unreadable files: empty.
std::string ephemeral_port_warning(int domain_id, const DomainPorts& ports,
                                   const std::filesystem::path& sysctl_dir = "/proc/sys/net/ipv4");

}  // namespace avf::dds
