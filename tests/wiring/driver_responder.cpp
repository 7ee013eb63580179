// A scripted peer of avf-robot-driver over DDS: answers every RobotState(k) with a
// HandWrench(k) (a slow circle of a few newtons, a function of k only) and a
// FixtureCommand(k) (a spring toward the start tip, a function of the state only), and
// records the trajectory it saw. Used by robot_driver_clock_test.sh (lockstep and real
// time give the same trajectory; silence and bad commands are caught by the watchdog)
// and by bench_robot_driver_lockstep (ticks per second with a trivial responder).
//
// usage: driver_responder --ticks N [--out FILE.csv] [--silent FROM:TO] [--nan-at K,K,...]
//                         [--huge-at K,...] [--no-wrench] [--timeout S] [--replay-missed FILE.csv]
//                         [--observe] [--wrench-only]
// --circle R,T: instead of the scripted push, a stiff hand (2000 N/m, 60 N*s/m) leads the
//   tip around a horizontal circle of radius R [m] and period T [s] of simulated time,
//   starting at the first tip position (the circle's centre is R to its -x side), with
//   zero fixture force: a kinesthetic demonstration along a known curve.
// --replay-missed: stay silent (command and/or wrench) exactly at the ticks where the run
// recorded in FILE.csv missed them (its missed_inputs column), to reproduce that run.
// --wrench-only: answers the hand wrench only, as sim-operator does (no FixtureCommand
// writer): beside a command-only responder, two peers as in the simulated lab.
// --observe: no writers at all (the driver's readers must not count it as a peer): only
//   records the states, with the wall clock (CLOCK_REALTIME, like `date +%s%N`) at which
//   each arrived (column recv_ns), and prints "mode M seq K recv_ns T" whenever the mode
//   changes and "seen K" every 1000 states, flushed (for a script to wait on).
// Prints "ticks T wall_s W rate_hz R" and exits 0 once state N-1 was answered (seen).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "avf/dds/participant.hpp"
#include "avf/core/periodic_loop.hpp"

