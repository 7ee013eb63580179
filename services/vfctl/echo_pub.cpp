// vfctl echo, pub and topics: any topic of topics.hpp, as JSON lines.
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <thread>

#include "avf/core/escape.hpp"
#include "avf/dds/json.hpp"
#include "avf/dds/topics.hpp"
#include "console.hpp"

namespace avf::vfctl {
namespace {

struct EchoOptions {
  std::string topic;
  std::uint64_t count = 0;  // 0: unlimited
  double timeout_s = 0;     // 0: none
};

int run_echo(Console& console, const EchoOptions& o) {
  if (!known_topic("echo", o.topic)) return kExitUsage;
  auto& participant = console.participant();
  int rc = kExitOk;
  dds::with_topic_type(o.topic, [&]<class T>() {
    std::mutex m;
    std::condition_variable cv;
    std::uint64_t printed = 0;
    dds::Reader<T> reader(participant, [&](const T& sample, const auto&) {
      std::lock_guard lock(m);
      if (o.count != 0 && printed >= o.count) return;
      std::cout << dds::to_json(sample).dump() << std::endl;
      ++printed;
      cv.notify_all();
    });
    std::unique_lock lock(m);
    auto done = [&] { return o.count != 0 && printed >= o.count; };
    if (o.timeout_s > 0) {
      cv.wait_for(lock, std::chrono::duration<double>(o.timeout_s), done);
    } else {
      cv.wait(lock, done);
    }
    if (o.count != 0 && printed < o.count) {
      std::cerr << "vfctl echo: " << printed << " of " << o.count << " samples within " << o.timeout_s
                << " s\n";
      rc = kExitFailure;
    }
  });
  return rc;
}

struct PubOptions {
  std::string topic;
  std::string json;
  double timeout_s = 10;
};

// Every other topic: written once a reader has matched; on a reliable topic, success
// means every matched reader acknowledged the sample.
template <class T>
int publish_sample(Console& console, const PubOptions& o, const T& sample) {
  auto& participant = console.participant();
  dds::Writer<T> writer(participant);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (writer.matched_readers() == 0 && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::size_t readers = writer.matched_readers();
  if (readers == 0) {
    std::cerr << "vfctl pub: nothing reads " << o.topic << " on domain " << participant.domain_id()
              << ": not sent\n";
    return kExitFailure;
  }
  // The reader's side of a match can lag the writer's: give it a moment.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  if (!writer.write(sample)) {
    std::cerr << "vfctl pub: the middleware refused the write\n";
    return kExitFailure;
  }
  const bool reliable =
      writer.raw().get_qos().reliability().kind == eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
  if (!reliable) {
    std::cout << "vfctl pub: written to " << readers << " matched readers (" << o.topic
              << " is best-effort: delivery is not confirmed)\n";
    return kExitOk;
  }
  const auto timeout = eprosima::fastrtps::Duration_t(o.timeout_s);
  if (writer.raw().wait_for_acknowledgments(timeout) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    std::cerr << "vfctl pub: not acknowledged by every reader of " << o.topic << " within " << o.timeout_s
              << " s\n";
    return kExitFailure;
  }
  std::cout << "vfctl pub: delivered to " << writer.matched_readers() << " readers\n";
  return kExitOk;
}

int run_pub(Console& console, const PubOptions& o) {
  if (!known_topic("pub", o.topic)) return kExitUsage;
  int rc = kExitOk;
  dds::with_topic_type(o.topic, [&]<class T>() {
    T sample;
    try {
      dds::from_json(nlohmann::json::parse(o.json), sample);
    } catch (const std::exception& e) {
      std::cerr << "vfctl pub: bad sample for " << o.topic << ": " << escaped(e.what(), 300) << "\n";
      rc = kExitUsage;
      return;
    }
    // Commands and parameter requests wait for their answer, not just for delivery.
    if constexpr (std::is_same_v<T, msg::SessionCommand>) {
      rc = send_command(console, sample, o.timeout_s);
    } else if constexpr (std::is_same_v<T, msg::FixtureParameters>) {
      rc = send_parameters(console, sample, o.timeout_s);
    } else {
      rc = publish_sample(console, o, sample);
    }
  });
  return rc;
}

}  // namespace

void add_echo_pub(CLI::App& app, Command& chosen) {
  auto e = std::make_shared<EchoOptions>();
  auto* echo = app.add_subcommand("echo", "Prints samples of TOPIC as JSON lines");
  echo->footer("Without --count it prints until stopped. Exits 1 if fewer than N samples arrive\n"
               "within --timeout seconds.");
  echo->add_option("TOPIC", e->topic, "topic name (vfctl topics lists them)")->required();
  echo->add_option("--count", e->count, "stop after N samples")->check(kPositiveInteger);
  echo->add_option("--timeout", e->timeout_s, "give up after S seconds (0: never)")->check(kSeconds);
  on_chosen(echo, chosen, e, run_echo);

  auto p = std::make_shared<PubOptions>();
  auto* pub = app.add_subcommand("pub", "Publishes one sample of TOPIC (absent fields keep their defaults)");
  pub->add_option("TOPIC", p->topic, "topic name (vfctl topics lists them)")->required();
  pub->add_option("JSON", p->json, "the sample, e.g. '{\"drive\": 0.5}'")->required();
  pub->add_option("--timeout", p->timeout_s, "seconds to wait for the delivery or the reply (default 10)")
      ->check(kSeconds);
  pub->footer("Fields not given keep their defaults; an unknown field, a value out of its type's range or a\n"
              "non-finite number is refused (exit 2). avf/session_command and avf/fixture_parameters wait for\n"
              "the service's reply (exit 1 if it refuses or none comes); other reliable topics for every\n"
              "matched reader's acknowledgement; nothing is sent when no reader matches (exit 1).");
  on_chosen(pub, chosen, p, run_pub);

  auto* topics_cmd = app.add_subcommand("topics", "Lists every topic with its type and QoS profile");
  topics_cmd->callback([&chosen] {
    chosen = [](Console&) {
      for (const auto& t : topics::kAll) std::cout << t.name << "  " << t.type << "  " << t.qos << "\n";
      return kExitOk;
    };
  });
}

}  // namespace avf::vfctl
