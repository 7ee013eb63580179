#include "console.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <set>
#include <thread>

#include "avf/core/periodic_loop.hpp"

namespace avf::vfctl {

dds::Participant& Console::participant() {
  if (!participant_) {
    dds::ParticipantOptions o;
    o.domain_id = domain_id_;
    o.name = "vfctl";
    o.profiles_file = profiles_file_;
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

int send_command(dds::Participant& participant, msg::SessionCommand cmd, double timeout_s) {
  cmd.stamp_ns(wall_clock_ns());
  // Unique enough across vfctl processes: the time, with the pid in the top bits.
  cmd.command_id(static_cast<std::uint64_t>(wall_clock_ns()) ^
                 (static_cast<std::uint64_t>(::getpid()) << 48));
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

}  // namespace avf::vfctl
