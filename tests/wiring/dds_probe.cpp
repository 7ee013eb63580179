// A foreign or a wrongly-entitled program on the lab's DDS domain, for the security tests
// (tests/wiring/dds_security_test.sh): it joins with or without DDS Security and tries to
// do what it must not, then prints one JSON line of what it managed.
//
// usage: dds_probe answer  --seconds S [--fve N] [--domain D] [--security-dir DIR --identity NAME]
//        dds_probe publish emg_frame|session_command --seconds S [--rate HZ] [--domain D] [security...]
//        dds_probe count emg_frame|session_command --seconds S [--domain D] [security...]
//        dds_probe datasharing emg_frame|robot_state --seconds S [--domain D] [security...]
//        dds_probe join --seconds S [--domain D] [security...]
//
// answer: reads RobotState and answers every state with a FixtureCommand of its seq that
//   pushes N newtons along x, engaged (the fault the issue found: a stray controller);
//   with no state heard for 10 ms it writes blind commands at 1 kHz, seq counting up.
// publish: writes samples that carry a marker (kEmgMarker in an EmgFrame's flags and
//   lost_samples, kTextMarker in a SessionCommand's subject and text) at HZ (default 200),
//   for a capture of the wire to look for.
// count: reads the topic and counts the samples with the marker (that delivery works).
// join: joins and stays for S seconds, no endpoint (discovery and authentication: "peers").
// datasharing: creates a writer on the topic with its profile's QoS but data sharing ON
//   (Fast DDS's zero-copy delivery between processes of one host): "writer" says whether
//   the middleware allows it under this participant's protection of the topic.
//
// The JSON: "participant", "writer", "reader": "created" or the error; "states_seen",
// "written", "received", "max_matched" (the most readers or writers matched at once),
// "peers" (the most remote participants discovered at once; with security: authenticated)
// and "last_peer_ms" (when that count was first reached, from the participant's creation).
// --participant-profile NAME takes the participant's QoS (its transports) from that profile
// of the profiles file (default avf_participant); --peers A,B and --discovery-server IP:PORT
// as dds.peers and dds.discovery_server.
// Exit 0 whatever was refused (the refusal is the result); 2 on a bad command line.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <nlohmann/json.hpp>

#include "avf/dds/participant.hpp"

using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint32_t kEmgMarkerFlags = 0xC0FFEE42u, kEmgMarkerLost = 0x5EC12E7Au;
constexpr const char* kTextMarker = "AVF-PLAINTEXT-MARKER-S07";

int usage(const std::string& why) {
  std::cerr << "dds_probe: " << why
            << "\nusage: dds_probe answer|join|publish TOPIC|count TOPIC --seconds S [--fve N] [--rate HZ] [--domain D]"
               " [--security-dir DIR --identity NAME]\n";
  return 2;
}

template <class F>
std::string attempt(F&& f) {
  try {
    f();
    return "created";
  } catch (const std::exception& e) {
    return e.what();
  }
}

