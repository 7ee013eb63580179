// Writes the seeds that are not copies of the project's files (tests/fuzz/make_corpus.sh
// copies those and runs this):
//   myo_link/     whole sessions of a scripted BLED112 dongle with a Myo behind it, in the
//                 target's record format ([dt_ms][n][n bytes]), played against the link
//                 exactly as fuzz_myo_link plays them, so each seed reaches the state it
//                 was recorded in (the dongle's answers follow tests/emg/test_myo_link.cpp);
//   path_json/    the task curves of configs/tasks and analytic demonstrations fitted at
//                 coarse steps (a few KB each), and a table-only path;
//   path_library/ those path files with an active.json after a NUL;
//   topic_json/   for every topic its default sample, behind the topic's byte;
//   csv/          a demonstration of Task 1 as the library stores it (byte 2), and the
//                 LibEMG recording rewritten in the avf EMG format (byte 3).
//
// usage: make_fuzz_seeds CORPUS_DIR SOURCE_DIR
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <type_traits>
#include <vector>

#include "avf/dds/json.hpp"
#include "avf/dds/topics.hpp"
#include "avf/dds/types.hpp"
#include "avf/emg/bgapi.hpp"
#include "avf/emg/emg_recording.hpp"
#include "avf/emg/myo_link.hpp"
#include "avf/path/library.hpp"
#include "avf/path/path.hpp"
#include "avf/path/tasks.hpp"

namespace {

namespace bgapi = avf::emg::bgapi;
namespace myo = avf::emg::myo;
using Bytes = std::vector<std::uint8_t>;
constexpr std::int64_t kMs = 1'000'000;

// The link, driven as fuzz_myo_link drives it, with every step recorded.
struct Recorder {
  myo::MyoLink link;
  std::int64_t now = 0;
  Bytes out;
  std::vector<bgapi::Packet> written;
  avf::emg::EmgFrame frame;
  std::size_t frames = 0;

