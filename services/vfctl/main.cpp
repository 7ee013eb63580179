// vfctl: the operator console. Joins the DDS domain as a plain participant (no
// heartbeat) and talks to the services over their topics.
//
//   vfctl [--domain N] [--profiles FILE] status [--wait S] [--expect a,b,...] [--json]
//   vfctl [--domain N] echo TOPIC [--count N] [--timeout S]
//   vfctl [--domain N] pub TOPIC JSON
//   vfctl topics
//   vfctl [--domain N] session start [ID] | stop
//   vfctl [--domain N] trial start --subject S --task 1|2|3 --condition free|vf | stop [--outcome O]
//   vfctl export SESSION --csv DIR [--sessions-dir DIR]
#include <unistd.h>

#include <fstream>
#include <optional>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "avf/dds/json.hpp"
#include "avf/dds/participant.hpp"
#include "avf/periodic_loop.hpp"
#include "export.hpp"
#include "offline.hpp"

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
        "  status [--wait S] [--expect NAME,...] [--allow-degraded] [--json]\n"
        "        one line per process whose heartbeat is seen within S seconds (default 2):\n"
        "        name, state, last heartbeat age, pid, loop rate, status. With --expect,\n"
        "        exits 3 unless every named process is seen in state RUNNING (or DEGRADED,\n"
        "        with --allow-degraded: up, but an input is missing).\n"
        "  echo TOPIC [--count N] [--timeout S]\n"
        "        prints samples of TOPIC as JSON lines (N samples, default unlimited;\n"
        "        exits 1 if fewer than N arrive within S seconds).\n"
        "  pub TOPIC JSON\n"
        "        publishes one sample (absent fields keep their defaults).\n"
        "  topics\n"
        "        lists every topic with its type and QoS profile.\n"
        "  path list | select ID | delete ID | import FILE | record start|stop [--name N]\n"
        "        the path library of path-server; * marks the active path.\n"
        "  emg calibrate rest|mvc --seconds N [--subject S]\n"
        "        record the rest level or the maximum voluntary contraction (intent-estimator).\n"
        "  emg process EMG.csv --config CFG.json -o OUT.csv\n"
        "        runs the EMG chain on a recording (MAV per channel, gamma, clutch), offline.\n"
        "  fixture on | off\n"
        "        switch the fixture (free-motion trials run with it off).\n"
        "  robot reset\n"
        "        simulation: robot-driver puts the robot back at its start pose, at rest\n"
        "        (refused unless the driver is idle: pedal released).\n"
        "  path fit DEMO.csv -o PATH.json [--name N] [--closed] [--resample-step M]\n"
        "           [--smoothing M] [--table-step M]\n"
        "        fits a path to a demonstration (columns t,x,y,z,ax,ay,az), offline.\n"
        "  fixture replay --path PATH.json [--params PARAMS.json] TRAJ.csv -o OUT.csv\n"
        "        runs the fixture law on a trajectory (t,x,y,z,vx,vy,vz,fx,fy,fz,gamma), offline.\n"
        "  session start [ID] | stop\n"
        "        opens (ID, or one generated from the UTC time) or closes the experiment-logger's session.\n"
        "  trial start --subject S --task 1|2|3 --condition free|vf\n"
        "  trial stop [--outcome completed|aborted]\n"
        "        starts or stops a trial; the stop answers with the trial's metrics (docs/logger.md).\n"
        "  export SESSION --csv DIR [--sessions-dir DIR]\n"
        "        writes one CSV per table of a session database, offline. SESSION is a database\n"
        "        file or a session id looked up in --sessions-dir, else AVF_SESSIONS_DIR, else var/sessions.\n\n"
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
  bool allow_degraded = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--allow-degraded") {
      allow_degraded = true;
    } else if (args[i] == "--wait" && i + 1 < args.size()) {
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
      for (const auto& [k, s] : seen) {
        ok |= s.last.name() == e && (s.last.state() == msg::PROCESS_RUNNING ||
                                     (allow_degraded && s.last.state() == msg::PROCESS_DEGRADED));
      }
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
      else if (newest[e]->last.state() != msg::PROCESS_RUNNING &&
               !(allow_degraded && newest[e]->last.state() == msg::PROCESS_DEGRADED))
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

// Sends a SessionCommand and waits for the CommandReply with its id.
int send_command(dds::Participant& participant, msg::SessionCommand cmd, double timeout_s = 10.0) {
  cmd.stamp_ns(wall_clock_ns());
  cmd.command_id(static_cast<std::uint64_t>(wall_clock_ns()) ^ (static_cast<std::uint64_t>(::getpid()) << 48));
  std::mutex m;
  std::condition_variable cv;
  std::optional<msg::CommandReply> reply;
  dds::Reader<msg::CommandReply> reader(participant, [&](const msg::CommandReply& r, const auto&) {
    std::lock_guard lock(m);
    if (r.command_id() == cmd.command_id() && !reply) {
      reply = r;
      cv.notify_all();
    }
  });
  dds::Writer<msg::SessionCommand> writer(participant);
  for (int i = 0; i < 150 && writer.matched_readers() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (writer.matched_readers() == 0) {
    std::cerr << "vfctl: no service subscribes to commands on domain " << participant.domain_id() << "\n";
    return kExitFailure;
  }
  // Several services read commands and discovery reaches them one by one: a command
  // written when only some of them had matched is lost for the others (a volatile
  // topic). So learn from the heartbeats (1 Hz) which command readers are alive, wait
  // until the writer has matched at least that many readers, then give the readers'
  // side of the match a moment.
  {
    static constexpr const char* kReaders[] = {"experiment-logger", "fixture-controller", "path-server",
                                               "intent-estimator", "sim-operator", "robot-driver"};
    std::mutex hm;
    std::set<std::string> alive;
    dds::Reader<msg::Heartbeat> hb_reader(participant, [&](const msg::Heartbeat& hb, const auto&) {
      const std::string n = hb.name().to_string();
      for (const char* r : kReaders) {
        if (n == r) {
          std::lock_guard lock(hm);
          alive.insert(n);
        }
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    std::size_t expected = 0;
    {
      std::lock_guard lock(hm);
      expected = alive.size();
    }
    for (int i = 0; i < 250 && (writer.matched_readers() < expected || reader.matched_writers() == 0); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  writer.write(cmd);
  std::unique_lock lock(m);
  if (!cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return reply.has_value(); })) {
    std::cerr << "vfctl: no reply within " << timeout_s << " s\n";
    return kExitFailure;
  }
  (reply->ok() ? std::cout : std::cerr) << reply->responder() << ": " << reply->message() << "\n";
  return reply->ok() ? kExitOk : kExitFailure;
}

int cmd_path(dds::Participant& participant, const std::vector<std::string>& args) {
  if (args.empty()) { std::cerr << "vfctl path: list | select ID | delete ID | import FILE | record start|stop [--name N]\n"; return kExitUsage; }
  msg::SessionCommand c;
  c.target("path-server");
  const auto& verb = args[0];
  if (verb == "list") {
    int rc = kExitFailure;
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    dds::Reader<msg::PathLibraryIndex> reader(participant, [&](const msg::PathLibraryIndex& idx, const auto&) {
      std::lock_guard lock(m);
      if (done) return;
      std::cout << std::left << std::setw(2) << "" << std::setw(44) << "ID" << std::setw(10) << "LENGTH[m]" << "NAME\n";
      for (const auto& e : idx.entries()) {
        const bool active = e.path_id() == idx.active_id();
        std::ostringstream len;
        len << std::fixed << std::setprecision(4) << e.length();
        std::cout << std::left << std::setw(2) << (active ? "*" : "") << std::setw(44) << e.path_id()
                  << std::setw(10) << len.str() << e.name() << (e.has_demonstration() ? "" : " (no demonstration)") << "\n";
      }
      std::cout << idx.entries().size() << " paths; active: "
                << (idx.active_id().size() ? idx.active_id().to_string() + " v" + std::to_string(idx.active_version()) : "none")
                << (idx.recording() ? "; recording" : "") << "\n";
      done = true;
      rc = kExitOk;
      cv.notify_all();
    });
    std::unique_lock lock(m);
    if (!cv.wait_for(lock, std::chrono::seconds(5), [&] { return done; })) std::cerr << "vfctl path list: no path-server answered\n";
    return rc;
  }
  if ((verb == "select" || verb == "delete") && args.size() == 2) {
    c.kind(verb == "select" ? msg::COMMAND_PATH_SELECT : msg::COMMAND_PATH_DELETE);
    c.text(args[1]);
    return send_command(participant, c);
  }
  if (verb == "import" && args.size() == 2) {
    std::ifstream in(args[1]);
    if (!in) { std::cerr << "vfctl path import: cannot read " << args[1] << "\n"; return kExitFailure; }
    std::stringstream ss;
    ss << in.rdbuf();
    if (ss.str().size() > 4096) {
      std::cerr << "vfctl path import: " << args[1] << " is " << ss.str().size()
                << " bytes; over DDS at most 4096 fit: copy the file into the library directory instead\n";
      return kExitFailure;
    }
    c.kind(msg::COMMAND_PATH_IMPORT);
    c.text(ss.str());
    return send_command(participant, c, 30.0);
  }
  if (verb == "record" && args.size() >= 2 && (args[1] == "start" || args[1] == "stop")) {
    c.kind(args[1] == "start" ? msg::COMMAND_PATH_RECORD_START : msg::COMMAND_PATH_RECORD_STOP);
    if (args.size() == 4 && args[2] == "--name") c.text(args[3]);
    else if (args.size() != 2) { std::cerr << "vfctl path record start|stop [--name NAME]\n"; return kExitUsage; }
    return send_command(participant, c, 30.0);
  }
  std::cerr << "vfctl path: unknown or incomplete command\n";
  return kExitUsage;
}

int cmd_emg(dds::Participant& participant, const std::vector<std::string>& args) {
  // vfctl emg calibrate rest|mvc --seconds N [--subject S]
  if (args.size() >= 2 && args[0] == "calibrate" && (args[1] == "rest" || args[1] == "mvc")) {
    double seconds = 5.0;
    std::string subject;
    for (std::size_t i = 2; i + 1 < args.size(); i += 2) {
      if (args[i] == "--seconds") {
        auto v = parse_double(args[i + 1]);
        if (!v || *v <= 0 || *v > 120) { std::cerr << "vfctl emg calibrate: --seconds in (0, 120]\n"; return kExitUsage; }
        seconds = *v;
      } else if (args[i] == "--subject") {
        subject = args[i + 1];
      } else {
        std::cerr << "vfctl emg calibrate: unknown option " << args[i] << "\n";
        return kExitUsage;
      }
    }
    if (args.size() % 2 != 0) { std::cerr << "vfctl emg calibrate: option without value\n"; return kExitUsage; }
    msg::SessionCommand c;
    c.kind(args[1] == "rest" ? msg::COMMAND_EMG_CALIBRATE_REST : msg::COMMAND_EMG_CALIBRATE_MVC);
    c.target("intent-estimator");
    c.value(seconds);
    c.subject(subject);
    std::cout << "recording " << args[1] << " for " << seconds << " s (plus the settle time)...\n";
    return send_command(participant, c, seconds + 15.0);
  }
  std::cerr << "vfctl emg: calibrate rest|mvc --seconds N [--subject S] | process EMG.csv --config CFG.json -o OUT.csv\n";
  return kExitUsage;
}

int cmd_fixture(dds::Participant& participant, const std::vector<std::string>& args) {
  if (args.size() == 1 && (args[0] == "on" || args[0] == "off")) {
    msg::SessionCommand c;
    c.kind(msg::COMMAND_FIXTURE_ENABLE);
    c.target("fixture-controller");
    c.value(args[0] == "on" ? 1.0 : 0.0);
    return send_command(participant, c);
  }
  std::cerr << "vfctl fixture: on | off | replay ...\n";
  return kExitUsage;
}

int cmd_robot(dds::Participant& participant, const std::vector<std::string>& args) {
  if (args.size() == 1 && args[0] == "reset") {
    msg::SessionCommand c;
    c.kind(msg::COMMAND_SIM_RESET_ROBOT);
    c.target("robot-driver");
    return send_command(participant, c);
  }
  std::cerr << "vfctl robot: reset\n";
  return kExitUsage;
}

// Session and trial commands of experiment-logger (issue 7). Arguments are checked here
// too, so a typo is reported before anything goes over DDS.
int cmd_session(dds::Participant& participant, const std::vector<std::string>& args) {
  msg::SessionCommand c;
  c.target("experiment-logger");
  if (!args.empty() && args[0] == "start" && args.size() <= 2) {
    c.kind(msg::COMMAND_SESSION_START);
    if (args.size() == 2) c.text(args[1]);
    return send_command(participant, c);
  }
  if (args.size() == 1 && args[0] == "stop") {
    c.kind(msg::COMMAND_SESSION_STOP);
    return send_command(participant, c);
  }
  std::cerr << "vfctl session: start [ID] | stop\n";
  return kExitUsage;
}

int cmd_trial(dds::Participant& participant, const std::vector<std::string>& args) {
  msg::SessionCommand c;
  c.target("experiment-logger");
  if (!args.empty() && args[0] == "start") {
    std::string subject, condition;
    int task = 0;
    for (std::size_t i = 1; i < args.size(); i += 2) {
      if (i + 1 >= args.size()) { std::cerr << "vfctl trial start: " << args[i] << " needs a value\n"; return kExitUsage; }
      if (args[i] == "--subject") subject = args[i + 1];
      else if (args[i] == "--task") {
        const auto& t = args[i + 1];
        if (t != "1" && t != "2" && t != "3") { std::cerr << "vfctl trial start: --task must be 1, 2 or 3 (got '" << t << "')\n"; return kExitUsage; }
        task = t[0] - '0';
      } else if (args[i] == "--condition") condition = args[i + 1];
      else { std::cerr << "vfctl trial start: unknown option " << args[i] << "\n"; return kExitUsage; }
    }
    if (subject.empty() || task == 0 || condition.empty()) {
      std::cerr << "vfctl trial start: --subject S --task 1|2|3 --condition free|vf are all required\n";
      return kExitUsage;
    }
    if (subject.size() > 64) { std::cerr << "vfctl trial start: --subject is at most 64 characters\n"; return kExitUsage; }
    if (condition != "free" && condition != "vf") {
      std::cerr << "vfctl trial start: --condition must be free or vf (got '" << condition << "')\n";
      return kExitUsage;
    }
    c.kind(msg::COMMAND_TRIAL_START);
    c.subject(subject);
    c.task(static_cast<std::uint32_t>(task));
    c.condition(condition == "vf" ? msg::CONDITION_VF : msg::CONDITION_FREE);
    return send_command(participant, c);
  }
  if (!args.empty() && args[0] == "stop") {
    std::string outcome = "completed";
    if (args.size() == 3 && args[1] == "--outcome") outcome = args[2];
    else if (args.size() != 1) { std::cerr << "vfctl trial stop [--outcome completed|aborted]\n"; return kExitUsage; }
    if (outcome != "completed" && outcome != "aborted") {
      std::cerr << "vfctl trial stop: --outcome must be completed or aborted (got '" << outcome << "')\n";
      return kExitUsage;
    }
    c.kind(msg::COMMAND_TRIAL_STOP);
    c.text(outcome);
    return send_command(participant, c, 60.0);  // the metrics are computed before the reply
  }
  std::cerr << "vfctl trial: start --subject S --task 1|2|3 --condition free|vf | stop [--outcome completed|aborted]\n";
  return kExitUsage;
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
  // Offline modes: files in, files out, no DDS.
  if (command == "path" && !rest.empty() && rest[0] == "fit") {
    return avf::vfctl::path_fit({rest.begin() + 1, rest.end()});
  }
  if (command == "emg" && !rest.empty() && rest[0] == "process") {
    return avf::vfctl::emg_process({rest.begin() + 1, rest.end()});
  }
  if (command == "fixture" && !rest.empty() && rest[0] == "replay") {
    return avf::vfctl::fixture_replay({rest.begin() + 1, rest.end()});
  }
  if (command == "export") {
    return avf::vfctl::export_session(rest);
  }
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
    if (command == "path") return avf::cmd_path(participant, rest);
    if (command == "fixture") return avf::cmd_fixture(participant, rest);
    if (command == "emg") return avf::cmd_emg(participant, rest);
    if (command == "robot") return avf::cmd_robot(participant, rest);
    if (command == "session") return avf::cmd_session(participant, rest);
    if (command == "trial") return avf::cmd_trial(participant, rest);
    std::cerr << "vfctl: unknown command '" << command << "'\n";
    avf::usage(std::cerr);
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "vfctl: " << e.what() << "\n";
    return avf::kExitFailure;
  }
}
