// bench_emg_latency: the delay from a step in muscle drive to the clutch opening, through
// the real processes (paper Sec. III-A: the 0.5 s moving average; issue 5's benchmark).
// A harness, not a test: it prints figures and asserts nothing.
//
// It starts avf-myo-bridge (synthetic source) and, in turn, avf-intent-estimator with the
// paper's boxcar (0.5 s) and with the low-latency exponential envelope (tau 75 ms), both
// with the same stored calibration, on their own DDS domain. For each, `--steps` times:
// muscle drive 0 until the clutch is closed and the envelope settled, then a step to
// `--level` on all channels; the delay is from publishing the step (the drive the
// synthetic source follows) to receiving the first Activation with the clutch open, on
// this process's monotonic clock: it includes the DDS hops drive -> bridge -> estimator
// -> here and the bridge's 5 ms poll and 10 ms frames.
//
//   bench_emg_latency [--bin DIR] [--qos FILE] [--domain N] [--steps N] [--level X] [--emg-netns NS]
//
// --emg-netns NS starts both services in network namespace NS (`ip netns exec`, root):
// with this process in another one, the drive and the activation cross a network.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "avf/dds/participant.hpp"

extern char** environ;

namespace avf {
namespace {

namespace fs = std::filesystem;

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The services run in network namespace `netns` when it is not empty (`ip netns exec`:
// another emulated host, tests/lab/multihost_test.sh latency).
pid_t spawn(const fs::path& exe, const fs::path& config, int domain, const fs::path& log, const std::string& netns) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  const std::string d = std::to_string(domain);
  std::vector<std::string> args{exe.string(), "--config", config.string(), "--domain", d};
  if (!netns.empty()) args.insert(args.begin(), {"/usr/bin/ip", "netns", "exec", netns});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "cannot start %s\n", exe.c_str());
    std::exit(1);
  }
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

void stop(pid_t pid) {
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

struct Stats {
  double median = 0, min = 0, max = 0, mean = 0;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  Stats s;
  if (v.empty()) return s;
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  s.min = v.front();
  s.max = v.back();
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  return s;
}

}  // namespace
}  // namespace avf

namespace avf {
int bench_main(int argc, char** argv) {
  fs::path bin = fs::read_symlink("/proc/self/exe").parent_path();
  fs::path qos = std::getenv("FASTDDS_DEFAULT_PROFILES_FILE") ? std::getenv("FASTDDS_DEFAULT_PROFILES_FILE")
                                                              : AVF_QOS_FILE;
  int domain = 45, steps = 9;
  double level = 0.6;
  std::string emg_netns;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--bin") bin = v;
    else if (a == "--qos") qos = v;
    else if (a == "--domain") domain = std::stoi(v);
    else if (a == "--steps") steps = std::stoi(v);
    else if (a == "--level") level = std::stod(v);
    else if (a == "--emg-netns") emg_netns = v;
    else {
      std::fprintf(stderr,
                   "usage: bench_emg_latency [--bin DIR] [--qos FILE] [--domain N] [--steps N] [--level X]"
                   " [--emg-netns NS]\n");
      return 2;
    }
  }
  ::setenv("FASTDDS_DEFAULT_PROFILES_FILE", qos.c_str(), 1);
  const fs::path tmp = fs::temp_directory_path() / ("avf-bench-emg-" + std::to_string(::getpid()));
  fs::create_directories(tmp);