  Recorder() {
    link.configure(myo::MyoLinkParams{});
    link.start(now);
    drain();
  }
  void drain() {
    bgapi::Bytes tx;
    while (link.pop_tx(tx)) {
      bgapi::Decoder d;
      bgapi::Packet p;
      for (std::size_t i = 0; i < tx.size; ++i) {
        if (d.push(tx.data[i], p)) written.push_back(p);
      }
    }
    while (link.poll(now, frame)) ++frames;
  }
  // One read of `bytes` (may be empty) dt_ms after the previous one.
  void step(std::int64_t dt_ms, const Bytes& bytes) {
    while (dt_ms > 255) {  // longer waits: empty records
      record(255, {});
      dt_ms -= 255;
    }
    record(dt_ms, bytes);
  }
  void record(std::int64_t dt_ms, const Bytes& bytes) {
    out.push_back(static_cast<std::uint8_t>(dt_ms));
    out.push_back(static_cast<std::uint8_t>(bytes.size()));
    out.insert(out.end(), bytes.begin(), bytes.end());
    now += dt_ms * kMs;
    link.feed(bytes, now);
    drain();
    link.tick(now);
    drain();
  }
  void deliver(std::int64_t dt_ms, const bgapi::Packet& p) {
    const auto b = bgapi::encode(p);
    step(dt_ms, Bytes(b.data.begin(), b.data.begin() + static_cast<long>(b.size)));
  }
  void respond(std::uint8_t cls, std::uint8_t id, Bytes payload) {
    deliver(1, bgapi::response(cls, id, payload));
  }
};

const bgapi::Address kMyoMac = *myo::parse_mac("c8:2f:0a:1b:2c:3d");

bgapi::Packet myo_advert() {
  bgapi::ScanResponse s;
  const std::uint8_t adv[] = {0x02, 0x01, 0x06, 0x11, 0x06, 0x42, 0x48, 0x12, 0x4a, 0x7f, 0x2c, 0x48,
                              0x47, 0xb9, 0xde, 0x04, 0xa9, 0x01, 0x00, 0x06, 0xd5};
  std::copy(std::begin(adv), std::end(adv), s.adv_data.begin());
  s.data_length = sizeof adv;
  s.rssi = -55;
  s.packet_type = 4;
  s.sender = kMyoMac;
  return bgapi::scan_response_event(s);
}

bgapi::Packet plain_advert() {
  bgapi::ScanResponse s;
  const std::uint8_t adv[] = {0x02, 0x01, 0x06, 0x03, 0x03, 0x0f, 0x18};
  std::copy(std::begin(adv), std::end(adv), s.adv_data.begin());
  s.data_length = sizeof adv;
  s.sender = *myo::parse_mac("00:11:22:33:44:55");
  return bgapi::scan_response_event(s);
}

// Reset, scan, connect and the whole configuration, up to streaming.
void connect(Recorder& r, bool first) {
  if (first) {
    for (std::uint8_t c = 0; c < 3; ++c) r.respond(3, 0, {c, 0x86, 0x01});
  }
  r.respond(6, 4, {0x81, 0x01});
  r.respond(6, 2, {0x00, 0x00});
  r.step(50, {});
  r.deliver(0, plain_advert());
  r.deliver(0, myo_advert());
  r.respond(6, 4, {0x00, 0x00});
  r.respond(6, 3, {0x00, 0x00, 0x00});
  bgapi::ConnectionStatus cs;
  cs.flags = 0x05;
  cs.address = kMyoMac;
  cs.interval = 6;
  cs.timeout = 64;
  r.deliver(30, bgapi::connection_status_event(cs));
  // never sleep, 4 EMG CCCDs, battery CCCD, set mode, vibrate: response, completion, pace.
  const std::uint16_t handles[] = {myo::kCommandHandle, myo::kEmgCccds[0], myo::kEmgCccds[1],
                                   myo::kEmgCccds[2], myo::kEmgCccds[3], myo::kBatteryCccd,
                                   myo::kCommandHandle, myo::kCommandHandle};
  for (std::uint16_t h : handles) {
    r.respond(4, 5, {0x00, 0x00, 0x00});
    r.deliver(5, bgapi::procedure_completed_event({0, 0, h}));
    r.step(50, {});
  }
  const std::uint8_t battery[] = {87};
  r.deliver(5, bgapi::attribute_value_event(0, myo::kBatteryHandle, 0, battery));
}

bgapi::Packet emg_packet(std::uint64_t k) {
  std::uint8_t v[16];
  for (std::size_t i = 0; i < 16; ++i) v[i] = static_cast<std::uint8_t>((7 * k + 13 * i) % 251);
  return bgapi::attribute_value_event(0, myo::kEmgHandles[k % 4], 1, v);
}

void stream(Recorder& r, std::uint64_t packets, std::uint64_t lose) {
  for (std::uint64_t k = 0; k < packets; ++k) {
    if (k == lose) {
      r.step(10, {});
      continue;
    }
    r.deliver(10, emg_packet(k));
  }
}

void write(const std::filesystem::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  std::printf("%s: %zu bytes\n", file.c_str(), bytes.size());
}

void save(const Recorder& r, const std::filesystem::path& file) {
  std::ofstream(file, std::ios::binary)
      .write(reinterpret_cast<const char*>(r.out.data()), static_cast<std::streamsize>(r.out.size()));
  std::printf("%s: %zu bytes, state %s, %zu frames, %zu packets written\n", file.c_str(), r.out.size(),
              myo::to_string(r.link.state()), r.frames, r.written.size());
}

// Paths fitted at coarse steps: the seeds stay small, the structure is the real one.
void write_paths(const std::filesystem::path& corpus, const std::filesystem::path& configs) {
  namespace path = avf::path;
  std::filesystem::create_directories(corpus / "path_json");
  std::filesystem::create_directories(corpus / "path_library");
  path::FitOptions coarse;
  coarse.resample_step = 2e-3;
  coarse.smoothing_length = 2e-2;
  coarse.table_step = 1e-2;
  std::vector<std::pair<std::string, path::Path>> paths;
  for (const char* task : {"task1.json"}) {
    const auto def = path::load_task(configs / "tasks" / task);
    paths.emplace_back(std::string("task_") + task, path::Path::fit(def.demonstration, coarse));
  }
  {  // an open arc, the tool axis tilted
    std::vector<path::DemoSample> demo;
    for (int i = 0; i <= 400; ++i) {
      const double th = 1.5 * i / 400.0;
      demo.push_back({i * 1e-3, {0.5 + 0.04 * std::cos(th), 0.04 * std::sin(th), 0.05}, {0.2, 0.1, 1.0}});
    }
    paths.emplace_back("arc.json", path::Path::fit(demo, coarse));
  }
  {  // a closed circle
    std::vector<path::DemoSample> demo;
    for (int i = 0; i <= 600; ++i) {
      const double th = 2 * M_PI * i / 600.0;
      demo.push_back({i * 1e-3, {0.5 + 0.03 * std::cos(th), 0.03 * std::sin(th), 0.05}, {0, 0, 1}});
    }
    path::FitOptions closed = coarse;
    closed.closed = true;
    paths.emplace_back("circle_closed.json", path::Path::fit(demo, closed));
  }
  {  // a table only (as a Path message carries it): a straight line, no spline
    std::vector<path::Path::Sample> table;
    for (int k = 0; k <= 5; ++k) {
      table.push_back({0.01 * k, {0.5 + 0.01 * k, 0.0, 0.05}, {1, 0, 0}, {0, 0, 1}});
    }
    paths.emplace_back("line_table_only.json", path::Path::from_samples(table, false));
  }
  for (const auto& [name, p] : paths) {
    const std::string text = p.to_json().dump(1);
    write(corpus / "path_json" / name, text);
    write(corpus / "path_library" / name,
          text + std::string(1, '\0') + R"({"id": "fuzz", "version": 3})" + "\n");
  }
}

// Fills every field of a message: strings to their bound, each sequence to `count`
// elements (themselves filled), numbers left as they are.
struct Fill {
  std::size_t count = 0;
  template <class F>
  void operator()(const char*, F& f) { fill(f); }
  template <class F>
  void fill(F& f) {
    using D = std::remove_cvref_t<F>;
    if constexpr (avf::dds::json_detail::IsFixedString<D>) {
      f = std::string(D::max_size, 'x');
    } else if constexpr (std::is_same_v<D, std::string>) {
      f = "text";
    } else if constexpr (std::is_arithmetic_v<D> || std::is_enum_v<D>) {
      // the default value
    } else if constexpr (avf::dds::HasFields<D, Fill>) {
      avf::dds::visit_fields(f, *this);
    } else {
      if constexpr (requires { f.resize(0); }) f.resize(count);
      for (auto& e : f) fill(e);
    }
  }
};

// The message with every sequence at the largest common length (at most 64) that keeps
// it within the type's serialised bound: the tightest sequence sits exactly at its IDL
// bound, where an off-by-one in a check shows.
template <class T>
T filled_to_bound() {
  typename avf::dds::TopicOf<T>::pubsub type;
  auto make = [](std::size_t n) {
    T m;
    Fill{n}.fill(m);
    return m;
  };
  std::size_t n = 0;
  while (n < 64) {
    T m = make(n + 1);
    if (type.getSerializedSizeProvider(&m)() > type.m_typeSize) break;
    ++n;
  }
  return make(n);
}

// Every topic's default sample and its sample filled to the bound, behind its byte (the
// order of topics::kAll).
void write_topics(const std::filesystem::path& corpus) {
  std::filesystem::create_directories(corpus / "topic_json");
  for (std::size_t i = 0; i < avf::topics::kAll.size(); ++i) {
    const auto& t = avf::topics::kAll[i];
    avf::dds::with_topic_type(t.name, [&]<class T>() {
      std::string name(t.name.substr(t.name.rfind('/') + 1));
      const std::string byte(1, static_cast<char>(i));
      write(corpus / "topic_json" / (name + ".json"), byte + avf::dds::to_json(T{}).dump());
      write(corpus / "topic_json" / (name + "_full.json"), byte + avf::dds::to_json(filled_to_bound<T>()).dump());
    });
  }
}

// CSV seeds in the formats the project writes, from its own data, a few KB each.
void write_csvs(const std::filesystem::path& corpus, const std::filesystem::path& source) {
  std::filesystem::create_directories(corpus / "csv");
  auto demo = avf::path::load_task(source / "configs" / "tasks" / "task1.json").demonstration;
  if (demo.size() > 60) demo.resize(60);
  write(corpus / "csv" / "demo_task1.csv", std::string(1, '\x02') + avf::path::demonstration_to_csv(demo));

  auto rec = avf::emg::read_emg_csv(source / "tests" / "emg" / "data" / "libemg_emg_data_myo.csv");
  rec.samples.resize(std::min<std::size_t>(rec.samples.size(), 80));
  const auto tmp = corpus / "csv" / "emg_avf.csv.tmp";
  avf::emg::write_emg_csv(tmp, rec);
  std::ifstream in(tmp, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(tmp);
  write(corpus / "csv" / "emg_avf_format.csv", std::string(1, '\x03') + text);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_fuzz_seeds CORPUS_DIR SOURCE_DIR\n");
    return 2;
  }
  const std::filesystem::path corpus = argv[1], source = argv[2];
  const std::filesystem::path configs = source / "configs";
  const std::filesystem::path dir = corpus / "myo_link";
  std::filesystem::create_directories(dir);
  {  // connect, stream with one lost packet, the armband goes away, reconnect, stream
    Recorder r;
    connect(r, true);
    stream(r, 40, 10);
    r.deliver(5, bgapi::disconnected_event({0, 0x0208}));
    r.step(500, {});
    connect(r, false);
    stream(r, 12, 100);
    save(r, dir / "session_reconnect.bin");
  }
  {  // connect and stream; the dongle delivers several packets in one read
    Recorder r;
    connect(r, true);
    Bytes burst;
    for (std::uint64_t k = 0; k < 8; ++k) {
      const auto b = bgapi::encode(emg_packet(k));
      burst.insert(burst.end(), b.data.begin(), b.data.begin() + static_cast<long>(b.size));
    }
    r.step(80, burst);
    stream(r, 8, 100);
    save(r, dir / "session_burst.bin");
  }
  {  // the armband never answers the configuration: timeouts and backoff
    Recorder r;
    for (std::uint8_t c = 0; c < 3; ++c) r.respond(3, 0, {c, 0x86, 0x01});
    r.respond(6, 4, {0x81, 0x01});
    r.respond(6, 2, {0x00, 0x00});
    r.deliver(20, myo_advert());
    r.respond(6, 4, {0x00, 0x00});
    r.respond(6, 3, {0x00, 0x00, 0x00});
    r.step(6000, {});
    save(r, dir / "session_timeout.bin");
  }
  write_paths(corpus, configs);
  write_topics(corpus);
  write_csvs(corpus, source);
  return 0;
}
