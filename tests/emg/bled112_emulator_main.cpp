// avf-bled112-emulator: the emulated BLED112 + Myo (bled112_emulator.hpp) as a program,
// for avf-myo-bridge as a process (tests/wiring/myo_bridge_pty_test.sh) and for trying the
// bridge without hardware (docs/emg.md).
//   avf-bled112-emulator --link PATH --recording FILE [--no-loop] [--drop P,P,...]
//                        [--disconnect-at P,...] [--battery N] [--report FILE]
//                        [--garbage BYTES_PER_S] [--mute]
// Creates a pseudo-terminal, points PATH at it, streams FILE (avf or LibEMG CSV) once
// configured, and on SIGINT/SIGTERM writes its counts as JSON to FILE (or stdout).
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include "avf/emg/emg_recording.hpp"
#include "bled112_emulator.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::set<std::uint64_t> list(const std::string& s) {
  std::set<std::uint64_t> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.insert(std::stoull(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace avf::emg;
  test::EmulatorScript script;
  script.loop = true;
  std::string recording, report;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--link") script.link_path = value();
    else if (a == "--recording") recording = value();
    else if (a == "--no-loop") script.loop = false;
    else if (a == "--drop") script.drop_packets = list(value());
    else if (a == "--disconnect-at") script.disconnect_at = list(value());
    else if (a == "--battery") script.battery = std::stoi(value());
    else if (a == "--report") report = value();
    else if (a == "--garbage") script.garbage_bytes_per_s = std::stod(value());
    else if (a == "--mute") script.mute = true;
    else {
      std::fprintf(stderr, "usage: %s --link PATH --recording FILE [--no-loop] [--drop P,..] "
                   "[--disconnect-at P,..] [--battery N] [--report FILE] [--garbage BYTES_PER_S] [--mute]\n",
                   argv[0]);
      return 2;
    }
  }
  if (script.link_path.empty() || recording.empty()) {
    std::fprintf(stderr, "--link and --recording are required\n");
    return 2;
  }
  try {
    for (const auto& s : read_emg_csv(recording).samples) script.samples.push_back(s.channel);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  test::Bled112Emulator emu(script);
  std::printf("emulated BLED112 on %s\n", emu.port().c_str());
  std::fflush(stdout);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto c = emu.counts();
  std::ostringstream j;
  j << "{\"disconnect_commands\": " << c.disconnect_commands << ", \"scans\": " << c.scans
    << ", \"connects\": " << c.connects << ", \"never_sleep\": " << c.never_sleep << ", \"set_mode\": " << c.set_mode
    << ", \"vibrate\": " << c.vibrate << ", \"battery_cccd\": " << c.battery_cccd << ", \"emg_cccd\": ["
    << c.emg_cccd[0] << ", " << c.emg_cccd[1] << ", " << c.emg_cccd[2] << ", " << c.emg_cccd[3] << "]"
    << ", \"configured\": " << c.configured << ", \"min_write_gap_s\": " << c.min_write_gap_s
    << ", \"packets_sent\": " << c.packets_sent << ", \"packets_dropped\": " << c.packets_dropped
    << ", \"garbage_bytes_sent\": " << c.garbage_bytes_sent << ", \"problems\": " << c.problems.size() << "}\n";
  if (report.empty()) {
    std::cout << j.str();
  } else {
    std::ofstream(report) << j.str();
  }
  for (const auto& p : c.problems) std::fprintf(stderr, "problem: %s\n", p.c_str());
  return 0;
}
