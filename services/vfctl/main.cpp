// vfctl: the operator console. Joins the DDS domain as a plain participant (no
// heartbeat) and talks to the services over their topics.
//
//   vfctl [--domain N] [--profiles FILE] status [--wait S] [--expect a,b,...] [--json]
//   vfctl [--domain N] echo TOPIC [--count N] [--timeout S]
//   vfctl [--domain N] pub TOPIC JSON
//   vfctl topics
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "avf/dds/json.hpp"
#include "avf/dds/participant.hpp"
#include "avf/periodic_loop.hpp"

#ifndef AVF_DEFAULT_QOS_FILES
#define AVF_DEFAULT_QOS_FILES ""
#endif

namespace avf {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
constexpr int kExitMissing = 3;  // status --expect: a process is missing or not running

void usage(std::ostream& os) {
  os << "usage: vfctl [--domain N] [--profiles FILE] COMMAND ...\n\n"
        "commands:\n"
        "  status [--wait S] [--expect NAME,...] [--json]\n"
        "        one line per process whose heartbeat is seen within S seconds (default 2):\n"
        "        name, state, last heartbeat age, pid, loop rate, status. With --expect,\n"
        "        exits 3 unless every named process is seen in state RUNNING.\n"
        "  echo TOPIC [--count N] [--timeout S]\n"
        "        prints samples of TOPIC as JSON lines (N samples, default unlimited;\n"
        "        exits 1 if fewer than N arrive within S seconds).\n"
        "  pub TOPIC JSON\n"
        "        publishes one sample (absent fields keep their defaults).\n"
        "  topics\n"
        "        lists every topic with its type and QoS profile.\n\n"
        "The domain is --domain, else AVF_DOMAIN_ID, else 0. The QoS profiles are --profiles,\n"
        "else FASTDDS_DEFAULT_PROFILES_FILE, else the installed configs/qos/avf_qos.xml.\n";
}

std::optional<double> parse_double(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v) || v < 0) return std::nullopt;
  return v;
}

std::filesystem::path default_profiles() {
  if (const char* env = std::getenv("FASTDDS_DEFAULT_PROFILES_FILE"); env && *env) return env;
  std::stringstream ss(AVF_DEFAULT_QOS_FILES);
  std::string candidate;
  while (std::getline(ss, candidate, ':')) {
    if (!candidate.empty() && std::filesystem::exists(candidate)) return candidate;
  }
  return {};
}

const char* state_name(msg::ProcessState s) {
  switch (s) {
    case msg::PROCESS_STARTING: return "STARTING";
    case msg::PROCESS_RUNNING: return "RUNNING";
    case msg::PROCESS_DEGRADED: return "DEGRADED";
    case msg::PROCESS_STOPPING: return "STOPPING";
    case msg::PROCESS_FAULT: return "FAULT";
  }
  return "?";
}

struct Seen {
  msg::Heartbeat last;
  std::int64_t received_ns = 0;
  std::uint64_t count = 0;
};

