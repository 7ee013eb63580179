// vfctl echo, pub and topics: any topic of topics.hpp, as JSON lines.
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <mutex>
#include <thread>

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
};

int run_pub(Console& console, const PubOptions& o) {
  if (!known_topic("pub", o.topic)) return kExitUsage;
  int rc = kExitOk;
  dds::with_topic_type(o.topic, [&]<class T>() {
    T sample;
    try {
      dds::from_json(nlohmann::json::parse(o.json), sample);
    } catch (const std::exception& e) {
      std::cerr << "vfctl pub: bad sample: " << e.what() << "\n";
      rc = kExitUsage;
      return;
    }
    dds::Writer<T> writer(console.participant());
    // Give discovery a moment so the sample reaches readers that exist now.
    for (int i = 0; i < 100 && writer.matched_readers() == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!writer.write(sample)) {
      std::cerr << "vfctl pub: write failed\n";
      rc = kExitFailure;
      return;
    }
    writer.raw().wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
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