namespace {

std::set<std::uint64_t> parse_list(const std::string& s) {
  std::set<std::uint64_t> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.insert(std::stoull(item));
  return out;
}

struct Row {
  std::uint64_t seq;
  std::int64_t stamp_ns;
  int mode;
  double tip[3];
  double f_ve[3];
  double f_h[3];
  bool in_contact;
  std::uint32_t missed_inputs;
  std::int64_t recv_ns;  // CLOCK_REALTIME at reception
};

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  namespace dds = avf::dds;
  namespace msg = avf::msg;
  std::uint64_t ticks = 1000;
  std::string out_path;
  std::uint64_t silent_from = 0, silent_to = 0;
  std::set<std::uint64_t> nan_at, huge_at, quiet_command, quiet_wrench;
  bool wrench = true, observe = false, wrench_only = false;
  double circle_r = 0, circle_T = 0;
  double timeout_s = 120;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "driver_responder: " << a << " needs a value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--ticks") ticks = std::stoull(next());
    else if (a == "--out") out_path = next();
    else if (a == "--silent") {
      const std::string v = next();
      const auto colon = v.find(':');
      silent_from = std::stoull(v.substr(0, colon));
      silent_to = std::stoull(v.substr(colon + 1));
    } else if (a == "--nan-at") nan_at = parse_list(next());
    else if (a == "--huge-at") huge_at = parse_list(next());
    else if (a == "--no-wrench") wrench = false;
    else if (a == "--observe") observe = true;
    else if (a == "--wrench-only") wrench_only = true;
    else if (a == "--timeout") timeout_s = std::stod(next());
    else if (a == "--circle") {
      const std::string v = next();
      circle_r = std::stod(v.substr(0, v.find(',')));
      circle_T = std::stod(v.substr(v.find(',') + 1));
      if (!(circle_r > 0 && circle_T > 0)) {
        std::cerr << "driver_responder: --circle needs R > 0 and T > 0\n";
        return 2;
      }
    }
    else if (a == "--replay-missed") {
      std::ifstream in(next());
      std::string line;
      std::getline(in, line);  // header; missed_inputs is the last column
      while (std::getline(in, line)) {
        const std::uint64_t s = std::stoull(line.substr(0, line.find(',')));
        const auto m = static_cast<std::uint32_t>(std::stoul(line.substr(line.rfind(',') + 1)));
        if (s == 0) continue;
        if (m & avf::msg::ROBOT_MISSED_COMMAND) quiet_command.insert(s - 1);
        if (m & avf::msg::ROBOT_MISSED_HAND_WRENCH) quiet_wrench.insert(s - 1);
      }
    }
    else {
      std::cerr << "driver_responder: unknown argument " << a << "\n";
      return 2;
    }
  }

  const char* domain_env = std::getenv("AVF_DOMAIN_ID");
  dds::ParticipantOptions po;
  po.domain_id = domain_env ? std::atoi(domain_env) : 0;
  po.name = "driver-responder";
  dds::Participant participant(po);
  std::optional<dds::Writer<msg::FixtureCommand>> command_writer;
  std::optional<dds::Writer<msg::HandWrench>> wrench_writer;
  if (!observe) {
    if (!wrench_only) command_writer.emplace(participant);
    wrench_writer.emplace(participant);
  }
  int last_mode = -1;

  std::vector<Row> rows(static_cast<std::size_t>(ticks));
  std::vector<char> seen(static_cast<std::size_t>(ticks), 0);
  std::mutex m;
  std::condition_variable cv;
  std::atomic<std::uint64_t> answered{0};
  std::int64_t first_ns = 0, last_ns = 0;
  bool have_origin = false;
  double origin[3] = {0, 0, 0};
  bool done = false;
  msg::FixtureCommand cmd;
  msg::HandWrench hw;

  dds::Reader<msg::RobotState> state_reader(participant, [&](const msg::RobotState& s, const auto&) {
    const std::uint64_t k = s.seq();
    const std::int64_t recv_ns = realtime_ns();
    if (observe) {
      if (static_cast<int>(s.mode()) != last_mode) {
        last_mode = static_cast<int>(s.mode());
        std::printf("mode %d seq %llu recv_ns %lld\n", last_mode, static_cast<unsigned long long>(k),
                    static_cast<long long>(recv_ns));
      }
      if (k % 1000 == 0) std::printf("seen %llu\n", static_cast<unsigned long long>(k));
      std::fflush(stdout);
    }
    if (!have_origin) {
      for (int i = 0; i < 3; ++i) origin[i] = s.tip_position()[static_cast<std::size_t>(i)];
      have_origin = true;
    }
    const bool silent = k >= silent_from && k < silent_to;
    if (wrench_writer && wrench && !quiet_wrench.count(k)) {
      const double t = 1e-3 * static_cast<double>(k);
      hw.stamp_ns(s.stamp_ns());
      hw.seq(k);
      if (circle_r > 0) {
        // Angular speed ramps up over the first second, then 2 pi / T.
        const double w = 2.0 * M_PI / circle_T;
        const double phase = t < 1.0 ? 0.5 * w * t * t : w * (t - 0.5);
        double f[3];
        const double target[3] = {origin[0] - circle_r + circle_r * std::cos(phase),
                                  origin[1] + circle_r * std::sin(phase), origin[2]};
        for (std::size_t i = 0; i < 3; ++i)
          f[i] = 2000.0 * (target[i] - s.tip_position()[i]) - 60.0 * s.tip_velocity()[i];
        hw.force({f[0], f[1], f[2]});
      } else {
        hw.force({2.0 * std::sin(2.0 * M_PI * 0.5 * t), 2.0 * (1.0 - std::cos(2.0 * M_PI * 0.5 * t)), 0.0});
      }
      hw.torque({0.0, 0.0, 0.0});
      wrench_writer->write(hw);
    }
    if (command_writer && !silent && !quiet_command.count(k)) {
      cmd.stamp_ns(s.stamp_ns());
      cmd.seq(k);
      cmd.engaged(true);
      cmd.path_version(1);
      for (std::size_t i = 0; i < 3; ++i)
        cmd.f_ve()[i] = circle_r > 0 ? 0.0 : -300.0 * (s.tip_position()[i] - origin[i]);
      if (nan_at.count(k)) cmd.f_ve()[0] = std::nan("");
      if (huge_at.count(k)) cmd.f_ve()[2] = 1e5;
      command_writer->write(cmd);
    }
    if (k < ticks) {
      Row& r = rows[static_cast<std::size_t>(k)];
      r.seq = k;
      r.stamp_ns = s.stamp_ns();
      r.mode = static_cast<int>(s.mode());
      for (std::size_t i = 0; i < 3; ++i) {
        r.tip[i] = s.tip_position()[i];
        r.f_ve[i] = s.applied_f_ve()[i];
        r.f_h[i] = s.f_h()[i];
      }
      r.in_contact = s.in_contact();
      r.missed_inputs = s.missed_inputs();
      r.recv_ns = recv_ns;
      if (!seen[static_cast<std::size_t>(k)]) {
        seen[static_cast<std::size_t>(k)] = 1;
        const auto n = answered.fetch_add(1) + 1;
        const std::int64_t now = avf::monotonic_ns();
        if (n == 1) first_ns = now;
        last_ns = now;
      }
    }
    if (k + 1 >= ticks) {
      std::lock_guard lock(m);
      done = true;
      cv.notify_all();
    }
  });

  {
    std::unique_lock lock(m);
    if (!cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return done; })) {
      std::cerr << "driver_responder: only " << answered.load() << " of " << ticks << " states within "
                << timeout_s << " s\n";
      return 1;
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the last answers leave
  const double wall = 1e-9 * static_cast<double>(last_ns - first_ns);
  const std::uint64_t n = answered.load();
  std::printf("ticks %llu wall_s %.3f rate_hz %.1f\n", static_cast<unsigned long long>(n), wall,
              wall > 0 ? static_cast<double>(n - 1) / wall : 0.0);
  if (!out_path.empty()) {
    std::ofstream f(out_path);
    // missed_inputs stays the last column (--replay-missed reads it there).
    f << "seq,stamp_ns,recv_ns,mode,tip_x,tip_y,tip_z,f_ve_x,f_ve_y,f_ve_z,f_h_x,f_h_y,f_h_z,in_contact,missed_inputs\n";
    f.precision(17);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!seen[i]) continue;
      const Row& r = rows[i];
      f << r.seq << ',' << r.stamp_ns << ',' << r.recv_ns << ',' << r.mode << ',' << r.tip[0] << ',' << r.tip[1] << ','
        << r.tip[2] << ',' << r.f_ve[0] << ',' << r.f_ve[1] << ',' << r.f_ve[2] << ',' << r.f_h[0] << ','
        << r.f_h[1] << ',' << r.f_h[2] << ',' << (r.in_contact ? 1 : 0) << ',' << r.missed_inputs << '\n';
    }
  }
  return 0;
}