int cmd_status(dds::Participant& participant, const std::vector<std::string>& args) {
  double wait_s = 2.0;
  std::vector<std::string> expect;
  bool json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--wait" && i + 1 < args.size()) {
      auto v = parse_double(args[++i]);
      if (!v) { std::cerr << "vfctl status: --wait takes seconds\n"; return kExitUsage; }
      wait_s = *v;
    } else if (args[i] == "--expect" && i + 1 < args.size()) {
      std::stringstream ss(args[++i]);
      std::string n;
      while (std::getline(ss, n, ',')) if (!n.empty()) expect.push_back(n);
    } else if (args[i] == "--json") {
      json = true;
    } else {
      std::cerr << "vfctl status: unknown argument '" << args[i] << "'\n";
      return kExitUsage;
    }
  }
  std::mutex m;
  std::condition_variable cv;
  std::map<std::string, Seen> seen;  // keyed by name + pid: a restarted process is new
  dds::Reader<msg::Heartbeat> reader(participant, [&](const msg::Heartbeat& hb, const auto&) {
    std::lock_guard lock(m);
    auto& s = seen[hb.name().to_string() + "#" + std::to_string(hb.pid())];
    s.last = hb;
    s.received_ns = monotonic_ns();
    ++s.count;
    cv.notify_all();
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  auto all_expected_running = [&] {
    for (const auto& e : expect) {
      bool ok = false;
      for (const auto& [k, s] : seen) ok |= s.last.name() == e && s.last.state() == msg::PROCESS_RUNNING;
      if (!ok) return false;
    }
    return true;
  };
  {
    std::unique_lock lock(m);
    // With --expect, stop early once every expected process is seen running.
    cv.wait_until(lock, deadline, [&] { return !expect.empty() && all_expected_running(); });
  }
  std::lock_guard lock(m);
  // Keep only the newest pid per name (an old pid of a restarted process is history).
  std::map<std::string, const Seen*> newest;
  for (const auto& [k, s] : seen) {
    auto& slot = newest[s.last.name().to_string()];
    if (slot == nullptr || s.received_ns > slot->received_ns) slot = &s;
  }
  const std::int64_t now = monotonic_ns();
  if (json) {
    for (const auto& [name, s] : newest) {
      auto j = dds::to_json(s->last);
      j["age_s"] = static_cast<double>(now - s->received_ns) / 1e9;
      j["state_name"] = state_name(s->last.state());
      std::cout << j.dump() << "\n";
    }
  } else {
    std::cout << std::left << std::setw(20) << "PROCESS" << std::setw(10) << "STATE"
              << std::setw(9) << "AGE[s]" << std::setw(9) << "PID" << std::setw(11) << "LOOP[Hz]"
              << std::setw(10) << "OVERRUNS" << "STATUS\n";
    for (const auto& [name, s] : newest) {
      std::ostringstream age, rate;
      age << std::fixed << std::setprecision(2) << static_cast<double>(now - s->received_ns) / 1e9;
      rate << std::fixed << std::setprecision(1) << s->last.loop_rate_hz();
      std::cout << std::left << std::setw(20) << name << std::setw(10) << state_name(s->last.state())
                << std::setw(9) << age.str() << std::setw(9) << s->last.pid() << std::setw(11)
                << rate.str() << std::setw(10) << s->last.loop_overruns() << s->last.status() << "\n";
    }
    if (newest.empty()) std::cout << "(no heartbeat within " << wait_s << " s on domain "
                                  << participant.domain_id() << ")\n";
  }
  if (!expect.empty() && !all_expected_running()) {
    for (const auto& e : expect) {
      if (!newest.count(e)) std::cerr << "vfctl status: no heartbeat from " << e << "\n";
      else if (newest[e]->last.state() != msg::PROCESS_RUNNING)
        std::cerr << "vfctl status: " << e << " is " << state_name(newest[e]->last.state()) << "\n";
    }
    return kExitMissing;
  }
  return kExitOk;
}

int cmd_echo(dds::Participant& participant, const std::vector<std::string>& args) {
  if (args.empty()) { std::cerr << "vfctl echo: TOPIC missing\n"; return kExitUsage; }
  std::uint64_t count = 0;  // 0: unlimited
  double timeout_s = 0;     // 0: none
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--count" && i + 1 < args.size()) {
      auto v = parse_double(args[++i]);
      if (!v || *v < 1) { std::cerr << "vfctl echo: --count takes a positive integer\n"; return kExitUsage; }
      count = static_cast<std::uint64_t>(*v);
    } else if (args[i] == "--timeout" && i + 1 < args.size()) {
      auto v = parse_double(args[++i]);
      if (!v) { std::cerr << "vfctl echo: --timeout takes seconds\n"; return kExitUsage; }
      timeout_s = *v;
    } else {
      std::cerr << "vfctl echo: unknown argument '" << args[i] << "'\n";
      return kExitUsage;
    }
  }
  int rc = kExitOk;
  const bool known = dds::with_topic_type(args[0], [&]<class T>() {
    std::mutex m;
    std::condition_variable cv;
    std::uint64_t printed = 0;
    dds::Reader<T> reader(participant, [&](const T& sample, const auto&) {
      std::lock_guard lock(m);
      if (count != 0 && printed >= count) return;
      std::cout << dds::to_json(sample).dump() << std::endl;
      ++printed;
      cv.notify_all();
    });
    std::unique_lock lock(m);
    auto done = [&] { return count != 0 && printed >= count; };
    if (timeout_s > 0) {
      cv.wait_for(lock, std::chrono::duration<double>(timeout_s), done);
    } else {
      cv.wait(lock, done);
    }
    if (count != 0 && printed < count) {
      std::cerr << "vfctl echo: " << printed << " of " << count << " samples within " << timeout_s << " s\n";
      rc = kExitFailure;
    }
  });
  if (!known) {
    std::cerr << "vfctl echo: unknown topic '" << args[0] << "' (vfctl topics lists them)\n";
    return kExitUsage;
  }
  return rc;
}