bool marked(const avf::msg::EmgFrame& f) { return f.flags() == kEmgMarkerFlags && f.lost_samples() == kEmgMarkerLost; }
bool marked(const avf::msg::SessionCommand& c) { return c.subject() == kTextMarker; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage("no mode");
  const std::string mode = argv[1];
  std::string topic;
  int first = 2;
  if (mode == "publish" || mode == "count" || mode == "datasharing") {
    if (argc < 3) return usage(mode + " needs a topic");
    topic = argv[2];
    if (mode == "datasharing" ? topic != "emg_frame" && topic != "robot_state"
                              : topic != "emg_frame" && topic != "session_command")
      return usage("topic is emg_frame or session_command (datasharing: emg_frame or robot_state)");
    first = 3;
  } else if (mode != "answer" && mode != "join") {
    return usage("unknown mode '" + mode + "'");
  }
  double seconds = 3, fve = 4, rate = 200;
  avf::dds::ParticipantOptions po;
  po.name = "dds_probe";
  if (const char* d = std::getenv("AVF_DOMAIN_ID"); d && *d) po.domain_id = std::atoi(d);
  try {
    for (int i = first; i < argc; ++i) {
      const std::string a = argv[i];
      if (i + 1 >= argc) return usage(a + " needs a value");
      const std::string v = argv[++i];
      if (a == "--seconds") seconds = std::stod(v);
      else if (a == "--fve") fve = std::stod(v);
      else if (a == "--rate") rate = std::stod(v);
      else if (a == "--domain") po.domain_id = std::stoi(v);
      else if (a == "--participant-profile") po.participant_profile = v;
      else if (a == "--peers") po.peers = avf::dds::parse_peers(v);
      else if (a == "--discovery-server") po.discovery_server = v;
      else if (a == "--security-dir") {
        po.security.enabled = true;
        po.security.dir = v;
      } else if (a == "--identity") po.security.identity = v;
      else return usage("unknown option " + a);
    }
  } catch (const std::exception&) {
    return usage("a value is not a number");
  }
  if (!(seconds > 0 && seconds < 600) || !(rate > 0 && rate <= 1000)) return usage("--seconds in (0, 600), --rate in (0, 1000]");

  nlohmann::json out;
  out["mode"] = mode;
  out["secure"] = po.security.enabled;
  out["identity"] = po.security.identity;
  // The most remote participants discovered (with security: authenticated) at once, and
  // when that count was first reached: how a stalled handshake shows (one peer fewer than
  // the participants that were started). The most, because peers that stop before this
  // probe does are forgotten again.
  std::atomic<std::size_t> peers{0};
  std::atomic<std::int64_t> last_peer_ms{-1};
  const auto started = Clock::now();
  po.on_peers_changed = [&](std::size_t n) {
    if (n > peers.load()) {
      peers.store(n);
      last_peer_ms.store(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - started).count());
    }
  };
  std::unique_ptr<avf::dds::Participant> participant;
  out["participant"] = attempt([&] { participant = std::make_unique<avf::dds::Participant>(po); });
  if (!participant) {
    std::cout << out.dump() << std::endl;
    return 0;
  }
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  std::size_t max_matched = 0;

  if (mode == "join") {
    std::this_thread::sleep_until(end);
  } else if (mode == "answer") {
    std::unique_ptr<avf::dds::Writer<avf::msg::FixtureCommand>> writer;
    out["writer"] = attempt([&] { writer = std::make_unique<avf::dds::Writer<avf::msg::FixtureCommand>>(*participant); });
    std::atomic<std::uint64_t> states{0}, written{0};
    std::atomic<std::int64_t> last_state_ns{0};
    avf::msg::FixtureCommand cmd;
    cmd.engaged(true);
    cmd.f_ve({fve, 0.0, 0.0});
    std::mutex write_mutex;
    std::unique_ptr<avf::dds::Reader<avf::msg::RobotState>> reader;
    out["reader"] = attempt([&] {
      reader = std::make_unique<avf::dds::Reader<avf::msg::RobotState>>(*participant, [&](const avf::msg::RobotState& s, const auto&) {
        states.fetch_add(1);
        last_state_ns.store(Clock::now().time_since_epoch().count());
        if (!writer) return;
        std::lock_guard lock(write_mutex);
        cmd.seq(s.seq());
        cmd.stamp_ns(s.stamp_ns());
        if (writer->write(cmd)) written.fetch_add(1);
      });
    });
    std::uint64_t blind_seq = 0;
    while (Clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (writer) max_matched = std::max(max_matched, writer->matched_readers());
      const auto since = Clock::now().time_since_epoch().count() - last_state_ns.load();
      if (writer && since > 10'000'000) {  // no state heard: blind commands
        std::lock_guard lock(write_mutex);
        cmd.seq(blind_seq++);
        cmd.stamp_ns(0);
        if (writer->write(cmd)) written.fetch_add(1);
      }
    }
    reader.reset();
    out["states_seen"] = states.load();
    out["written"] = written.load();
  } else if (mode == "publish") {
    const auto period = std::chrono::duration<double>(1.0 / rate);
    std::uint64_t written = 0;
    const auto run = [&]<class T>(T& sample) {
      std::unique_ptr<avf::dds::Writer<T>> writer;
      out["writer"] = attempt([&] { writer = std::make_unique<avf::dds::Writer<T>>(*participant); });
      if (!writer) return;
      auto next = Clock::now();
      while (Clock::now() < end) {
        next += std::chrono::duration_cast<Clock::duration>(period);
        std::this_thread::sleep_until(next);
        max_matched = std::max(max_matched, writer->matched_readers());
        if (writer->write(sample)) ++written;
      }
    };
    if (topic == "emg_frame") {
      avf::msg::EmgFrame f;
      f.flags(kEmgMarkerFlags);
      f.lost_samples(kEmgMarkerLost);
      f.sample_rate_hz(200);
      f.samples().resize(4);
      run(f);
    } else {
      avf::msg::SessionCommand c;
      c.subject(kTextMarker);
      c.text(std::string(kTextMarker) + " questionnaire answers of a subject");
      c.kind(avf::msg::COMMAND_SESSION_START);
      run(c);
    }
    out["written"] = written;
  } else if (mode == "datasharing") {
    const auto try_writer = [&]<class T>() {
      namespace fdds = eprosima::fastdds::dds;
      auto& t = participant->topic(avf::dds::TopicOf<T>::info, new typename avf::dds::TopicOf<T>::pubsub());
      fdds::DataWriterQos qos;
      participant->publisher().get_datawriter_qos_from_profile(std::string(avf::dds::TopicOf<T>::info.qos), qos);
      qos.data_sharing().on("");
      fdds::DataWriter* w = participant->publisher().create_datawriter(&t, qos);
      out["writer"] = w != nullptr ? "created" : "refused";
      if (w != nullptr) participant->publisher().delete_datawriter(w);
    };
    if (topic == "emg_frame") try_writer.operator()<avf::msg::EmgFrame>();
    else try_writer.operator()<avf::msg::RobotState>();
  } else {
    std::atomic<std::uint64_t> received{0}, with_marker{0};
    const auto count = [&]<class T>() {
      std::unique_ptr<avf::dds::Reader<T>> reader;
      out["reader"] = attempt([&] {
        reader = std::make_unique<avf::dds::Reader<T>>(*participant, [&](const T& s, const auto&) {
          received.fetch_add(1);
          if (marked(s)) with_marker.fetch_add(1);
        });
      });
      while (reader && Clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        max_matched = std::max(max_matched, reader->matched_writers());
      }
    };
    if (topic == "emg_frame") count.operator()<avf::msg::EmgFrame>();
    else count.operator()<avf::msg::SessionCommand>();
    out["received"] = received.load();
    out["with_marker"] = with_marker.load();
  }
  out["max_matched"] = max_matched;
  out["peers"] = peers.load();
  out["last_peer_ms"] = last_peer_ms.load();
  std::cout << out.dump() << std::endl;
  return 0;
}
