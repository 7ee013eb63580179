// vfctl session and trial: experiment-logger's sessions and trials (docs/logger.md).
// Arguments are checked here too, so a typo is reported (exit 2) before anything goes
// over DDS.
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
    return send_command(console.participant(), c);
  });
  session->add_subcommand("stop", "Closes the session")->callback([&chosen] {
    chosen = [](Console& console) { return send_command(console.participant(), to_logger(msg::COMMAND_SESSION_STOP)); };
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
    return send_command(console.participant(), c);
  });

  auto outcome = std::make_shared<std::string>("completed");
  auto* trial_stop = trial->add_subcommand("stop", "Stops the trial; replies with its metrics (docs/logger.md)");
  trial_stop->add_option("--outcome", *outcome, "how the trial ended")
      ->check(one_of({"completed", "aborted"}))
      ->capture_default_str();
  on_chosen(trial_stop, chosen, outcome, [](Console& console, const std::string& how) {
    auto c = to_logger(msg::COMMAND_TRIAL_STOP);
    c.text(how);
    return send_command(console.participant(), c, 60.0);  // the metrics are computed before the reply
  });
}

}  // namespace avf::vfctl