  // Synthetic EMG: sigma = rest_noise + full_scale * drive, MAV = sigma * sqrt(2/pi).
  const double rest_noise = 2.0, full_scale = 60.0, k = std::sqrt(2.0 / M_PI);
  const double rest = rest_noise * k, mvc = (rest_noise + full_scale) * k;
  {
    std::ofstream c(tmp / "calibration.json");
    c << "{\"format\": \"avf-emg-calibration\", \"version\": 1, \"subject\": \"bench\", \"stamp_ns\": 0,"
      << " \"smoothing\": \"analytic\", \"rest\": [";
    for (int i = 0; i < 8; ++i) c << (i ? ", " : "") << rest;
    c << "], \"mvc\": [";
    for (int i = 0; i < 8; ++i) c << (i ? ", " : "") << mvc;
    c << "]}\n";
    std::ofstream(tmp / "myo.json") << "{\"myo_bridge\": {\"source\": \"synthetic\", \"synthetic\": {\"rest_noise\": "
                                    << rest_noise << ", \"full_scale\": " << full_scale << "}}}\n";
  }
  struct Config {
    const char* name;
    const char* processing;
  };
  const Config configs[] = {
      {"boxcar 0.5 s (default)", "\"smoothing\": \"boxcar\", \"smoothing_window_s\": 0.5"},
      {"exponential tau 75 ms", "\"smoothing\": \"exponential\", \"smoothing_tau_s\": 0.075"},
  };

  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "bench-emg-latency";
  po.profiles_file = qos;
  dds::Participant participant(po);
  dds::Writer<msg::MuscleDrive> drive_writer(participant);
  std::atomic<bool> clutch_open{false}, calibrated{false};
  std::atomic<std::int64_t> opened_at{0};
  std::atomic<std::uint64_t> activations{0};
  dds::Reader<msg::Activation> reader(participant, [&](const msg::Activation& a, const auto&) {
    const std::int64_t t = now_ns();
    if (a.clutch_open() && !clutch_open.load()) opened_at.store(t);
    clutch_open.store(a.clutch_open());
    calibrated.store(a.calibrated());
    activations.fetch_add(1);
  });
  auto drive = [&](double d) {
    msg::MuscleDrive m;
    m.stamp_ns(now_ns());
    for (std::size_t i = 0; i < 8; ++i) m.drive()[i] = d;
    m.co_contraction(d);
    drive_writer.write(m);
  };
  // Holds the drive at `d` (republished at 50 Hz, as sim-operator does) until `until`.
  auto hold = [&](double d, const std::function<bool()>& until, double timeout_s) {
    const std::int64_t end = now_ns() + static_cast<std::int64_t>(timeout_s * 1e9);
    while (now_ns() < end) {
      drive(d);
      if (until()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  };

  const pid_t bridge = spawn(bin / "avf-myo-bridge", tmp / "myo.json", domain, tmp / "myo.log", emg_netns);
  std::vector<double> results[2];
  for (int c = 0; c < 2; ++c) {
    const fs::path cfg = tmp / ("intent" + std::to_string(c) + ".json");
    std::ofstream(cfg) << "{\"intent\": {\"processing\": {" << configs[c].processing
                       << ", \"threshold_open\": 0.3, \"threshold_close\": 0.3},"
                       << " \"calibration\": {\"file\": \"" << (tmp / "calibration.json").string() << "\"}}}\n";
    const pid_t estimator = spawn(bin / "avf-intent-estimator", cfg, domain, tmp / ("intent" + std::to_string(c) + ".log"), emg_netns);
    activations = 0;
    if (!hold(0.0, [&] { return activations.load() > 50 && calibrated.load(); }, 30)) {
      std::fprintf(stderr, "no calibrated activation from the estimator (logs in %s)\n", tmp.c_str());
      stop(estimator);
      stop(bridge);
      return 1;
    }
    for (int s = 0; s < steps; ++s) {
      // Rest until the clutch is closed, then 1.5 s more: every window holds rest only.
      hold(0.0, [&] { return !clutch_open.load(); }, 10);
      const std::int64_t settled = now_ns() + 1'500'000'000;
      hold(0.0, [&] { return now_ns() >= settled; }, 5);
      opened_at = 0;
      const std::int64_t step = now_ns();
      drive(level);
      if (!hold(level, [&] { return opened_at.load() != 0; }, 5)) {
        std::fprintf(stderr, "%s: the clutch did not open after step %d\n", configs[c].name, s);
        continue;
      }
      results[c].push_back(static_cast<double>(opened_at.load() - step) * 1e-6);
    }
    stop(estimator);
  }
  stop(bridge);
  drive(0.0);

  std::printf("EMG latency: muscle drive step 0 -> %.2f to clutch open (threshold 0.3), through avf-myo-bridge "
              "(synthetic) and avf-intent-estimator over DDS, %d steps each\n",
              level, steps);
  std::printf("%-26s %8s %8s %8s %8s  %s\n", "configuration", "median", "min", "max", "mean", "[ms]");
  Stats st[2];
  for (int c = 0; c < 2; ++c) {
    st[c] = stats(results[c]);
    std::printf("%-26s %8.1f %8.1f %8.1f %8.1f  (n=%zu)\n", configs[c].name, st[c].median, st[c].min, st[c].max,
                st[c].mean, results[c].size());
  }
  if (st[1].median > 0) std::printf("ratio boxcar / exponential (medians): %.2f\n", st[0].median / st[1].median);
  fs::remove_all(tmp);
  return results[0].empty() || results[1].empty() ? 1 : 0;
}
}  // namespace avf

int main(int argc, char** argv) { return avf::bench_main(argc, argv); }
