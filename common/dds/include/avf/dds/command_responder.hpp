// The answering side of every console command (SessionCommand -> CommandReply): which
// service owns each kind, and a responder that answers every command addressed to its
// service exactly once, refuses the kinds it does not handle with a reason, and answers a
// repeat of a command (a sender retrying after a lost sample or a late match) with the
// same reply without acting again. docs/topics.md, "Commands and replies".
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "avf/dds/participant.hpp"

namespace avf::dds {

// The service that owns `kind`, or nullptr if no service does (an unknown kind).
const char* command_owner(msg::CommandKind kind);
// "trial-stop", ..., or "kind 99" for a value outside the enum.
std::string command_kind_name(msg::CommandKind kind);
// Whether `name` is a service that answers commands.
bool command_service_known(const std::string& name);

// The replies to the last `capacity` commands, by command id: a repeat of a command gets
// the reply it already got (or nothing yet, while it is being carried out). Thread-safe.
class ReplyCache {
 public:
  explicit ReplyCache(std::size_t capacity = 256) : capacity_(capacity) {}
  enum class Seen { kNew, kPending, kAnswered };
  // Registers `id` as pending if new; else says what it is and, if answered, its reply.
  Seen begin(std::uint64_t id, msg::CommandReply* reply);
  // Stores the reply of `id` (registering it if begin() was not called). Returns false
  // if `id` already had a reply (the second answer is not sent).
  bool answer(const msg::CommandReply& reply);

 private:
  struct Entry {
    std::uint64_t id;
    bool answered;
    msg::CommandReply reply;
  };
  Entry* find(std::uint64_t id);
  std::mutex mutex_;
  std::size_t capacity_;
  std::deque<Entry> entries_;
};

struct ResponderOptions {
  // The session owner (experiment-logger) also answers what no service owns: kinds
  // outside the enum and targets that name no service.
  bool answer_unowned = false;
};

class CommandResponder {
 public:
  struct Answer {
    bool ok;
    std::string message;
  };
  // Runs in the middleware's listener thread for each new command this service must
  // answer, of a kind in `kinds`. Returns the answer, or nullopt if the service answers
  // later with reply() (a calibration, a command carried out by another thread).
  using Handler = std::function<std::optional<Answer>(const msg::SessionCommand&)>;
  // Called for a command this service refused without the handler (unknown kind, not
  // handled here), with the reason: for the service's diagnostic.
  using OnRefusal = std::function<void(const msg::SessionCommand&, const std::string&)>;

  CommandResponder(Participant& p, std::string service, std::vector<msg::CommandKind> kinds, Handler handler,
                   OnRefusal on_refusal = {}, ResponderOptions options = {});
  CommandResponder(const CommandResponder&) = delete;
  CommandResponder& operator=(const CommandResponder&) = delete;

  // The answer to `command_id` (after the handler returned nullopt); a second answer to the
  // same command is ignored.
  void reply(std::uint64_t command_id, bool ok, const std::string& message);

  std::uint64_t answered() const { return answered_.load(std::memory_order_relaxed); }
  std::uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }
  std::uint64_t repeats() const { return repeats_.load(std::memory_order_relaxed); }

 private:
  void on_command(const msg::SessionCommand& c);
  void send(const msg::CommandReply& r);

  std::string service_;
  std::vector<msg::CommandKind> kinds_;
  Handler handler_;
  OnRefusal on_refusal_;
  ResponderOptions options_;
  ReplyCache cache_;
  std::mutex write_mutex_;
  Writer<msg::CommandReply> writer_;
  std::atomic<std::uint64_t> answered_{0}, refused_{0}, repeats_{0};
  Reader<msg::SessionCommand> reader_;  // last: no command arrives before the rest exists
};

}  // namespace avf::dds
