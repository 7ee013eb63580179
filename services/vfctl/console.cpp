#include "console.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <mutex>
#include <set>
#include <thread>

#include "avf/core/periodic_loop.hpp"
#include "avf/dds/command_responder.hpp"

namespace avf::vfctl {

dds::Participant& Console::participant() {
  if (!participant_) {
    dds::ParticipantOptions o;
    o.domain_id = domain_id_;
    o.name = "vfctl";
    o.profiles_file = profiles_file_;
    o.security = security_;
    o.peers = peers_;
    o.discovery_server = discovery_server_;
    participant_ = std::make_unique<dds::Participant>(o);
  }
  return *participant_;
}

std::optional<double> parse_seconds(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v < 0) return std::nullopt;
  return v;
}

const CLI::Validator kSeconds(
    [](std::string& text) -> std::string {
      return parse_seconds(text) ? "" : "takes seconds (a finite number >= 0, got '" + text + "')";
    },
    "SECONDS");

const CLI::Validator kPositiveInteger(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
      const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
      return digits && *end == '\0' && v >= 1 ? "" : "takes a positive integer (got '" + text + "')";
    },
    "N >= 1");

CLI::Validator one_of(std::vector<std::string> choices) {
  std::string list;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
  }
  return CLI::Validator(
      [choices, list](std::string& text) -> std::string {
        for (const auto& c : choices) if (text == c) return "";
        return "must be " + list + " (got '" + text + "')";
      },
      "{" + list + "}");
}

bool known_topic(const std::string& command, const std::string& name) {
  if (dds::with_topic_type(name, []<class T>() {})) return true;
  std::cerr << "vfctl " << command << ": unknown topic '" << name << "' (vfctl topics lists them)\n";
  return false;
}

std::uint64_t new_request_id() {
  // Unique enough across vfctl processes: the time, with the pid in the top bits.
  return static_cast<std::uint64_t>(wall_clock_ns()) ^ (static_cast<std::uint64_t>(::getpid()) << 48);
}

namespace {

using Clock = std::chrono::steady_clock;

// Waits for the CommandReply to `id`, calling `send` at once and again after 0.25, 0.5, 1,
// 1, ... s while none has come: a command lost to a late match or a dropped sample is
// sent again, and the responder answers a repeat with its first reply without acting
// twice (dds::CommandResponder). Prints the reply; the exit code says what it was.
// `may_rejoin` (with `service` named): returns kJoinAgain instead of waiting on when no
// reply came and this participant has heard no heartbeat of `service` kRejoinAfter after
// joining: the two are not talking; the same id from a new participant is answered once.
int await_reply(dds::Participant& participant, std::uint64_t id, const std::function<bool()>& send,
                const std::function<std::size_t()>& matched, const std::string& who, double timeout_s,
                Clock::time_point deadline, const std::string& service, bool may_rejoin) {
  std::mutex m;
  std::condition_variable cv;
  std::optional<msg::CommandReply> reply;
  std::atomic<bool> heard{false};
  const auto joined = Clock::now();
  dds::Reader<msg::CommandReply> reader(participant, [&](const msg::CommandReply& r, const auto&) {
    std::lock_guard lock(m);
    if (r.command_id() == id && !reply) {
      reply = r;
      cv.notify_all();
    }
  });
  std::optional<dds::Reader<msg::Heartbeat>> heartbeats;
  if (may_rejoin) {
    heartbeats.emplace(participant, [&](const msg::Heartbeat& hb, const auto&) {
      if (hb.name().to_string() == service) heard.store(true);
    });
  }
  // Discovery first: a command written before any reader matched reaches nobody.
  const auto discovery_end = std::min(deadline, Clock::now() + std::chrono::seconds(5));
  while ((matched() == 0 || reader.matched_writers() == 0) && Clock::now() < discovery_end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (matched() == 0) {
    if (heartbeats && !heard.load()) return kJoinAgain;
    std::cerr << "vfctl: nothing reads " << who << " on domain " << participant.domain_id()
              << ": not sent (is the service running, on this domain?)\n";
    return kExitFailure;
  }
  int sent = 0;
  auto wait = std::chrono::milliseconds(250);
  std::unique_lock lock(m);
  while (!reply) {
    lock.unlock();
    if (send()) ++sent;
    lock.lock();
    const auto until = std::min(deadline, Clock::now() + wait);
    cv.wait_until(lock, until, [&] { return reply.has_value(); });
    if (reply || Clock::now() >= deadline) break;
    if (heartbeats && !heard.load() && Clock::now() - joined >= kRejoinAfter) return kJoinAgain;
    wait = std::min(wait * 2, std::chrono::milliseconds(1000));
  }
  if (!reply) {
    std::cerr << "vfctl: no reply to " << who << " within " << timeout_s << " s (sent " << sent
              << (sent == 1 ? " time" : " times") << " to " << matched() << " matched readers)\n";
    return kExitFailure;
  }
  (reply->ok() ? std::cout : std::cerr) << reply->responder() << ": " << reply->message() << "\n";
  return reply->ok() ? kExitOk : kExitFailure;
}

Clock::time_point deadline_in(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

}  // namespace

int with_rejoin(Console& console, const std::string& missing,
                const std::function<int(dds::Participant&, bool may_rejoin)>& attempt) {
  for (int join = 1;; ++join) {
    const int rc = attempt(console.participant(), console.secure() && join < kJoins);
    if (rc != kJoinAgain) return rc;
    std::cerr << "vfctl: " << missing << " " << kRejoinAfter.count()
              << " s after joining; joining the domain again (DDS Security handshakes of Fast DDS 2.9 can stall,"
                 " docs/security.md)\n";
    console.rejoin();
  }
}

int send_command(Console& console, msg::SessionCommand cmd, double timeout_s) {
  cmd.stamp_ns(wall_clock_ns());
  if (cmd.command_id() == 0) cmd.command_id(new_request_id());
  // Addressed to the owner, so a refusal names it and nobody else acts.
  const char* owner = dds::command_owner(cmd.kind());
  if (cmd.target().size() == 0 && owner != nullptr) cmd.target(owner);
  const std::string service = cmd.target().to_string();
  const std::string who = "command " + dds::command_kind_name(cmd.kind()) + " for " +
                          (service.empty() ? std::string("any service") : service);
  const auto deadline = deadline_in(timeout_s);
  return with_rejoin(console, service + " not heard", [&](dds::Participant& participant, bool may_rejoin) {
    dds::Writer<msg::SessionCommand> writer(participant);
    return await_reply(
        participant, cmd.command_id(), [&] { return writer.write(cmd); }, [&] { return writer.matched_readers(); },
        who, timeout_s, deadline, service, may_rejoin && !service.empty());
  });
}

int send_parameters(Console& console, msg::FixtureParameters set, double timeout_s) {
  if (set.request_id() == 0) set.request_id(new_request_id());
  if (set.requester().size() == 0) set.requester("vfctl");
  const std::string who = "parameter set revision " + std::to_string(set.revision());
  const auto deadline = deadline_in(timeout_s);
  return with_rejoin(console, "fixture-controller not heard", [&](dds::Participant& participant, bool may_rejoin) {
    dds::Writer<msg::FixtureParameters> writer(participant);
    return await_reply(
        participant, set.request_id(), [&] { return writer.write(set); }, [&] { return writer.matched_readers(); },
        who, timeout_s, deadline, "fixture-controller", may_rejoin);
  });
}

}  // namespace avf::vfctl
