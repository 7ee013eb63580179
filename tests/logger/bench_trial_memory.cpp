// The logger's resident memory over trials of several lengths (issue 15, the soak: the
// RSS grew in steps at trial stops). A SessionLogger records robot_state rows for twelve
// trials of 25 000-74 000 samples (the soak's 25-74 s trials at 1 kHz), in batches of
// 1000 rows; VmRSS is printed before and after each trial stop, which reads the trial's
// samples and computes its metrics. Not a test (docs/testing.md: memory is measured,
// not asserted); docs/logger.md, "Memory of the trial stop", quotes a run.
// usage: bench_logger_trial_memory [DIR]   (a scratch directory, removed first)
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "avf/logger/session_logger.hpp"

namespace {

std::string vm_rss() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return line.substr(std::strlen("VmRSS:"));
  }
  return "?";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace avf::logger;
  const std::filesystem::path dir =
      argc > 1 ? std::filesystem::path(argv[1]) : std::filesystem::temp_directory_path() / "avf-bench-trial-memory";
  std::filesystem::remove_all(dir);
  TableSchema rs{"robot_state", "avf/robot_state", {}, 1};
  rs.columns = {{"stamp_ns", ColumnType::kInteger}, {"seq", ColumnType::kInteger},
                {"tip_position_0", ColumnType::kReal}, {"tip_position_1", ColumnType::kReal},
                {"tip_position_2", ColumnType::kReal}, {"f_h_0", ColumnType::kReal},
                {"f_h_1", ColumnType::kReal}, {"f_h_2", ColumnType::kReal},
                {"in_contact", ColumnType::kInteger}, {"contact_force", ColumnType::kReal}};
  LoggerOptions o;
  o.database_dir = dir;
  SessionLogger log(o, {rs});
  if (!log.start_session("memory").ok) return 1;
  std::vector<avf::path::Path::Sample> samples;  // a straight 0.2 m path along x
  for (int i = 0; i <= 200; ++i) {
    samples.push_back({i * 1e-3, Eigen::Vector3d(i * 1e-3, 0, 0), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()});
  }
  const auto path = avf::path::Path::from_samples(std::move(samples), false);
  const ReferenceProvider reference = [&path](int, std::string&) {
    MetricsReference r;
    r.path = path;
    r.source = "bench";
    return std::optional<MetricsReference>(r);
  };
  std::cout << "start: VmRSS" << vm_rss() << "\n";
  std::int64_t seq = 0;
  int n = 0;
  for (const int length : {25'000, 60'000, 40'000, 74'000, 50'000, 60'000, 30'000, 74'000, 45'000, 70'000, 74'000, 60'000}) {
    if (!log.start_trial({"bench", 1, "vf"}).ok) return 1;
    for (int i = 0; i < length; ++i, ++seq) {
      Row r;
      r.table = 0;
      r.recv_ns = seq;
      r.writer = 1;
      r.values = {seq * 1'000'000, seq, 0.01 + static_cast<double>(seq % 150) * 1e-3, 2e-3, 0.0, 0.0, 0.3, -0.4,
                  std::int64_t{1}, 1.5};
      while (!log.push(std::move(r))) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // not moved when full
      if (i % 1000 == 999) log.flush();
    }
    log.flush();
    const auto before = vm_rss();
    if (!log.stop_trial("completed", reference).ok) return 1;
    std::cout << "trial " << ++n << " (" << length << " samples): VmRSS before the stop" << before << ", after"
              << vm_rss() << "; trial buffers " << log.stats().trial_buffer_bytes << " B\n";
  }
  std::filesystem::remove_all(dir);
  return 0;
}
