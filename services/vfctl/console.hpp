// What vfctl's command groups share. Each group (status.cpp, echo_pub.cpp, path.cpp, ...)
// adds its subcommands to the CLI11 app; the subcommand chosen on the command line
// leaves its command in `chosen`, and main() runs it once parsing has succeeded, so a
// bad command line is reported (exit 2) before anything joins the DDS domain.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "avf/dds/participant.hpp"

namespace avf::vfctl {

// Exit codes (docs/running.md, "vfctl"); scripts and tests rely on them.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // the command ran and failed: no reply, refused, bad file
inline constexpr int kExitUsage = 2;    // bad command line, unknown topic, malformed sample
inline constexpr int kExitMissing = 3;  // status --expect: a process is missing or not running

// The global part of the command line, and the DDS participant of the online commands.
class Console {
 public:
  Console(int domain_id, std::filesystem::path profiles_file, dds::SecurityOptions security = {},
          std::vector<std::string> peers = {}, std::string discovery_server = {})
      : domain_id_(domain_id),
        profiles_file_(std::move(profiles_file)),
        security_(std::move(security)),
        peers_(std::move(peers)),
        discovery_server_(std::move(discovery_server)) {}

  int domain_id() const { return domain_id_; }
  bool secure() const { return security_.enabled; }
  // Joins the domain on first use (offline commands never do). Throws dds::DdsError.
  dds::Participant& participant();
  // Leaves the domain; the next participant() joins again as a new participant (a new
  // GUID, so every peer authenticates it afresh). Every endpoint on the old one must be
  // gone.
  void rejoin() { participant_.reset(); }

 private:
  int domain_id_;
  std::filesystem::path profiles_file_;
  dds::SecurityOptions security_;
  std::vector<std::string> peers_;
  std::string discovery_server_;
  std::unique_ptr<dds::Participant> participant_;
};

using Command = std::function<int(Console&)>;

// Makes `sub` leave `run(console, *options)` in `chosen` when it is the subcommand given.
// `options` holds the values CLI11 binds while parsing; the callback keeps it alive.
template <class Options, class Run>
void on_chosen(CLI::App* sub, Command& chosen, std::shared_ptr<Options> options, Run run) {
  sub->callback([&chosen, options, run] {
    chosen = [options, run](Console& console) { return run(console, *options); };
  });
}

// The command groups.
void add_status(CLI::App& app, Command& chosen);    // status
void add_echo_pub(CLI::App& app, Command& chosen);  // echo, pub, topics
void add_path(CLI::App& app, Command& chosen);      // path list|select|delete|import|record|fit
void add_emg(CLI::App& app, Command& chosen);       // emg calibrate|process
void add_fixture(CLI::App& app, Command& chosen);   // fixture on|off|replay, robot reset
void add_session(CLI::App& app, Command& chosen);   // session start|stop, trial start|stop
void add_export(CLI::App& app, Command& chosen);    // export

// Option checks shared by the groups (a failed check is a usage error, exit 2). Their
// messages read after the option's name: "--wait takes seconds ...", the wording the
// scripts and tests have always seen.
std::optional<double> parse_seconds(const std::string& text);  // finite and >= 0
extern const CLI::Validator kSeconds;          // finite, >= 0
extern const CLI::Validator kPositiveInteger;  // 1, 2, ...
// Exactly one of `choices`: "must be free or vf (got 'x')".
CLI::Validator one_of(std::vector<std::string> choices);
// Whether `name` is a topic of topics.hpp; if not, says so (exit 2 follows).
bool known_topic(const std::string& command, const std::string& name);

// Sends a SessionCommand (to its owner, dds::command_owner, unless a target is set) and
// waits up to `timeout_s` for the CommandReply with its id, sending it again while none
// has come; prints the reply. kExitOk if the reply says ok, kExitFailure if it refuses,
// nothing reads commands, or no reply comes in time. With DDS Security, a console that
// has not heard the addressed service's heartbeat 3 s after joining (a Fast DDS 2.9
// handshake that stalled between the two, docs/security.md) joins again as a new
// participant, up to twice, and sends the same command id (answered once).
int send_command(Console& console, msg::SessionCommand cmd, double timeout_s = 10.0);
// The same for a fixture parameter request (FixtureParameters with a request_id, chosen
// here if 0): fixture-controller answers it, applied or refused with the reason.
int send_parameters(Console& console, msg::FixtureParameters set, double timeout_s = 10.0);
// A correlation id for a command or request: the time, with the pid in the top bits.
std::uint64_t new_request_id();

// A secured console can sit on the losing side of a Fast DDS 2.9 handshake that stalled
// (docs/security.md): joined, and never hearing the service it waits for. An attempt
// returns kJoinAgain when, allowed to (`may_rejoin`), it saw no sign of that service
// kRejoinAfter after joining; with_rejoin then leaves the domain and runs it again on a
// new participant, kJoins participants at most, saying "vfctl: <missing> 3 s after
// joining; joining the domain again" first. Unsecured, `may_rejoin` is always false.
inline constexpr int kJoinAgain = -1;
inline constexpr int kJoins = 3;
inline constexpr std::chrono::seconds kRejoinAfter{3};
int with_rejoin(Console& console, const std::string& missing,
                const std::function<int(dds::Participant&, bool may_rejoin)>& attempt);

}  // namespace avf::vfctl
