// vfctl status: the processes seen on the domain, from their heartbeats.
#include <chrono>
#include <condition_variable>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>

#include "avf/core/periodic_loop.hpp"
#include "avf/dds/json.hpp"
#include "console.hpp"

namespace avf::vfctl {
namespace {

struct StatusOptions {
  double wait_s = 2.0;
  std::string expect;  // comma-separated process names
  bool json = false;
  bool allow_degraded = false;
  std::int64_t expect_peers = 0;  // with --expect: each one's dds_peers counter at least this
};

// A heartbeat's counter `name`, or -1.
std::int64_t counter_of(const msg::Heartbeat& hb, const char* name) {
  for (const auto& c : hb.counters())
    if (c.name() == name) return c.value();
  return -1;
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

int run_status(Console& console, const StatusOptions& o) {
  std::vector<std::string> expect;
  {
    std::stringstream ss(o.expect);
    std::string n;
    while (std::getline(ss, n, ',')) if (!n.empty()) expect.push_back(n);
  }
  auto& participant = console.participant();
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
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  auto up = [&](msg::ProcessState s) {
    return s == msg::PROCESS_RUNNING || (o.allow_degraded && s == msg::PROCESS_DEGRADED);
  };
  auto meshed = [&](const msg::Heartbeat& hb) { return o.expect_peers <= 0 || counter_of(hb, "dds_peers") >= o.expect_peers; };
  auto all_expected_running = [&] {
    for (const auto& e : expect) {
      bool ok = false;
      for (const auto& [k, s] : seen) ok |= s.last.name() == e && up(s.last.state()) && meshed(s.last);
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
  if (o.json) {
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
    if (newest.empty()) {
      std::cout << "(no heartbeat within " << o.wait_s << " s on domain " << participant.domain_id() << ")\n";
    }
  }
  if (!expect.empty() && !all_expected_running()) {
    for (const auto& e : expect) {
      if (!newest.count(e)) {
        std::cerr << "vfctl status: no heartbeat from " << e << "\n";
      } else if (!up(newest[e]->last.state())) {
        std::cerr << "vfctl status: " << e << " is " << state_name(newest[e]->last.state()) << "\n";
      } else if (!meshed(newest[e]->last)) {
        std::cerr << "vfctl status: " << e << " is matched with " << counter_of(newest[e]->last, "dds_peers")
                  << " DDS participants, fewer than " << o.expect_peers << "\n";
      }
    }
    return kExitMissing;
  }
  return kExitOk;
}

}  // namespace

void add_status(CLI::App& app, Command& chosen) {
  auto o = std::make_shared<StatusOptions>();
  auto* sub = app.add_subcommand("status", "The processes on the domain, from their heartbeats");
  sub->footer(
      "One line per process whose heartbeat is seen within --wait seconds: name, state, last\n"
      "heartbeat age, pid, loop rate, overruns, status. With --expect, exits 3 unless every\n"
      "named process is seen RUNNING (or DEGRADED, with --allow-degraded: up, but an input\n"
      "is missing).");
  sub->add_option("--wait", o->wait_s, "seconds to listen for heartbeats")
      ->check(kSeconds)
      ->capture_default_str();
  sub->add_option("--expect", o->expect, "processes that must be up, comma-separated")
      ->type_name("NAME,...");
  sub->add_flag("--allow-degraded", o->allow_degraded, "with --expect: DEGRADED counts as up");
  sub->add_option("--expect-peers", o->expect_peers,
                  "with --expect: each must be matched with at least N DDS participants (its dds_peers counter; "
                  "this vfctl counts): a secured lab's mesh is complete (docs/security.md)")
      ->check(kPositiveInteger);
  sub->add_flag("--json", o->json, "one heartbeat per line as JSON, with age_s and state_name");
  on_chosen(sub, chosen, o, run_status);
}

}  // namespace avf::vfctl