int cmd_pub(dds::Participant& participant, const std::vector<std::string>& args) {
  if (args.size() != 2) { std::cerr << "vfctl pub: usage: pub TOPIC JSON\n"; return kExitUsage; }
  int rc = kExitOk;
  const bool known = dds::with_topic_type(args[0], [&]<class T>() {
    T sample;
    try {
      dds::from_json(nlohmann::json::parse(args[1]), sample);
    } catch (const std::exception& e) {
      std::cerr << "vfctl pub: bad sample: " << e.what() << "\n";
      rc = kExitUsage;
      return;
    }
    dds::Writer<T> writer(participant);
    // Give discovery a moment so the sample reaches readers that exist now.
    for (int i = 0; i < 100 && writer.matched_readers() == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!writer.write(sample)) { std::cerr << "vfctl pub: write failed\n"; rc = kExitFailure; return; }
    writer.raw().wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  });
  if (!known) {
    std::cerr << "vfctl pub: unknown topic '" << args[0] << "'\n";
    return kExitUsage;
  }
  return rc;
}

}  // namespace
}  // namespace avf

int main(int argc, char** argv) {
  using avf::kExitUsage;
  std::vector<std::string> args(argv + 1, argv + argc);
  int domain = 0;
  if (const char* env = std::getenv("AVF_DOMAIN_ID"); env && *env) domain = std::atoi(env);
  std::filesystem::path profiles = avf::default_profiles();
  std::size_t i = 0;
  for (; i < args.size(); ++i) {
    if (args[i] == "--domain" && i + 1 < args.size()) {
      domain = std::atoi(args[++i].c_str());
    } else if (args[i] == "--profiles" && i + 1 < args.size()) {
      profiles = args[++i];
    } else if (args[i] == "--help" || args[i] == "-h") {
      avf::usage(std::cout);
      return 0;
    } else {
      break;
    }
  }
  if (i == args.size()) { avf::usage(std::cerr); return kExitUsage; }
  const std::string command = args[i];
  const std::vector<std::string> rest(args.begin() + static_cast<long>(i) + 1, args.end());
  if (domain < 0 || domain > 232) { std::cerr << "vfctl: domain must be in [0, 232]\n"; return kExitUsage; }
  if (command == "topics") {
    for (const auto& t : avf::topics::kAll) std::cout << t.name << "  " << t.type << "  " << t.qos << "\n";
    return 0;
  }
  try {
    avf::dds::ParticipantOptions o;
    o.domain_id = domain;
    o.name = "vfctl";
    o.profiles_file = profiles;
    avf::dds::Participant participant(o);
    if (command == "status") return avf::cmd_status(participant, rest);
    if (command == "echo") return avf::cmd_echo(participant, rest);
    if (command == "pub") return avf::cmd_pub(participant, rest);
    std::cerr << "vfctl: unknown command '" << command << "'\n";
    avf::usage(std::cerr);
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "vfctl: " << e.what() << "\n";
    return avf::kExitFailure;
  }
}
