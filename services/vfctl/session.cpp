// vfctl session and trial: experiment-logger's sessions and trials (docs/logger.md).
// Arguments are checked here too, so a typo is reported (exit 2) before anything goes
// over DDS.
#include <chrono>
#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>

#include "console.hpp"

namespace avf::vfctl {
namespace {

struct TrialStartOptions {
  std::string subject;
  std::string task;       // 1 | 2 | 3
  std::string condition;  // free | vf
};

// The subject travels in a bounded string (idl/Session.idl).
constexpr std::size_t kMaxSubject = 64;

msg::SessionCommand to_logger(msg::CommandKind kind) {
  msg::SessionCommand c;
  c.target("experiment-logger");
  c.kind(kind);
  return c;
}

struct TrialWaitOptions {
  double timeout_s = 600.0;
  double progress_s = 0.0;  // 0: no progress lines
};

// The value of a heartbeat counter, or 0 if the process has none of that name.
std::uint64_t counter(const msg::Heartbeat& hb, const char* name) {
  for (const auto& c : hb.counters()) if (c.name() == name) return c.value();
  return 0;
}

// One progress line: sim-operator's simulated trial time and the rate against `elapsed_s`,
// its status, robot-driver's status. Empty until both heartbeats have been seen.
std::string progress_line(const std::map<std::string, msg::Heartbeat>& last, double elapsed_s) {
  const auto so = last.find("sim-operator"), rd = last.find("robot-driver");
  if (so == last.end() || rd == last.end()) return {};
  const double sim_s = static_cast<double>(counter(so->second, "trial_sim_time_ms")) / 1e3;
  char line[200];
  std::snprintf(line, sizeof line, "sim %5.1f s, %4.2fx real time | %-34.34s | driver %.20s", sim_s,
                sim_s / std::max(1.0, elapsed_s), so->second.status().c_str(), rd->second.status().c_str());
  return line;
}

// vfctl trial wait: blocks until experiment-logger's latched SessionState says no trial is
// running. One participant for the whole wait, so a script that watches a trial does not
// join the domain again every few seconds (each join is discovery work for every process).
int run_trial_wait(Console& console, const TrialWaitOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration<double>(o.timeout_s);
  // The latched state arrives within discovery; without one nobody runs trials.
  constexpr double kNoStateS = 10.0;
  const auto no_state = start + std::chrono::duration<double>(std::min(kNoStateS, o.timeout_s));
  auto next_line = start + std::chrono::duration<double>(o.progress_s);
  // One participant's wait; secured, without a state kRejoinAfter after joining it asks
  // to join again (with_rejoin, console.hpp).
  auto wait_on = [&](dds::Participant& participant, bool may_rejoin) -> int {
    const decltype(deadline) rejoin_at = Clock::now() + kRejoinAfter;
    std::mutex m;
    std::condition_variable cv;
    std::optional<bool> active;  // of the newest SessionState
    std::map<std::string, msg::Heartbeat> last;
    dds::Reader<msg::SessionState> state_reader(participant, [&](const msg::SessionState& s, const auto&) {
      std::lock_guard lock(m);
      active = s.trial_active();
      cv.notify_all();
    });
    std::optional<dds::Reader<msg::Heartbeat>> heartbeat_reader;
    if (o.progress_s > 0) {
      heartbeat_reader.emplace(participant, [&](const msg::Heartbeat& hb, const auto&) {
        std::lock_guard lock(m);
        last[hb.name().to_string()] = hb;
      });
    }
    std::unique_lock lock(m);
    for (;;) {
      auto until = active.has_value() ? deadline : no_state;
      if (!active.has_value() && may_rejoin) until = std::min(until, rejoin_at);
      if (o.progress_s > 0) until = std::min(until, next_line);
      cv.wait_until(lock, until, [&] { return active.has_value() && !*active; });
      if (active.has_value() && !*active) return kExitOk;
      const auto now = Clock::now();
      if (!active.has_value() && now >= no_state) {
        std::cerr << "vfctl trial wait: no SessionState from experiment-logger within " << kNoStateS
                  << " s on domain " << participant.domain_id() << "\n";
        return kExitFailure;
      }
      if (now >= deadline) {
        std::cerr << "vfctl trial wait: the trial still runs after " << o.timeout_s << " s\n";
        return kExitFailure;
      }
      if (!active.has_value() && may_rejoin && now >= rejoin_at) return kJoinAgain;
      if (o.progress_s > 0 && now >= next_line) {
        const double elapsed = std::chrono::duration<double>(now - start).count();
        const std::string line = progress_line(last, elapsed);
        std::cout << (line.empty() ? "waiting for the heartbeats" : line) << std::endl;
        while (next_line <= now) next_line += std::chrono::duration<double>(o.progress_s);
      }
    }
  };
  return with_rejoin(console, "trial wait: no SessionState", wait_on);
}

}  // namespace

void add_session(CLI::App& app, Command& chosen) {
  auto* session = app.add_subcommand("session", "Opens or closes experiment-logger's session");
  session->require_subcommand(1);
  auto id = std::make_shared<std::string>();
  auto* start = session->add_subcommand("start", "Opens session ID (default: one generated from the UTC time)");
  start->add_option("ID", *id, "session id");
  on_chosen(start, chosen, id, [](Console& console, const std::string& session_id) {
    auto c = to_logger(msg::COMMAND_SESSION_START);
    c.text(session_id);
    return send_command(console, c);
  });
  session->add_subcommand("stop", "Closes the session")->callback([&chosen] {
    chosen = [](Console& console) { return send_command(console, to_logger(msg::COMMAND_SESSION_STOP)); };
  });

  auto* trial = app.add_subcommand("trial", "Starts or stops a trial; the stop replies with its metrics");
  trial->require_subcommand(1);
  auto t = std::make_shared<TrialStartOptions>();
  auto* trial_start = trial->add_subcommand("start", "Starts a trial of the open session");
  trial_start->add_option("--subject", t->subject, "subject id")
      ->required()
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            return s.size() <= kMaxSubject ? "" : "is at most " + std::to_string(kMaxSubject) + " characters long";
          },
          "S"));
  trial_start->add_option("--task", t->task, "the task of the paper (1, 2 or 3)")
      ->required()
      ->check(one_of({"1", "2", "3"}));
  trial_start->add_option("--condition", t->condition, "free (fixture off) or vf")
      ->required()
      ->check(one_of({"free", "vf"}));
  on_chosen(trial_start, chosen, t, [](Console& console, const TrialStartOptions& o) {
    auto c = to_logger(msg::COMMAND_TRIAL_START);
    c.subject(o.subject);
    c.task(static_cast<std::uint32_t>(o.task[0] - '0'));
    c.condition(o.condition == "vf" ? msg::CONDITION_VF : msg::CONDITION_FREE);
    return send_command(console, c);
  });

  auto outcome = std::make_shared<std::string>("completed");
  auto* trial_stop = trial->add_subcommand("stop", "Stops the trial; replies with its metrics (docs/logger.md)");
  trial_stop->add_option("--outcome", *outcome, "how the trial ended")
      ->check(one_of({"completed", "aborted"}))
      ->capture_default_str();
  on_chosen(trial_stop, chosen, outcome, [](Console& console, const std::string& how) {
    auto c = to_logger(msg::COMMAND_TRIAL_STOP);
    c.text(how);
    return send_command(console, c, 60.0);  // the metrics are computed before the reply
  });

  auto w = std::make_shared<TrialWaitOptions>();
  auto* trial_wait = trial->add_subcommand(
      "wait", "Waits until no trial runs; exit 1 if one still runs after --timeout seconds");
  trial_wait->add_option("--timeout", w->timeout_s, "seconds to wait at most")->check(kSeconds)->capture_default_str();
  trial_wait->add_option("--progress", w->progress_s,
                         "every this many seconds, a line on stdout: simulated trial time, rate, "
                         "sim-operator's and robot-driver's status (0: none)")
      ->check(kSeconds)
      ->capture_default_str();
  on_chosen(trial_wait, chosen, w, run_trial_wait);
}

}  // namespace avf::vfctl
